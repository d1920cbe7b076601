//! The world grid: a coarse grid over the visible volumes' world box whose cells list
//! the volumes that may matter there, so that a sample visits those volumes and no
//! others, and its cost follows the volumes present at the sample, not their total.
//!
//! Every cell keeps three sets of volume slots (bit `k` for slot `k`):
//! - `here`: the volumes whose index box `[−½, n − ½]³` meets the cell. Outside its box a
//!   volume has no extinction, no scattering and no value, so a sum over `here` is the
//!   sum over every volume, to the bit (the terms left out are zeros).
//! - `reach`: the volumes whose majorant reaches the cell (the box grown by
//!   [`REACH_VOXELS`]): the path tracer's bound sums these.
//! - `toward_light`: the volumes whose box a ray from a point of the cell towards the
//!   light can cross, which is what a shadow ray visits. It depends on the light's
//!   direction and is found again when the light moves: cells × volumes slab tests, no
//!   work in proportion to the voxels.
//!
//! The CPU reference loops over every volume, which gives the same images; the GPU
//! kernels read this grid (`shaders/common/world_grid.wgsl`, `lumivol_render`). The
//! cells of the grid's outer layer reach to infinity outwards, so every point of space
//! has a cell, and a point outside the grid takes the nearest one's sets, which hold
//! every volume that point can meet.

use glam::{Mat4, UVec3, Vec3};
use rayon::prelude::*;

use crate::majorant::REACH_VOXELS;

/// A set of volume slots: bit `k` stands for slot `k` (the kernels' `vec2u`, low word
/// first). 64 bits hold `MAX_VOLUMES` slots.
pub type SlotSet = u64;

/// Where the cells that hold a volume hold on average this share of the volumes or
/// more, the grid is one cell.
pub const DENSE_SHARE: f32 = 0.75;

/// The most cells along the grid's longest axis.
pub const MAX_CELLS_PER_AXIS: u32 = 32;

/// A cell's reach beyond its faces when a box is tested against it, as a fraction of
/// the cell: a point that rounding puts in the neighbouring cell still finds a volume
/// whose face it lies on.
const CELL_MARGIN: f32 = 1e-3;

/// One volume's place in the world: the world-mm boxes round its index box and round
/// its majorant's reach.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placed {
    lo: Vec3,
    hi: Vec3,
    reach_lo: Vec3,
    reach_hi: Vec3,
}

/// The grid of cells over the volumes' world box (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WorldGrid {
    /// World mm of the grid's low corner.
    pub origin: Vec3,
    /// Cells per mm along each world axis.
    pub per_mm: Vec3,
    /// Cells along each axis.
    pub dims: UVec3,
    /// Per cell, x fastest: the volumes whose box meets it.
    pub here: Vec<SlotSet>,
    /// Per cell: the volumes whose majorant reaches it.
    pub reach: Vec<SlotSet>,
    /// Per cell: the volumes a ray from the cell along the light's direction can cross.
    pub toward_light: Vec<SlotSet>,
    /// The light direction (unit, towards the light) `toward_light` was found for.
    pub light_dir: Vec3,
    /// Every volume's slot.
    pub all: SlotSet,
    placed: Vec<Placed>,
}

impl WorldGrid {
    /// The grid of volumes given as `(index_from_world, dims)` in slot order (at most 64),
    /// for light direction `light_dir` (unit, from a point towards the light).
    pub fn new(volumes: &[(Mat4, UVec3)], light_dir: Vec3) -> Self {
        assert!(volumes.len() <= 64, "a slot set holds 64 volumes");
        let placed: Vec<Placed> = volumes.iter().map(|&(m, d)| placed(m, d)).collect();
        let lo = placed
            .iter()
            .map(|p| p.reach_lo)
            .fold(Vec3::splat(f32::INFINITY), Vec3::min);
        let hi = placed
            .iter()
            .map(|p| p.reach_hi)
            .fold(Vec3::splat(f32::NEG_INFINITY), Vec3::max);
        let (origin, extent) = match placed.is_empty() {
            true => (Vec3::ZERO, Vec3::ONE),
            false => (lo, (hi - lo).max(Vec3::splat(1e-6))),
        };
        let grid = Self::with_dims(
            placed.clone(),
            origin,
            extent,
            grid_dims(extent, volumes.len()),
        );
        // Volumes that mostly overlap (a registered pair) gain nothing from cells, and
        // the primary ray's empty skip would stop at each cell's exit: one cell.
        let mut grid = match grid.mean_here() >= DENSE_SHARE * volumes.len() as f32 {
            true => Self::with_dims(placed, origin, extent, UVec3::ONE),
            false => grid,
        };
        grid.set_light(light_dir);
        grid
    }

