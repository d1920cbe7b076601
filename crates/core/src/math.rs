//! Small geometric helpers shared by the methods and the path tracer. Twin of
//! `shaders/common/math.wgsl` (which also holds the hashing of [`crate::rng`]).

use glam::Vec3;

/// A right-handed orthonormal pair `(t, b)` perpendicular to unit `axis` (Duff et al.
/// 2017, branch-free and continuous except across `z = 0`).
#[inline]
pub fn orthonormal_basis(axis: Vec3) -> (Vec3, Vec3) {
    let sign = if axis.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + axis.z);
    let b = axis.x * axis.y * a;
    (
        Vec3::new(1.0 + sign * axis.x * axis.x * a, sign * b, -sign * axis.x),
        Vec3::new(b, sign + axis.y * axis.y * a, -axis.y),
    )
}

/// `∫₀ᴸ e^{−x u} du = (1 − e^{−xL})/x` (mm): the length-weighted share of a step of
/// length `L` (mm) whose contribution decays at rate `x` (per mm) along it; `L` as
/// `x → 0`. `x ≥ −1/L` keeps it finite and positive.
#[inline]
pub fn step_integral(x: f32, length: f32) -> f32 {
    let xl = x * length;
    if xl.abs() < 1e-4 {
        length * (1.0 - 0.5 * xl)
    } else {
        -(-xl).exp_m1() / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_for_awkward_axes() {
        for axis in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(1.0, 2.0, -3.0).normalize(),
            Vec3::new(0.0, 1e-8, -1.0).normalize(),
        ] {
            let (t, b) = orthonormal_basis(axis);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
            assert!(t.dot(b).abs() < 1e-5 && t.dot(axis).abs() < 1e-5 && b.dot(axis).abs() < 1e-5);
        }
    }

    #[test]
    fn step_integral_matches_its_limits() {
        assert!((step_integral(0.0, 2.0) - 2.0).abs() < 1e-6);
        assert!((step_integral(1e-7, 2.0) - 2.0).abs() < 1e-5);
        let exact = (1.0 - (-9.0f32 * 0.5).exp()) / 9.0;
        assert!((step_integral(9.0, 0.5) - exact).abs() < 1e-7);
        assert!(step_integral(-1.0, 0.5) > 0.5);
    }
}
