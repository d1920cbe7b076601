// Hashing and small vector helpers. Twins: lumivol_core::rng, march::orthonormal_basis.

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn unit_float(v: u32) -> f32 {
    return f32(v >> 8u) * (1.0 / 16777216.0);
}

fn pixel_jitter(seed: u32, x: u32, y: u32) -> f32 {
    return unit_float(pcg_hash(x ^ pcg_hash(y ^ pcg_hash(seed))));
}

// A right-handed orthonormal pair perpendicular to unit `axis` (Duff et al. 2017).
fn orthonormal_basis(axis: vec3f) -> array<vec3f, 2> {
    let sign = select(-1.0, 1.0, axis.z >= 0.0);
    let a = -1.0 / (sign + axis.z);
    let b = axis.x * axis.y * a;
    return array<vec3f, 2>(
        vec3f(1.0 + sign * axis.x * axis.x * a, sign * b, -sign * axis.x),
        vec3f(b, sign + axis.y * axis.y * a, -axis.y),
    );
}

fn linear_to_srgb(v: f32) -> f32 {
    let c = clamp(v, 0.0, 1.0);
    return select(1.055 * pow(c, 1.0 / 2.4) - 0.055, 12.92 * c, c <= 0.0031308);
}
