// Float targets hold linear radiance and alpha as computed.
fn encode_output(c: vec4f) -> vec4f {
    return c;
}
