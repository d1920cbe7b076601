//! Transfer functions: the material a windowed value `s ∈ [0,1]` stands for.
//!
//! A transfer function is a sorted list of control points, piecewise linear between
//! them, each giving an albedo (rgb, single-scattering albedo), an opacity `α` per
//! reference length `ℓ` and a scatter fraction `β` (the paper's
//! "translucent/scattering ratio"). It is baked once into a [`Lut`] of extinction per
//! millimetre, which is what the renderers and kernels sample.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Entries in a baked lookup table.
pub const LUT_SIZE: usize = 256;
/// Opacities are clamped below this so that extinction stays finite: an "opaque" point
/// has extinction `−ln(1e-4)/ℓ ≈ 9.2` per reference length.
pub const MAX_OPACITY: f32 = 0.9999;

/// One control point of a transfer function.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlPoint {
    /// Position on the windowed value axis, in `[0, 1]`.
    pub s: f32,
    /// Single-scattering albedo, linear rgb in `[0, 1]`.
    pub color: [f32; 3],
    /// Opacity of a slab one reference length thick, in `[0, 1]`.
    pub opacity: f32,
    /// Scatter fraction β in `[0, 1]`: 0 reflects like a surface, 1 scatters like a medium.
    #[serde(default)]
    pub scatter: f32,
}

/// A piecewise-linear transfer function over `s ∈ [0,1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Control points sorted by `s`.
    pub points: Vec<ControlPoint>,
    /// Thickness in millimetres of the slab whose opacity the points give.
    #[serde(default = "default_reference_length")]
    pub reference_length_mm: f32,
}

fn default_reference_length() -> f32 {
    1.0
}

/// What a sample is made of, as the renderers see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Single-scattering albedo, rgb.
    pub albedo: [f32; 3],
    /// Extinction per millimetre (before the volume's density scale).
    pub sigma: f32,
    /// Scatter fraction β.
    pub scatter: f32,
}

/// A baked transfer function: `LUT_SIZE` entries evenly spaced over `s ∈ [0,1]`,
/// linearly interpolated (as a filtered 1-D texture is on the GPU).
#[derive(Clone, Debug, PartialEq)]
pub struct Lut {
    /// Albedo rgb and extinction per millimetre.
    pub albedo_sigma: Vec<[f32; 4]>,
    /// Scatter fraction β.
    pub scatter: Vec<f32>,
    /// `∫₀^{s_i} σ(u) du` at each entry `s_i` (per mm × window units): the running
    /// integral of the interpolated extinction, so a step's mean extinction between two
    /// windowed values costs two lookups ([`mean_sigma`]).
    pub sigma_integral: Vec<f32>,
}

impl TransferFunction {
    /// Builds a transfer function, checking that every point is finite and in range and
    /// that the points are sorted by `s`.
    pub fn new(points: Vec<ControlPoint>, reference_length_mm: f32) -> Result<Self> {
        let tf = TransferFunction {
            points,
            reference_length_mm,
        };
        tf.validate()?;
        Ok(tf)
    }

