//! L1: the local source lit through a shadow ray to the light, and an ambient occluded
//! by the estimate of [`crate::shadow::ambient_occlusion`]: single scattering with
//! shadows. Twin of `shaders/l1.wgsl`.

use glam::Vec3;

use crate::march::{LightSample, Source, shade_sample};
use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::shadow::{TAU_OPAQUE, ambient_occlusion, shadow_depth, transmittance};

/// The shadow ray from `x` (extinction `sigma` there) to the light, stopping at
/// [`TAU_OPAQUE`], and the ambient occlusion at `x`.
#[inline]
pub fn light_sample(scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
    let tau = shadow_depth(scene, x, scene.light_dir, sigma, TAU_OPAQUE);
    LightSample {
        transmittance: transmittance(tau),
        optical_depth: tau,
        occlusion: ambient_occlusion(scene, x),
    }
}

/// The local source term (see [`shade_sample`]).
#[inline]
pub fn source(
    scene: &PreparedScene,
    _index: usize,
    _x: Vec3,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    shade_sample(scene, vs, to_eye, light)
}
