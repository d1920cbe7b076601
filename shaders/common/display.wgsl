// Exposure and tone map for 8-bit display targets. Twin: lumivol_core::display.

// Display values in [0, 1] of radiance rgb × scale: mode 0 filmic (Narkowicz's ACES
// fit), 1 clamp. Twin: lumivol_core::display::tone_map.
fn tone_map(rgb: vec3f, scale: f32, mode: u32) -> vec3f {
    let x = max(rgb * scale, vec3f(0.0));
    var y = x;
    if mode == 0u {
        y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
    }
    return clamp(y, vec3f(0.0), vec3f(1.0));
}
