// One volume's voxels: the index box and the fetch. Twin: lumivol_core::volume
// (`fetch` is volume::sample_trilinear, read through the brick pool: pool::sample_pool).
//
// A module's functions after its `#per_volume` line read one volume slot: the composer
// pastes them once per visible volume with SLOT replaced by the slot number, and
// unrolls the loops over volumes (`loops` in lumivol_render::shader). Why not a loop
// with a runtime slot index: without texture binding arrays the index must pick a
// texture in a switch, and llvmpipe then pays one texture sample per case; specialised
// code read exactly one texture per fetch (6× faster on the demo scene). Since the
// brick pool every slot reads the one atlas, so the slot could become a runtime index;
// the specialisation stays until the loops over volumes are loops (issue 14).

// Whether index point p lies in the box [lo, hi] (a volume's cells, or its crop box).
fn inside_box(lo: vec3f, hi: vec3f, p: vec3f) -> bool {
    return all(p >= lo) && all(p <= hi);
}

#per_volume

// Trilinear, clamped to the edge; texel centres at integer index coordinates.
fn fetch_SLOT(p: vec3f) -> f32 {
    return sample_pool(SLOTu, p);
}
