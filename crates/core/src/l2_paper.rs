//! The paper's L2, read literally: L1 plus up to 15 gradient-guided scatter samples
//! per sample point, kept as its own method so the study can chart it beside the
//! multiple-scattering L2. Twin of `shaders/l2_paper.wgsl`.

use glam::Vec3;

use crate::math::orthonormal_basis;
use crate::phase::hg_phase;
use crate::prepared::PreparedScene;
use crate::sample::{GRADIENT_EPS, VolumeSample, sample_volume};
use crate::source::{LightSample, Source, shade_sample};

pub use crate::settings::MAX_SCATTER_SAMPLES;

/// The same light as L1: a shadow ray and the ambient occlusion.
#[inline]
pub fn light_sample(scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
    crate::l1::light_sample(scene, x, sigma)
}

/// L1's source plus `a ⊙ β·E·T_l·scatter_l2`: the scatter estimate lit by the light
/// that reaches the sample.
#[inline]
pub fn source(
    scene: &PreparedScene,
    index: usize,
    x: Vec3,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    let mut s = shade_sample(scene, vs, to_eye, light);
    // The count folds in the β = 0 and unlit cases, so no lane enters the loop idle.
    let lit = vs.material.scatter > 0.0 && light.transmittance > 0.0;
    let n = if lit {
        scatter_count(scene.settings.max_scatter_samples, vs.surfaceness)
    } else {
        0
    };
    let extra = scatter_l2(scene, index, x, vs, n);
    s.light += Vec3::from(vs.material.albedo)
        * vs.material.scatter
        * scene.irradiance
        * light.transmittance
        * extra;
    s
}

/// One point of the fixed scatter pattern: a unit-hemisphere offset around +z and its
/// distance falloff.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatterPoint {
    /// Offset in units of the scatter radius, `z ≥ 0` towards the axis.
    pub offset: Vec3,
    /// `exp(−|offset|)`: nearer points weigh more.
    pub falloff: f32,
}

/// The 15-point pattern, nearest first, so that the first `N` points of a sample that
/// uses fewer still cover the hemisphere: radii `((k+1)/15)^{1/3}` (uniform in volume),
/// directions a Fibonacci hemisphere visited with stride 7 (co-prime to 15).
pub fn scatter_pattern() -> [ScatterPoint; MAX_SCATTER_SAMPLES as usize] {
    let n = MAX_SCATTER_SAMPLES as usize;
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    std::array::from_fn(|k| {
        let j = (k * 7) % n;
        let z = 1.0 - (j as f32 + 0.5) / n as f32;
        let rho = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * j as f32;
        let r = ((k + 1) as f32 / n as f32).cbrt();
        ScatterPoint {
            offset: r * Vec3::new(rho * phi.cos(), rho * phi.sin(), z),
            falloff: (-r).exp(),
        }
    })
}

/// How many scatter samples a sample with surfaceness `m` gets: `⌈N_max (1 − m)⌉`, so
/// strong gradients (surfaces, which reflect rather than scatter) get few.
#[inline]
pub fn scatter_count(max_samples: u32, surfaceness: f32) -> u32 {
    ((max_samples as f32 * (1.0 - surfaceness)).ceil() as u32).min(max_samples)
}

/// The paper's gradient-guided scatter estimate for volume `index` at world point `x`
/// (rgb, per unit irradiance reaching `x`) from `n` scatter samples ([`scatter_count`],
/// or 0 where β = 0 or no light arrives): the first `n` points of the fixed pattern placed
/// in the hemisphere towards `−∇s` within `scatter_radius_mm`; each contributes
/// `a_k · exp(−½(σ + σ_k) r_k) · p_HG(cos θ_k)` with `cos θ_k = 1 − ĝ·ĝ_k` (zero when the
/// gradients agree, the paper's literal reading), weighted by `w_k = falloff_k (¼ + m_k)`
/// and normalised by `Σ w_k`, so the estimate never exceeds the largest phase value.
pub fn scatter_l2(scene: &PreparedScene, index: usize, x: Vec3, vs: &VolumeSample, n: u32) -> Vec3 {
    let st = &scene.settings;
    if n == 0 {
        return Vec3::ZERO;
    }
    let vol = &scene.volumes[index];
    let g_len = vs.gradient.length();
    let g_hat = if g_len > GRADIENT_EPS {
        vs.gradient / g_len
    } else {
        Vec3::ZERO
    };
    let axis = if g_len > GRADIENT_EPS {
        -g_hat
    } else {
        scene.light_dir
    };
    let (t, b) = orthonormal_basis(axis);
    let pattern = scatter_pattern();
    let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
    for sp in &pattern[..n as usize] {
        let o = sp.offset * st.scatter_radius_mm;
        let xk = x + o.x * t + o.y * b + o.z * axis;
        let r = o.length();
        match sample_volume(vol, xk, st.surface_gradient) {
            Some(sk) => {
                let w = sp.falloff * (0.25 + sk.surfaceness);
                sum += w * scatter_contribution(vs, g_hat, g_len > GRADIENT_EPS, &sk, r, st.hg_g);
                weight += w;
            }
            None => weight += 0.25 * sp.falloff,
        }
    }
    sum / weight
}

/// `L_k` of scatter sample `sk` at distance `r` (mm) from sample `vs`, before its
/// weight: albedo · two-point transmittance `exp(−½(σ + σ_k) r)` · HG at the paper's
/// gradient angle `cos θ = 1 − ĝ·ĝ_k` (0 when either gradient vanishes).
#[inline]
pub fn scatter_contribution(
    vs: &VolumeSample,
    g_hat: Vec3,
    has_g: bool,
    sk: &VolumeSample,
    r: f32,
    g: f32,
) -> Vec3 {
    let gk = sk.gradient.length();
    let cos = if has_g && gk > GRADIENT_EPS {
        (1.0 - g_hat.dot(sk.gradient / gk)).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let atten = (-0.5 * (vs.material.sigma + sk.material.sigma) * r).exp();
    Vec3::from(sk.material.albedo) * atten * hg_phase(cos, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_fills_the_hemisphere_nearest_first() {
        let p = scatter_pattern();
        for w in p.windows(2) {
            assert!(w[0].offset.length() < w[1].offset.length());
        }
        assert!(
            p.iter()
                .all(|s| s.offset.z >= 0.0 && s.offset.length() <= 1.0 + 1e-6)
        );
        // The first five points already point into different quadrants.
        let quads: std::collections::HashSet<_> = p[..5]
            .iter()
            .map(|s| (s.offset.x > 0.0, s.offset.y > 0.0))
            .collect();
        assert!(quads.len() >= 3, "{quads:?}");
    }

    #[test]
    fn scatter_count_falls_with_surfaceness() {
        assert_eq!(scatter_count(15, 0.0), 15);
        assert_eq!(scatter_count(15, 1.0), 0);
        assert_eq!(scatter_count(15, 0.5), 8);
    }
}
