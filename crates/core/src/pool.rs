//! The brick pool: how the GPU holds a scene's voxels, and how a sample finds them.
//! Twin: `shaders/common/pool.wgsl`.
//!
//! Each volume is cut into bricks of [`POOL_BRICK`]³ voxels. A brick keeps its voxels
//! and, on its three high faces, a one-voxel apron (the next brick's first layer, or
//! the volume's last layer repeated at its edge), so that every trilinear blend of a
//! point in the brick reads texels of its own slot. Every brick takes a slot of
//! [`POOL_STORED`]³ texels in one 3-D atlas that all the scene's volumes share, except
//! that bricks whose stored voxels, apron included, all hold one value share one slot
//! per value and voxel type: air, or the inside of a solid segment, costs one slot in
//! all. A volume's page table maps its brick grid to slots, so a sample reads its
//! brick's slot without a branch for the constant case.
//!
//! Nothing is lost: the atlas stores each voxel's own value, and a sample through the
//! page table blends the same eight voxels with the same weights as
//! [`crate::volume::sample_trilinear`] (tested below, to the bit). Because the atlas is
//! addressed by brick, a volume may be longer than the GPU's 3-D texture limit along
//! any axis (up to `volume::MAX_DIM`); only the atlas is bounded by the texture limit.

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use crate::volume::{VolumeData, trilinear_blend};

/// Voxels along each edge of a brick. 32 keeps the apron's share of the atlas at
/// 33³/32³ − 1 = 9.7 % while a brick is still small next to a head (a 181 × 217 × 181
/// MNI volume has 6 × 7 × 6 of them).
pub const POOL_BRICK: u32 = 32;
/// Texels along each edge of a slot: the brick and its one-voxel apron.
pub const POOL_STORED: u32 = POOL_BRICK + 1;

/// Where a brick's voxels are: the atlas slot whose first texel is at `slot` (texel
/// coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Page {
    /// A slot of the brick's own.
    Stored { slot: [u32; 3] },
    /// Every stored voxel of the brick (apron included) holds one value; `slot` is
    /// shared by every constant brick of that value and voxel type.
    Constant { slot: [u32; 3] },
}

impl Page {
    /// The first texel of the brick's slot.
    pub fn slot(self) -> [u32; 3] {
        match self {
            Page::Stored { slot } | Page::Constant { slot } => slot,
        }
    }
}

/// One volume's page table: its brick grid and a page per brick, x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumePages {
    /// Bricks along x, y, z: `ceil(dims / POOL_BRICK)`.
    pub bricks: [u32; 3],
    /// One per brick, x fastest.
    pub pages: Vec<Page>,
}

/// Where every visible volume's bricks live: the page tables and the atlas's slot grid.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolLayout {
    /// Per volume, in the scene's order.
    pub volumes: Vec<VolumePages>,
    /// Slots along x, y, z of the atlas (at least one each).
    pub slots: [u32; 3],
    /// The bricks that have a slot of their own, over all volumes.
    pub stored: u32,
    /// The slots shared by constant bricks, each with a volume and a voxel index that
    /// holds its value (to fill it from).
    pub shared: Vec<SharedSlot>,
}

/// A slot that every constant brick of one value and voxel type reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedSlot {
    /// Its first texel.
    pub slot: [u32; 3],
    /// A volume (its index in the layout) and one of its voxels that hold the value.
    pub volume: usize,
    pub voxel: usize,
}

/// A pool that cannot be laid out: more stored bricks than an atlas within the
/// texture limit holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PoolTooLarge {
    /// Bricks that need a slot.
    pub bricks: u64,
    /// Slots an atlas of `limit` texels per axis has.
    pub capacity: u64,
    /// The 3-D texture limit (texels per axis) the atlas was laid out for.
    pub limit: u32,
}

/// Bricks along each axis of a grid of `dims` voxels.
pub fn pool_bricks(dims: [u32; 3]) -> [u32; 3] {
    dims.map(|d| d.div_ceil(POOL_BRICK))
}

/// The linear index of the voxel stored at `local` (0..=POOL_BRICK per axis) of brick
/// `brick`: the apron past the volume's last voxel repeats it, as a clamp-to-edge
/// texture would.
fn stored_voxel(dims: [u32; 3], brick: [u32; 3], local: [u32; 3]) -> usize {
    let i = |a: usize| (brick[a] * POOL_BRICK + local[a]).min(dims[a] - 1) as usize;
    i(0) + dims[0] as usize * (i(1) + dims[1] as usize * i(2))
}

