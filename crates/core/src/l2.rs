//! L2: L1 plus an approximation of all higher orders of scattering, computed from the
//! shadow ray's own optical depth and the ambient-occlusion rays' view of the
//! surroundings — no precomputed light volumes. Twin of `shaders/l2.wgsl`; the model and
//! where its three constants come from are in `docs/method.md` ("L2").
//!
//! The multiply scattered light at a point is taken as isotropic, with radiance
//! `E·G(a·c, g)/(4π)` per unit irradiance on the medium, attenuated along the shadow ray
//! with a reduced optical depth `κ(a, g)·τ_l` (diffuse light penetrates further than the
//! direct beam). `κ = √(3(1−a)(1−ag))` is the diffusion attenuation (units of σ), and
//! `G` makes a semi-infinite medium reflect, in multiple scattering, `H(1)² − 1` times
//! its single scattering, with Chandrasekhar's `H(1) ≈ 3/(1 + 2√(1−a'))` at the
//! similarity albedo `a' = a(1−g)/(1−ag)`, times a fitted scale `MS_GAIN + MS_GAIN_G·g`.
//! `c = 1 − openness` is the chance that scattered light meets matter again within
//! 63 mm: thin or small matter lets it escape, so fewer orders follow (`a·c` is the
//! albedo of the series that does). Surface reflection gets its own series,
//! interreflection between surfaces that see each other: `P·f·cos·K·q/(1 − q)`, `q = a·c`.
use glam::Vec3;
use std::f32::consts::PI;

use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::shading::{brdf_cos, facing_normal, phase_split};
use crate::shadow::{
    AO_COUNT, AO_SERIES_COUNT, TAU_OPAQUE, shadow_depth, surroundings, transmittance,
};
use crate::source::{LightSample, Source, shade_sample};

/// Scale of the multiple-scattering gain `G` at `g = 0` (fitted with the `fit_ms`
/// example on media that are not the study's; see `docs/method.md`).
pub const MS_GAIN: f32 = 1.67;

/// How the gain's scale grows with the HG asymmetry: `MS_GAIN + MS_GAIN_G·g` (fitted
/// with `MS_GAIN`): forward-scattered light keeps going the way the beam went, which
/// the isotropic closure alone underestimates.
pub const MS_GAIN_G: f32 = 2.62;

/// Scale `K` of the interreflection series of surface reflection (fitted with
/// `MS_GAIN` on opaque media that are not the study's).
pub const MS_INTERREFLECTION: f32 = 0.15;

/// Largest ratio `q` of the interreflection series `q/(1 − q)`: bounds it at 9 times
/// the surface's direct reflection even in a closed, lossless cavity.
pub const MS_SERIES_CAP: f32 = 0.9;

/// Scale of the diffusion attenuation `κ` (fitted; see `docs/method.md`).
pub const MS_KAPPA: f32 = 1.0;

/// Smallest `κ`: light in a nearly lossless medium still fades with depth.
pub const MS_KAPPA_MIN: f32 = 0.15;

/// The furthest the shadow ray runs: until multiply scattered light is negligible too,
/// in the most lossless matter (see [`ms_tau_stop`]).
pub const MS_TAU_STOP: f32 = TAU_OPAQUE / MS_KAPPA_MIN;

/// Where the shadow ray can stop in a scene whose largest albedo is `max_albedo`: past
/// `TAU_OPAQUE/κ` for the smallest `κ` its matter can have, the multiply scattered light
/// has fallen below 10⁻³ in every channel (`κ` falls as the albedo rises). At most
/// [`MS_TAU_STOP`]; 6.9/0.50 = 14 at albedo 0.9 and g = 0.2, for example.
#[inline]
pub fn ms_tau_stop(max_albedo: f32, g: f32) -> f32 {
    TAU_OPAQUE / ms_closure(max_albedo, 0.0, g).1
}

/// The fitted scales of L2's two series, as one value, so the `fit_ms` example (built
/// with the `fit` feature) can set them while it fits them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MsGains {
    /// `MS_GAIN`.
    pub gain: f32,
    /// `MS_GAIN_G`.
    pub gain_g: f32,
    /// `MS_INTERREFLECTION`.
    pub interreflection: f32,
}

impl MsGains {
    /// The compiled constants, which the GPU kernel also uses.
    pub const FITTED: MsGains = MsGains {
        gain: MS_GAIN,
        gain_g: MS_GAIN_G,
        interreflection: MS_INTERREFLECTION,
    };
}

/// The scales in use: always [`MsGains::FITTED`] unless built with the `fit` feature.
#[cfg(not(feature = "fit"))]
#[inline]
pub fn gains() -> MsGains {
    MsGains::FITTED
}

#[cfg(feature = "fit")]
static GAINS: std::sync::RwLock<MsGains> = std::sync::RwLock::new(MsGains::FITTED);

/// The scales in use (settable with [`set_gains`] in a `fit` build).
#[cfg(feature = "fit")]
pub fn gains() -> MsGains {
    *GAINS.read().expect("gains lock")
}

/// Sets the scales every later L2 render uses (the `fit_ms` example only).
#[cfg(feature = "fit")]
pub fn set_gains(g: MsGains) {
    *GAINS.write().expect("gains lock") = g;
}

/// The shadow ray to [`ms_tau_stop`], and the surroundings at `x` (which the series
/// need even with the ambient off).
#[inline]
pub fn light_sample(scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
    let stop = ms_tau_stop(scene.max_albedo, scene.settings.hg_g);
    let tau = shadow_depth(scene, x, scene.light_dir, sigma, stop);
    // The series take the first directions; the ambient, when on, every one.
    let count = match scene.ambient == Vec3::ZERO {
        true => AO_SERIES_COUNT,
        false => AO_COUNT,
    };
    let around = surroundings(scene, x, sigma, count);
    LightSample {
        transmittance: transmittance(tau),
        optical_depth: tau,
        occlusion: around.openness,
        open_dir: around.open_dir,
        surround_albedo: around.albedo,
        ambient: around.transmittance,
    }
}

