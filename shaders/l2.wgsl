// L2: L1 plus the multiple-scattering closure from the shadow ray's optical depth.
// Twin: lumivol_core::l2 (model in docs/method.md).
#import constants
#import bindings
#import math
#import phase
#import shading
#import march
#import shadow
#import volume
#import loops
#import output

fn light_sample(x: vec3f, sigma: f32) -> LightSample {
    return shadowed_light(x, sigma, MS_TAU_STOP);
}

// (gain G, attenuation kappa) of one colour channel.
fn ms_closure(albedo: f32, g_in: f32) -> vec2f {
    let a = clamp(albedo, 0.0, 1.0);
    let g = clamp(g_in, -0.999, 0.999);
    let kappa = max(MS_KAPPA * sqrt(max(3.0 * (1.0 - a) * (1.0 - a * g), 0.0)), MS_KAPPA_MIN);
    let reduced = clamp(a * (1.0 - g) / (1.0 - a * g), 0.0, 1.0);
    let h = 3.0 / (1.0 + 2.0 * sqrt(1.0 - reduced));
    let scale = max(MS_GAIN + MS_GAIN_G * g, 0.0);
    return vec2f(scale * (h * h - 1.0) * (1.0 + kappa) / 2.0, kappa);
}

fn l2_source(vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    var s = shade_sample(vs, to_eye, light);
    let scatter = 1.0 - phase_split(vs.surfaceness, vs.material.scatter);
    let a = vs.material.albedo;
    let cr = ms_closure(a.r, scene.hg_g);
    let cg = ms_closure(a.g, scene.hg_g);
    let cb = ms_closure(a.b, scene.hg_g);
    let gain = vec3f(cr.x, cg.x, cb.x);
    let kappa = vec3f(cr.y, cg.y, cb.y);
    let tau = light.optical_depth;
    let reach = vec3f(transmittance(kappa.x * tau), transmittance(kappa.y * tau), transmittance(kappa.z * tau));
    s.ms = a * scene.irradiance * gain * reach * (scatter / (4.0 * PI));
    s.ms_rate = kappa;
    s.ambient += a * scene.ambient * gain * (light.occlusion * scatter / 2.0);
    return s;
}

#per_volume
fn source_SLOT(x: vec3f, vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    return l2_source(vs, to_eye, light);
}
