// Hashing: the pixels' jitter, and the path tracer's streams. Twin: lumivol_core::rng.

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

fn frame_seed(seed: u32, frame: u32) -> u32 {
    return seed + frame;
}

// The path tracer's PCG32 stream (lumivol_core::rng::Rng), its 64-bit state and
// increment held as (low, high) u32 pairs: WGSL has no u64.
struct Rng {
    state: vec2u,
    inc: vec2u,
}

// a·b mod 2^64 of (low, high) pairs: the low words' full product from 16-bit halves.
fn mul64(a: vec2u, b: vec2u) -> vec2u {
    let a0 = a.x & 0xffffu;
    let a1 = a.x >> 16u;
    let b0 = b.x & 0xffffu;
    let b1 = b.x >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let lo = (p00 & 0xffffu) | (mid << 16u);
    let hi = a1 * b1 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2u(lo, hi + a.x * b.y + a.y * b.x);
}

// a + b mod 2^64 of (low, high) pairs.
fn add64(a: vec2u, b: vec2u) -> vec2u {
    let lo = a.x + b.x;
    return vec2u(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

// Twin: Rng::next_u32 (PCG-XSH-RR).
fn next_u32(rng: ptr<function, Rng>) -> u32 {
    let old = (*rng).state;
    (*rng).state = add64(mul64(old, vec2u(0x4c957f2du, 0x5851f42du)), (*rng).inc);
    // ((old >> 18) ^ old) >> 27 to 32 bits, rotated right by old >> 59.
    let x = vec2u(old.x ^ ((old.x >> 18u) | (old.y << 14u)), old.y ^ (old.y >> 18u));
    let xorshifted = (x.x >> 27u) | (x.y << 5u);
    let rot = old.y >> 27u;
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

// Twin: Rng::next_f32.
fn next_f32(rng: ptr<function, Rng>) -> f32 {
    return unit_float(next_u32(rng));
}

// Twin: lumivol_core::rng::path_stream (Rng::new).
fn path_stream(seed: u32, pixel: u32, sample: u32) -> Rng {
    // inc = ((pixel << 32) | sample) << 1 | 1
    var rng = Rng(vec2u(0u), vec2u((sample << 1u) | 1u, (pixel << 1u) | (sample >> 31u)));
    _ = next_u32(&rng);
    rng.state = add64(rng.state, vec2u(pcg_hash(seed) ^ 0x748fea9bu, 0x853c49e6u));
    _ = next_u32(&rng);
    return rng;
}
