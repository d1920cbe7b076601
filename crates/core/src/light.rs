//! One directional light plus a uniform ambient (environment) radiance.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A directional light and the ambient environment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Direction towards the light (normalised on use).
    pub direction: [f32; 3],
    /// Irradiance on a surface facing the light, linear rgb.
    #[serde(default = "default_irradiance")]
    pub irradiance: [f32; 3],
    /// Uniform environment radiance, linear rgb.
    #[serde(default = "default_ambient")]
    pub ambient: [f32; 3],
}

fn default_irradiance() -> [f32; 3] {
    [3.0; 3]
}
fn default_ambient() -> [f32; 3] {
    [0.08; 3]
}

impl Default for Light {
    fn default() -> Self {
        Light {
            direction: [0.4, 0.8, 0.6],
            irradiance: default_irradiance(),
            ambient: default_ambient(),
        }
    }
}

impl Light {
    /// Unit direction towards the light.
    pub fn dir(&self) -> Vec3 {
        Vec3::from(self.direction).normalize()
    }

    /// Checks that the direction is non-zero and everything is finite and non-negative.
    pub fn validate(&self) -> crate::Result<()> {
        let d = Vec3::from(self.direction);
        if !d.is_finite() || d.length() < 1e-6 {
            return Err(crate::Error::invalid(
                "light.direction",
                format!("must be a finite non-zero vector, got {:?}", self.direction),
            ));
        }
        for (name, v) in [
            ("light.irradiance", self.irradiance),
            ("light.ambient", self.ambient),
        ] {
            if v.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
                return Err(crate::Error::invalid(
                    name,
                    format!("must be finite and non-negative, got {v:?}"),
                ));
            }
        }
        Ok(())
    }
}