/// The multiple-scattering gain `G` and attenuation `κ` (units of σ) of one colour
/// channel with single-scattering albedo `albedo` and HG asymmetry `g`, where the light
/// it scatters comes back with the series ratio `series` (the surroundings' albedo
/// times the chance of meeting them, 0..1).
#[inline]
pub fn ms_closure(albedo: f32, series: f32, g: f32) -> (f32, f32) {
    let a = albedo.clamp(0.0, 1.0);
    let g = g.clamp(-0.999, 0.999);
    let kappa = (MS_KAPPA * (3.0 * (1.0 - a) * (1.0 - a * g)).max(0.0).sqrt()).max(MS_KAPPA_MIN);
    let q = series.clamp(0.0, 1.0);
    let reduced = (q * (1.0 - g) / (1.0 - q * g)).clamp(0.0, 1.0);
    let h = 3.0 / (1.0 + 2.0 * (1.0 - reduced).sqrt());
    let k = gains();
    let scale = (k.gain + k.gain_g * g).max(0.0);
    (scale * (h * h - 1.0) * (1.0 + kappa) / 2.0, kappa)
}

/// The interreflection factor `K·q/(1 − q)` of surface reflection, with the series ratio
/// `q = series` capped at [`MS_SERIES_CAP`]: light a surface reflects that the matter
/// around it sends back.
#[inline]
pub fn interreflection(series: f32) -> f32 {
    let q = series.clamp(0.0, MS_SERIES_CAP);
    gains().interreflection * q / (1.0 - q)
}

/// L1's source plus the multiply scattered light. Weighted by the sample's scatter share
/// `1 − P`: from the light, `a ⊙ E·(1−P)·G/(4π)·e^{−κτ_l}` (fading inside the step at `κ`
/// times the direct rate), and from the environment `a ⊙ L_amb·occlusion·(1−P)·G/2`.
/// Weighted by the surface share `P`: the interreflection of the surface's direct
/// reflection, `a ⊙ E·T_l·P·f·cos·K·q/(1 − q)`.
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
    let surface = phase_split(vs.surfaceness, vs.material.scatter);
    let a = Vec3::from(vs.material.albedo);
    let g = scene.settings.hg_g;
    let series = light.surround_albedo * (1.0 - light.occlusion);
    let (mut gain, mut kappa, mut reach, mut inter) =
        (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    for c in 0..3 {
        let (gc, kc) = ms_closure(a[c], series[c], g);
        gain[c] = gc;
        kappa[c] = kc;
        reach[c] = transmittance(kc * light.optical_depth);
        inter[c] = interreflection(series[c]);
    }
    let scatter = 1.0 - surface;
    s.ms = a * scene.irradiance * gain * reach * (scatter / (4.0 * PI));
    s.ms_rate = kappa;
    s.ambient += a * scene.ambient * gain * (light.occlusion * scatter / 2.0);
    if surface > 0.0 {
        let st = &scene.settings;
        let n = facing_normal(vs.gradient, to_eye);
        let reflected = surface * brdf_cos(n, to_eye, scene.light_dir, st.specular, st.shininess);
        s.light += a * scene.irradiance * inter * (light.transmittance * reflected);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shadow_ray_stops_where_every_albedo_up_to_the_largest_has_faded() {
        assert!((ms_tau_stop(1.0, 0.2) - MS_TAU_STOP).abs() < 1e-3);
        for g in [-0.5, 0.0, 0.2, 0.7] {
            let stop = ms_tau_stop(0.9, g);
            assert!(stop < MS_TAU_STOP);
            for a in [0.0, 0.5, 0.8, 0.9] {
                let kappa = ms_closure(a, 0.0, g).1;
                assert!(kappa * stop >= TAU_OPAQUE * 0.9999, "a {a} g {g}");
            }
        }
    }

    #[test]
    fn closure_is_bounded_and_vanishes_without_albedo() {
        let (g0, _) = ms_closure(0.0, 0.0, 0.2);
        assert!(g0.abs() < 1e-6);
        for a in [0.1, 0.5, 0.9, 0.99, 1.0] {
            for g in [-0.9, 0.0, 0.3, 0.7, 0.999] {
                let (gain, kappa) = ms_closure(a, a, g);
                assert!(
                    gain.is_finite()
                        && gain >= 0.0
                        && gain <= (MS_GAIN + MS_GAIN_G) * 4.0 * (1.0 + 6f32.sqrt())
                );
                assert!(kappa >= MS_KAPPA_MIN && kappa.is_finite());
            }
        }
        // More albedo, more multiple scattering.
        assert!(ms_closure(0.9, 0.9, 0.0).0 > ms_closure(0.5, 0.5, 0.0).0);
        // Open or dark surroundings, fewer orders: nothing comes back where nothing is near.
        assert!(ms_closure(0.9, 0.3, 0.0).0 < ms_closure(0.9, 0.9, 0.0).0);
        assert!(ms_closure(0.9, 0.0, 0.0).0.abs() < 1e-6);
        assert!(interreflection(0.0).abs() < 1e-6);
        let cap = MS_INTERREFLECTION * MS_SERIES_CAP / (1.0 - MS_SERIES_CAP);
        for q in [0.5, 0.9, 1.0, 2.0, f32::INFINITY] {
            assert!(interreflection(q) <= cap * 1.0001 && interreflection(q).is_finite());
        }
    }
}
