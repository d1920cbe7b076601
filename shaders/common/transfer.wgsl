// The transfer function's lookup table. Twin: lumivol_core::transfer::classify.

#per_volume

fn classify_SLOT(s: f32) -> Material {
    let x = clamp(s, 0.0, 1.0) * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let t = x - f32(i0);
    let base = volumes[SLOT].lut_offset + i0;
    let e = mix(lut_albedo_sigma[base], lut_albedo_sigma[base + 1u], t);
    let beta = mix(lut_scatter[base], lut_scatter[base + 1u], t);
    return Material(e.rgb, e.a * volumes[SLOT].density, beta);
}
