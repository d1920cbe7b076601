//! Render settings shared by every method (units: world millimetres).

use serde::{Deserialize, Serialize};

/// The paper's largest number of scatter samples per sample point (`l2-paper`).
pub const MAX_SCATTER_SAMPLES: u32 = 15;

/// Quality and model settings. Every length is in world millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RenderSettings {
    /// Primary-ray step, mm.
    pub step_mm: f32,
    /// Shadow-ray step, mm (L1, L2).
    pub shadow_step_mm: f32,
    /// Henyey–Greenstein asymmetry g in `[-1, 1]`.
    pub hg_g: f32,
    /// Most scatter samples L2 takes per sample (the paper's 15).
    pub max_scatter_samples: u32,
    /// Radius of L2's scatter neighbourhood, mm.
    pub scatter_radius_mm: f32,
    /// Seed of the per-pixel jitter and the path tracer's streams.
    pub seed: u32,
    /// Rays stop when their transmittance falls below this.
    pub early_termination: f32,
    /// Gradient magnitude (of `s`, per mm) at which a sample counts as a surface:
    /// surfaceness is `1 − exp(−(|∇s|/G)³)`.
    pub surface_gradient: f32,
    /// Specular weight k_s of the Blinn–Phong BRDF (diffuse gets 1 − k_s).
    pub specular: f32,
    /// Blinn–Phong exponent.
    pub shininess: f32,
    /// Jump over samples (primary and shadow) where every volume's majorant brick is
    /// zero. The image is the same either way; off only to measure what it saves.
    pub empty_space_skipping: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            step_mm: 0.5,
            shadow_step_mm: 1.0,
            hg_g: 0.2,
            max_scatter_samples: 15,
            scatter_radius_mm: 3.0,
            seed: 1,
            early_termination: 1e-3,
            surface_gradient: 0.1,
            specular: 0.2,
            shininess: 20.0,
            empty_space_skipping: true,
        }
    }
}

impl RenderSettings {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> crate::Result<()> {
        let positive = [
            ("settings.step_mm", self.step_mm),
            ("settings.shadow_step_mm", self.shadow_step_mm),
            ("settings.scatter_radius_mm", self.scatter_radius_mm),
            ("settings.surface_gradient", self.surface_gradient),
            ("settings.shininess", self.shininess),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::Error::invalid(
                    name,
                    format!("must be positive, got {v}"),
                ));
            }
        }
        if !(self.hg_g.is_finite() && (-1.0..=1.0).contains(&self.hg_g)) {
            return Err(crate::Error::invalid(
                "settings.hg_g",
                format!("must be in [-1, 1], got {}", self.hg_g),
            ));
        }
        if !(self.specular.is_finite() && (0.0..=1.0).contains(&self.specular)) {
            return Err(crate::Error::invalid(
                "settings.specular",
                format!("must be in [0, 1], got {}", self.specular),
            ));
        }
        if !(self.early_termination.is_finite() && (0.0..1.0).contains(&self.early_termination)) {
            return Err(crate::Error::invalid(
                "settings.early_termination",
                format!("must be in [0, 1), got {}", self.early_termination),
            ));
        }
        if self.max_scatter_samples > MAX_SCATTER_SAMPLES {
            return Err(crate::Error::invalid(
                "settings.max_scatter_samples",
                format!(
                    "at most {} (the paper's pattern), got {}",
                    MAX_SCATTER_SAMPLES, self.max_scatter_samples
                ),
            ));
        }
        Ok(())
    }
}
