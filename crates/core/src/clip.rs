//! Clip planes: half-spaces of the world that keep matter, as VTK's and ParaView's
//! cropping does. A clipped volume's matter on the removed side neither emits, scatters
//! nor casts shadows, for every method and the path tracer alike; the cut face is no
//! surface of its own (it is shaded by the gradient of the data, not of the cut).

use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The most clip planes a scene may have (the kernels test them unrolled).
pub const MAX_CLIP_PLANES: usize = 4;

/// A plane through `point` (world mm) that keeps matter where `(p − point)·normal ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipPlane {
    /// A point on the plane, world mm.
    pub point: [f32; 3],
    /// Points into the kept half-space (any non-zero length).
    pub normal: [f32; 3],
}

impl ClipPlane {
    /// The plane through `point` keeping the side `normal` points to.
    pub fn new(point: Vec3, normal: Vec3) -> Self {
        ClipPlane {
            point: point.to_array(),
            normal: normal.to_array(),
        }
    }

    /// `(n, −n·point)` with unit `n`: `equation · (x, 1)` is the signed distance (mm) of
    /// world point `x` from the plane, positive on the kept side.
    pub fn equation(&self) -> Vec4 {
        let n = Vec3::from(self.normal).normalize();
        n.extend(-n.dot(Vec3::from(self.point)))
    }

    /// The same plane keeping the other side.
    pub fn flipped(&self) -> Self {
        ClipPlane::new(Vec3::from(self.point), -Vec3::from(self.normal))
    }

    /// Checks that the point is finite and the normal finite and non-zero; errors name
    /// `clip_planes[index]`.
    pub fn validate(&self, index: usize) -> Result<()> {
        let (p, n) = (Vec3::from(self.point), Vec3::from(self.normal));
        if !p.is_finite() || p.abs().max_element() > 1e7 {
            return Err(Error::invalid(
                format!("clip_planes[{index}].point"),
                format!("must be finite (|x| ≤ 1e7 mm), got {:?}", self.point),
            ));
        }
        if !n.is_finite() || n.length() < 1e-6 || n.length() > 1e12 {
            return Err(Error::invalid(
                format!("clip_planes[{index}].normal"),
                format!("must be a finite non-zero vector, got {:?}", self.normal),
            ));
        }
        Ok(())
    }

    /// Parses the command line's `px,py,pz,nx,ny,nz` (world mm; the normal points to
    /// the kept side).
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|c| c.trim().parse::<f32>().map_err(|e| format!("{c:?}: {e}")))
            .collect::<std::result::Result<_, _>>()?;
        let [px, py, pz, nx, ny, nz] = v[..] else {
            return Err(format!(
                "expected six numbers px,py,pz,nx,ny,nz, got {} in {s:?}",
                v.len()
            ));
        };
        let plane = ClipPlane::new(Vec3::new(px, py, pz), Vec3::new(nx, ny, nz));
        plane.validate(0).map_err(|e| e.to_string())?;
        Ok(plane)
    }
}

/// Checks every plane and their count; errors name `clip_planes[i]`.
pub fn validate_planes(planes: &[ClipPlane]) -> Result<()> {
    if planes.len() > MAX_CLIP_PLANES {
        return Err(Error::invalid(
            "clip_planes",
            format!(
                "at most {MAX_CLIP_PLANES} clip planes, got {}",
                planes.len()
            ),
        ));
    }
    planes
        .iter()
        .enumerate()
        .try_for_each(|(i, p)| p.validate(i))
}

/// Whether world point `x` lies on the kept side of every plane (`equation`s of
/// [`ClipPlane::equation`]); true without planes.
#[inline]
pub fn keeps(planes: &[Vec4], x: Vec3) -> bool {
    planes.iter().all(|e| e.dot(x.extend(1.0)) >= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_keeps_the_side_its_normal_points_to() {
        let p = ClipPlane::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0));
        let e = [p.equation()];
        assert!(keeps(&e, Vec3::new(1.5, 9.0, -3.0)));
        assert!(keeps(&e, Vec3::new(1.0, 0.0, 0.0)));
        assert!(!keeps(&e, Vec3::new(0.5, 0.0, 0.0)));
        assert!((p.equation().dot(Vec3::new(4.0, 0.0, 0.0).extend(1.0)) - 3.0).abs() < 1e-6);
        assert!(keeps(&[p.flipped().equation()], Vec3::new(0.5, 0.0, 0.0)));
        assert!(keeps(&[], Vec3::splat(f32::MAX)));
    }

    #[test]
    fn absurd_planes_are_refused_with_their_field() {
        for (s, field) in [
            ("0,0,0,0,0,0", "normal"),
            ("0,0,0,NaN,0,1", "normal"),
            ("0,0,0,1e-9,0,0", "normal"),
            ("NaN,0,0,0,0,1", "point"),
            ("1e9,0,0,0,0,1", "point"),
            ("inf,0,0,0,0,1", "point"),
        ] {
            let e = ClipPlane::parse(s).unwrap_err();
            assert!(e.contains(&format!("clip_planes[0].{field}")), "{s}: {e}");
        }
        for s in ["1,2,3", "1,2,3,4,5,6,7", "a,0,0,0,0,1", ""] {
            assert!(ClipPlane::parse(s).is_err(), "{s}");
        }
        let p = ClipPlane::parse("-1, 0, 2.5, 0, 0, -1").unwrap();
        assert_eq!(p.point, [-1.0, 0.0, 2.5]);
        let five = vec![p; MAX_CLIP_PLANES + 1];
        assert!(
            validate_planes(&five)
                .unwrap_err()
                .to_string()
                .contains("clip_planes")
        );
        assert!(validate_planes(&five[..MAX_CLIP_PLANES]).is_ok());
    }
}
