// Gradients and surfaceness. Twin: lumivol_core::gradient.

fn surfaceness(gradient_magnitude: f32, surface_gradient: f32) -> f32 {
    let x = gradient_magnitude / surface_gradient;
    return 1.0 - exp(-(x * x * x));
}

#per_volume

// The six taps read the page of p's brick (sample_s_near), and their own only where
// they leave its slot.
fn gradient_index_SLOT(p: vec3f) -> vec3f {
    let c = page_of(SLOTu, p);
    let dx = sample_s_near_SLOT(c, p + vec3f(1.0, 0.0, 0.0)) - sample_s_near_SLOT(c, p - vec3f(1.0, 0.0, 0.0));
    let dy = sample_s_near_SLOT(c, p + vec3f(0.0, 1.0, 0.0)) - sample_s_near_SLOT(c, p - vec3f(0.0, 1.0, 0.0));
    let dz = sample_s_near_SLOT(c, p + vec3f(0.0, 0.0, 1.0)) - sample_s_near_SLOT(c, p - vec3f(0.0, 0.0, 1.0));
    return 0.5 * vec3f(dx, dy, dz);
}

fn gradient_world_SLOT(p: vec3f) -> vec3f {
    return volumes[SLOT].gradient_to_world * gradient_index_SLOT(p);
}
