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
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        if mask_alpha && pa[3] <= 0.0 && pb[3] <= 0.0 {
            continue;
        }
        n += 1;
        for c in 0..3 {
            let d = (pa[c] - pb[c]) as f64;
            diff2 += d * d;
            ref2 += (pb[c] as f64).powi(2);
            max_abs = max_abs.max(d.abs());
            let ds = (linear_to_srgb(pa[c]) - linear_to_srgb(pb[c])) as f64;
            srgb2 += ds * ds;
        }
    }
    let rel_rmse = if ref2 > 0.0 {
        (diff2 / ref2).sqrt()
    } else if diff2 > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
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
    })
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
    }
}
