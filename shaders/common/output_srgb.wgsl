// 8-bit targets hold what a display shows: exposed, tone mapped, sRGB encoded (storage
// textures cannot be *-srgb formats).
fn encode_output(c: vec4f) -> vec4f {
    let d = tone_map(c.rgb, scene.exposure_scale, scene.tone_map);
    return vec4f(linear_to_srgb(d.r), linear_to_srgb(d.g), linear_to_srgb(d.b), clamp(c.a, 0.0, 1.0));
}