    /// Checks the invariants [`TransferFunction::new`] promises; the error's field
    /// names the point (e.g. `points[3].s`).
    pub fn validate(&self) -> Result<()> {
        let len = self.reference_length_mm;
        if !(len.is_finite() && len > 0.0) {
            return Err(Error::invalid(
                "reference_length_mm",
                format!("must be a positive number of millimetres, got {len}"),
            ));
        }
        if self.points.is_empty() {
            return Err(Error::invalid("points", "needs at least one control point"));
        }
        let unit = |v: f32| v.is_finite() && (0.0..=1.0).contains(&v);
        for (i, p) in self.points.iter().enumerate() {
            let checks = [
                ("s", p.s),
                ("opacity", p.opacity),
                ("scatter", p.scatter),
                ("color[0]", p.color[0]),
                ("color[1]", p.color[1]),
                ("color[2]", p.color[2]),
            ];
            for (name, v) in checks {
                if !unit(v) {
                    return Err(Error::invalid(
                        format!("points[{i}].{name}"),
                        format!("must be in [0, 1], got {v}"),
                    ));
                }
            }
            if i > 0 && p.s < self.points[i - 1].s {
                return Err(Error::invalid(
                    format!("points[{i}].s"),
                    format!(
                        "points must be sorted by s: {} comes after {}",
                        p.s,
                        self.points[i - 1].s
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The piecewise-linear material at `s` (clamped to the first/last point).
    pub fn eval(&self, s: f32) -> ControlPoint {
        let pts = &self.points;
        if s <= pts[0].s {
            return pts[0];
        }
        let last = pts[pts.len() - 1];
        if s >= last.s {
            return last;
        }
        let i = pts.partition_point(|p| p.s <= s);
        let (a, b) = (pts[i - 1], pts[i]);
        let t = if b.s > a.s {
            (s - a.s) / (b.s - a.s)
        } else {
            1.0
        };
        let mix = |x: f32, y: f32| x + (y - x) * t;
        ControlPoint {
            s,
            color: [
                mix(a.color[0], b.color[0]),
                mix(a.color[1], b.color[1]),
                mix(a.color[2], b.color[2]),
            ],
            opacity: mix(a.opacity, b.opacity),
            scatter: mix(a.scatter, b.scatter),
        }
    }

    /// Bakes the lookup table: opacity per reference length becomes extinction per mm,
    /// `σ = −ln(1 − α)/ℓ`.
    pub fn bake(&self) -> Lut {
        let mut albedo_sigma = Vec::with_capacity(LUT_SIZE);
        let mut scatter = Vec::with_capacity(LUT_SIZE);
        for i in 0..LUT_SIZE {
            let p = self.eval(i as f32 / (LUT_SIZE - 1) as f32);
            let sigma = opacity_to_extinction(p.opacity, self.reference_length_mm);
            albedo_sigma.push([p.color[0], p.color[1], p.color[2], sigma]);
            scatter.push(p.scatter);
        }
        let sigma_integral = running_integral(&albedo_sigma);
        Lut {
            albedo_sigma,
            scatter,
            sigma_integral,
        }
    }

    /// A named preset (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        let pts = match name {
            // Tinted as VTK's and Slicer's MR presets are (brown-red CSF edge, flesh-pink
            // grey matter, cream white matter), over the auto window [min, 99.5th
            // percentile]: the colours of the MNI T1's 80, 130 and 200 in VTK's preset.
            "mri-t1" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.18, [0.45, 0.20, 0.12], 0.0, 0.6),
                cp(0.35, [0.60, 0.30, 0.20], 0.04, 0.6),
                cp(0.60, [0.88, 0.60, 0.50], 0.25, 0.3),
                cp(1.0, [1.0, 0.94, 0.86], 0.9, 0.1),
            ],
            "fa" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.20, [0.9, 0.5, 0.1], 0.0, 0.5),
                cp(0.35, [0.95, 0.55, 0.15], 0.15, 0.5),
                cp(0.6, [1.0, 0.75, 0.2], 0.6, 0.2),
                cp(1.0, [1.0, 0.95, 0.6], 0.95, 0.1),
            ],
            "ct-bone" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.42, [0.9, 0.85, 0.75], 0.0, 0.1),
                cp(0.47, [0.95, 0.9, 0.8], 0.7, 0.1),
                cp(1.0, [1.0, 1.0, 0.95], 0.98, 0.05),
            ],
            "ct-skin-bone" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.27, [0.9, 0.6, 0.5], 0.0, 0.7),
                cp(0.31, [0.92, 0.65, 0.55], 0.06, 0.7),
                cp(0.36, [0.92, 0.65, 0.55], 0.02, 0.7),
                cp(0.42, [0.9, 0.85, 0.75], 0.0, 0.1),
                cp(0.47, [0.95, 0.9, 0.8], 0.7, 0.1),
                cp(1.0, [1.0, 1.0, 0.95], 0.98, 0.05),
            ],
            "opaque" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.30, [0.9, 0.9, 0.9], 0.0, 0.0),
                cp(0.36, [0.9, 0.9, 0.9], 1.0, 0.0),
                cp(1.0, [0.9, 0.9, 0.9], 1.0, 0.0),
            ],
            "translucent" => vec![
                cp(0.0, [0.0; 3], 0.0, 0.0),
                cp(0.15, [0.8, 0.85, 0.95], 0.0, 1.0),
                cp(0.35, [0.8, 0.85, 0.95], 0.04, 1.0),
                cp(1.0, [0.85, 0.9, 1.0], 0.15, 1.0),
            ],
            other => {
                return Err(Error::invalid(
                    "transfer_function",
                    format!(
                        "unknown preset {other:?}; known presets: {}",
                        PRESETS.join(", ")
                    ),
                ));
            }
        };
        TransferFunction::new(pts, 1.0)
    }
}

/// The names [`TransferFunction::preset`] knows.
pub const PRESETS: &[&str] = &[
    "mri-t1",
    "fa",
    "ct-bone",
    "ct-skin-bone",
    "opaque",
    "translucent",
];

