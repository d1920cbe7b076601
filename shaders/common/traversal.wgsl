// Boxes, bricks and the sample grid along a ray, and the loops over the volumes.
// Twin: lumivol_core::traversal. Every per-volume function takes the volume's slot
// (0..scene.volume_count) at run time: all slots read the one brick pool, so one
// pipeline serves every volume count. A ray's own loops (its interval, its faces) and
// the cut test's scan of the faces go over every volume; a point's go over the volumes
// of its world cell (world_grid.wgsl).
//
// The loops test their end at the bottom. llvmpipe runs a loop's body once more, with
// every lane off, after the iteration whose test at the top fails, and that pass costs
// as much as a real one (it runs an `if` whose lanes are all off in the same way): a
// loop over one volume written as `for` samples it twice (README, "One pipeline per
// method").

// The interval (t_enter, t_exit) in world mm where the ray is inside the index box
// [lo, hi] of the volume with this index-from-world matrix; t_enter >= t_exit when it
// misses. Twin: lumivol_core::traversal::ray_box.
fn ray_box_index(m: mat4x4f, lo: vec3f, hi: vec3f, origin: vec3f, dir: vec3f) -> vec2f {
    let o = (m * vec4f(origin, 1.0)).xyz;
    let d = (m * vec4f(dir, 0.0)).xyz;
    // Per axis, without a loop: llvmpipe's loops share one iteration budget
    // (lumivol_render::passes), and this runs at every empty shadow sub-step.
    let flat = abs(d) < vec3f(1e-12);
    if any(flat & ((o < lo) | (o > hi))) {
        return vec2f(1.0, 0.0);
    }
    let inv = 1.0 / select(d, vec3f(1.0), flat);
    let ta = (lo - o) * inv;
    let tb = (hi - o) * inv;
    let near = select(min(ta, tb), vec3f(-BIG), flat);
    let far = select(max(ta, tb), vec3f(BIG), flat);
    let t0 = max(max(max(near.x, near.y), near.z), 0.0);
    let t1 = min(min(far.x, far.y), far.z);
    if t0 < t1 {
        return vec2f(t0, t1);
    }
    return vec2f(1.0, 0.0);
}

// Distance (world mm) from index point p to the faces of its majorant brick, clipped
// to the box, along index-space direction d. Twin: lumivol_core::traversal::brick_exit.
fn brick_exit(dims: vec3f, bricks: vec3u, p: vec3f, d: vec3f) -> f32 {
    let b = vec3f(clamp(vec3i(floor(p / BRICK)), vec3i(0), vec3i(bricks) - 1));
    let lo = select(b * BRICK, vec3f(-0.5), b == vec3f(0.0));
    let hi = min((b + 1.0) * BRICK, dims - 0.5);
    let up = d > vec3f(1e-12);
    let down = d < vec3f(-1e-12);
    let safe = select(d, vec3f(1.0), !(up | down));
    let ta = select(select(vec3f(BIG), (lo - p) / safe, down), (hi - p) / safe, up);
    return max(min(min(ta.x, ta.y), ta.z), 0.0);
}

// The first sample index of the grid start + (k + jitter)·step at or beyond t_target
// (clamped to t_max + step), and at least k + 1. Twin: traversal::next_sample.
fn next_sample(k: u32, start: f32, t_target: f32, t_max: f32, jitter: f32, step: f32) -> u32 {
    let t = min(t_target, t_max + step);
    return max(u32(max(ceil((t - start) / step - jitter), 0.0)), k + 1u);
}


// Twin: lumivol_core::traversal::ray_box (the box, then the clip planes).
fn ray_box(slot: u32, origin: vec3f, dir: vec3f) -> vec2f {
    let i = ray_box_index(volumes[slot].index_from_world, volumes[slot].box_lo, volumes[slot].box_hi, origin, dir);
    return clip_interval(slot, origin, dir, i);
}

