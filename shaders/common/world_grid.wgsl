// The world grid: per coarse cell, the volumes that may matter there, so that a sample
// visits those and no others. Twin: lumivol_core::world_grid (which builds the cells;
// the CPU reference loops over every volume and gives the same images, since a volume
// a cell leaves out holds nothing at the cell's points).

// Slot sets as bit masks over MAX_VOLUMES (64) slots: bit k of word k / 32.
fn with_slot(m: vec2u, k: u32) -> vec2u {
    let bit = 1u << (k & 31u);
    return select(vec2u(m.x | bit, m.y), vec2u(m.x, m.y | bit), k >= 32u);
}

// The lowest slot in *m, taken out of it (*m must not be empty). Without a branch:
// llvmpipe would run both of an if's sides.
fn pop_slot(m: ptr<function, vec2u>) -> u32 {
    let low = (*m).x != 0u;
    let w = select((*m).y, (*m).x, low);
    let k = firstTrailingBit(w);
    let rest = w & (w - 1u);
    *m = select(vec2u((*m).x, rest), vec2u(rest, (*m).y), low);
    return select(32u + k, k, low);
}

// A cell's sets of volume slots lie in world_cells (bindings.wgsl) as three vec2u:
// here (the volumes whose box meets the cell), reach (those whose majorant reaches it)
// and toward_light (those whose box a ray from the cell towards the light can cross).

// The cell holding world point x; a point outside the grid takes the nearest cell.
fn cell_index(x: vec3f) -> vec3u {
    let f = floor((x - scene.grid_origin) * scene.grid_per_mm);
    return vec3u(clamp(f, vec3f(0.0), vec3f(scene.grid_dims - 1u)));
}

// The flat index of x's cell, x fastest.
fn cell_flat(x: vec3f) -> u32 {
    let i = cell_index(x);
    let n = scene.grid_dims;
    return i.x + n.x * (i.y + n.y * i.z);
}

// Each reads the one set its loop needs (llvmpipe reads storage lane by lane).
fn volumes_at(x: vec3f) -> vec2u {
    return world_cells[3u * cell_flat(x)];
}

fn volumes_in_reach(x: vec3f) -> vec2u {
    return world_cells[3u * cell_flat(x) + 1u];
}

// Every volume for a point outside the grid (no shadow ray starts there).
fn volumes_toward_light(x: vec3f) -> vec2u {
    if !in_grid(x) {
        // WGSL takes a shift modulo 32; the selects keep the full words.
        let n = scene.volume_count;
        let low = select((1u << n) - 1u, 0xffffffffu, n >= 32u);
        let high = select(0u, select((1u << (n - 32u)) - 1u, 0xffffffffu, n >= 64u), n > 32u);
        return vec2u(low, high);
    }
    return world_cells[3u * cell_flat(x) + 2u];
}

fn in_grid(x: vec3f) -> bool {
    let f = (x - scene.grid_origin) * scene.grid_per_mm;
    return all(f >= vec3f(0.0)) && all(f < vec3f(scene.grid_dims));
}

// How far (mm) the ray from x along unit dir stays in the cell of x, whose faces on
// the grid's outside lie at infinity.
fn cell_exit(x: vec3f, dir: vec3f) -> f32 {
    let i = cell_index(x);
    let lo = select(scene.grid_origin + vec3f(i) / scene.grid_per_mm, vec3f(-BIG), i == vec3u(0u));
    let hi = select(scene.grid_origin + vec3f(i + 1u) / scene.grid_per_mm, vec3f(BIG), i + 1u == scene.grid_dims);
    let up = dir > vec3f(1e-12);
    let down = dir < vec3f(-1e-12);
    let safe = select(dir, vec3f(1.0), !(up | down));
    let t = select(select(vec3f(BIG), (lo - x) / safe, down), (hi - x) / safe, up);
    return max(min(min(t.x, t.y), t.z), 0.0);
}
