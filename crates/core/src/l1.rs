//! L1: the local source lit through a shadow ray to the light, and an ambient occluded
//! by the estimate of [`crate::shadow::ambient_occlusion`]: single scattering with
//! shadows. Twin of `shaders/l1.wgsl`.

use glam::Vec3;

use crate::prepared::PreparedScene;
use crate::shadow::{TAU_OPAQUE, shadowed_light};
use crate::source::LightSample;

/// Phong's local source, now lit through the shadow ray.
pub use crate::phong::source;

/// The shadow ray from `x` (extinction `sigma` there) to the light, stopping at
/// [`TAU_OPAQUE`], and the ambient occlusion at `x`.
#[inline]
pub fn light_sample(scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
    shadowed_light(scene, x, sigma, TAU_OPAQUE)
}
