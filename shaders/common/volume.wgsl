// One volume's voxels: the index box and the fetch. Twin: lumivol_core::volume
// (`fetch` is volume::sample_trilinear, read through the brick pool: pool::sample_pool).
//
// Every function that reads one volume takes its slot, an index into `volumes`, at run
// time: since the brick pool every slot reads the one atlas, so no kernel picks a
// texture by slot, and one pipeline per method serves any number of volumes.

// Whether index point p lies in the box [lo, hi] (a volume's cells, or its crop box).
fn inside_box(lo: vec3f, hi: vec3f, p: vec3f) -> bool {
    return all(p >= lo) && all(p <= hi);
}


// Trilinear, clamped to the edge; texel centres at integer index coordinates.
fn fetch(slot: u32, p: vec3f) -> f32 {
    return sample_pool(slot, p);
}