    /// The grid of `dims` cells over the box from `origin` of size `extent`, without
    /// the light's sets.
    fn with_dims(placed: Vec<Placed>, origin: Vec3, extent: Vec3, dims: UVec3) -> Self {
        let per_mm = dims.as_vec3() / extent;
        let cells = (dims.x * dims.y * dims.z) as usize;
        let mut grid = WorldGrid {
            origin,
            per_mm,
            dims,
            here: vec![0; cells],
            reach: vec![0; cells],
            toward_light: vec![0; cells],
            light_dir: Vec3::NAN,
            all: match placed.len() {
                64 => u64::MAX,
                n => (1u64 << n) - 1,
            },
            placed,
        };
        for slot in 0..grid.placed.len() {
            let p = grid.placed[slot];
            grid.mark(slot, p.lo, p.hi, false);
            grid.mark(slot, p.reach_lo, p.reach_hi, true);
        }
        grid
    }

    /// The mean number of volumes a cell's `here` holds, over the cells that hold one.
    pub fn mean_here(&self) -> f32 {
        let held = self.here.iter().filter(|s| **s != 0);
        let (sum, cells) = held.fold((0, 0), |(n, c), s| (n + s.count_ones(), c + 1));
        sum as f32 / cells.max(1) as f32
    }

    /// Finds `toward_light` for a new light direction (a no-op for the same one).
    pub fn set_light(&mut self, light_dir: Vec3) {
        if light_dir == self.light_dir {
            return;
        }
        self.light_dir = light_dir;
        let n = self.dims;
        // Per volume and axis, the interval of t over which the ray from each layer of
        // cells along that axis lies in the volume's slab: a cell's ray meets the box
        // where its three intervals (and t ≥ 0) overlap.
        let spans: Vec<[Vec<(f32, f32)>; 3]> = self
            .placed
            .iter()
            .map(|p| std::array::from_fn(|a| self.axis_spans(a, p.lo[a], p.hi[a], light_dir[a])))
            .collect();
        let layer = (n.x * n.y) as usize;
        let mut sets = vec![0; self.here.len()];
        sets.par_chunks_mut(layer).enumerate().for_each(|(k, out)| {
            for (slot, [sx, sy, sz]) in spans.iter().enumerate() {
                let (z0, z1) = sz[k];
                for (j, &(y0, y1)) in sy.iter().enumerate() {
                    let (t0, t1) = (z0.max(y0).max(0.0), z1.min(y1));
                    if t0 > t1 {
                        continue;
                    }
                    let row = &mut out[j * n.x as usize..(j + 1) * n.x as usize];
                    for (cell, &(x0, x1)) in row.iter_mut().zip(sx) {
                        if t0.max(x0) <= t1.min(x1) {
                            *cell |= 1 << slot;
                        }
                    }
                }
            }
        });
        self.toward_light = sets;
    }

    /// Along axis `a`, for each layer of cells, the interval of `t` over which the ray
    /// `x + t·d` from some point `x` of the layer lies between `b_lo` and `b_hi`: `t·d`
    /// within their Minkowski difference `[b_lo − c_hi, b_hi − c_lo]`, grown by the
    /// cell margin (empty: `(∞, −∞)`; every `t` where `d` is 0 and the layer is inside).
    fn axis_spans(&self, a: usize, b_lo: f32, b_hi: f32, d: f32) -> Vec<(f32, f32)> {
        let size = 1.0 / self.per_mm[a];
        let pad = size * CELL_MARGIN;
        (0..self.dims[a])
            .map(|i| {
                let c_lo = self.origin[a] + i as f32 * size;
                let lo = b_lo - (c_lo + size) - pad;
                let hi = b_hi - c_lo + pad;
                if d.abs() <= 1e-12 {
                    return match lo <= 0.0 && hi >= 0.0 {
                        true => (f32::NEG_INFINITY, f32::INFINITY),
                        false => (f32::INFINITY, f32::NEG_INFINITY),
                    };
                }
                let (u, v) = (lo / d, hi / d);
                (u.min(v), u.max(v))
            })
            .collect()
    }

    /// Sets `slot`'s bit in every cell that the world box `[lo, hi]` meets.
    fn mark(&mut self, slot: usize, lo: Vec3, hi: Vec3, reach: bool) {
        let a = self.cell_range(lo, -CELL_MARGIN);
        let b = self.cell_range(hi, CELL_MARGIN);
        for z in a.z..=b.z {
            for y in a.y..=b.y {
                for x in a.x..=b.x {
                    let c = self.flat(UVec3::new(x, y, z));
                    let sets = if reach {
                        &mut self.reach
                    } else {
                        &mut self.here
                    };
                    sets[c] |= 1 << slot;
                }
            }
        }
    }