// Where the ray enters this slot's kept part (its box and the kept side of its planes)
// and the outward unit normal (world) of the face crossed there, as (t, n); t = -1 when
// it misses that part or starts inside it. Written apart from ray_box, which runs
// at every empty shadow sub-step and needs no face. Twin:
// lumivol_core::traversal::entry_face.
fn entry_face(slot: u32, origin: vec3f, dir: vec3f) -> vec4f {
    let none = vec4f(-1.0, 0.0, 0.0, 0.0);
    let m = volumes[slot].index_from_world;
    let o = (m * vec4f(origin, 1.0)).xyz;
    let d = (m * vec4f(dir, 0.0)).xyz;
    let lo = volumes[slot].box_lo;
    let hi = volumes[slot].box_hi;
    let flat = abs(d) < vec3f(1e-12);
    if any(flat & ((o < lo) | (o > hi))) {
        return none;
    }
    let inv = 1.0 / select(d, vec3f(1.0), flat);
    let ta = (lo - o) * inv;
    let tb = (hi - o) * inv;
    let near = select(min(ta, tb), vec3f(-BIG), flat);
    let far = select(max(ta, tb), vec3f(BIG), flat);
    // In by the low face going up, by the high face going down.
    var t0 = near.x;
    var face = vec3f(-sign(d.x), 0.0, 0.0);
    if near.y > t0 {
        t0 = near.y;
        face = vec3f(0.0, -sign(d.y), 0.0);
    }
    if near.z > t0 {
        t0 = near.z;
        face = vec3f(0.0, 0.0, -sign(d.z));
    }
    var t1 = min(min(far.x, far.y), far.z);
    let g = volumes[slot].gradient_to_world * face;
    var n = select(vec3f(0.0), g / length(g), length(g) > 0.0);
    // The planes unrolled, without a loop (llvmpipe's loops share one budget).
    if volumes[slot].clipped != 0u {
        let c = plane_crossings(origin, dir);
        if c.blocked {
            return none;
        }
        let exits = select(vec4f(BIG), c.t, c.exits);
        t1 = min(t1, min(min(exits.x, exits.y), min(exits.z, exits.w)));
        let p = scene.clip_planes;
        if c.enters.x && c.t.x > t0 {
            t0 = c.t.x;
            n = -p[0].xyz;
        }
        if c.enters.y && c.t.y > t0 {
            t0 = c.t.y;
            n = -p[1].xyz;
        }
        if c.enters.z && c.t.z > t0 {
            t0 = c.t.z;
            n = -p[2].xyz;
        }
        if c.enters.w && c.t.w > t0 {
            t0 = c.t.w;
            n = -p[3].xyz;
        }
    }
    if t0 > 0.0 && t0 < t1 {
        return vec4f(t0, n);
    }
    return none;
}

fn empty_distance(slot: u32, x: vec3f, dir: vec3f) -> f32 {
    let p = to_index(slot, x);
    if !inside(slot, p) || !keeps(slot, x) {
        let i = ray_box(slot, x, dir);
        return select(BIG, i.x, i.x < i.y);
    }
    if majorant_lookup(slot, p) > 0.0 {
        return 0.0;
    }
    let d = (volumes[slot].index_from_world * vec4f(dir, 0.0)).xyz;
    return brick_exit(volumes[slot].dims, volumes[slot].bricks, p, d);
}

fn volume_extinction(slot: u32, x: vec3f) -> f32 {
    let p = to_index(slot, x);
    if !inside(slot, p) || majorant_lookup(slot, p) == 0.0 || !keeps(slot, x) {
        return 0.0;
    }
    return classify(slot, sample_s(slot, p)).sigma;
}

// (the unclamped windowed value, 1) where the volume may hold matter at x; (0, 0) in an
// empty brick; (0, -1) outside its box or clipped away. Twin: traversal::VolumeValue.
fn volume_value(slot: u32, x: vec3f) -> vec2f {
    let p = to_index(slot, x);
    if !inside(slot, p) || !keeps(slot, x) {
        return vec2f(0.0, -1.0);
    }
    if majorant_lookup(slot, p) == 0.0 {
        return vec2f(0.0);
    }
    return vec2f(sample_s_unclamped(slot, p), 1.0);
}

// This volume's optical depth along the step s = (s0, s1) of the ray, its ends' values
// a and b as volume_value gives them, span its kept interval along the ray.
fn volume_step_depth(slot: u32, origin: vec3f, dir: vec3f, span: vec2f, s: vec2f, a_in: vec2f, b_in: vec2f) -> f32 {
    let lo = max(s.x, span.x);
    let hi = min(s.y, span.y);
    if hi <= lo {
        return 0.0;
    }
    var a = a_in;
    var b = b_in;
    if lo > s.x || a.y < 0.0 {
        a = vec2f(sample_s_unclamped(slot, to_index(slot, origin + lo * dir)), 1.0);
    }
    if hi < s.y || b.y < 0.0 {
        b = vec2f(sample_s_unclamped(slot, to_index(slot, origin + hi * dir)), 1.0);
    }
    if a.y > 0.0 && b.y > 0.0 {
        return (hi - lo) * mean_sigma(slot, a.x, b.x);
    }
    let one_a = select(0.0, sigma_at(slot, a.x), a.y > 0.0);
    let one_b = select(0.0, sigma_at(slot, b.x), b.y > 0.0);
    return (hi - lo) * 0.5 * (one_a + one_b);
}

