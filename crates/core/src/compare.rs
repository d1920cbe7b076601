//! Error measures between a rendered image and a reference, on pixels with signal.

use crate::error::{Error, Result};
use crate::image::{Image, linear_to_srgb};

/// The figures `lumivol compare` prints.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Comparison {
    /// `rms(a − b) / rms(b)` over linear RGB of the compared pixels.
    pub rel_rmse: f64,
    /// PSNR in dB of the sRGB-encoded images (peak 1).
    pub psnr_db: f64,
    /// Largest absolute difference of any linear RGB channel.
    pub max_abs: f64,
    /// How many pixels were compared.
    pub pixels: usize,
    /// `min_k ‖k·a − b‖ / ‖b‖`: the error left once brightness is matched (structure).
    pub scaled_rel_rmse: f64,
    /// relRMSE of each channel (r, g, b) on its own.
    pub channel_rel_rmse: [f64; 3],
}

/// Compares `a` against reference `b`. With `mask_alpha`, only pixels where either
/// image has alpha > 0 count (the background is left out).
pub fn compare(a: &Image, b: &Image, mask_alpha: bool) -> Result<Comparison> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::invalid(
            "images",
            format!(
                "sizes differ: {}x{} against {}x{}",
                a.width, a.height, b.width, b.height
            ),
        ));
    }
    let (mut diff2, mut ref2, mut srgb2, mut max_abs, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
    let (mut ab, mut aa) = (0.0f64, 0.0f64);
    let (mut cd2, mut cr2) = ([0.0f64; 3], [0.0f64; 3]);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        if mask_alpha && pa[3] <= 0.0 && pb[3] <= 0.0 {
            continue;
        }
        n += 1;
        for c in 0..3 {
            let d = (pa[c] - pb[c]) as f64;
            diff2 += d * d;
            ref2 += (pb[c] as f64).powi(2);
            ab += pa[c] as f64 * pb[c] as f64;
            aa += (pa[c] as f64).powi(2);
            cd2[c] += d * d;
            cr2[c] += (pb[c] as f64).powi(2);
            max_abs = max_abs.max(d.abs());
            let ds = (linear_to_srgb(pa[c]) - linear_to_srgb(pb[c])) as f64;
            srgb2 += ds * ds;
        }
    }
    let rel = |d2: f64, r2: f64| {
        if r2 > 0.0 {
            (d2 / r2).sqrt()
        } else if d2 > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    };
    let rel_rmse = rel(diff2, ref2);
    // ‖k a − b‖² = k²·aa − 2k·ab + bb, least at k = ab/aa.
    let scaled_rel_rmse = match aa > 0.0 {
        true => rel((ref2 - ab * ab / aa).max(0.0), ref2),
        false => rel_rmse,
    };
    let channel_rel_rmse = [
        rel(cd2[0], cr2[0]),
        rel(cd2[1], cr2[1]),
        rel(cd2[2], cr2[2]),
    ];
    let mse = if n > 0 { srgb2 / (3 * n) as f64 } else { 0.0 };
    let psnr_db = if mse > 0.0 {
        -10.0 * mse.log10()
    } else {
        f64::INFINITY
    };
    Ok(Comparison {
        rel_rmse,
        psnr_db,
        max_abs,
        pixels: n,
        scaled_rel_rmse,
        channel_rel_rmse,
    })
}

