//! A loaded volume: a regular grid of scalar voxels placed in world millimetres by an
//! affine, and trilinear sampling on it.
//!
//! Voxels keep the storage type they were loaded with when the GPU has a texture format
//! that holds it without loss (u8 → r8unorm, u16 → r16unorm, i16 → r16unorm with an
//! offset); everything else (i8, u32, i32, f64 and float data) becomes f32 once at load.
//! This keeps memory at the file's own size for the common medical types while every
//! sample is computed in f32, as the kernels do.

use glam::{Mat3, Mat4, Vec3};

use crate::error::{Error, Result};

/// The largest number of voxels accepted along one axis. The GPU holds volumes by
/// brick (the `pool` module), so its 3-D texture limit bounds the atlas, not this.
pub const MAX_DIM: u32 = 16_384;
/// The largest total number of voxels accepted (2³²−1, the largest index the kernels
/// can address); checked before anything is allocated.
pub const MAX_VOXELS: u64 = u32::MAX as u64;

/// Voxel values as stored, x fastest, then y, then z.
#[derive(Clone, Debug, PartialEq)]
pub enum Voxels {
    U8(Vec<u8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    F32(Vec<f32>),
}

impl Voxels {
    /// Number of voxels.
    pub fn len(&self) -> usize {
        match self {
            Voxels::U8(v) => v.len(),
            Voxels::U16(v) => v.len(),
            Voxels::I16(v) => v.len(),
            Voxels::F32(v) => v.len(),
        }
    }

    /// True when there are no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored value at linear index `i`, as f32 (before the value scale).
    #[inline]
    pub fn get(&self, i: usize) -> f32 {
        match self {
            Voxels::U8(v) => f32::from(v[i]),
            Voxels::U16(v) => f32::from(v[i]),
            Voxels::I16(v) => f32::from(v[i]),
            Voxels::F32(v) => v[i],
        }
    }

    /// Name of the storage type: `u8`, `u16`, `i16` or `f32`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Voxels::U8(_) => "u8",
            Voxels::U16(_) => "u16",
            Voxels::I16(_) => "i16",
            Voxels::F32(_) => "f32",
        }
    }

    /// Bytes per voxel as stored.
    pub fn bytes_per_voxel(&self) -> usize {
        match self {
            Voxels::U8(_) => 1,
            Voxels::U16(_) | Voxels::I16(_) => 2,
            Voxels::F32(_) => 4,
        }
    }
}

/// A scalar volume: voxels, grid size, and placement in world millimetres.
///
/// The voxel with index `(i, j, k)` sits at `world_from_index * (i, j, k, 1)`; the
/// volume's box is `[-0.5, n-0.5]` along each index axis. A stored value `v` means the
/// physical value `value_scale * v + value_offset` (NIfTI's `scl_slope`/`scl_inter`).
#[derive(Clone, Debug)]
pub struct VolumeData {
    /// Where it came from (file name or built-in scene), for messages and the UI.
    pub name: String,
    /// Voxels along x, y, z.
    pub dims: [u32; 3],
    /// The voxel values, x fastest.
    pub voxels: Voxels,
    /// Physical value per stored unit.
    pub value_scale: f32,
    /// Physical value of a stored zero.
    pub value_offset: f32,
    /// World millimetres from voxel index coordinates.
    pub world_from_index: Mat4,
    /// The data type in the file (e.g. `i8`, `f64`), which may differ from the storage.
    pub source_type: String,
}

impl VolumeData {
    /// Builds a volume, checking sizes and the affine. `name` is used in errors.
    pub fn new(
        name: impl Into<String>,
        dims: [u32; 3],
        voxels: Voxels,
        world_from_index: Mat4,
    ) -> Result<Self> {
        let name = name.into();
        check_dims(&name, dims)?;
        let expected = dims.iter().map(|&d| d as usize).product::<usize>();
        if voxels.len() != expected {
            return Err(Error::invalid(
                "voxels",
                format!(
                    "{name}: {} voxels for dims {dims:?} (expected {expected})",
                    voxels.len()
                ),
            ));
        }
        check_affine(&world_from_index)?;
        let source_type = voxels.type_name().to_string();
        Ok(VolumeData {
            name,
            dims,
            voxels,
            value_scale: 1.0,
            value_offset: 0.0,
            world_from_index,
            source_type,
        })
    }