/// The stored value every voxel of brick `b` (apron included) holds, if they hold one.
fn constant_value(data: &VolumeData, b: [u32; 3]) -> Option<f32> {
    let first = data.voxels.get(stored_voxel(data.dims, b, [0; 3]));
    for z in 0..POOL_STORED {
        for y in 0..POOL_STORED {
            for x in 0..POOL_STORED {
                if data.voxels.get(stored_voxel(data.dims, b, [x, y, z])) != first {
                    return None;
                }
            }
        }
    }
    Some(first)
}

/// The slot grid with the fewest slots that holds `n` slots (at least one), at most
/// `cap` slots per axis; among equals, the most nearly cubic.
fn slot_grid(n: u32, cap: u32) -> Option<[u32; 3]> {
    let n = n.max(1) as u64;
    let mut best: Option<([u32; 3], u64)> = None;
    for z in 1..=cap {
        for y in 1..=cap {
            let x = n.div_ceil(y as u64 * z as u64);
            if x > cap as u64 {
                continue;
            }
            let total = x * y as u64 * z as u64;
            let spread = x.max(y as u64).max(z as u64);
            let better = best.is_none_or(|([bx, by, bz], t)| {
                total < t || (total == t && spread < (bx.max(by).max(bz)) as u64)
            });
            if better {
                best = Some(([x as u32, y, z], total));
            }
        }
    }
    best.map(|(g, _)| g)
}

impl PoolLayout {
    /// Lays out `volumes` in an atlas of at most `limit` texels per axis (the device's
    /// `max_texture_dimension_3d`): bricks of their own in volume order, then one
    /// shared slot per constant value and voxel type.
    pub fn new(volumes: &[&VolumeData], limit: u32) -> Result<Self, PoolTooLarge> {
        let kinds: Vec<Vec<Option<f32>>> = volumes
            .iter()
            .map(|data| {
                let nb = pool_bricks(data.dims);
                let count = (nb[0] * nb[1] * nb[2]) as usize;
                (0..count)
                    .into_par_iter()
                    .map(|i| constant_value(data, brick_of(nb, i)))
                    .collect()
            })
            .collect();
        // One shared slot per (voxel type, value), in order of first appearance: the
        // volume and voxel to fill it from.
        let mut values: Vec<(usize, usize)> = Vec::new();
        let mut index: HashMap<(&str, u32), usize> = HashMap::new();
        let mut stored = 0u32;
        for (v, constants) in kinds.iter().enumerate() {
            let ty = volumes[v].voxels.type_name();
            for (i, c) in constants.iter().enumerate() {
                match c {
                    None => stored += 1,
                    Some(x) => {
                        index.entry((ty, x.to_bits())).or_insert_with(|| {
                            let b = brick_of(pool_bricks(volumes[v].dims), i);
                            let voxel = stored_voxel(volumes[v].dims, b, [0; 3]);
                            values.push((v, voxel));
                            values.len() - 1
                        });
                    }
                }
            }
        }
        let cap = limit / POOL_STORED;
        let n = stored as u64 + values.len() as u64;
        let too_large = PoolTooLarge {
            bricks: n,
            capacity: (cap as u64).pow(3),
            limit,
        };
        let slots = u32::try_from(n)
            .ok()
            .and_then(|n| slot_grid(n, cap))
            .ok_or(too_large)?;
        let origin = |k: u32| {
            let s = [
                k % slots[0],
                k / slots[0] % slots[1],
                k / (slots[0] * slots[1]),
            ];
            s.map(|c| c * POOL_STORED)
        };
        let shared: Vec<SharedSlot> = values
            .iter()
            .enumerate()
            .map(|(k, &(volume, voxel))| SharedSlot {
                slot: origin(stored + k as u32),
                volume,
                voxel,
            })
            .collect();
        let mut next = 0u32;
        let tables = kinds
            .into_iter()
            .enumerate()
            .map(|(v, constants)| {
                let ty = volumes[v].voxels.type_name();
                let pages = constants
                    .into_iter()
                    .map(|c| match c {
                        Some(value) => {
                            let k = index[&(ty, value.to_bits())];
                            Page::Constant {
                                slot: shared[k].slot,
                            }
                        }
                        None => {
                            next += 1;
                            Page::Stored {
                                slot: origin(next - 1),
                            }
                        }
                    })
                    .collect();
                VolumePages {
                    bricks: pool_bricks(volumes[v].dims),
                    pages,
                }
            })
            .collect();
        Ok(PoolLayout {
            volumes: tables,
            slots,
            stored,
            shared,
        })
    }

