//! Clip planes and crop boxes: half-spaces of the world, and boxes in one volume's own
//! voxel grid, that keep matter, as VTK's and ParaView's cropping does. Matter on the
//! removed side neither emits, scatters nor casts shadows, for every method and the
//! path tracer alike; the cut face is no surface of its own (it is shaded by the
//! gradient of the data, not of the cut).

use glam::{UVec3, Vec3, Vec4};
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
        let v = parse_numbers(s)?;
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

/// The comma-separated numbers of a command-line value.
fn parse_numbers(s: &str) -> std::result::Result<Vec<f32>, String> {
    s.split(',')
        .map(|c| c.trim().parse::<f32>().map_err(|e| format!("{c:?}: {e}")))
        .collect()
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

/// How a ray meets one clip plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Crossing {
    /// It crosses onto the kept side at this `t` (mm).
    Enters(f32),
    /// It crosses onto the removed side at this `t` (mm).
    Exits(f32),
    /// It runs parallel to the plane, on the kept side or not.
    Parallel {
        /// Whether it runs on the kept side.
        kept: bool,
    },
}

/// How the ray `origin + t·dir` meets each plane (`equation`s of
/// [`ClipPlane::equation`]), in order. Twin: clip.wgsl `plane_crossings`.
#[inline]
pub fn plane_crossings(
    planes: &[Vec4],
    origin: Vec3,
    dir: Vec3,
) -> impl Iterator<Item = Crossing> + '_ {
    planes.iter().map(move |e| {
        // Signed distance e·(origin + t·dir, 1) = at_origin + t·rate.
        let at_origin = e.dot(origin.extend(1.0));
        let rate = e.truncate().dot(dir);
        match rate {
            r if r.abs() < 1e-12 => Crossing::Parallel {
                kept: at_origin >= 0.0,
            },
            r if r > 0.0 => Crossing::Enters(-at_origin / r),
            r => Crossing::Exits(-at_origin / r),
        }
    })
}

/// The part of the ray interval `t = (t_enter, t_exit)` (mm along `origin + t·dir`) that
/// lies on the kept side of every plane (`equation`s of [`ClipPlane::equation`]); empty
/// (enter ≥ exit) when none does. The kept region is an intersection of half-spaces, so
/// along a ray it is one interval. Twin: clip.wgsl `clip_interval`.
#[inline]
pub fn clip_interval(planes: &[Vec4], origin: Vec3, dir: Vec3, t: (f32, f32)) -> (f32, f32) {
    plane_crossings(planes, origin, dir).fold(t, |(t0, t1), c| match c {
        Crossing::Enters(c) => (t0.max(c), t1),
        Crossing::Exits(c) => (t0, t1.min(c)),
        Crossing::Parallel { kept: true } => (t0, t1),
        Crossing::Parallel { kept: false } => (1.0, 0.0),
    })
}

/// A box in one volume's voxel grid that keeps its matter: voxel indices (continuous)
/// `min ..= max` along i, j, k, as VTK's cropping region or a 3D Slicer ROI aligned to
/// the volume. It follows the volume's affine, so an oblique scan is cropped along its
/// own axes. Parts outside the volume are ignored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CropBox {
    /// The lowest voxel index kept per axis.
    pub min: [f32; 3],
    /// The highest voxel index kept per axis.
    pub max: [f32; 3],
}

impl CropBox {
    /// The box keeping every voxel of a grid of `dims`.
    pub fn whole(dims: [u32; 3]) -> Self {
        CropBox {
            min: [0.0; 3],
            max: dims.map(|d| d as f32 - 1.0),
        }
    }

    /// The kept region in index space, `[lo, hi]`: the voxels' cells `min − ½ ..= max + ½`
    /// within the volume's box `[−½, dims − ½]`.
    pub fn index_bounds(&self, dims: [u32; 3]) -> (Vec3, Vec3) {
        let full = UVec3::from(dims).as_vec3() - 0.5;
        let lo = (Vec3::from(self.min) - 0.5).clamp(Vec3::splat(-0.5), full);
        let hi = (Vec3::from(self.max) + 0.5).clamp(Vec3::splat(-0.5), full);
        (lo, hi)
    }