fn cp(s: f32, color: [f32; 3], opacity: f32, scatter: f32) -> ControlPoint {
    ControlPoint {
        s,
        color,
        opacity,
        scatter,
    }
}

/// Extinction per millimetre of a slab of thickness `reference_mm` with opacity `alpha`.
pub fn opacity_to_extinction(alpha: f32, reference_mm: f32) -> f32 {
    -(1.0 - alpha.clamp(0.0, MAX_OPACITY)).ln() / reference_mm
}

/// Looks up the LUT at `s ∈ [0,1]` with linear interpolation between entries (the
/// twin of `classify` in `shaders/common/transfer.wgsl`). `density` scales extinction.
#[inline]
pub fn classify(lut: &Lut, s: f32, density: f32) -> Material {
    let x = s.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32;
    let i0 = (x.floor() as usize).min(LUT_SIZE - 2);
    let t = x - i0 as f32;
    let a = lut.albedo_sigma[i0];
    let b = lut.albedo_sigma[i0 + 1];
    let mix = |u: f32, v: f32| u + (v - u) * t;
    Material {
        albedo: [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])],
        sigma: mix(a[3], b[3]) * density,
        scatter: mix(lut.scatter[i0], lut.scatter[i0 + 1]),
    }
}

impl Lut {
    /// Largest extinction per mm over the entries between `s_lo` and `s_hi` (a bound on
    /// what `classify` can return for any `s` in that range, since it interpolates).
    pub fn max_sigma(&self, s_lo: f32, s_hi: f32) -> f32 {
        let n = (LUT_SIZE - 1) as f32;
        let lo = (s_lo.clamp(0.0, 1.0) * n).floor() as usize;
        let hi = ((s_hi.clamp(0.0, 1.0) * n).ceil() as usize).min(LUT_SIZE - 1);
        self.albedo_sigma[lo..=hi]
            .iter()
            .map(|e| e[3])
            .fold(0.0, f32::max)
    }
}

/// The running integral of the entries' interpolated extinction (trapezoids, exact for
/// the linear interpolation between entries).
fn running_integral(albedo_sigma: &[[f32; 4]]) -> Vec<f32> {
    let du = 1.0 / (LUT_SIZE - 1) as f32;
    let mut sum = 0.0f32;
    let mut out = Vec::with_capacity(albedo_sigma.len());
    out.push(0.0);
    for w in albedo_sigma.windows(2) {
        sum += 0.5 * (w[0][3] + w[1][3]) * du;
        out.push(sum);
    }
    out
}

/// The LUT's interpolated extinction (per mm) at `s`, `density` applied: `classify`'s
/// `sigma` without the albedo and β.
#[inline]
pub fn sigma_at(lut: &Lut, s: f32, density: f32) -> f32 {
    let x = s.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32;
    let i0 = (x.floor() as usize).min(LUT_SIZE - 2);
    let (a, b) = (lut.albedo_sigma[i0][3], lut.albedo_sigma[i0 + 1][3]);
    (a + (b - a) * (x - i0 as f32)) * density
}

/// `(∫₀^s σ(u) du, σ(s))` of the LUT's interpolated extinction (without density) at an
/// unclamped windowed value `s`: below 0 and above 1 the extinction is the end entry's,
/// as the window's clamp makes it, so the integral runs on linearly there.
#[inline]
pub fn sigma_integral(lut: &Lut, s: f32) -> (f32, f32) {
    let n = (LUT_SIZE - 1) as f32;
    let c = s.clamp(0.0, 1.0);
    let x = c * n;
    let i0 = (x.floor() as usize).min(LUT_SIZE - 2);
    let f = x - i0 as f32;
    let (a, b) = (lut.albedo_sigma[i0][3], lut.albedo_sigma[i0 + 1][3]);
    let sigma = a + (b - a) * f;
    let inside = lut.sigma_integral[i0] + (a * f + 0.5 * (b - a) * f * f) / n;
    (inside + sigma * (s - c), sigma)
}

/// Windowed values closer than this count as one: the step's mean extinction is then
/// the mean of its ends' (a quarter of a LUT entry's spacing). So do two values past
/// the same end of the window, where the extinction is that end's.
pub const MEAN_SIGMA_FLAT: f32 = 0.25 / (LUT_SIZE - 1) as f32;