    /// The cell of `x` moved by `margin` cells, clamped to the grid.
    fn cell_range(&self, x: Vec3, margin: f32) -> UVec3 {
        let f = ((x - self.origin) * self.per_mm + margin).floor();
        let top = (self.dims - 1).as_vec3();
        f.clamp(Vec3::ZERO, top).as_uvec3()
    }

    fn flat(&self, i: UVec3) -> usize {
        (i.x + self.dims.x * (i.y + self.dims.y * i.z)) as usize
    }

    /// The cell holding world point `x` (mm); a point outside the grid takes the
    /// nearest cell. Twin: world_grid.wgsl `cell_index`.
    pub fn cell_index(&self, x: Vec3) -> UVec3 {
        self.cell_range(x, 0.0)
    }

    /// Where the cell of `x` lies in the cell lists (x fastest). Twin: world_grid.wgsl
    /// `cell_flat`.
    pub fn cell_flat(&self, x: Vec3) -> usize {
        self.flat(self.cell_index(x))
    }

    /// The volumes whose box may hold `x`. Twin: world_grid.wgsl `volumes_at`.
    pub fn volumes_at(&self, x: Vec3) -> SlotSet {
        self.here[self.cell_flat(x)]
    }

    /// The volumes whose majorant may reach `x`. Twin: world_grid.wgsl `volumes_in_reach`.
    pub fn volumes_in_reach(&self, x: Vec3) -> SlotSet {
        self.reach[self.cell_flat(x)]
    }

    /// The volumes a ray from `x` towards the light can cross: its cell's, or every
    /// volume for a point outside the grid (no shadow ray starts there: they start at
    /// matter, inside a volume's box). Twin: world_grid.wgsl `volumes_toward_light`.
    pub fn volumes_toward_light(&self, x: Vec3) -> SlotSet {
        match self.in_grid(x) {
            true => self.toward_light[self.cell_flat(x)],
            false => self.all,
        }
    }

    /// Whether world point `x` lies in the grid's box. Twin: world_grid.wgsl
    /// `in_grid`.
    pub fn in_grid(&self, x: Vec3) -> bool {
        let f = (x - self.origin) * self.per_mm;
        f.cmpge(Vec3::ZERO).all() && f.cmplt(self.dims.as_vec3()).all()
    }

    /// How far (mm) the ray from `x` along unit `dir` stays in the cell of `x` (its
    /// outer faces at infinity on the grid's outer layer): no volume outside that
    /// cell's sets meets the ray before then. Twin: world_grid.wgsl `cell_exit`.
    pub fn cell_exit(&self, x: Vec3, dir: Vec3) -> f32 {
        let (lo, hi) = cell_bounds(self.origin, self.per_mm, self.dims, self.cell_index(x));
        let mut t = f32::INFINITY;
        for a in 0..3 {
            if dir[a] > 1e-12 {
                t = t.min((hi[a] - x[a]) / dir[a]);
            } else if dir[a] < -1e-12 {
                t = t.min((lo[a] - x[a]) / dir[a]);
            }
        }
        t.max(0.0)
    }

    /// The most volumes any cell's `here` holds.
    pub fn most_here(&self) -> usize {
        most(&self.here)
    }

    /// The most volumes any cell's `toward_light` holds.
    pub fn most_toward_light(&self) -> usize {
        most(&self.toward_light)
    }

    /// Cells in the grid.
    pub fn cell_count(&self) -> usize {
        self.here.len()
    }
}

fn most(sets: &[SlotSet]) -> usize {
    sets.iter()
        .map(|s| s.count_ones() as usize)
        .max()
        .unwrap_or(0)
}

/// Cells per axis: one for one volume (nothing to tell apart); otherwise the longest
/// axis gets 8·⌈∛n⌉ (two cells or more across a volume in a cube of n of them), at
/// most [`MAX_CELLS_PER_AXIS`], and the other axes cells of about the same size.
fn grid_dims(extent: Vec3, volumes: usize) -> UVec3 {
    if volumes <= 1 {
        return UVec3::ONE;
    }
    let n = (8 * (volumes as f32).cbrt().ceil() as u32).min(MAX_CELLS_PER_AXIS);
    let cell = extent.max_element() / n as f32;
    (extent / cell)
        .ceil()
        .as_uvec3()
        .clamp(UVec3::ONE, UVec3::splat(MAX_CELLS_PER_AXIS))
}

