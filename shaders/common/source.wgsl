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
    s.ambient = vs.material.albedo * scene.ambient * light.occlusion;
    return s;
}