    /// Checks that the box is finite, ordered and keeps at least part of a voxel of a
    /// grid of `dims`; errors name `field.min` or `field.max`.
    pub fn validate(&self, field: &str, dims: [u32; 3]) -> Result<()> {
        for (a, axis) in ["i", "j", "k"].iter().enumerate() {
            let (lo, hi, n) = (self.min[a], self.max[a], dims[a] as f32);
            for (name, v) in [("min", lo), ("max", hi)] {
                if !v.is_finite() || v.abs() > 1e7 {
                    return Err(Error::invalid(
                        format!("{field}.{name}"),
                        format!("{axis} must be a finite voxel index (|x| ≤ 1e7), got {v}"),
                    ));
                }
            }
            if lo > hi {
                return Err(Error::invalid(
                    format!("{field}.min"),
                    format!("{axis} = {lo} lies above max {axis} = {hi}"),
                ));
            }
            if lo > n - 0.5 || hi < -0.5 {
                return Err(Error::invalid(
                    format!("{field}.min"),
                    format!(
                        "{axis} from {lo} to {hi} keeps no voxel of the {n}-voxel axis (0 ..= {})",
                        n - 1.0
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Parses the command line's `N:I0,J0,K0,I1,J1,K1`: volume `N` (its place in the
    /// scene, from 0) keeps voxels `I0 ..= I1`, `J0 ..= J1`, `K0 ..= K1`.
    pub fn parse(s: &str) -> std::result::Result<(usize, Self), String> {
        let (n, rest) = s
            .split_once(':')
            .ok_or_else(|| format!("expected N:I0,J0,K0,I1,J1,K1 (N the volume), got {s:?}"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|e| format!("volume number {n:?}: {e}"))?;
        let v = parse_numbers(rest)?;
        let [i0, j0, k0, i1, j1, k1] = v[..] else {
            return Err(format!(
                "expected six voxel indices I0,J0,K0,I1,J1,K1, got {} in {s:?}",
                v.len()
            ));
        };
        let b = CropBox {
            min: [i0, j0, k0],
            max: [i1, j1, k1],
        };
        // The grid is not known yet: check what does not depend on it.
        b.validate("crop", [u32::MAX; 3])
            .map_err(|e| e.to_string())?;
        Ok((n, b))
    }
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

    #[test]
    fn a_crop_box_keeps_whole_voxel_cells_inside_the_volume() {
        let dims = [10, 20, 30];
        let (lo, hi) = CropBox::whole(dims).index_bounds(dims);
        assert_eq!((lo, hi), (Vec3::splat(-0.5), Vec3::new(9.5, 19.5, 29.5)));
        let b = CropBox {
            min: [2.0, -5.0, 4.0],
            max: [3.0, 99.0, 4.0],
        };
        assert!(b.validate("c", dims).is_ok());
        let (lo, hi) = b.index_bounds(dims);
        assert_eq!(lo, Vec3::new(1.5, -0.5, 3.5));
        assert_eq!(hi, Vec3::new(3.5, 19.5, 4.5));
    }

    #[test]
    fn absurd_crop_boxes_are_refused_with_their_field() {
        let dims = [10, 10, 10];
        for (min, max, field) in [
            ([f32::NAN, 0.0, 0.0], [1.0; 3], "c.min"),
            ([0.0; 3], [1.0, f32::INFINITY, 1.0], "c.max"),
            ([0.0; 3], [1e9, 1.0, 1.0], "c.max"),
            ([5.0, 0.0, 0.0], [4.0, 1.0, 1.0], "c.min"),
            ([0.0, 0.0, 10.0], [1.0, 1.0, 12.0], "c.min"),
            ([0.0, -9.0, 0.0], [1.0, -1.0, 1.0], "c.min"),
        ] {
            let e = CropBox { min, max }
                .validate("c", dims)
                .unwrap_err()
                .to_string();
            assert!(e.contains(field), "{min:?} {max:?}: {e}");
        }
        assert_eq!(
            CropBox::parse("1: 0,1,2, 3,4,5").unwrap(),
            (
                1,
                CropBox {
                    min: [0.0, 1.0, 2.0],
                    max: [3.0, 4.0, 5.0]
                }
            )
        );
        for s in [
            "0,1,2,3,4,5",
            "x:0,1,2,3,4,5",
            "0:1,2,3",
            "0:NaN,0,0,1,1,1",
            "0:5,0,0,1,1,1",
            "-1:0,0,0,1,1,1",
        ] {
            assert!(CropBox::parse(s).is_err(), "{s}");
        }
    }
}