/// Cell `i`'s world box, its faces on the grid's outside moved to infinity (where the
/// points outside the grid that take this cell lie).
fn cell_bounds(origin: Vec3, per_mm: Vec3, dims: UVec3, i: UVec3) -> (Vec3, Vec3) {
    let lo = origin + i.as_vec3() / per_mm;
    let hi = origin + (i + 1).as_vec3() / per_mm;
    let outer = |v: f32, edge: bool, inf: f32| if edge { inf } else { v };
    (
        Vec3::new(
            outer(lo.x, i.x == 0, f32::NEG_INFINITY),
            outer(lo.y, i.y == 0, f32::NEG_INFINITY),
            outer(lo.z, i.z == 0, f32::NEG_INFINITY),
        ),
        Vec3::new(
            outer(hi.x, i.x + 1 == dims.x, f32::INFINITY),
            outer(hi.y, i.y + 1 == dims.y, f32::INFINITY),
            outer(hi.z, i.z + 1 == dims.z, f32::INFINITY),
        ),
    )
}

/// The world boxes round a volume's index box and its majorant's reach.
fn placed(index_from_world: Mat4, dims: UVec3) -> Placed {
    let world = index_from_world.inverse();
    let n = dims.as_vec3();
    let corners = |a: Vec3, b: Vec3| {
        (0..8).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), c| {
                let p = Vec3::new(
                    if c & 1 == 0 { a.x } else { b.x },
                    if c & 2 == 0 { a.y } else { b.y },
                    if c & 4 == 0 { a.z } else { b.z },
                );
                let w = world.transform_point3(p);
                (lo.min(w), hi.max(w))
            },
        )
    };
    let (lo, hi) = corners(Vec3::splat(-0.5), n - 0.5);
    let (reach_lo, reach_hi) = corners(Vec3::splat(-0.5 - REACH_VOXELS), n - 0.5 + REACH_VOXELS);
    Placed {
        lo,
        hi,
        reach_lo,
        reach_hi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiles(n: u32) -> Vec<(Mat4, UVec3)> {
        // n × n columns of 8 × 8 × 64 voxels of 1 mm, side by side in x and y.
        (0..n * n)
            .map(|k| {
                let at = Vec3::new((k % n) as f32 * 8.0, (k / n) as f32 * 8.0, 0.0);
                (Mat4::from_translation(-at), UVec3::new(8, 8, 64))
            })
            .collect()
    }

    fn inside(lo: Vec3, hi: Vec3, x: Vec3) -> bool {
        x.cmpge(lo).all() && x.cmple(hi).all()
    }

    /// Every point of a volume's box (and of its reach) finds the volume in its cell,
    /// on the faces between side-by-side volumes too.
    #[test]
    fn a_cell_lists_every_volume_at_its_points() {
        let vols = tiles(8);
        let g = WorldGrid::new(&vols, Vec3::new(0.3, -0.5, 0.8).normalize());
        let mut rng = crate::rng::Rng::new(7, 0, 0);
        for _ in 0..20_000 {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let x = Vec3::new(-10.0, -10.0, -10.0) + u * Vec3::new(84.0, 84.0, 84.0);
            // Snap some points onto the faces between tiles.
            let x = if rng.next_f32() < 0.3 {
                Vec3::new((x.x / 8.0).round() * 8.0 - 0.5, x.y, x.z)
            } else {
                x
            };
            for (slot, p) in g.placed.iter().enumerate() {
                let bit = 1u64 << slot;
                if inside(p.lo, p.hi, x) {
                    assert_ne!(g.volumes_at(x) & bit, 0, "{x} in volume {slot}");
                }
                if inside(p.reach_lo, p.reach_hi, x) {
                    assert_ne!(g.volumes_in_reach(x) & bit, 0, "{x} in reach of {slot}");
                }
            }
        }
        // Side-by-side columns: a cell holds the few around it, not all 64, and a ray
        // towards the light from a cell crosses a few columns.
        assert!(g.most_here() <= 4, "{}", g.most_here());
        assert!(g.most_toward_light() <= 16, "{}", g.most_toward_light());
        assert_eq!(g.cell_count(), 32 * 32 * 32);
    }

    /// A ray from any point towards the light meets no volume outside its cell's
    /// `toward_light`, and leaves the cell before it meets one outside `here`.
    #[test]
    fn a_ray_meets_only_the_volumes_its_cell_lists() {
        let vols = tiles(4);
        for dir in [
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::X,
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0).normalize(),
        ] {
            let g = WorldGrid::new(&vols, dir);
            let mut rng = crate::rng::Rng::new(3, 1, 0);
            for _ in 0..3_000 {
                let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                let x = Vec3::splat(-5.0) + u * Vec3::new(42.0, 42.0, 74.0);
                let exit = g.cell_exit(x, dir);
                for s in 0..400 {
                    let t = s as f32 * 0.25;
                    let y = x + t * dir;
                    for (slot, p) in g.placed.iter().enumerate() {
                        if inside(p.lo, p.hi, y) {
                            let bit = 1u64 << slot;
                            assert_ne!(g.volumes_toward_light(x) & bit, 0, "{x} {dir} {slot}");
                            if t < exit {
                                assert_ne!(g.volumes_at(x) & bit, 0, "{x} {dir} {t} {exit}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// Rotated, anisotropic and flipped volumes far from the world origin: a point
    /// whose index coordinates fall in a volume's box (or its reach) finds it in its
    /// cell, and a ray towards the light that enters the box has it in its light set.
    #[test]
    fn rotated_volumes_far_away_are_found_by_their_index_boxes() {
        let far = Vec3::new(5000.0, -3000.0, 2000.0);
        let mut rng = crate::rng::Rng::new(11, 2, 0);
        let mut vols = Vec::new();
        for k in 0..27u32 {
            let at = far + 40.0 * Vec3::new((k % 3) as f32, (k / 3 % 3) as f32, (k / 9) as f32);
            let axis = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
            let spacing = Vec3::new(0.8, -1.25, 2.0); // y flipped, z anisotropic
            let world_from_index = Mat4::from_translation(at)
                * Mat4::from_axis_angle(axis.normalize(), 6.0 * rng.next_f32())
                * Mat4::from_scale(spacing);
            vols.push((world_from_index.inverse(), UVec3::new(16, 12, 9)));
        }
        let dir = Vec3::new(-0.4, 0.7, 0.6).normalize();
        let g = WorldGrid::new(&vols, dir);
        assert!(g.cell_count() > 1, "27 disjoint volumes take several cells");
        assert!(
            g.mean_here() < 3.0,
            "a cell lists the few volumes near it: {}",
            g.mean_here()
        );
        let in_box = |m: Mat4, d: UVec3, x: Vec3, grow: f32| {
            let p = m.transform_point3(x);
            p.cmpge(Vec3::splat(-0.5 - grow)).all() && p.cmple(d.as_vec3() - 0.5 + grow).all()
        };
        let (mut inside, mut crossed) = (0, 0);
        for _ in 0..20_000 {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let x = far + Vec3::splat(-30.0) + u * 140.0;
            for (slot, &(m, d)) in vols.iter().enumerate() {
                let bit = 1u64 << slot;
                if in_box(m, d, x, 0.0) {
                    inside += 1;
                    assert_ne!(g.volumes_at(x) & bit, 0, "{x} in volume {slot}");
                }
                if in_box(m, d, x, REACH_VOXELS) {
                    assert_ne!(g.volumes_in_reach(x) & bit, 0, "{x} in reach of {slot}");
                }
            }
        }
        for _ in 0..2_000 {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let x = far + Vec3::splat(-30.0) + u * 140.0;
            for s in 0..300 {
                let y = x + s as f32 * 0.5 * dir;
                for (slot, &(m, d)) in vols.iter().enumerate() {
                    if in_box(m, d, y, 0.0) {
                        crossed += 1;
                        let bit = 1u64 << slot;
                        assert_ne!(g.volumes_toward_light(x) & bit, 0, "{x} {slot}");
                    }
                }
            }
        }
        assert!(
            inside > 200 && crossed > 2_000,
            "{inside} points in, {crossed} ray steps in"
        );
    }

    /// One volume takes one cell holding it; the light's sets move with the light.
    #[test]
    fn one_volume_is_one_cell_and_the_light_is_found_again() {
        let g = WorldGrid::new(&tiles(1), Vec3::Z);
        assert_eq!(g.dims, UVec3::ONE);
        assert_eq!((g.here[0], g.reach[0], g.toward_light[0]), (1, 1, 1));
        // Two volumes in one place: one cell.
        let twice = [tiles(1)[0], tiles(1)[0]];
        assert_eq!(WorldGrid::new(&twice, Vec3::Z).dims, UVec3::ONE);
        let mut g = WorldGrid::new(&tiles(2), Vec3::X);
        let before = g.toward_light.clone();
        g.set_light(Vec3::new(-1.0, 0.0, 0.0));
        assert_ne!(before, g.toward_light);
        g.set_light(Vec3::X);
        assert_eq!(before, g.toward_light);
    }
}
