//! What a method's light model hands the march: the light at a step's light point
//! ([`LightSample`]), a volume's source radiance split by how it fades inside the step
//! ([`Source`]), and the local source every method starts from ([`shade_sample`]).
//! Twin of `shaders/common/source.wgsl` (the structs are in `bindings.wgsl`).

use glam::Vec3;

use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::shading::{facing_normal, phase_split, shade_response};

/// How many directions the ambient-occlusion estimate marches.
pub const AO_COUNT: usize = 14;

/// How many of [`AO_DIRECTIONS`], the first, L2's series takes (`shadow::Surroundings`):
/// the three axes' pairs, which by themselves weigh every direction alike.
pub const AO_SERIES_COUNT: usize = 6;

/// Directions of the ambient-occlusion estimate: the 3 axes and then the 4 diagonals of
/// a rotated cube, each as an antipodal pair, so a half-space always hides exactly half
/// of them and no pair lies along a volume's axes. Each set weighs every direction alike
/// (`Σ d_k d_kᵀ = (count/3)·I`), so a transmittance linear in the direction is
/// integrated exactly by the first moments that [`seen_occlusion`] takes.
pub const AO_DIRECTIONS: [[f32; 3]; AO_COUNT] = [
    [0.8728721, 0.43643606, 0.21821803],
    [-0.8728721, -0.43643606, -0.21821803],
    [-0.4082483, 0.4082483, 0.8164966],
    [0.4082483, -0.4082483, -0.8164966],
    [0.26726124, -0.8017837, 0.5345225],
    [-0.26726124, 0.8017837, -0.5345225],
    [0.42255402, 0.024768708, 0.9059995],
    [-0.42255402, -0.024768708, -0.9059995],
    [0.11394733, 0.95058876, 0.28878605],
    [-0.11394733, -0.95058876, -0.28878605],
    [0.89395857, -0.4466358, -0.036809582],
    [-0.89395857, 0.4466358, 0.036809582],
    [-0.5853519, -0.47918424, 0.654023],
    [0.5853519, 0.47918424, -0.654023],
];

/// What a method's light model gives at a step's light point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Transmittance to the directional light (1 without shadows).
    pub transmittance: f32,
    /// Optical depth to the light (0 without shadows; at least the stop value where the
    /// shadow ray stopped early).
    pub optical_depth: f32,
    /// The surroundings' openness over the first [`AO_SERIES_COUNT`] directions
    /// (`shadow::Surroundings::openness`; 1 for an unshadowed ambient), which L2's
    /// series take, even with the ambient off.
    pub occlusion: f32,
    /// Its first moment over those directions (`shadow::Surroundings::open_dir`; 0 for
    /// an unshadowed ambient).
    pub open_dir: Vec3,
    /// Albedo of the matter around the point (`shadow::Surroundings`; L2 only, 0 for the
    /// other methods).
    pub surround_albedo: Vec3,
    /// The environment's transmittance along each of `shadow::AO_DIRECTIONS` (1 for an
    /// unshadowed ambient); the march fades it over the step (`march::fade_ambient`).
    pub ambient: [f32; AO_COUNT],
}

impl LightSample {
    /// Light that arrives unattenuated from the light and the environment.
    pub const UNSHADOWED: LightSample = LightSample {
        transmittance: 1.0,
        optical_depth: 0.0,
        occlusion: 1.0,
        open_dir: Vec3::ZERO,
        surround_albedo: Vec3::ZERO,
        ambient: [1.0; AO_COUNT],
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
    /// Light from the environment (its fade inside the step is already in
    /// [`LightSample::ambient`], by `march::fade_ambient`).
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
        ambient: a * scene.ambient * seen_occlusion(light, to_eye, n, p, st.hg_g),
        ..Source::default()
    }
}