// (extinction × albedo, extinction), per mm.
fn volume_scattering(slot: u32, x: vec3f) -> vec4f {
    let p = to_index(slot, x);
    if !inside(slot, p) || majorant_lookup(slot, p) == 0.0 || !keeps(slot, x) {
        return vec4f(0.0);
    }
    let m = classify(slot, sample_s(slot, p));
    return vec4f(m.albedo * m.sigma, m.sigma);
}

// The ray's interval through the union of the volumes' kept parts (t0 >= t1: none).
fn union_interval(origin: vec3f, dir: vec3f) -> vec2f {
    var r = vec2f(BIG, -BIG);
    if scene.volume_count == 0u {
        return r;
    }
    var k = 0u;
    loop {
        let i = ray_box(k, origin, dir);
        if i.x < i.y {
            r = vec2f(min(r.x, i.x), max(r.y, i.y));
        }
        k += 1u;
        if k >= scene.volume_count {
            break;
        }
    }
    return r;
}

// Where the ray leaves the last of the volumes' kept parts (0: it meets none).
fn last_exit(origin: vec3f, dir: vec3f) -> f32 {
    var t = 0.0;
    if scene.volume_count == 0u {
        return t;
    }
    var k = 0u;
    loop {
        let i = ray_box(k, origin, dir);
        if i.x < i.y {
            t = max(t, i.y);
        }
        k += 1u;
        if k >= scene.volume_count {
            break;
        }
    }
    return t;
}

// The summed extinction (per mm) of all volumes at x: of those whose box meets x's
// cell of the world grid, in slot order (the others add zeros).
fn extinction_at(x: vec3f) -> f32 {
    var sigma = 0.0;
    var slots = volumes_at(x);
    if all(slots == vec2u(0u)) {
        return sigma;
    }
    loop {
        sigma += volume_extinction(pop_slot(&slots), x);
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    return sigma;
}

// This volume's extinction bound (per mm) around x: its majorant brick's, 0 beyond
// every brick's reach.
fn volume_majorant(slot: u32, x: vec3f) -> f32 {
    let p = to_index(slot, x);
    return select(majorant_lookup(slot, p), 0.0, out_of_reach(volumes[slot].dims, p));
}

// The summed extinction bound (per mm) of all volumes around x: of those whose
// majorant reaches x's cell.
fn majorant_at(x: vec3f) -> f32 {
    var mu = 0.0;
    var slots = volumes_in_reach(x);
    if all(slots == vec2u(0u)) {
        return mu;
    }
    loop {
        mu += volume_majorant(pop_slot(&slots), x);
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    return mu;
}

// The majorant segment's length (mm): scene.segment_mm, found on the CPU.
fn segment_length() -> f32 {
    return scene.segment_mm;
}

// (extinction × albedo, extinction) summed over all volumes at x, per mm (those of
// x's cell).
fn scattering_at(x: vec3f) -> vec4f {
    var m = vec4f(0.0);
    var slots = volumes_at(x);
    if all(slots == vec2u(0u)) {
        return m;
    }
    loop {
        m += volume_scattering(pop_slot(&slots), x);
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    return m;
}

// How far (mm) from x along dir no volume can hold matter, as far as x's cell of the
// world grid: the volumes it leaves out are met, if at all, beyond its exit. The twin
// (traversal::empty_skip) asks every volume and jumps further; the samples between
// the two jumps' ends are empty, so the image is the same.
fn empty_skip(x: vec3f, dir: vec3f) -> f32 {
    var skip = cell_exit(x, dir);
    var slots = volumes_at(x);
    if all(slots == vec2u(0u)) {
        return skip;
    }
    loop {
        skip = min(skip, empty_distance(pop_slot(&slots), x, dir));
        if all(slots == vec2u(0u)) || skip == 0.0 {
            break;
        }
    }
    return skip;
}

// Every volume's entry face along the primary ray, into `faces`, and the range of
// their distances into `face_range` (empty, BIG and -BIG, without any).
fn entry_faces(origin: vec3f, dir: vec3f) {
    face_range = vec2f(BIG, -BIG);
    if scene.volume_count == 0u {
        return;
    }
    var k = 0u;
    loop {
        let f = entry_face(k, origin, dir);
        faces[k] = f;
        if f.x >= 0.0 {
            face_range = vec2f(min(face_range.x, f.x), max(face_range.y, f.x));
        }
        k += 1u;
        if k >= scene.volume_count {
            break;
        }
    }
}
