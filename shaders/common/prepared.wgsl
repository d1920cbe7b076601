// A volume placed and windowed. Twin: lumivol_core::prepared::PreparedVolume.


// Whether index point p lies in the part of the grid the volume keeps.
// Twin: lumivol_core::prepared::PreparedVolume::inside.
fn inside(slot: u32, p: vec3f) -> bool {
    return inside_box(volumes[slot].box_lo, volumes[slot].box_hi, p);
}

fn to_index(slot: u32, x: vec3f) -> vec3f {
    return (volumes[slot].index_from_world * vec4f(x, 1.0)).xyz;
}

fn sample_s(slot: u32, p: vec3f) -> f32 {
    return clamp(fetch(slot, p) * volumes[slot].tex_scale + volumes[slot].tex_offset, 0.0, 1.0);
}

// sample_s at p through the page of a nearby point's hit c (a gradient's taps).
fn sample_s_near(slot: u32, c: PageHit, p: vec3f) -> f32 {
    return clamp(sample_pool_near(slot, c, p) * volumes[slot].tex_scale + volumes[slot].tex_offset, 0.0, 1.0);
}

// The windowed value before the window's clamp. Twin: PreparedVolume::sample_s_unclamped.
fn sample_s_unclamped(slot: u32, p: vec3f) -> f32 {
    return fetch(slot, p) * volumes[slot].tex_scale + volumes[slot].tex_offset;
}
