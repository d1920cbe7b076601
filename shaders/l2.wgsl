// L2: L1 plus the multiple-scattering series from the shadow ray's optical depth and
// the surroundings that the ambient-occlusion rays see.
// Twin: lumivol_core::l2 (model in docs/method.md).
#import common

fn light_sample(x: vec3f, sigma: f32) -> LightSample {
    let tau = shadow_depth(x, scene.light_dir, sigma, ms_tau_stop());
    // The series take the first directions; the ambient, when on, every one.
    let count = select(AO_DIRECTION_COUNT, AO_SERIES_COUNT, all(scene.ambient == vec3f(0.0)));
    let around = surroundings(x, sigma, count);
    return LightSample(transmittance(tau), tau, around.openness, around.open_dir, around.albedo, around.transmittance);
}

// (gain G, attenuation kappa) of one colour channel; `series` is the surroundings'
// albedo times the chance of meeting them.
fn ms_closure(albedo: f32, series: f32, g_in: f32) -> vec2f {
    let a = clamp(albedo, 0.0, 1.0);
    let g = clamp(g_in, -0.999, 0.999);
    let kappa = max(MS_KAPPA * sqrt(max(3.0 * (1.0 - a) * (1.0 - a * g), 0.0)), MS_KAPPA_MIN);
    let q = clamp(series, 0.0, 1.0);
    let reduced = clamp(q * (1.0 - g) / (1.0 - q * g), 0.0, 1.0);
    let h = 3.0 / (1.0 + 2.0 * sqrt(1.0 - reduced));
    let scale = max(MS_GAIN + MS_GAIN_G * g, 0.0);
    return vec2f(scale * (h * h - 1.0) * (1.0 + kappa) / 2.0, kappa);
}

// Twin: lumivol_core::l2::ms_tau_stop, for the scene's largest albedo.
fn ms_tau_stop() -> f32 {
    return TAU_OPAQUE / ms_closure(scene.max_albedo, 0.0, scene.hg_g).y;
}

fn interreflection(series: vec3f) -> vec3f {
    let q = clamp(series, vec3f(0.0), vec3f(MS_SERIES_CAP));
    return MS_INTERREFLECTION * q / (1.0 - q);
}

fn l2_source(vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    var s = shade_sample(vs, to_eye, light);
    let surface = phase_split(vs.surfaceness, vs.material.scatter);
    let a = vs.material.albedo;
    let series = light.surround_albedo * (1.0 - light.occlusion);
    let cr = ms_closure(a.r, series.r, scene.hg_g);
    let cg = ms_closure(a.g, series.g, scene.hg_g);
    let cb = ms_closure(a.b, series.b, scene.hg_g);
    let gain = vec3f(cr.x, cg.x, cb.x);
    let kappa = vec3f(cr.y, cg.y, cb.y);
    let tau = light.optical_depth;
    let reach = vec3f(transmittance(kappa.x * tau), transmittance(kappa.y * tau), transmittance(kappa.z * tau));
    let scatter = 1.0 - surface;
    s.ms = a * scene.irradiance * gain * reach * (scatter / (4.0 * PI));
    s.ms_rate = kappa;
    s.ambient += a * scene.ambient * gain * (light.occlusion * scatter / 2.0);
    if surface > 0.0 {
        let n = facing_normal(vs.gradient, to_eye);
        let reflected = surface * brdf_cos(n, to_eye, scene.light_dir, scene.specular, scene.shininess);
        s.light += a * scene.irradiance * interreflection(series) * (light.transmittance * reflected);
    }
    return s;
}

fn source(slot: u32, x: vec3f, vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    return l2_source(vs, to_eye, light);
}
