// The per-brick extinction bound. Twin: lumivol_core::majorant.

#per_volume

fn majorant_lookup_SLOT(p: vec3f) -> f32 {
    let nb = volumes[SLOT].bricks;
    let b = vec3u(clamp(vec3i(floor(p / BRICK)), vec3i(0), vec3i(nb) - 1));
    return majorants[volumes[SLOT].majorant_offset + b.x + nb.x * (b.y + nb.y * b.z)];
}
