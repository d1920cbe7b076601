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
/// `a ⊙ E·T_l·R` towards the light and `a ⊙ L_amb·occlusion` from the environment, where
/// `R` is [`shade_response`] (BRDF weighted by `P = m(1−β)`, HG by `1−P`).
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
        ambient: a * scene.ambient * light.occlusion,
        ..Source::default()
    }
}
