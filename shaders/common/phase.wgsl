// Henyey–Greenstein. Twin: lumivol_core::phase::hg_phase.

const PI: f32 = 3.14159265358979;
const G_LIMIT: f32 = 0.999;

fn hg_phase(cos_theta: f32, g_in: f32) -> f32 {
    let g = clamp(g_in, -G_LIMIT, G_LIMIT);
    let denom = max(1.0 + g * g - 2.0 * g * clamp(cos_theta, -1.0, 1.0), 1e-12);
    return (1.0 - g * g) / (4.0 * PI * denom * sqrt(denom));
}

// Twin: lumivol_core::phase::hg_sample (an outgoing direction for light travelling
// along unit `dir`, from two uniform numbers).
fn hg_sample(dir: vec3f, g_in: f32, u1: f32, u2: f32) -> vec3f {
    let g = clamp(g_in, -G_LIMIT, G_LIMIT);
    var cos_theta = 1.0 - 2.0 * u1;
    if abs(g) >= 1e-3 {
        let t = (1.0 - g * g) / (1.0 - g + 2.0 * g * u1);
        cos_theta = clamp((1.0 + g * g - t * t) / (2.0 * g), -1.0, 1.0);
    }
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let phi = 2.0 * PI * u2;
    let tb = orthonormal_basis(dir);
    return normalize(sin_theta * (cos(phi) * tb[0] + sin(phi) * tb[1]) + cos_theta * dir);
}
