//! L2: L1 plus an approximation of all higher orders of scattering, computed from the
//! shadow ray's own optical depth — no extra rays, no precomputed light volumes. Twin of
//! `shaders/l2.wgsl`; the model and where its two constants come from are in
//! `docs/method.md` ("L2: multiple scattering").
//!
//! The multiply scattered light at a point is taken as isotropic, with radiance
//! `E·G(a, g)/(4π)` per unit irradiance on the medium, attenuated along the shadow ray
//! with a reduced optical depth `κ(a, g)·τ_l` (diffuse light penetrates further than the
//! direct beam). `κ = √(3(1−a)(1−ag))` is the diffusion attenuation (units of σ), and
//! `G` makes a semi-infinite medium reflect, in multiple scattering, `H(1)² − 1` times
//! its single scattering, with Chandrasekhar's `H(1) ≈ 3/(1 + 2√(1−a'))` at the
//! similarity albedo `a' = a(1−g)/(1−ag)`, times a fitted scale `MS_GAIN + MS_GAIN_G·g`.

use glam::Vec3;
use std::f32::consts::PI;

use crate::march::{LightSample, Source, shade_sample};
use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::shading::phase_split;
use crate::shadow::{TAU_OPAQUE, shadowed_light, transmittance};

/// Scale of the multiple-scattering gain `G` at `g = 0` (fitted with the `fit_ms`
/// example on media that are not the study's; see `docs/method.md`).
pub const MS_GAIN: f32 = 0.51;

/// How the gain's scale grows with the HG asymmetry: `MS_GAIN + MS_GAIN_G·g` (fitted
/// with `MS_GAIN`): forward-scattered light keeps going the way the beam went, which
/// the isotropic closure alone underestimates.
pub const MS_GAIN_G: f32 = 0.47;

/// Scale of the diffusion attenuation `κ` (fitted; see `docs/method.md`).
pub const MS_KAPPA: f32 = 1.0;

/// Smallest `κ`: light in a nearly lossless medium still fades with depth.
pub const MS_KAPPA_MIN: f32 = 0.15;

/// The shadow ray runs until multiply scattered light is negligible too.
pub const MS_TAU_STOP: f32 = TAU_OPAQUE / MS_KAPPA_MIN;

/// The shadow ray to [`MS_TAU_STOP`] and the ambient occlusion at `x`.
#[inline]
pub fn light_sample(scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
    shadowed_light(scene, x, sigma, MS_TAU_STOP)
}

/// The multiple-scattering gain `G` and attenuation `κ` (units of σ) of one colour
/// channel with single-scattering albedo `albedo` and HG asymmetry `g`.
#[inline]
pub fn ms_closure(albedo: f32, g: f32) -> (f32, f32) {
    let a = albedo.clamp(0.0, 1.0);
    let g = g.clamp(-0.999, 0.999);
    let kappa = (MS_KAPPA * (3.0 * (1.0 - a) * (1.0 - a * g)).max(0.0).sqrt()).max(MS_KAPPA_MIN);
    let reduced = (a * (1.0 - g) / (1.0 - a * g)).clamp(0.0, 1.0);
    let h = 3.0 / (1.0 + 2.0 * (1.0 - reduced).sqrt());
    let scale = (MS_GAIN + MS_GAIN_G * g).max(0.0);
    (scale * (h * h - 1.0) * (1.0 + kappa) / 2.0, kappa)
}

/// L1's source plus the multiply scattered light, weighted by the sample's scatter
/// share `1 − P`: from the light, `a ⊙ E·(1−P)·G/(4π)·e^{−κτ_l}` (fading inside the step
/// at `κ` times the direct rate), and from the environment `a ⊙ L_amb·occlusion·(1−P)·G/2`.
#[inline]
pub fn source(
    scene: &PreparedScene,
    _index: usize,
    _x: Vec3,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    let mut s = shade_sample(scene, vs, to_eye, light);
    let scatter = 1.0 - phase_split(vs.surfaceness, vs.material.scatter);
    let a = Vec3::from(vs.material.albedo);
    let g = scene.settings.hg_g;
    let (mut gain, mut kappa, mut reach) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    for c in 0..3 {
        let (gc, kc) = ms_closure(a[c], g);
        gain[c] = gc;
        kappa[c] = kc;
        reach[c] = transmittance(kc * light.optical_depth);
    }
    s.ms = a * scene.irradiance * gain * reach * (scatter / (4.0 * PI));
    s.ms_rate = kappa;
    s.ambient += a * scene.ambient * gain * (light.occlusion * scatter / 2.0);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closure_is_bounded_and_vanishes_without_albedo() {
        let (g0, _) = ms_closure(0.0, 0.2);
        assert!(g0.abs() < 1e-6);
        for a in [0.1, 0.5, 0.9, 0.99, 1.0] {
            for g in [-0.9, 0.0, 0.3, 0.7, 0.999] {
                let (gain, kappa) = ms_closure(a, g);
                assert!(
                    gain.is_finite()
                        && gain >= 0.0
                        && gain <= (MS_GAIN + MS_GAIN_G) * 4.0 * (1.0 + 6f32.sqrt())
                );
                assert!(kappa >= MS_KAPPA_MIN && kappa.is_finite());
            }
        }
        // More albedo, more multiple scattering.
        assert!(ms_closure(0.9, 0.0).0 > ms_closure(0.5, 0.0).0);
    }
}
