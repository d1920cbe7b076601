//! Source terms: the BRDF and phase-function split shared by every method.
//!
//! A sample reflects by a Blinn–Phong BRDF on its normal with weight
//! `P = m·(1 − β)` and scatters by Henyey–Greenstein with weight `1 − P`, where `m` is
//! its surfaceness and `β` its scatter fraction. The ground truth uses the same split.

use glam::Vec3;
use std::f32::consts::PI;

use crate::phase::hg_phase;

/// The normal `n = −∇s/|∇s|` (towards less dense matter) flipped to face the viewer,
/// or zero where the gradient vanishes. `to_eye` is the unit direction to the camera.
#[inline]
pub fn facing_normal(gradient: Vec3, to_eye: Vec3) -> Vec3 {
    let len = gradient.length();
    if len < 1e-12 {
        return Vec3::ZERO;
    }
    let n = -gradient / len;
    if n.dot(to_eye) < 0.0 { -n } else { n }
}

/// Weight of surface reflection against volume scattering: `P = m·(1 − β)`.
#[inline]
pub fn phase_split(surfaceness: f32, scatter: f32) -> f32 {
    surfaceness * (1.0 - scatter)
}

/// The energy-normalised Blinn–Phong BRDF times the cosine at the light, per sr:
/// `max(n·l, 0)·[(1 − k_s)/π + k_s (q + 8)/(8π) max(n·h, 0)^q]`. Albedo is applied by
/// the caller.
#[inline]
pub fn brdf_cos(n: Vec3, to_eye: Vec3, to_light: Vec3, specular: f32, shininess: f32) -> f32 {
    let nl = n.dot(to_light);
    if nl <= 0.0 {
        return 0.0;
    }
    let h = (to_eye + to_light).normalize_or_zero();
    let nh = n.dot(h).max(0.0);
    nl * ((1.0 - specular) / PI + specular * (shininess + 8.0) / (8.0 * PI) * nh.powf(shininess))
}

/// Radiance scattered towards the eye per unit irradiance and unit albedo:
/// `P·brdf_cos + (1 − P)·p_HG(cos θ)`, with `cos θ = l·d` for view-ray direction
/// `d = −to_eye`.
#[inline]
pub fn shade_response(
    n: Vec3,
    to_eye: Vec3,
    to_light: Vec3,
    p_surface: f32,
    g: f32,
    specular: f32,
    shininess: f32,
) -> f32 {
    let surface = if p_surface > 0.0 {
        brdf_cos(n, to_eye, to_light, specular, shininess)
    } else {
        0.0
    };
    p_surface * surface + (1.0 - p_surface) * hg_phase(-to_light.dot(to_eye), g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brdf_reflects_at_most_what_arrives() {
        // Directional albedo ∫ f cos dω ≤ 1 for every light direction.
        let n = Vec3::Z;
        for theta_l in [0.0f32, 0.5, 1.0, 1.4] {
            let l = Vec3::new(theta_l.sin(), 0.0, theta_l.cos());
            let (nt, np) = (200, 400);
            let mut sum = 0.0f64;
            for i in 0..nt {
                let th = (i as f32 + 0.5) / nt as f32 * PI / 2.0;
                for j in 0..np {
                    let ph = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                    let v = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                    // brdf_cos divided by n·l gives f; integrate f cos θ_v over the hemisphere.
                    let f = brdf_cos(n, v, l, 0.2, 20.0) / n.dot(l).max(1e-6);
                    sum += (f * th.cos() * th.sin()) as f64
                        * (PI / 2.0 / nt as f32) as f64
                        * (2.0 * PI / np as f32) as f64;
                }
            }
            assert!(sum <= 1.02, "theta_l {theta_l}: {sum}");
            assert!(sum > 0.6, "theta_l {theta_l}: {sum}");
        }
    }

    #[test]
    fn normal_faces_the_viewer() {
        let n = facing_normal(Vec3::new(0.0, 0.0, 2.0), Vec3::Z);
        assert_eq!(n, Vec3::Z);
        assert_eq!(facing_normal(Vec3::ZERO, Vec3::Z), Vec3::ZERO);
    }
}