    /// The atlas's size in texels along x, y, z.
    pub fn size(&self) -> [u32; 3] {
        self.slots.map(|s| s * POOL_STORED)
    }

    /// Texels in the atlas.
    pub fn texels(&self) -> u64 {
        self.size().iter().map(|&s| s as u64).product()
    }

    /// The atlas, x fastest: each stored brick's voxels as `texel(volume, voxel index)`
    /// gives them, each shared slot filled with its value, and `empty` in slots no
    /// brick uses.
    pub fn atlas<T: Copy + Send + Sync>(
        &self,
        volumes: &[&VolumeData],
        empty: T,
        texel: impl Fn(usize, usize) -> T + Sync,
    ) -> Vec<T> {
        let [sx, sy, _] = self.size().map(|s| s as usize);
        let mut out = vec![empty; self.texels() as usize];
        // Bricks are filled in parallel, then copied row by row into their slots.
        let jobs: Vec<(usize, [u32; 3], [u32; 3])> = self
            .volumes
            .iter()
            .enumerate()
            .flat_map(|(v, t)| {
                t.pages
                    .iter()
                    .enumerate()
                    .filter_map(move |(i, p)| match p {
                        Page::Stored { slot } => Some((v, brick_of(t.bricks, i), *slot)),
                        Page::Constant { .. } => None,
                    })
            })
            .collect();
        let e = POOL_STORED as usize;
        let bricks: Vec<Vec<T>> = jobs
            .par_iter()
            .map(|&(v, b, _)| {
                let dims = volumes[v].dims;
                let mut brick = Vec::with_capacity(e * e * e);
                for z in 0..POOL_STORED {
                    for y in 0..POOL_STORED {
                        for x in 0..POOL_STORED {
                            brick.push(texel(v, stored_voxel(dims, b, [x, y, z])));
                        }
                    }
                }
                brick
            })
            .collect();
        let mut put = |o: [u32; 3], brick: &[T]| {
            let [ox, oy, oz] = o.map(|c| c as usize);
            for (r, row) in brick.chunks_exact(e).enumerate() {
                let (y, z) = (r % e, r / e);
                let start = ox + sx * (oy + y + sy * (oz + z));
                out[start..start + e].copy_from_slice(row);
            }
        };
        for ((_, _, o), brick) in jobs.iter().zip(&bricks) {
            put(*o, brick);
        }
        for s in &self.shared {
            put(s.slot, &vec![texel(s.volume, s.voxel); e * e * e]);
        }
        out
    }
}

/// Brick `i` (x fastest) of a grid of `nb` bricks.
pub fn brick_of(nb: [u32; 3], i: usize) -> [u32; 3] {
    let i = i as u32;
    [i % nb[0], i / nb[0] % nb[1], i / (nb[0] * nb[1])]
}

/// The voxels of a grid of `dims` inside brick `b` (fewer than 32³ at the grid's far
/// edges).
pub fn brick_voxels(dims: [u32; 3], b: [u32; 3]) -> u64 {
    (0..3)
        .map(|a| (dims[a] - b[a] * POOL_BRICK).min(POOL_BRICK) as u64)
        .product()
}

/// The page of the brick that holds index point `p` of a volume of `dims` voxels, and
/// `p` in that brick's texels (clamped to the voxel centres first, which is what the
/// clamp-to-edge sampler did for a volume in a texture of its own).
pub fn page_of(pages: &VolumePages, dims: [u32; 3], p: Vec3) -> (Page, Vec3) {
    let n = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) - 1.0;
    let q = p.clamp(Vec3::ZERO, n);
    let nb = pages.bricks;
    let b = (q / POOL_BRICK as f32)
        .as_uvec3()
        .min(glam::UVec3::from(nb) - 1);
    let page = pages.pages[(b.x + nb[0] * (b.y + nb[1] * b.z)) as usize];
    (page, q - b.as_vec3() * POOL_BRICK as f32)
}

