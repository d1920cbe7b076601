// L1: shadow rays through all volumes and an occluded ambient (single scattering).
// Twin: lumivol_core::l1.
#import common

fn light_sample(x: vec3f, sigma: f32) -> LightSample {
    return shadowed_light(x, sigma, TAU_OPAQUE);
}

fn source(slot: u32, x: vec3f, vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    return shade_sample(vs, to_eye, light);
}