    /// Voxel spacing in millimetres along each index axis (column norms of the affine).
    pub fn spacing_mm(&self) -> Vec3 {
        let m = Mat3::from_mat4(self.world_from_index);
        Vec3::new(m.x_axis.length(), m.y_axis.length(), m.z_axis.length())
    }

    /// The physical value of voxel `(i, j, k)` (indices clamped to the grid).
    #[inline]
    pub fn voxel(&self, i: i32, j: i32, k: i32) -> f32 {
        let [nx, ny, nz] = self.dims;
        let i = i.clamp(0, nx as i32 - 1) as usize;
        let j = j.clamp(0, ny as i32 - 1) as usize;
        let k = k.clamp(0, nz as i32 - 1) as usize;
        let idx = i + nx as usize * (j + ny as usize * k);
        self.voxels.get(idx) * self.value_scale + self.value_offset
    }

    /// Minimum and maximum physical value over all voxels.
    pub fn value_range(&self) -> [f32; 2] {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for i in 0..self.voxels.len() {
            let v = self.voxels.get(i) * self.value_scale + self.value_offset;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if self.value_scale < 0.0 {
            std::mem::swap(&mut lo, &mut hi);
        }
        [lo.min(hi), hi.max(lo)]
    }

    /// World-space axis-aligned bounds of the volume's box (min and max corners, mm).
    pub fn world_bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for c in 0..8 {
            let p = Vec3::new(
                if c & 1 == 0 {
                    -0.5
                } else {
                    self.dims[0] as f32 - 0.5
                },
                if c & 2 == 0 {
                    -0.5
                } else {
                    self.dims[1] as f32 - 0.5
                },
                if c & 4 == 0 {
                    -0.5
                } else {
                    self.dims[2] as f32 - 0.5
                },
            );
            let w = self.world_from_index.transform_point3(p);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo, hi)
    }
}

/// Trilinear interpolation of the physical value at index coordinates `p`, clamped to
/// the edge voxels (the kernels' clamp-to-edge sampler with texel centres at integers).
/// Callers check the box first: outside it a volume contributes nothing.
#[inline]
pub fn sample_trilinear(vol: &VolumeData, p: Vec3) -> f32 {
    let n = Vec3::new(
        vol.dims[0] as f32 - 1.0,
        vol.dims[1] as f32 - 1.0,
        vol.dims[2] as f32 - 1.0,
    );
    let c = p.clamp(Vec3::ZERO, n);
    let i0 = c.floor();
    let f = c - i0;
    let (x, y, z) = (i0.x as i32, i0.y as i32, i0.z as i32);
    trilinear_blend(f, |dx, dy, dz| {
        vol.voxel(x + dx as i32, y + dy as i32, z + dz as i32)
    })
}

/// The trilinear blend at fraction `f` (0–1 per axis) of the cell whose eight corners
/// `corner(dx, dy, dz)` gives (each offset 0 or 1), in the order a texture unit blends.
#[inline]
pub fn trilinear_blend(f: Vec3, corner: impl Fn(u32, u32, u32) -> f32) -> f32 {
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c00 = lerp(corner(0, 0, 0), corner(1, 0, 0), f.x);
    let c10 = lerp(corner(0, 1, 0), corner(1, 1, 0), f.x);
    let c01 = lerp(corner(0, 0, 1), corner(1, 0, 1), f.x);
    let c11 = lerp(corner(0, 1, 1), corner(1, 1, 1), f.x);
    lerp(lerp(c00, c10, f.y), lerp(c01, c11, f.y), f.z)
}

/// True when index coordinates `p` lie inside the box `[lo, hi]` (the volume's
/// `[-0.5, n-0.5]³`, or the part its crop box keeps).
#[inline]
pub fn inside_box(lo: Vec3, hi: Vec3, p: Vec3) -> bool {
    p.cmpge(lo).all() && p.cmple(hi).all()
}

/// Refuses empty, oversized or overflowing grids before anything is allocated.
pub fn check_dims(name: &str, dims: [u32; 3]) -> Result<()> {
    for (axis, &d) in ["x", "y", "z"].iter().zip(dims.iter()) {
        if d == 0 {
            return Err(Error::invalid(
                format!("dims.{axis}"),
                format!("{name}: zero voxels along {axis}"),
            ));
        }
        if d > MAX_DIM {
            return Err(Error::invalid(
                format!("dims.{axis}"),
                format!("{name}: {d} voxels along {axis}, more than the limit of {MAX_DIM}"),
            ));
        }
    }
    let total = dims.iter().map(|&d| u64::from(d)).product::<u64>();
    if total > MAX_VOXELS {
        return Err(Error::invalid(
            "dims",
            format!("{name}: {dims:?} is {total} voxels, more than the limit of {MAX_VOXELS}"),
        ));
    }
    Ok(())
}

