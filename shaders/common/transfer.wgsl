// The baked transfer function. Twin: lumivol_core::transfer::classify.

struct Material {
    albedo: vec3f,
    sigma: f32,
    scatter: f32,
}

fn classify(v: u32, s: f32) -> Material {
    let x = clamp(s, 0.0, 1.0) * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let t = x - f32(i0);
    let base = volumes[v].lut_offset + i0;
    let e = mix(lut_albedo_sigma[base], lut_albedo_sigma[base + 1u], t);
    let beta = mix(lut_scatter[base], lut_scatter[base + 1u], t);
    return Material(e.rgb, e.a * volumes[v].density, beta);
}

// The majorant brick containing index point `p` (clamped). Twin: MajorantGrid::lookup.
fn majorant_lookup(v: u32, p: vec3f) -> f32 {
    let nb = volumes[v].bricks;
    let b = vec3u(clamp(vec3i(floor(p / BRICK)), vec3i(0), vec3i(nb) - 1));
    return majorants[volumes[v].majorant_offset + b.x + nb.x * (b.y + nb.y * b.z)];
}
