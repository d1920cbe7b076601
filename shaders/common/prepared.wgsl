// A volume placed and windowed. Twin: lumivol_core::prepared::PreparedVolume.

#per_volume

// Whether index point p lies in the part of the grid the volume keeps.
// Twin: lumivol_core::prepared::PreparedVolume::inside.
fn inside_SLOT(p: vec3f) -> bool {
    return inside_box(volumes[SLOT].box_lo, volumes[SLOT].box_hi, p);
}

fn to_index_SLOT(x: vec3f) -> vec3f {
    return (volumes[SLOT].index_from_world * vec4f(x, 1.0)).xyz;
}

fn sample_s_SLOT(p: vec3f) -> f32 {
    return clamp(fetch_SLOT(p) * volumes[SLOT].tex_scale + volumes[SLOT].tex_offset, 0.0, 1.0);
}

// sample_s at p through the page of a nearby point's hit c (a gradient's taps).
fn sample_s_near_SLOT(c: PageHit, p: vec3f) -> f32 {
    return clamp(sample_pool_near(SLOTu, c, p) * volumes[SLOT].tex_scale + volumes[SLOT].tex_offset, 0.0, 1.0);
}

// The windowed value before the window's clamp. Twin: PreparedVolume::sample_s_unclamped.
fn sample_s_unclamped_SLOT(p: vec3f) -> f32 {
    return fetch_SLOT(p) * volumes[SLOT].tex_scale + volumes[SLOT].tex_offset;
}
