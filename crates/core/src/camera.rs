//! A perspective pinhole camera in world millimetres, with orbit and framing helpers.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A perspective pinhole camera. One ray per pixel centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Eye position, world mm.
    pub position: [f32; 3],
    /// The point looked at, world mm (the orbit centre).
    pub target: [f32; 3],
    /// Approximate up direction.
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov_y_deg: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}
fn default_fov() -> f32 {
    30.0
}

/// A ray: origin (mm) and unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

/// The camera's orthonormal frame and image-plane scale, computed once per frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    pub origin: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// tan(fov_y/2).
    pub tan_half_fov: f32,
}

impl Camera {
    /// A camera at `target + distance * dir` looking at `target`.
    pub fn looking_at(target: Vec3, dir: Vec3, distance: f32, fov_y_deg: f32) -> Self {
        Camera {
            position: (target + dir.normalize() * distance).to_array(),
            target: target.to_array(),
            up: default_up(),
            fov_y_deg,
        }
    }

    /// A camera that frames the world box `[lo, hi]` from direction `dir` (from the
    /// target towards the eye) so that 90 % of its bounding sphere fits the vertical view
    /// (a box seldom fills its bounding sphere, and a full fit leaves it small).
    pub fn framing(lo: Vec3, hi: Vec3, dir: Vec3, fov_y_deg: f32) -> Self {
        let centre = 0.5 * (lo + hi);
        let radius = 0.5 * (hi - lo).length();
        let half = (0.5 * fov_y_deg).to_radians();
        Camera::looking_at(centre, dir, radius / half.sin() * 0.9, fov_y_deg)
    }

    /// Rotates the eye about the target: `yaw` about the up axis, `pitch` about the
    /// camera's right axis, both in radians.
    pub fn orbit(&mut self, yaw: f32, pitch: f32) {
        let target = Vec3::from(self.target);
        let up = Vec3::from(self.up).normalize();
        let offset = Vec3::from(self.position) - target;
        let right = offset.cross(up).normalize_or_zero();
        let q = glam::Quat::from_axis_angle(up, yaw) * glam::Quat::from_axis_angle(right, pitch);
        let rotated = q * offset;
        // Keep away from the poles, where up and the view direction become parallel.
        if rotated.normalize().dot(up).abs() < 0.995 {
            self.position = (target + rotated).to_array();
        } else {
            self.position = (target + glam::Quat::from_axis_angle(up, yaw) * offset).to_array();
        }
    }

    /// The frame used to generate rays.
    pub fn frame(&self) -> CameraFrame {
        let origin = Vec3::from(self.position);
        let forward = (Vec3::from(self.target) - origin).normalize();
        let mut right = forward.cross(Vec3::from(self.up));
        if right.length_squared() < 1e-12 {
            right = forward.any_orthonormal_vector();
        }
        let right = right.normalize();
        let up = right.cross(forward);
        CameraFrame {
            origin,
            forward,
            right,
            up,
            tan_half_fov: (0.5 * self.fov_y_deg).to_radians().tan(),
        }
    }

    /// Checks the camera is usable: finite, eye distinct from target, sane field of view.
    pub fn validate(&self) -> crate::Result<()> {
        let all = self.position.iter().chain(&self.target).chain(&self.up);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(crate::Error::invalid(
                "camera",
                "has a non-finite coordinate",
            ));
        }
        if Vec3::from(self.position).distance(Vec3::from(self.target)) < 1e-6 {
            return Err(crate::Error::invalid(
                "camera.position",
                "must differ from camera.target",
            ));
        }
        if !(self.fov_y_deg > 0.1 && self.fov_y_deg < 179.0) {
            return Err(crate::Error::invalid(
                "camera.fov_y_deg",
                format!(
                    "must be between 0.1 and 179 degrees, got {}",
                    self.fov_y_deg
                ),
            ));
        }
        Ok(())
    }
}

impl CameraFrame {
    /// The ray through the centre of pixel `(x, y)` of a `width × height` image
    /// (y = 0 is the top row).
    #[inline]
    pub fn ray(&self, x: u32, y: u32, width: u32, height: u32) -> Ray {
        let aspect = width as f32 / height as f32;
        let u = ((x as f32 + 0.5) / width as f32 * 2.0 - 1.0) * self.tan_half_fov * aspect;
        let v = (1.0 - (y as f32 + 0.5) / height as f32 * 2.0) * self.tan_half_fov;
        Ray {
            origin: self.origin,
            dir: (self.forward + u * self.right + v * self.up).normalize(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_target_and_framing_fits() {
        let cam = Camera::framing(Vec3::splat(-10.0), Vec3::splat(10.0), Vec3::Y, 30.0);
        let f = cam.frame();
        let r = f.ray(50, 50, 101, 101);
        assert!(r.dir.dot((Vec3::from(cam.target) - r.origin).normalize()) > 0.9999);
        let d = r.origin.length();
        // 90 % of the bounding sphere fits: a box rarely fills its bounding sphere.
        assert!(
            d * (15f32).to_radians().sin() >= 0.9 * 17.32 - 1e-3,
            "sphere fits: {d}"
        );
    }

    #[test]
    fn orbit_keeps_distance() {
        let mut cam = Camera::looking_at(Vec3::ZERO, Vec3::Y, 100.0, 30.0);
        cam.orbit(0.3, 0.2);
        assert!((Vec3::from(cam.position).length() - 100.0).abs() < 1e-3);
    }
}