/// The mean extinction (per mm) along a step whose unclamped windowed value runs
/// linearly from `sa` to `sb` (pre-integrated classification): a thin layer of dense
/// matter between two samples still counts, where a point sample would miss it.
#[inline]
pub fn mean_sigma(lut: &Lut, sa: f32, sb: f32, density: f32) -> f32 {
    let (a, b) = (sigma_integral(lut, sa), sigma_integral(lut, sb));
    let flat = (sb - sa).abs() < MEAN_SIGMA_FLAT || sa.clamp(0.0, 1.0) == sb.clamp(0.0, 1.0);
    let mean = match flat {
        true => 0.5 * (a.1 + b.1),
        false => (b.0 - a.0) / (sb - sa),
    };
    mean * density
}

/// Maps a physical value to `s ∈ [0,1]` through the window `[lo, lo + 1/inv_width]`.
#[inline]
pub fn window(value: f32, lo: f32, inv_width: f32) -> f32 {
    ((value - lo) * inv_width).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every preset's pre-integrated mean extinction, and a TF dense at both ends of
    /// its window, against a 20 000-interval midpoint sum of the interpolated (and
    /// clamped) extinction, over steps inside the window, across it and past both ends.
    #[test]
    fn mean_sigma_is_the_mean_of_the_interpolated_extinction() {
        let ends = [-0.3f32, 0.0, 0.013, 0.2, 0.37, 0.5, 0.5004, 0.81, 1.0, 1.4];
        let p = |s, opacity| ControlPoint {
            s,
            color: [1.0; 3],
            opacity,
            scatter: 0.5,
        };
        let dense_ends = TransferFunction::new(vec![p(0.0, 0.6), p(0.5, 0.1), p(1.0, 0.9)], 1.0);
        let mut tfs: Vec<TransferFunction> = PRESETS
            .iter()
            .map(|n| TransferFunction::preset(n).unwrap())
            .collect();
        tfs.push(dense_ends.unwrap());
        for (k, tf) in tfs.iter().enumerate() {
            let lut = tf.bake();
            for &a in &ends {
                for &b in &ends {
                    let n = 20_000;
                    let fine = (0..n)
                        .map(|i| a + (b - a) * (i as f32 + 0.5) / n as f32)
                        .map(|u| sigma_at(&lut, u, 2.0))
                        .sum::<f32>()
                        / n as f32;
                    let got = mean_sigma(&lut, a, b, 2.0);
                    let tol = 1e-3 * fine.abs() + 1e-5;
                    assert!(
                        (got - fine).abs() < tol,
                        "TF {k}, {a}..{b}: {got} vs {fine}"
                    );
                }
            }
        }
    }

    #[test]
    fn presets_are_valid_and_bake() {
        for name in PRESETS {
            let tf = TransferFunction::preset(name).unwrap();
            let lut = tf.bake();
            assert_eq!(lut.albedo_sigma.len(), LUT_SIZE);
            assert!(
                lut.albedo_sigma
                    .iter()
                    .all(|e| e.iter().all(|v| v.is_finite()))
            );
        }
        assert!(TransferFunction::preset("nope").is_err());
    }

    #[test]
    fn rejects_unsorted_and_nan_points() {
        let a = cp(0.5, [1.0; 3], 0.5, 0.0);
        let b = cp(0.2, [1.0; 3], 0.5, 0.0);
        let err = TransferFunction::new(vec![a, b], 1.0).unwrap_err();
        assert!(err.to_string().contains("points[1].s"), "{err}");
        let nan = cp(f32::NAN, [1.0; 3], 0.5, 0.0);
        let err = TransferFunction::new(vec![nan], 1.0).unwrap_err();
        assert!(err.to_string().contains("points[0].s"), "{err}");
        assert!(TransferFunction::new(vec![a], 0.0).is_err());
    }

    #[test]
    fn extinction_matches_opacity_per_reference_length() {
        let tf = TransferFunction::new(vec![cp(0.0, [1.0; 3], 0.5, 0.0)], 2.0).unwrap();
        let m = classify(&tf.bake(), 0.7, 1.0);
        // A 2 mm slab has opacity 0.5.
        assert!((1.0 - (-m.sigma * 2.0).exp() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn lut_interpolates_the_piecewise_linear_function() {
        let tf = TransferFunction::new(
            vec![cp(0.0, [0.0; 3], 0.0, 0.0), cp(1.0, [1.0; 3], 0.0, 1.0)],
            1.0,
        )
        .unwrap();
        let m = classify(&tf.bake(), 0.3, 1.0);
        assert!((m.albedo[0] - 0.3).abs() < 1e-5 && (m.scatter - 0.3).abs() < 1e-5);
        assert!(tf.bake().max_sigma(0.0, 1.0) == 0.0);
    }
}