/// The stored value at index point `p` of the volume with page table `pages`, read
/// from `atlas` (x fastest, `size` texels) with the trilinear blend a texture unit
/// does: the GPU's `fetch`.
pub fn sample_pool(
    pages: &VolumePages,
    dims: [u32; 3],
    atlas: &[f32],
    size: [u32; 3],
    p: Vec3,
) -> f32 {
    let (page, local) = page_of(pages, dims, p);
    let origin = page.slot();
    let i0 = local.floor();
    let f = local - i0;
    trilinear_blend(f, |dx, dy, dz| {
        let c = |a: usize, d: u32| (origin[a] + i0[a] as u32 + d) as usize;
        atlas[c(0, dx) + size[0] as usize * (c(1, dy) + size[1] as usize * c(2, dz))]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::volume::{Voxels, sample_trilinear};
    use glam::Mat4;

    /// A volume that is zero but for a ball of varying values, so that some bricks are
    /// constant and some are not.
    fn ball(dims: [u32; 3], centre: Vec3, radius: f32) -> VolumeData {
        let mut v = Vec::new();
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let d = (Vec3::new(x as f32, y as f32, z as f32) - centre).length();
                    v.push(if d < radius {
                        1.0 + (x * 7 + y * 3 + z) as f32 % 11.0
                    } else {
                        0.0
                    });
                }
            }
        }
        VolumeData::new("ball", dims, Voxels::F32(v), Mat4::IDENTITY).unwrap()
    }

    /// Through the page table, every point (inside, on brick faces, outside the grid)
    /// reads what the volume's own trilinear sample reads, to the bit.
    #[test]
    fn sampling_through_the_pool_is_sampling_the_volume() {
        let a = ball([70, 33, 40], Vec3::new(20.0, 16.0, 18.0), 14.0);
        let b = ball([31, 65, 9], Vec3::new(25.0, 50.0, 4.0), 6.0);
        let layout = PoolLayout::new(&[&a, &b], 4 * POOL_STORED).unwrap();
        let constant = |t: &VolumePages| {
            t.pages
                .iter()
                .filter(|p| matches!(p, Page::Constant { .. }))
                .count()
        };
        assert!(constant(&layout.volumes[0]) > 0 && constant(&layout.volumes[1]) > 0);
        assert!((layout.stored as usize) < layout.volumes.iter().map(|t| t.pages.len()).sum());
        // Air in both f32 volumes: one shared slot.
        assert_eq!(layout.shared.len(), 1);
        let vols = [&a, &b];
        let atlas = layout.atlas(&vols, f32::NAN, |v, i| vols[v].voxels.get(i));
        let mut rng = Rng::new(7, 0, 0);
        for (v, data) in vols.iter().enumerate() {
            let dims = Vec3::new(
                data.dims[0] as f32,
                data.dims[1] as f32,
                data.dims[2] as f32,
            );
            for k in 0..20_000 {
                let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                let mut p = u * (dims + 2.0) - 1.5;
                if k % 4 == 0 {
                    // Onto a brick face or the last voxel centre.
                    let axis = k / 4 % 3;
                    p[axis] = (p[axis] / POOL_BRICK as f32).round() * POOL_BRICK as f32;
                    if k % 8 == 0 {
                        p[axis] = dims[axis] - 1.0;
                    }
                }
                let want = sample_trilinear(data, p);
                let got = sample_pool(&layout.volumes[v], data.dims, &atlas, layout.size(), p);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "volume {v} at {p}: {got} against {want}"
                );
            }
        }
    }

    /// A grid longer than the atlas's texture limit along one axis still lays out,
    /// and a pool with more stored bricks than the atlas holds is refused with counts.
    #[test]
    fn the_atlas_limit_binds_bricks_not_volumes() {
        let long = ball([8, 8, 300], Vec3::new(4.0, 4.0, 150.0), 200.0);
        let layout = PoolLayout::new(&[&long], 3 * POOL_STORED).unwrap();
        assert_eq!(layout.volumes[0].bricks, [1, 1, 10]);
        assert_eq!(layout.stored, 10);
        assert!(layout.size().iter().all(|&s| s <= 3 * POOL_STORED));
        let e = PoolLayout::new(&[&long], 2 * POOL_STORED + 5).unwrap_err();
        assert_eq!((e.bricks, e.capacity), (10, 8));
    }

    /// The slot grid wastes no slot where a factorisation fits, and stays in the cap.
    #[test]
    fn slot_grids_are_tight() {
        assert_eq!(slot_grid(0, 4), Some([1, 1, 1]));
        assert_eq!(slot_grid(8, 4).map(|g| g.iter().product::<u32>()), Some(8));
        assert_eq!(slot_grid(64, 4), Some([4, 4, 4]));
        assert_eq!(slot_grid(65, 4), None);
        let g = slot_grid(300, 62).unwrap();
        assert_eq!(g.iter().product::<u32>(), 300);
    }
}
