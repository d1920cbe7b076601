// Hashing: the pixels' jitter. Twin: lumivol_core::rng.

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