/// The fraction of the uniform environment that a sample seen from unit `to_eye`
/// scatters towards the eye (0..1), with facing unit normal `n` (0 without one), BRDF
/// share `p` and HG asymmetry `g`, from the transmittances `T_k` along
/// `shadow::AO_DIRECTIONS` `d_k` ([`LightSample::ambient`]). Each share weights them by
/// the first moments of its lobe, which are exact for a transmittance linear in the
/// direction: the medium share by `(1 − 3g·d_k·v)/N` (light from `d_k` travels along
/// `−d_k`, and HG's mean cosine is `g`: forward-scattering matter sends the eye the
/// environment behind it), the surface share by `(1 + 2·d_k·n)/N` (the cosine lobe over
/// the hemisphere about `n`), `N` = [`AO_COUNT`]; each clamped to `[0, 1]`.
#[inline]
pub fn seen_occlusion(light: &LightSample, to_eye: Vec3, n: Vec3, p: f32, g: f32) -> f32 {
    if light.ambient == LightSample::UNSHADOWED.ambient {
        return 1.0;
    }
    let (mut surface, mut medium) = (0.0, 0.0);
    for (t, d) in light.ambient.iter().zip(AO_DIRECTIONS.map(Vec3::from)) {
        surface += t * (1.0 + 2.0 * d.dot(n));
        medium += t * (1.0 - 3.0 * g * d.dot(to_eye));
    }
    let n_dirs = AO_DIRECTIONS.len() as f32;
    let (surface, medium) = (
        (surface / n_dirs).clamp(0.0, 1.0),
        (medium / n_dirs).clamp(0.0, 1.0),
    );
    p * surface + (1.0 - p) * medium
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The environment open only on the eye's side of a plane through the sample.
    fn half_open(to_eye: Vec3) -> LightSample {
        let mut ambient = [0.0; AO_COUNT];
        for (t, d) in ambient.iter_mut().zip(AO_DIRECTIONS.map(Vec3::from)) {
            *t = if d.dot(to_eye) > 0.0 { 1.0 } else { 0.0 };
        }
        LightSample {
            ambient,
            ..LightSample::UNSHADOWED
        }
    }

    #[test]
    fn each_lobe_sees_its_own_part_of_the_environment() {
        let v = Vec3::new(0.3, -0.5, 0.8).normalize();
        let lit = half_open(v);
        // Isotropic matter sees the plain mean: half of the directions are open.
        assert_eq!(seen_occlusion(&lit, v, Vec3::ZERO, 0.0, 0.0), 0.5);
        // Forward scattering towards the eye draws on the closed side behind the sample
        // (HG at g = 0.3 takes 0.286 of its light from the hemisphere behind the eye):
        // less than the mean, more the larger g, never below 0.
        let (g3, g7) = (
            seen_occlusion(&lit, v, Vec3::ZERO, 0.0, 0.3),
            seen_occlusion(&lit, v, Vec3::ZERO, 0.0, 0.7),
        );
        assert!(0.2 < g3 && g3 < 0.4, "{g3}");
        assert!((0.0..g3).contains(&g7), "{g7}");
        // Seen from the closed side, it draws on the open side.
        assert!(seen_occlusion(&half_open(-v), v, Vec3::ZERO, 0.0, 0.3) > 0.6);
        // A surface facing the open side gathers its cosine lobe there: nearly all of
        // it; one facing the closed side, little; without a normal, the plain mean.
        let open = seen_occlusion(&lit, v, v, 1.0, 0.0);
        assert!(open > 0.95, "{open}");
        let closed = seen_occlusion(&half_open(-v), v, v, 1.0, 0.0);
        assert!(closed < 0.05, "{closed}");
        assert_eq!(seen_occlusion(&lit, v, Vec3::ZERO, 1.0, 0.0), 0.5);
        // Everything open stays 1.
        assert_eq!(
            seen_occlusion(&LightSample::UNSHADOWED, v, v, 0.3, 0.7),
            1.0
        );
    }
}
