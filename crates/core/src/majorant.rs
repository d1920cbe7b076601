//! A coarse, conservative bound of each volume's extinction: one value per brick of
//! `BRICK³` voxels, dilated by one brick.
//!
//! It serves empty-space skipping (a zero means no matter can be sampled there) and the
//! path tracer's delta and ratio tracking (a local majorant instead of one global bound,
//! which would waste thousands of null collisions in empty space). It must be rebuilt
//! when the transfer function, window or density scale changes: per brick, from the
//! bricks' value ranges ([`BrickRanges`]), which depend on the voxels alone.

use glam::{Mat3, Vec3};

use crate::transfer::{Lut, window};
use crate::volume::VolumeData;

/// Voxels along each edge of a brick.
pub const BRICK: u32 = 8;

/// Per-brick upper bound of extinction (per mm), dilated so that the value at the
/// brick containing a point bounds every trilinear sample within `REACH_VOXELS` of it.
#[derive(Clone, Debug)]
pub struct MajorantGrid {
    /// Bricks along x, y, z.
    pub bricks: [u32; 3],
    /// Dilated maximum extinction per brick, per mm, x fastest.
    pub max_sigma: Vec<f32>,
    /// World distance (mm) that stays within `REACH_VOXELS` voxels of index space along
    /// every axis, whatever the direction.
    pub reach_mm: f32,
}

/// How far (in voxels per axis) from a point the dilated brick bound stays valid,
/// accounting for the one extra voxel a trilinear sample reads.
pub const REACH_VOXELS: f32 = (BRICK - 1) as f32;

/// Each brick's lowest and highest physical voxel value (the first voxel of the next
/// brick included: samples between the two interpolate it). They depend on the voxels
/// alone, so a renderer keeps them while the window, transfer function or density
/// changes, and the majorant grid is then rebuilt per brick, not per voxel.
#[derive(Clone, Debug, PartialEq)]
pub struct BrickRanges {
    /// Bricks along x, y, z.
    pub bricks: [u32; 3],
    /// `(lowest, highest)` physical value per brick, x fastest.
    pub ranges: Vec<(f32, f32)>,
}

impl BrickRanges {
    /// One pass over `data`'s voxels.
    pub fn of(data: &VolumeData) -> Self {
        let [nx, ny, nz] = data.dims;
        let bricks = [nx.div_ceil(BRICK), ny.div_ceil(BRICK), nz.div_ceil(BRICK)];
        let mut ranges = Vec::with_capacity((bricks[0] * bricks[1] * bricks[2]) as usize);
        for bz in 0..bricks[2] {
            for by in 0..bricks[1] {
                for bx in 0..bricks[0] {
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for k in bz * BRICK..=((bz + 1) * BRICK).min(nz - 1) {
                        for j in by * BRICK..=((by + 1) * BRICK).min(ny - 1) {
                            for i in bx * BRICK..=((bx + 1) * BRICK).min(nx - 1) {
                                let v = data.voxel(i as i32, j as i32, k as i32);
                                lo = lo.min(v);
                                hi = hi.max(v);
                            }
                        }
                    }
                    ranges.push((lo, hi));
                }
            }
        }
        BrickRanges { bricks, ranges }
    }
}

impl MajorantGrid {
    /// Builds the grid from the voxels, window, LUT and density scale.
    pub fn build(
        data: &VolumeData,
        window_lo: f32,
        inv_width: f32,
        lut: &Lut,
        density: f32,
    ) -> Self {
        let ranges = BrickRanges::of(data);
        Self::from_ranges(data, &ranges, window_lo, inv_width, lut, density)
    }

    /// [`MajorantGrid::build`] from `data`'s [`BrickRanges`], found before: the same
    /// grid, at a cost per brick.
    pub fn from_ranges(
        data: &VolumeData,
        ranges: &BrickRanges,
        window_lo: f32,
        inv_width: f32,
        lut: &Lut,
        density: f32,
    ) -> Self {
        let bricks = ranges.bricks;
        let count = ranges.ranges.len();
        debug_assert_eq!(
            bricks,
            data.dims.map(|n| n.div_ceil(BRICK)),
            "{}'s ranges",
            data.name
        );
        let bidx = |b: [u32; 3]| (b[0] + bricks[0] * (b[1] + bricks[1] * b[2])) as usize;
        let raw: Vec<f32> = (ranges.ranges.iter())
            .map(|&(lo, hi)| {
                let (s_lo, s_hi) = (
                    window(lo, window_lo, inv_width),
                    window(hi, window_lo, inv_width),
                );
                lut.max_sigma(s_lo.min(s_hi), s_lo.max(s_hi)) * density
            })
            .collect();
        let mut max_sigma = vec![0.0f32; count];
        for bz in 0..bricks[2] {
            for by in 0..bricks[1] {
                for bx in 0..bricks[0] {
                    let mut m = 0.0f32;
                    for dz in -1i32..=1 {
                        for dy in -1i32..=1 {
                            for dx in -1i32..=1 {
                                let b = [bx as i32 + dx, by as i32 + dy, bz as i32 + dz];
                                if (0..3).all(|a| b[a] >= 0 && b[a] < bricks[a] as i32) {
                                    m = m.max(raw[bidx([b[0] as u32, b[1] as u32, b[2] as u32])]);
                                }
                            }
                        }
                    }
                    max_sigma[bidx([bx, by, bz])] = m;
                }
            }
        }
        let lin_inv = Mat3::from_mat4(data.world_from_index).inverse();
        let frob = (lin_inv.x_axis.length_squared()
            + lin_inv.y_axis.length_squared()
            + lin_inv.z_axis.length_squared())
        .sqrt();
        MajorantGrid {
            bricks,
            max_sigma,
            reach_mm: REACH_VOXELS / frob,
        }
    }

    /// The bound at the brick containing index coordinates `p` (clamped to the grid).
    #[inline]
    pub fn lookup(&self, p: Vec3) -> f32 {
        let b = |a: usize| {
            ((p[a] / BRICK as f32).floor() as i32).clamp(0, self.bricks[a] as i32 - 1) as u32
        };
        let (bx, by, bz) = (b(0), b(1), b(2));
        self.max_sigma[(bx + self.bricks[0] * (by + self.bricks[1] * bz)) as usize]
    }

    /// True when index point `p` is so far outside the box that nothing within
    /// `REACH_VOXELS` of it can be inside.
    #[inline]
    pub fn out_of_reach(dims: [u32; 3], p: Vec3) -> bool {
        (0..3).any(|a| p[a] < -0.5 - REACH_VOXELS || p[a] > dims[a] as f32 - 0.5 + REACH_VOXELS)
    }
}

/// The majorant `grid` of a volume at index point `p` (per mm): zero means no matter can be
/// sampled near `p`. Twin of `majorant_lookup` in `shaders/common/volume.wgsl`.
#[inline]
pub fn majorant_lookup(grid: &MajorantGrid, p: Vec3) -> f32 {
    grid.lookup(p)
}
