// The transfer function's lookup table. Twin: lumivol_core::transfer (classify,
// sigma_at, sigma_integral, mean_sigma).


fn classify(slot: u32, s: f32) -> Material {
    let x = clamp(s, 0.0, 1.0) * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let t = x - f32(i0);
    let base = volumes[slot].lut_offset + i0;
    let e = mix(lut_albedo_sigma[base], lut_albedo_sigma[base + 1u], t);
    let beta = mix(lut_sigma[base].w, lut_sigma[base + 1u].w, t);
    return Material(e.rgb, e.a * volumes[slot].density, beta);
}

// The extinction (per mm, density included) at s, from lut_sigma alone.
fn sigma_at(slot: u32, s: f32) -> f32 {
    let x = clamp(s, 0.0, 1.0) * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let e = lut_sigma[volumes[slot].lut_offset + i0];
    return mix(e.y, e.z, x - f32(i0)) * volumes[slot].density;
}

// The extinction's integral from 0 to the unclamped windowed value s, before density,
// and the extinction there (x, y): one load, no branch.
fn sigma_integral(slot: u32, s: f32) -> vec2f {
    let c = clamp(s, 0.0, 1.0);
    let x = c * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let f = x - f32(i0);
    let e = lut_sigma[volumes[slot].lut_offset + i0];
    let sigma = mix(e.y, e.z, f);
    let inside = e.x + (e.y * f + 0.5 * (e.z - e.y) * f * f) / f32(LUT_SIZE - 1u);
    return vec2f(inside + sigma * (s - c), sigma);
}

// The mean extinction (per mm) of a step whose value runs linearly from sa to sb.
fn mean_sigma(slot: u32, sa: f32, sb: f32) -> f32 {
    let a = sigma_integral(slot, sa);
    let b = sigma_integral(slot, sb);
    let d = sb - sa;
    let flat = abs(d) < MEAN_SIGMA_FLAT || clamp(sa, 0.0, 1.0) == clamp(sb, 0.0, 1.0);
    let mean = select((b.x - a.x) / select(d, 1.0, flat), 0.5 * (a.y + b.y), flat);
    return mean * volumes[slot].density;
}
