//! Linear-radiance images and their files: EXR (f32 RGBA, linear) and PNG (sRGB).

/// A linear RGBA image, rows top to bottom. RGB is radiance (same units as the light's
/// irradiance per steradian), A is `1 − transmittance`.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// `width × height` pixels, x fastest.
    pub pixels: Vec<[f32; 4]>,
}

impl Image {
    /// A black, transparent image.
    pub fn new(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![[0.0; 4]; (width * height) as usize],
        }
    }

    /// The pixel at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// The image as a display shows it: each pixel's radiance exposed and tone mapped
    /// ([`crate::display::tone_map`]) to linear display values in `[0, 1]`; alpha kept.
    pub fn displayed(&self, d: &crate::display::Display) -> Image {
        let mut out = self.clone();
        for p in &mut out.pixels {
            let v =
                crate::display::tone_map(glam::Vec3::new(p[0], p[1], p[2]), d.scale(), d.tone_map);
            p[..3].copy_from_slice(&v.to_array());
        }
        out
    }

    /// The sRGB encoding of the image, 8 bits per channel, alpha dropped (the
    /// background is black, so radiance is already composited over it).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| [srgb8(p[0]), srgb8(p[1]), srgb8(p[2])])
            .collect()
    }
}

impl Image {
    /// The images side by side, left to right (all must share this one's height).
    pub fn hstack(images: &[&Image]) -> Image {
        let h = images.first().map_or(0, |i| i.height);
        let mut out = Image::new(images.iter().map(|i| i.width).sum(), h);
        let mut x0 = 0;
        for img in images {
            for y in 0..h.min(img.height) {
                for x in 0..img.width {
                    out.pixels[(y * out.width + x0 + x) as usize] = img.get(x, y);
                }
            }
            x0 += img.width;
        }
        out
    }

    /// The images one above the other, top to bottom (all as wide as the first).
    pub fn vstack(images: &[&Image]) -> Image {
        let w = images.first().map_or(0, |i| i.width);
        let mut out = Image::new(w, images.iter().map(|i| i.height).sum());
        let mut y0 = 0;
        for img in images {
            for y in 0..img.height {
                for x in 0..w.min(img.width) {
                    out.pixels[((y0 + y) * w + x) as usize] = img.get(x, y);
                }
            }
            y0 += img.height;
        }
        out
    }

    /// Each pixel repeated `factor × factor` times (nearest neighbour), for pictures
    /// large enough to judge.
    pub fn upscale(&self, factor: u32) -> Image {
        let f = factor.max(1);
        let mut out = Image::new(self.width * f, self.height * f);
        for y in 0..out.height {
            for x in 0..out.width {
                out.pixels[(y * out.width + x) as usize] = self.get(x / f, y / f);
            }
        }
        out
    }

    /// A grey image of `gain · max_c |self − reference|` per pixel (opaque), for strips
    /// that show where a method goes wrong.
    pub fn error_map(&self, reference: &Image, gain: f32) -> Image {
        let mut out = Image::new(self.width, self.height);
        for (d, (a, b)) in out
            .pixels
            .iter_mut()
            .zip(self.pixels.iter().zip(&reference.pixels))
        {
            let e = (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f32::max) * gain;
            *d = [e, e, e, 1.0];
        }
        out
    }
}

/// The sRGB transfer curve of a linear value in `[0,1]` (clamped).
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn srgb8(v: f32) -> u8 {
    (linear_to_srgb(v) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_is_exact() {
        let dir = std::env::temp_dir().join(format!("lumivol-img-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = Image::new(5, 3);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = [i as f32 * 0.1, 1.5, -0.25, 0.5];
        }
        let path = dir.join("a.exr");
        img.save(&path).unwrap();
        assert_eq!(Image::load_exr(&path).unwrap(), img);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn srgb_curve_end_points() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.214) - 0.5).abs() < 0.01);
    }
}

/// The image files: PNG (sRGB) and EXR (linear), with the `io` feature.
#[cfg(feature = "io")]
mod files {
    use std::path::Path;

    use super::Image;
    use crate::error::{Error, Result};

    impl Image {
        /// Writes PNG (sRGB) or EXR (linear f32 RGBA) by the extension of `path`. The file is
        /// written to a temporary name beside it and renamed, so a failed write never
        /// leaves a half-written image.
        pub fn save(&self, path: &Path) -> Result<()> {
            let ext = extension(path);
            let tmp = path.with_file_name(format!(
                ".{}.partial.{ext}",
                path.file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default()
            ));
            let result = match ext.as_str() {
                "png" => self.write_png(&tmp),
                "exr" => self.write_exr(&tmp),
                other => {
                    return Err(Error::invalid(
                        "--out",
                        format!(
                            "{}: unknown image type {other:?}; use .png or .exr",
                            path.display()
                        ),
                    ));
                }
            };
            match result.and_then(|_| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))) {
                Ok(()) => Ok(()),
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp);
                    Err(e)
                }
            }
        }

        /// Writes PNG through `display` (exposure and tone map), or EXR as linear
        /// radiance (the display settings do not apply), by the extension of `path`.
        pub fn save_displayed(&self, path: &Path, display: &crate::display::Display) -> Result<()> {
            match extension(path).as_str() {
                "png" => self.displayed(display).save(path),
                _ => self.save(path),
            }
        }

        fn write_png(&self, path: &Path) -> Result<()> {
            image::save_buffer_with_format(
                path,
                &self.to_srgb8(),
                self.width,
                self.height,
                image::ColorType::Rgb8,
                image::ImageFormat::Png,
            )
            .map_err(|e| Error::format(path, "png", e.to_string()))
        }

        fn write_exr(&self, path: &Path) -> Result<()> {
            let w = self.width as usize;
            exr::prelude::write_rgba_file(path, w, self.height as usize, |x, y| {
                let p = self.pixels[y * w + x];
                (p[0], p[1], p[2], p[3])
            })
            .map_err(|e| Error::format(path, "exr", e.to_string()))
        }

        /// Reads an RGBA EXR written by [`Image::save`] (or any EXR with RGB(A) channels).
        pub fn load_exr(path: &Path) -> Result<Image> {
            use exr::prelude::read_first_rgba_layer_from_file;
            let img = read_first_rgba_layer_from_file(
                path,
                |res, _| {
                    let (w, h) = (res.width(), res.height());
                    (w, vec![[0.0f32; 4]; w * h])
                },
                |(w, px): &mut (usize, Vec<[f32; 4]>), pos, (r, g, b, a): (f32, f32, f32, f32)| {
                    px[pos.y() * *w + pos.x()] = [r, g, b, a];
                },
            )
            .map_err(|e| match e {
                exr::error::Error::Io(io) => Error::io(path, io),
                other => Error::format(path, "exr", other.to_string()),
            })?;
            let size = img.layer_data.size;
            Ok(Image {
                width: size.width() as u32,
                height: size.height() as u32,
                pixels: img.layer_data.channel_data.pixels.1,
            })
        }
    }

    fn extension(path: &Path) -> String {
        path.extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default()
    }
}
