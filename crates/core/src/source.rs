//! What a method's light model hands the march: the light at a step's light point
//! ([`LightSample`]), a volume's source radiance split by how it fades inside the step
//! ([`Source`]), and the local source every method starts from ([`shade_sample`]).
//! Twin of `shaders/common/source.wgsl` (the structs are in `bindings.wgsl`).

use glam::Vec3;

use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::shading::{facing_normal, phase_split, shade_response};

/// What a method's light model gives at a step's light point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Transmittance to the directional light (1 without shadows).
    pub transmittance: f32,
    /// Optical depth to the light (0 without shadows; at least the stop value where the
    /// shadow ray stopped early).
    pub optical_depth: f32,
    /// Fraction of the uniform environment that arrives (1 for an unshadowed ambient);
    /// for L2, the surroundings' openness (`shadow::Surroundings`) even with the ambient
    /// off.
    pub occlusion: f32,
    /// Where the environment is open (`shadow::Surroundings::open_dir`; 0 for an
    /// unshadowed ambient): the occlusion's first moment over directions, which
    /// [`seen_occlusion`] weights by the sample's phase function.
    pub open_dir: Vec3,
    /// Albedo of the matter around the point (`shadow::Surroundings`; L2 only, 0 for the
    /// other methods).
    pub surround_albedo: Vec3,
}

impl LightSample {
    /// Light that arrives unattenuated from the light and the environment.
    pub const UNSHADOWED: LightSample = LightSample {
        transmittance: 1.0,
        optical_depth: 0.0,
        occlusion: 1.0,
        open_dir: Vec3::ZERO,
        surround_albedo: Vec3::ZERO,
    };
}

/// One volume's source radiance at a sample, per unit of its extinction, split by how
/// each part fades inside the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Source {
    /// Light from the directional light at the step's light point (fades at the in-step rate).
    pub light: Vec3,
    /// Multiply scattered light at the light point (fades at `ms_rate` × the in-step rate).
    pub ms: Vec3,
    /// Its rate, relative to the direct light's.
    pub ms_rate: Vec3,
    /// Light from the environment (does not fade inside the step).
    pub ambient: Vec3,
}

/// The local source every method starts from, per unit extinction:
/// `a ⊙ E·T_l·R` towards the light and `a ⊙ L_amb·O` from the environment, where
/// `R` is [`shade_response`] (BRDF weighted by `P = m(1−β)`, HG by `1−P`) and `O` is
/// [`seen_occlusion`], the occlusion weighted by the phase function where it applies.
#[inline]
pub fn shade_sample(
    scene: &PreparedScene,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    let st = &scene.settings;
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(
        n,
        to_eye,
        scene.light_dir,
        p,
        st.hg_g,
        st.specular,
        st.shininess,
    );
    let a = Vec3::from(vs.material.albedo);
    Source {
        light: a * scene.irradiance * (light.transmittance * r),
        ambient: a * scene.ambient * seen_occlusion(light, to_eye, p, st.hg_g),
        ..Source::default()
    }
}

/// The fraction of the uniform environment that a sample seen from unit `to_eye`
/// scatters towards the eye (0..1), with BRDF share `p` and HG asymmetry `g`. Its
/// medium share `1 − p` integrates the transmittance `T(ω) ≈ O + 3·b·ω`
/// (`b` = [`LightSample::open_dir`]) against Henyey–Greenstein, which gives
/// `O − 3g·b·v` clamped to `[0, 1]` (light from `ω` travels along `−ω`, and HG's mean
/// cosine is `g`): forward-scattering matter sends the eye the environment behind it,
/// not the open side it faces. The surface share keeps the plain mean `O`: the open
/// hemisphere's `O + 2·b·n` ignores that the environment fades into a dense surface's
/// step as the direct light does (a half-space under an open sky reflects
/// `2∫₀¹ μ²/(μ + μ_v) dμ` of it: 0.39 seen head-on, 1 at grazing), and the plain mean's
/// half is the nearer of the two (docs/method.md).
#[inline]
pub fn seen_occlusion(light: &LightSample, to_eye: Vec3, p: f32, g: f32) -> f32 {
    let o = light.occlusion;
    let medium = (o - 3.0 * g * light.open_dir.dot(to_eye)).clamp(0.0, 1.0);
    p * o + (1.0 - p) * medium
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shadow::AO_DIRECTIONS;

    /// The environment open only on the eye's side of a plane through the sample.
    fn half_open(to_eye: Vec3) -> LightSample {
        let mut b = Vec3::ZERO;
        for d in AO_DIRECTIONS.map(Vec3::from) {
            if d.dot(to_eye) > 0.0 {
                b += d / 6.0;
            }
        }
        LightSample {
            occlusion: 0.5,
            open_dir: b,
            ..LightSample::UNSHADOWED
        }
    }

    #[test]
    fn forward_scattering_sees_the_environment_behind_it() {
        let v = Vec3::new(0.3, -0.5, 0.8).normalize();
        let lit = half_open(v);
        // Isotropic matter and surfaces see the plain mean.
        assert_eq!(seen_occlusion(&lit, v, 0.0, 0.0), 0.5);
        assert_eq!(seen_occlusion(&lit, v, 1.0, 0.7), 0.5);
        // Forward scattering towards the eye draws on the closed side behind the sample
        // (HG at g = 0.3 takes 0.286 of its light from the hemisphere behind the eye):
        // less than the mean, more the larger g, never below 0.
        let (g3, g7) = (
            seen_occlusion(&lit, v, 0.0, 0.3),
            seen_occlusion(&lit, v, 0.0, 0.7),
        );
        assert!(0.2 < g3 && g3 < 0.4, "{g3}");
        assert!((0.0..g3).contains(&g7), "{g7}");
        // Seen from the closed side, it draws on the open side.
        assert!(seen_occlusion(&half_open(-v), v, 0.0, 0.3) > 0.6);
        // Everything open stays 1.
        assert_eq!(seen_occlusion(&LightSample::UNSHADOWED, v, 0.3, 0.7), 1.0);
    }
}
