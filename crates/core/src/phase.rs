//! The Henyey–Greenstein phase function, evaluated and sampled.
//!
//! Convention: `cos θ` is the cosine between the direction light travels before the
//! scattering event and the direction it travels after; g > 0 scatters forward.

use glam::Vec3;
use std::f32::consts::PI;

/// |g| is clamped to this on evaluation and sampling: at |g| = 1 HG is a delta, whose
/// value is infinite; 0.999 keeps every value finite (peak ≈ 1.6·10⁵ per sr).
pub const G_LIMIT: f32 = 0.999;

/// `p(cos θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2})`, per steradian. Twin of
/// `hg_phase` in `shaders/common/phase.wgsl`.
#[inline]
pub fn hg_phase(cos_theta: f32, g: f32) -> f32 {
    let g = g.clamp(-G_LIMIT, G_LIMIT);
    let denom = (1.0 + g * g - 2.0 * g * cos_theta.clamp(-1.0, 1.0)).max(1e-12);
    (1.0 - g * g) / (4.0 * PI * denom * denom.sqrt())
}

/// Samples an outgoing direction for light travelling along `dir` with density
/// `hg_phase`, from two uniform numbers in `[0,1)`.
pub fn hg_sample(dir: Vec3, g: f32, u1: f32, u2: f32) -> Vec3 {
    let g = g.clamp(-G_LIMIT, G_LIMIT);
    let cos_theta = if g.abs() < 1e-3 {
        1.0 - 2.0 * u1
    } else {
        let t = (1.0 - g * g) / (1.0 - g + 2.0 * g * u1);
        ((1.0 + g * g - t * t) / (2.0 * g)).clamp(-1.0, 1.0)
    };
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    let (t, b) = dir.any_orthonormal_pair();
    (sin_theta * (phi.cos() * t + phi.sin() * b) + cos_theta * dir).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2π ∫₀^π p(cos θ) sin θ dθ by the midpoint rule, in f64 for the sharp lobes.
    fn integral(g: f32) -> f64 {
        let n = 400_000;
        let h = std::f64::consts::PI / n as f64;
        (0..n)
            .map(|i| {
                let th = (i as f64 + 0.5) * h;
                hg_phase(th.cos() as f32, g) as f64 * th.sin() * h
            })
            .sum::<f64>()
            * 2.0
            * std::f64::consts::PI
    }

    #[test]
    fn integrates_to_one() {
        for g in [0.0, 0.3, -0.3, 0.7, -0.7, 0.9, -0.9, 0.99, -0.99] {
            let i = integral(g);
            assert!((i - 1.0).abs() < 2e-3, "g = {g}: ∫p = {i}");
        }
    }

    #[test]
    fn finite_at_the_delta_limit() {
        for g in [1.0, -1.0, 0.999, -0.999] {
            for c in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                let p = hg_phase(c, g);
                assert!(p.is_finite() && p >= 0.0, "g={g} cos={c}: {p}");
            }
            let d = hg_sample(Vec3::Z, g, 0.37, 0.81);
            assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-5);
            // The lobe points forward for g = 1, backward for g = −1.
            assert!(d.z * g.signum() > 0.99, "g={g}: {d}");
        }
        assert!((integral(1.0) - 1.0).abs() < 5e-2);
    }

    #[test]
    fn sampling_matches_the_mean_cosine() {
        for g in [-0.6f32, 0.0, 0.5, 0.9] {
            let n = 200_000;
            let mut rng = crate::rng::Rng::new(3, 0, 0);
            let mean: f64 = (0..n)
                .map(|_| hg_sample(Vec3::Z, g, rng.next_f32(), rng.next_f32()).z as f64)
                .sum::<f64>()
                / n as f64;
            // The mean cosine of HG is g.
            assert!((mean - g as f64).abs() < 0.01, "g={g}: mean cos {mean}");
        }
    }

    #[test]
    fn isotropic_at_zero() {
        let p = hg_phase(0.3, 0.0);
        assert!((p - 1.0 / (4.0 * PI)).abs() < 1e-7);
    }
}
