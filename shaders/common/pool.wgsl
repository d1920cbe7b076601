// The brick pool: every visible volume's bricks in one atlas texture, found through
// each volume's page table. Twin: lumivol_core::pool. A constant brick's page names the
// slot its value shares, so no fetch branches: on llvmpipe a branch around the
// texture sample for constant bricks made frames up to 1.6× slower. A page holds
// float texel offsets rather than packed slot numbers, whose unpacking measured slower
// on llvmpipe (README, "The pool's cost").

// Twin: pool::page_of. The page of the brick holding index point p: the atlas texel
// coordinate of index point (0, 0, 0) as that brick's slot places it, plus half a
// texel, so that uvw = (q + offset) · pool_inv_size; with q, p clamped to the voxel
// centres (as a clamp-to-edge texture of the volume alone would), and q's place in
// its brick.
fn page_of(slot: u32, p: vec3f) -> PageHit {
    let q = clamp(p, vec3f(0.0), volumes[slot].dims - 1.0);
    let nb = volumes[slot].pool_bricks;
    // q >= 0, so the conversion floors; min keeps a NaN's index inside the table.
    let b = min(vec3u(q / POOL_BRICK), nb - 1u);
    let page = pages[volumes[slot].page_offset + b.x + nb.x * (b.y + nb.y * b.z)];
    return PageHit(page.xyz, q, q - vec3f(b) * POOL_BRICK);
}

// Twin: pool::sample_pool. The texel value at index point p of the volume in `slot`,
// blended by the texture unit inside its brick's slot (the apron holds the next
// brick's first voxels, so no blend leaves the slot).
fn sample_pool(slot: u32, p: vec3f) -> f32 {
    let hit = page_of(slot, p);
    let uvw = (hit.q + hit.offset) * volumes[slot].pool_inv_size;
    return textureSampleLevel(pool, volume_sampler, uvw, 0.0).r;
}

// sample_pool at p, through the page of a nearby point's hit `c` where p's blend lies
// in c's slot too (a gradient's taps, one voxel from its centre): one table read for
// the stencil instead of one per tap.
fn sample_pool_near(slot: u32, c: PageHit, p: vec3f) -> f32 {
    let q = clamp(p, vec3f(0.0), volumes[slot].dims - 1.0);
    let cell = c.cell + (q - c.q);
    var offset = c.offset;
    // page_of's own cells end before 32; the same bound keeps the blend in the slot.
    if any(cell < vec3f(0.0)) || any(cell >= vec3f(POOL_BRICK)) {
        offset = page_of(slot, q).offset;
    }
    return textureSampleLevel(pool, volume_sampler, (q + offset) * volumes[slot].pool_inv_size, 0.0).r;
}
