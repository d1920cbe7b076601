// 8-bit targets hold the sRGB encoding (storage textures cannot be *-srgb formats).
fn encode_output(c: vec4f) -> vec4f {
    return vec4f(linear_to_srgb(c.r), linear_to_srgb(c.g), linear_to_srgb(c.b), clamp(c.a, 0.0, 1.0));
}
