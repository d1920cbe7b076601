//! What one volume holds at one world point: its material from the transfer function,
//! its world gradient and surfaceness. Shared by every method and the path tracer.
//! Twin of `shaders/common/sample.wgsl`.

use glam::Vec3;

use crate::gradient::{gradient_world, surfaceness};
use crate::majorant::majorant_lookup;
use crate::prepared::PreparedVolume;
use crate::transfer::{Material, classify};

/// Below this world gradient magnitude (per mm) a gradient has no usable direction.
pub const GRADIENT_EPS: f32 = 1e-6;

/// Everything one volume contributes at one sample point.
#[derive(Clone, Copy, Debug)]
pub struct VolumeSample {
    /// Albedo, extinction (per mm) and scatter fraction from the transfer function.
    pub material: Material,
    /// World gradient of `s`, per mm.
    pub gradient: Vec3,
    /// Surfaceness `m` from the gradient magnitude.
    pub surfaceness: f32,
}

/// Samples volume `vol` at world point `x`: `None` outside its (cropped) box, in an empty brick,
/// on the removed side of its clip planes, or where its extinction is zero (nothing to
/// shade).
#[inline]
pub fn sample_volume(vol: &PreparedVolume, x: Vec3, surface_gradient: f32) -> Option<VolumeSample> {
    let mut vs = sample_material(vol, x)?;
    regradient(vol, x, surface_gradient, &mut vs);
    Some(vs)
}

/// [`sample_volume`] without the gradient (zero, surfaceness 0): its material only, where
/// it has matter. The kernels' gathers take every volume's this way and ask the gradient
/// of the dominant one alone, where the shadowed methods' in-step light needs it.
#[inline]
pub fn sample_material(vol: &PreparedVolume, x: Vec3) -> Option<VolumeSample> {
    let p = vol.to_index(x);
    if !vol.inside(p) || majorant_lookup(&vol.majorant, p) == 0.0 || !vol.keeps(x) {
        return None;
    }
    let material = classify(&vol.lut, vol.sample_s(p), vol.density);
    if material.sigma <= 0.0 {
        return None;
    }
    Some(VolumeSample {
        material,
        gradient: Vec3::ZERO,
        surfaceness: 0.0,
    })
}

/// Takes `vs`'s gradient and surfaceness at world point `x` (its material stays).
#[inline]
pub fn regradient(vol: &PreparedVolume, x: Vec3, surface_gradient: f32, vs: &mut VolumeSample) {
    vs.gradient = gradient_world(vol, vol.to_index(x));
    vs.surfaceness = surfaceness(vs.gradient.length(), surface_gradient);
}
