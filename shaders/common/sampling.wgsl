// Sampling a volume slot at index coordinates. Twins: lumivol_core::prepared
// (to_index, sample_s) and volume::inside_box.

// The texel value (normalised) of slot `v` at index coordinates `p`, trilinear,
// clamped to the edge. Texel centres sit at integer index coordinates.
fn fetch(v: u32, p: vec3f) -> f32 {
    let uvw = (p + 0.5) / volumes[v].dims;
    switch v {
        case 0u: { return textureSampleLevel(vol0, volume_sampler, uvw, 0.0).r; }
        case 1u: { return textureSampleLevel(vol1, volume_sampler, uvw, 0.0).r; }
        case 2u: { return textureSampleLevel(vol2, volume_sampler, uvw, 0.0).r; }
        case 3u: { return textureSampleLevel(vol3, volume_sampler, uvw, 0.0).r; }
        case 4u: { return textureSampleLevel(vol4, volume_sampler, uvw, 0.0).r; }
        case 5u: { return textureSampleLevel(vol5, volume_sampler, uvw, 0.0).r; }
        case 6u: { return textureSampleLevel(vol6, volume_sampler, uvw, 0.0).r; }
        default: { return textureSampleLevel(vol7, volume_sampler, uvw, 0.0).r; }
    }
}

fn to_index(v: u32, x: vec3f) -> vec3f {
    return (volumes[v].index_from_world * vec4f(x, 1.0)).xyz;
}

// The windowed value s in [0,1] at index coordinates `p`.
fn sample_s(v: u32, p: vec3f) -> f32 {
    return clamp(fetch(v, p) * volumes[v].tex_scale + volumes[v].tex_offset, 0.0, 1.0);
}

fn inside_box(dims: vec3f, p: vec3f) -> bool {
    return all(p >= vec3f(-0.5)) && all(p <= dims - 0.5);
}
