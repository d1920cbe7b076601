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
    s.ambient = vs.material.albedo * scene.ambient * seen_occlusion(light, to_eye, n, p, scene.hg_g);
    return s;
}

// The environment a sample scatters towards the eye: the transmittance along each
// direction weighted by the first moments of the medium's HG lobe and of the surface's
// cosine lobe about n (see the twin). Phong's environment is open, and with the
// ambient off every direction is (the twin's test of all of them).
fn seen_occlusion(light: LightSample, to_eye: vec3f, n: vec3f, p: f32, g: f32) -> f32 {
    if !METHOD_SHADOWS || all(scene.ambient == vec3f(0.0)) {
        return 1.0;
    }
    var surface = 0.0;
    var medium = 0.0;
    var k = 0u;
    loop {
        let t = light.ambient[k];
        let d = AO_DIRECTIONS[k];
        surface += t * (1.0 + 2.0 * dot(d, n));
        medium += t * (1.0 - 3.0 * g * dot(d, to_eye));
        k += 1u;
        if k >= AO_DIRECTION_COUNT {
            break;
        }
    }
    let count = f32(AO_DIRECTION_COUNT);
    return p * clamp(surface / count, 0.0, 1.0) + (1.0 - p) * clamp(medium / count, 0.0, 1.0);
}
