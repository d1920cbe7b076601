// One volume's sample: material, gradient, surfaceness. Twin: lumivol_core::sample.

#per_volume

fn sample_volume_SLOT(x: vec3f) -> VolumeSample {
    var vs: VolumeSample;
    vs.valid = false;
    let p = to_index_SLOT(x);
    if !inside_SLOT(p) || majorant_lookup_SLOT(p) == 0.0 || !keeps_SLOT(x) {
        return vs;
    }
    vs.material = classify_SLOT(sample_s_SLOT(p));
    if vs.material.sigma <= 0.0 {
        return vs;
    }
    vs.valid = true;
    regradient_SLOT(x, &vs);
    return vs;
}

// Twin: lumivol_core::sample::regradient.
fn regradient_SLOT(x: vec3f, vs: ptr<function, VolumeSample>) {
    (*vs).gradient = gradient_world_SLOT(to_index_SLOT(x));
    (*vs).surfaceness = surfaceness(length((*vs).gradient), scene.surface_gradient);
}
