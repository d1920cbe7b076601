// One volume's sample: material, gradient, surfaceness. Twin: lumivol_core::sample.


fn sample_volume(slot: u32, x: vec3f) -> VolumeSample {
    var vs: VolumeSample;
    vs.valid = false;
    let p = to_index(slot, x);
    if !inside(slot, p) || majorant_lookup(slot, p) == 0.0 || !keeps(slot, x) {
        return vs;
    }
    vs.material = classify(slot, sample_s(slot, p));
    if vs.material.sigma <= 0.0 {
        return vs;
    }
    vs.valid = true;
    regradient(slot, x, &vs);
    return vs;
}

// Twin: lumivol_core::sample::regradient.
fn regradient(slot: u32, x: vec3f, vs: ptr<function, VolumeSample>) {
    (*vs).gradient = gradient_world(slot, to_index(slot, x));
    (*vs).surfaceness = surfaceness(length((*vs).gradient), scene.surface_gradient);
}
