//! How linear radiance becomes a picture on a display: an exposure in stops and a tone
//! map, applied to PNG output and the viewer; EXR output stays linear radiance.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The curve from exposed radiance to display values in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToneMap {
    /// Narkowicz's fit of the ACES filmic curve: a toe, a near-linear middle and a
    /// shoulder that rolls highlights off towards white instead of clipping them
    /// (1.0 → 0.80, 2.0 → 0.92, 0.18 → 0.27).
    #[default]
    Filmic,
    /// Exposed radiance clamped to `[0, 1]`: what lumivol did before, and what a
    /// comparison of two images wants.
    Clamp,
}

/// Display settings of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Display {
    /// Exposure in stops: radiance is multiplied by `2^exposure` before the tone map.
    #[serde(default)]
    pub exposure: f32,
    /// The tone map.
    #[serde(default)]
    pub tone_map: ToneMap,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            exposure: 0.0,
            tone_map: ToneMap::Filmic,
        }
    }
}

/// The largest exposure (stops, either sign) accepted: 2^±24 already maps any radiance a
/// scene can hold to black or white.
pub const MAX_EXPOSURE_STOPS: f32 = 24.0;

impl Display {
    /// The radiance multiplier `2^exposure`.
    pub fn scale(&self) -> f32 {
        self.exposure.exp2()
    }

    /// Checks the exposure is finite and within ±[`MAX_EXPOSURE_STOPS`].
    pub fn validate(&self) -> Result<()> {
        if self.exposure.is_finite() && self.exposure.abs() <= MAX_EXPOSURE_STOPS {
            return Ok(());
        }
        Err(Error::invalid(
            "display.exposure",
            format!(
                "must be finite stops within ±{MAX_EXPOSURE_STOPS}, got {}",
                self.exposure
            ),
        ))
    }
}

/// Display values in `[0, 1]` (linear, before the sRGB encoding) of linear radiance
/// `rgb` multiplied by `scale`, through the curve `mode`.
#[inline]
pub fn tone_map(rgb: Vec3, scale: f32, mode: ToneMap) -> Vec3 {
    let x = (rgb * scale).max(Vec3::ZERO);
    let y = match mode {
        ToneMap::Clamp => x,
        ToneMap::Filmic => x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14),
    };
    y.clamp(Vec3::ZERO, Vec3::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filmic_rolls_off_and_clamp_clips() {
        let f = |v: f32| tone_map(Vec3::splat(v), 1.0, ToneMap::Filmic).x;
        assert_eq!(f(0.0), 0.0);
        assert!((f(1.0) - 0.8).abs() < 0.01 && (f(0.18) - 0.267).abs() < 0.01);
        let mut last = 0.0;
        for i in 1..200 {
            let y = f(i as f32 * 0.05);
            // Rising until the curve (which tends to 2.51/2.43 > 1) reaches white.
            assert!(
                (y > last || y == 1.0) && y <= 1.0,
                "monotonic below white at {i}"
            );
            last = y;
        }
        assert!(f(4.0) < 0.99, "highlights keep detail where clamp is white");
        assert_eq!(tone_map(Vec3::splat(4.0), 1.0, ToneMap::Clamp).x, 1.0);
        assert_eq!(tone_map(Vec3::splat(0.25), 2.0, ToneMap::Clamp).x, 0.5);
        assert_eq!(tone_map(Vec3::splat(-1.0), 1.0, ToneMap::Filmic).x, 0.0);
    }

    #[test]
    fn absurd_exposures_are_refused() {
        for e in [f32::NAN, f32::INFINITY, 1e9, -25.0] {
            let d = Display {
                exposure: e,
                ..Display::default()
            };
            let msg = d.validate().unwrap_err().to_string();
            assert!(msg.contains("display.exposure"), "{msg}");
        }
        for e in [0.0, -1.0, 1e-9, 24.0] {
            let d = Display {
                exposure: e,
                ..Display::default()
            };
            d.validate().unwrap();
        }
        assert_eq!(
            Display {
                exposure: -1.0,
                ..Display::default()
            }
            .scale(),
            0.5
        );
    }
}
