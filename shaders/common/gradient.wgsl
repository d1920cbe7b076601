// Gradients and surfaceness. Twin: lumivol_core::gradient.

fn gradient_index(v: u32, p: vec3f) -> vec3f {
    let dx = sample_s(v, p + vec3f(1.0, 0.0, 0.0)) - sample_s(v, p - vec3f(1.0, 0.0, 0.0));
    let dy = sample_s(v, p + vec3f(0.0, 1.0, 0.0)) - sample_s(v, p - vec3f(0.0, 1.0, 0.0));
    let dz = sample_s(v, p + vec3f(0.0, 0.0, 1.0)) - sample_s(v, p - vec3f(0.0, 0.0, 1.0));
    return 0.5 * vec3f(dx, dy, dz);
}

fn gradient_world(v: u32, p: vec3f) -> vec3f {
    return volumes[v].gradient_to_world * gradient_index(v, p);
}

fn surfaceness(gradient_magnitude: f32, surface_gradient: f32) -> f32 {
    let x = gradient_magnitude / surface_gradient;
    return 1.0 - exp(-(x * x * x));
}
