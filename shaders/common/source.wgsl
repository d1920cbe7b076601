// The local source every method starts from. Twin: lumivol_core::source (its structs,
// LightSample and Source, are declared in bindings.wgsl).

fn shade_sample(vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(n, to_eye, scene.light_dir, p, scene.hg_g, scene.specular, scene.shininess);
    var s: Source;
    s.light = vs.material.albedo * scene.irradiance * (light.transmittance * r);
    s.ms = vec3f(0.0);
    s.ms_rate = vec3f(0.0);
    s.ambient = vs.material.albedo * scene.ambient * seen_occlusion(light, to_eye, p, scene.hg_g);
    return s;
}

// The environment a sample scatters towards the eye: HG-weighted for its medium share,
// the plain mean for its surface share (see the twin).
fn seen_occlusion(light: LightSample, to_eye: vec3f, p: f32, g: f32) -> f32 {
    let o = light.occlusion;
    let medium = clamp(o - 3.0 * g * dot(light.open_dir, to_eye), 0.0, 1.0);
    return p * o + (1.0 - p) * medium;
}
