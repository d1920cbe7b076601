// Gradients and surfaceness. Twin: lumivol_core::gradient.

fn surfaceness(gradient_magnitude: f32, surface_gradient: f32) -> f32 {
    let x = gradient_magnitude / surface_gradient;
    return 1.0 - exp(-(x * x * x));
}


// The six taps read the page of p's brick (sample_s_near), and their own only where
// they leave its slot.
fn gradient_index(slot: u32, p: vec3f) -> vec3f {
    let c = page_of(slot, p);
    let dx = sample_s_near(slot, c, p + vec3f(1.0, 0.0, 0.0)) - sample_s_near(slot, c, p - vec3f(1.0, 0.0, 0.0));
    let dy = sample_s_near(slot, c, p + vec3f(0.0, 1.0, 0.0)) - sample_s_near(slot, c, p - vec3f(0.0, 1.0, 0.0));
    let dz = sample_s_near(slot, c, p + vec3f(0.0, 0.0, 1.0)) - sample_s_near(slot, c, p - vec3f(0.0, 0.0, 1.0));
    return 0.5 * vec3f(dx, dy, dz);
}

fn gradient_world(slot: u32, p: vec3f) -> vec3f {
    return volumes[slot].gradient_to_world * gradient_index(slot, p);
}
