// Phong: local shading, no shadows. Twin: lumivol_core::phong.
#import common

fn light_sample(x: vec3f, sigma: f32) -> LightSample {
    return LightSample(1.0, 0.0, 1.0, vec3f(0.0), vec3f(0.0), AO_OPEN);
}

fn source(slot: u32, x: vec3f, vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    return shade_sample(vs, to_eye, light);
}
