// Boxes, bricks and the sample grid along a ray. Twin: lumivol_core::traversal (the
// loops over volumes, union_interval … empty_skip, are generated: `loops`).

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

#per_volume

// Twin: lumivol_core::traversal::ray_box (the box, then the clip planes).
fn ray_box_SLOT(origin: vec3f, dir: vec3f) -> vec2f {
    let i = ray_box_index(volumes[SLOT].index_from_world, volumes[SLOT].box_lo, volumes[SLOT].box_hi, origin, dir);
    return clip_interval_SLOT(origin, dir, i);
}

// Where the ray enters this slot's kept part (its box and the kept side of its planes)
// and the outward unit normal (world) of the face crossed there, as (t, n); t = -1 when
// it misses that part or starts inside it. Written apart from ray_box_SLOT, which runs
// at every empty shadow sub-step and needs no face. Twin:
// lumivol_core::traversal::entry_face.
fn entry_face_SLOT(origin: vec3f, dir: vec3f) -> vec4f {
    let none = vec4f(-1.0, 0.0, 0.0, 0.0);
    let m = volumes[SLOT].index_from_world;
    let o = (m * vec4f(origin, 1.0)).xyz;
    let d = (m * vec4f(dir, 0.0)).xyz;
    let lo = volumes[SLOT].box_lo;
    let hi = volumes[SLOT].box_hi;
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
    let g = volumes[SLOT].gradient_to_world * face;
    var n = select(vec3f(0.0), g / length(g), length(g) > 0.0);
    // The planes unrolled, without a loop (llvmpipe's loops share one budget).
    if (scene.clip_mask & (1u << u32(SLOT))) != 0u {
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

fn empty_distance_SLOT(x: vec3f, dir: vec3f) -> f32 {
    let p = to_index_SLOT(x);
    if !inside_SLOT(p) || !keeps_SLOT(x) {
        let i = ray_box_SLOT(x, dir);
        return select(BIG, i.x, i.x < i.y);
    }
    if majorant_lookup_SLOT(p) > 0.0 {
        return 0.0;
    }
    let d = (volumes[SLOT].index_from_world * vec4f(dir, 0.0)).xyz;
    return brick_exit(volumes[SLOT].dims, volumes[SLOT].bricks, p, d);
}

fn volume_extinction_SLOT(x: vec3f) -> f32 {
    let p = to_index_SLOT(x);
    if !inside_SLOT(p) || majorant_lookup_SLOT(p) == 0.0 || !keeps_SLOT(x) {
        return 0.0;
    }
    return classify_SLOT(sample_s_SLOT(p)).sigma;
}

// (the unclamped windowed value, 1) where the volume may hold matter at x; (0, 0) in an
// empty brick; (0, -1) outside its box or clipped away. Twin: traversal::VolumeValue.
fn volume_value_SLOT(x: vec3f) -> vec2f {
    let p = to_index_SLOT(x);
    if !inside_SLOT(p) || !keeps_SLOT(x) {
        return vec2f(0.0, -1.0);
    }
    if majorant_lookup_SLOT(p) == 0.0 {
        return vec2f(0.0);
    }
    return vec2f(sample_s_unclamped_SLOT(p), 1.0);
}

// This volume's optical depth along the step s = (s0, s1) of the ray, its ends' values
// a and b as volume_value_SLOT gives them, span its kept interval along the ray.
fn step_depth_SLOT(origin: vec3f, dir: vec3f, span: vec2f, s: vec2f, a_in: vec2f, b_in: vec2f) -> f32 {
    let lo = max(s.x, span.x);
    let hi = min(s.y, span.y);
    if hi <= lo {
        return 0.0;
    }
    var a = a_in;
    var b = b_in;
    if lo > s.x || a.y < 0.0 {
        a = vec2f(sample_s_unclamped_SLOT(to_index_SLOT(origin + lo * dir)), 1.0);
    }
    if hi < s.y || b.y < 0.0 {
        b = vec2f(sample_s_unclamped_SLOT(to_index_SLOT(origin + hi * dir)), 1.0);
    }
    if a.y > 0.0 && b.y > 0.0 {
        return (hi - lo) * mean_sigma_SLOT(a.x, b.x);
    }
    let one_a = select(0.0, sigma_at_SLOT(a.x), a.y > 0.0);
    let one_b = select(0.0, sigma_at_SLOT(b.x), b.y > 0.0);
    return (hi - lo) * 0.5 * (one_a + one_b);
}

// (extinction × albedo, extinction), per mm.
fn volume_scattering_SLOT(x: vec3f) -> vec4f {
    let p = to_index_SLOT(x);
    if !inside_SLOT(p) || majorant_lookup_SLOT(p) == 0.0 || !keeps_SLOT(x) {
        return vec4f(0.0);
    }
    let m = classify_SLOT(sample_s_SLOT(p));
    return vec4f(m.albedo * m.sigma, m.sigma);
}
