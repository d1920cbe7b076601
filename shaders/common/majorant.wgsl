// The per-brick extinction bound. Twin: lumivol_core::majorant.

// Twin: MajorantGrid::out_of_reach: index point `p` lies beyond every brick's reach
// (no sample near it can hold matter).
fn out_of_reach(dims: vec3f, p: vec3f) -> bool {
    return any(p < vec3f(-0.5 - REACH_VOXELS)) || any(p > dims - 0.5 + REACH_VOXELS);
}


fn majorant_lookup(slot: u32, p: vec3f) -> f32 {
    let nb = volumes[slot].bricks;
    let b = vec3u(clamp(vec3i(floor(p / BRICK)), vec3i(0), vec3i(nb) - 1));
    return majorants[volumes[slot].majorant_offset + b.x + nb.x * (b.y + nb.y * b.z)];
}
