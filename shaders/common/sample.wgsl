// One volume's sample: material, gradient, surfaceness. Twin: lumivol_core::sample.


fn sample_volume(slot: u32, x: vec3f) -> VolumeSample {
    var vs = sample_material(slot, x);
    if vs.valid {
        regradient(slot, x, &vs);
    }
    return vs;
}

// Twin: lumivol_core::sample::sample_material. sample_volume without the gradient (zero,
// surfaceness 0): what the march's gathers need of every volume, where only the
// dominant one's gradient is asked for, and only by the shadowed methods.
fn sample_material(slot: u32, x: vec3f) -> VolumeSample {
    var vs: VolumeSample;
    vs.valid = false;
    let p = to_index(slot, x);
    if !inside(slot, p) || majorant_lookup(slot, p) == 0.0 || !keeps(slot, x) {
        return vs;
    }
    vs.material = classify(slot, sample_s(slot, p));
    // As the twin's `sigma <= 0` test: a NaN passes both.
    vs.valid = !(vs.material.sigma <= 0.0);
    return vs;
}

// Twin: lumivol_core::sample::regradient.
fn regradient(slot: u32, x: vec3f, vs: ptr<function, VolumeSample>) {
    (*vs).gradient = gradient_world(slot, to_index(slot, x));
    (*vs).surfaceness = surfaceness(length((*vs).gradient), scene.surface_gradient);
}
