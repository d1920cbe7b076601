// Clip planes: world half-spaces that keep a clipped volume's matter. Twin:
// lumivol_core::clip.

#per_volume

// Whether this slot's matter at world point x survives the scene's planes. Unrolled
// over the MAX_CLIP_PLANES (4) planes, without a loop (llvmpipe's loops share one
// iteration budget and this runs at every sample); unused planes are (0, 0, 0, 1),
// which keep everything. Twin: lumivol_core::prepared::PreparedVolume::keeps.
fn keeps_SLOT(x: vec3f) -> bool {
    if (scene.clip_mask & (1u << u32(SLOT))) == 0u {
        return true;
    }
    let h = vec4f(x, 1.0);
    let a = min(dot(scene.clip_planes[0], h), dot(scene.clip_planes[1], h));
    let b = min(dot(scene.clip_planes[2], h), dot(scene.clip_planes[3], h));
    return min(a, b) >= 0.0;
}
