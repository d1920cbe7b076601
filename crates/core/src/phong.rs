//! Phong: local shading, no shadows; the light and the ambient arrive unattenuated.
//! Twin of `shaders/phong.wgsl`.

use glam::Vec3;

use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::source::{LightSample, Source, shade_sample};

/// Phong casts no rays: the light is unattenuated everywhere.
#[inline]
pub fn light_sample(_scene: &PreparedScene, _x: Vec3, _sigma: f32) -> LightSample {
    LightSample::UNSHADOWED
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
