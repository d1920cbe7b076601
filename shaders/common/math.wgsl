// Small numerical helpers. Twin: lumivol_core::math.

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

// (1 - exp(-x L)) / x, and L as x -> 0. Twin: lumivol_core::math::step_integral.
fn step_integral(x: f32, length: f32) -> f32 {
    let xl = x * length;
    if abs(xl) < 1e-4 {
        return length * (1.0 - 0.5 * xl);
    }
    return (1.0 - exp(-xl)) / x;
}