/// relRMSE of `a` against the noise-free image that the Monte Carlo estimate `b`
/// stands for, given `b`'s per-pixel standard errors `b_std_err` (same units, linear
/// rgb): since `E‖a − b‖² = ‖a − b̄‖² + Σσ²` and `E‖b‖² = ‖b̄‖² + Σσ²`, it is
/// `√(max(‖a − b‖² − Σσ², 0) / (‖b‖² − Σσ²))`. An error below the reference's own noise
/// reads as 0. With `mask_alpha`, only pixels where either image has alpha > 0 count.
pub fn noise_free_rel_rmse(
    a: &Image,
    b: &Image,
    b_std_err: &Image,
    mask_alpha: bool,
) -> Result<f64> {
    compare(a, b, mask_alpha)?;
    compare(b_std_err, b, false)?;
    let (mut d2, mut b2, mut e2) = (0.0f64, 0.0f64, 0.0f64);
    for ((pa, pb), pe) in a.pixels.iter().zip(&b.pixels).zip(&b_std_err.pixels) {
        if mask_alpha && pa[3] <= 0.0 && pb[3] <= 0.0 {
            continue;
        }
        for c in 0..3 {
            d2 += ((pa[c] - pb[c]) as f64).powi(2);
            b2 += (pb[c] as f64).powi(2);
            e2 += (pe[c] as f64).powi(2);
        }
    }
    let signal = b2 - e2;
    Ok(match signal > 0.0 {
        true => ((d2 - e2).max(0.0) / signal).sqrt(),
        false => f64::INFINITY,
    })
}

/// A Monte Carlo image's own noise relative to its signal: `‖std_err‖ / ‖mean‖` over
/// the rgb channels of every pixel (0 for a noise-free image).
pub fn rel_noise(mean: &Image, std_err: &Image) -> f64 {
    let (mut e2, mut m2) = (0.0f64, 0.0f64);
    for (m, e) in mean.pixels.iter().zip(&std_err.pixels) {
        for c in 0..3 {
            e2 += (e[c] as f64).powi(2);
            m2 += (m[c] as f64).powi(2);
        }
    }
    (e2 / m2.max(1e-30)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_differences() {
        let mut b = Image::new(2, 1);
        b.pixels = vec![[1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0]];
        let mut a = b.clone();
        a.pixels[0] = [1.1, 1.1, 1.1, 1.0];
        let c = compare(&a, &b, true).unwrap();
        assert_eq!(c.pixels, 1);
        assert!((c.rel_rmse - 0.1).abs() < 1e-6);
        assert!((c.max_abs - 0.1).abs() < 1e-6);
        // 1.1 and 1.0 both encode to sRGB 1.0.
        assert!(c.psnr_db.is_infinite());
        assert_eq!(compare(&b, &b, false).unwrap().rel_rmse, 0.0);
        // A uniformly brighter image differs only in brightness.
        assert!(c.scaled_rel_rmse < 1e-6);
        assert!((c.channel_rel_rmse[1] - 0.1).abs() < 1e-6);
    }

    #[test]
    fn noise_free_error_removes_the_references_noise() {
        // A truth of 1, estimated with errors of exactly ±σ = 0.05 (alternating).
        let (n, sigma) = (64usize, 0.05f32);
        let mut truth = Image::new(n as u32, 1);
        truth.pixels = vec![[1.0, 1.0, 1.0, 1.0]; n];
        let mut estimate = truth.clone();
        let mut err = truth.clone();
        for (i, (p, e)) in estimate.pixels.iter_mut().zip(&mut err.pixels).enumerate() {
            let s = if i % 2 == 0 { sigma } else { -sigma };
            *p = [1.0 + s, 1.0 + s, 1.0 + s, 1.0];
            *e = [sigma, sigma, sigma, 1.0];
        }
        // The truth itself: its raw error is the noise, its noise-free error 0.
        assert!(compare(&truth, &estimate, true).unwrap().rel_rmse > 0.04);
        assert!(noise_free_rel_rmse(&truth, &estimate, &err, true).unwrap() < 1e-6);
        // 10 % too bright: the noise-free error is 10 % (the ±σ cancel pairwise).
        let mut bright = truth.clone();
        for p in &mut bright.pixels {
            *p = [1.1, 1.1, 1.1, 1.0];
        }
        let e = noise_free_rel_rmse(&bright, &estimate, &err, true).unwrap();
        assert!((e - 0.1).abs() < 2e-3, "{e}");
        // Sizes must agree.
        assert!(noise_free_rel_rmse(&bright, &estimate, &Image::new(1, 1), true).is_err());
    }
}