/// Refuses non-finite or singular world-from-index affines (and projective ones).
pub fn check_affine(m: &Mat4) -> Result<()> {
    let cols = m.to_cols_array();
    if cols.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "affine",
            format!(
                "has a non-finite entry: {:?}",
                m.transpose().to_cols_array_2d()
            ),
        ));
    }
    if m.row(3) != glam::Vec4::new(0.0, 0.0, 0.0, 1.0) {
        return Err(Error::invalid(
            "affine",
            format!(
                "last row must be [0, 0, 0, 1], got {:?}",
                m.row(3).to_array()
            ),
        ));
    }
    let lin = Mat3::from_mat4(*m);
    let scale = lin.x_axis.length() * lin.y_axis.length() * lin.z_axis.length();
    let det = lin.determinant();
    let ratio = det.abs() / scale;
    if scale == 0.0 || ratio.is_nan() || ratio <= 1e-6 {
        return Err(Error::invalid(
            "affine",
            format!(
                "is singular (determinant {det:e}): rows {:?}",
                m.transpose().to_cols_array_2d()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_field(dims: [u32; 3]) -> VolumeData {
        let mut v = Vec::new();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    v.push(0.5 + 2.0 * i as f32 - 3.0 * j as f32 + 0.25 * k as f32);
                }
            }
        }
        VolumeData::new("lin", dims, Voxels::F32(v), Mat4::IDENTITY).unwrap()
    }

    #[test]
    fn trilinear_is_exact_on_a_linear_field() {
        let vol = linear_field([5, 6, 7]);
        for p in [
            Vec3::new(0.3, 0.7, 1.1),
            Vec3::new(3.99, 4.01, 5.5),
            Vec3::new(2.0, 3.0, 4.0),
            Vec3::new(1.25, 0.0, 6.0),
        ] {
            let expect = 0.5 + 2.0 * p.x - 3.0 * p.y + 0.25 * p.z;
            let got = sample_trilinear(&vol, p);
            assert!((got - expect).abs() < 1e-4, "at {p}: {got} vs {expect}");
        }
        // Beyond the last voxel centre the sampler clamps to the edge value.
        let edge = sample_trilinear(&vol, Vec3::new(4.0, 0.0, 0.0));
        assert_eq!(sample_trilinear(&vol, Vec3::new(4.4, 0.0, 0.0)), edge);
    }

    #[test]
    fn refuses_bad_grids_and_affines() {
        assert!(check_dims("v", [0, 2, 2]).is_err());
        assert!(check_dims("v", [MAX_DIM + 1, 1, 1]).is_err());
        assert!(check_dims("v", [16_000, 16_000, 16_000]).is_err());
        assert!(check_dims("v", [64, 64, 64]).is_ok());
        let mut singular = Mat4::IDENTITY;
        singular.z_axis = glam::Vec4::new(1.0, 0.0, 0.0, 0.0);
        assert!(check_affine(&singular).is_err());
        let mut nan = Mat4::IDENTITY;
        nan.w_axis.x = f32::NAN;
        assert!(check_affine(&nan).is_err());
        let flipped = Mat4::from_scale(Vec3::new(-1.25, 1.25, 1.25));
        assert!(check_affine(&flipped).is_ok());
    }

    #[test]
    fn world_bounds_follow_the_affine() {
        let vol = VolumeData::new(
            "v",
            [4, 2, 2],
            Voxels::U8(vec![0; 16]),
            Mat4::from_scale_rotation_translation(
                Vec3::new(-2.0, 1.0, 1.0),
                glam::Quat::IDENTITY,
                Vec3::new(10.0, 0.0, 0.0),
            ),
        )
        .unwrap();
        let (lo, hi) = vol.world_bounds();
        assert_eq!(lo, Vec3::new(3.0, -0.5, -0.5));
        assert_eq!(hi, Vec3::new(11.0, 1.5, 1.5));
    }
}
