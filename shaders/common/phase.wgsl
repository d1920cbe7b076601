// Henyey–Greenstein. Twin: lumivol_core::phase::hg_phase.

const PI: f32 = 3.14159265358979;
const G_LIMIT: f32 = 0.999;

fn hg_phase(cos_theta: f32, g_in: f32) -> f32 {
    let g = clamp(g_in, -G_LIMIT, G_LIMIT);
    let denom = max(1.0 + g * g - 2.0 * g * clamp(cos_theta, -1.0, 1.0), 1e-12);
    return (1.0 - g * g) / (4.0 * PI * denom * sqrt(denom));
}
