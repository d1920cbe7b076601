//! Rays against the volumes' oriented boxes, and the total extinction at a point.
//!
//! Each volume is intersected in its own index space, so any affine (rotations, shears,
//! flipped axes) is handled the same way; the ray parameter `t` is world millimetres
//! along the unit world direction, shared by all volumes.

use glam::Vec3;

use crate::camera::Ray;
use crate::majorant::majorant_lookup;
use crate::prepared::{PreparedScene, PreparedVolume};
use crate::transfer::classify;
use crate::volume::inside_box;

/// The interval `[t_enter, t_exit]` (mm) where `ray` is inside the volume's box
/// `[-0.5, n-0.5]³` in index space, or `None` when it misses or the box lies behind.
#[inline]
pub fn ray_box(vol: &PreparedVolume, ray: &Ray) -> Option<(f32, f32)> {
    let o = vol.index_from_world.transform_point3(ray.origin);
    let d = vol.index_from_world.transform_vector3(ray.dir);
    let lo = Vec3::splat(-0.5);
    let hi = Vec3::new(
        vol.data.dims[0] as f32 - 0.5,
        vol.data.dims[1] as f32 - 0.5,
        vol.data.dims[2] as f32 - 0.5,
    );
    let (mut t0, mut t1) = (f32::NEG_INFINITY, f32::INFINITY);
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let (ta, tb) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    let t0 = t0.max(0.0);
    (t0 < t1).then_some((t0, t1))
}

/// The hull of all visible volumes' intervals along `ray`: from the first entry to the
/// last exit (gaps between disjoint volumes are crossed by the march, which finds no
/// volume there and so does no work).
#[inline]
pub fn union_interval(scene: &PreparedScene, ray: &Ray) -> Option<(f32, f32)> {
    scene
        .volumes
        .iter()
        .filter_map(|v| ray_box(v, ray))
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// The distance (mm) along `ray` to the last exit from any visible volume's box (0 when
/// it meets none): where shadow and environment rays can stop.
#[inline]
pub fn last_exit(scene: &PreparedScene, ray: &Ray) -> f32 {
    scene
        .volumes
        .iter()
        .filter_map(|v| ray_box(v, ray))
        .fold(0.0f32, |m, (_, t1)| m.max(t1))
}

/// Extinction of one volume at world point `x`, per mm (0 outside its box).
#[inline]
pub fn volume_extinction(vol: &PreparedVolume, x: Vec3) -> f32 {
    let p = vol.to_index(x);
    if !inside_box(vol.data.dims, p) || majorant_lookup(vol, p) == 0.0 {
        return 0.0;
    }
    classify(&vol.lut, vol.sample_s(p), vol.density).sigma
}

/// Total extinction of all volumes at world point `x`, per mm: extinctions add.
#[inline]
pub fn extinction_at(scene: &PreparedScene, x: Vec3) -> f32 {
    scene.volumes.iter().map(|v| volume_extinction(v, x)).sum()
}
