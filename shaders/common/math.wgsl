// Hashing and small geometric helpers. Twins: lumivol_core::rng::{pcg_hash,
// unit_float, pixel_jitter}, march::orthonormal_basis, volume::inside_box,
// gradient::surfaceness, traversal::{brick_exit, next_sample}, image::linear_to_srgb.

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn unit_float(v: u32) -> f32 {
    return f32(v >> 8u) * (1.0 / 16777216.0);
}

fn pixel_jitter(seed: u32, x: u32, y: u32) -> f32 {
    return unit_float(pcg_hash(x ^ pcg_hash(y ^ pcg_hash(seed))));
}

// A right-handed orthonormal pair perpendicular to unit `axis` (Duff et al. 2017).
fn orthonormal_basis(axis: vec3f) -> array<vec3f, 2> {
    let sign = select(-1.0, 1.0, axis.z >= 0.0);
    let a = -1.0 / (sign + axis.z);
    let b = axis.x * axis.y * a;
    return array<vec3f, 2>(
        vec3f(1.0 + sign * axis.x * axis.x * a, sign * b, -sign * axis.x),
        vec3f(b, sign + axis.y * axis.y * a, -axis.y),
    );
}

fn inside_box(dims: vec3f, p: vec3f) -> bool {
    return all(p >= vec3f(-0.5)) && all(p <= dims - 0.5);
}

fn surfaceness(gradient_magnitude: f32, surface_gradient: f32) -> f32 {
    let x = gradient_magnitude / surface_gradient;
    return 1.0 - exp(-(x * x * x));
}

// The interval (t_enter, t_exit) in world mm where the ray is inside the box
// [-0.5, dims-0.5] of the volume with this index-from-world matrix; t_enter >= t_exit
// when it misses. Twin: lumivol_core::traversal::ray_box.
fn ray_box_index(m: mat4x4f, dims: vec3f, origin: vec3f, dir: vec3f) -> vec2f {
    let o = (m * vec4f(origin, 1.0)).xyz;
    let d = (m * vec4f(dir, 0.0)).xyz;
    let lo = vec3f(-0.5);
    let hi = dims - 0.5;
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

fn linear_to_srgb(v: f32) -> f32 {
    let c = clamp(v, 0.0, 1.0);
    return select(1.055 * pow(c, 1.0 / 2.4) - 0.055, 12.92 * c, c <= 0.0031308);
}

// (1 - exp(-x L)) / x, and L as x -> 0. Twin: lumivol_core::math::step_integral.
fn step_integral(x: f32, length: f32) -> f32 {
    let xl = x * length;
    if abs(xl) < 1e-4 {
        return length * (1.0 - 0.5 * xl);
    }
    return (1.0 - exp(-xl)) / x;
}
