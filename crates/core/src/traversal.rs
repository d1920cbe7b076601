//! Rays against the volumes' oriented boxes, and the total extinction at a point.
//!
//! Each volume is intersected in its own index space, so any affine (rotations, shears,
//! flipped axes) is handled the same way; the ray parameter `t` is world millimetres
//! along the unit world direction, shared by all volumes.

use glam::Vec3;

use crate::camera::Ray;
use crate::clip::{Crossing, clip_interval, plane_crossings};
use crate::majorant::{BRICK, MajorantGrid, majorant_lookup};
use crate::prepared::{PreparedScene, PreparedVolume};
use crate::transfer::{classify, mean_sigma, sigma_at};

/// The interval `[t_enter, t_exit]` (mm) where `ray` is inside the volume's box
/// `[box_lo, box_hi]` in index space (`[-0.5, n-0.5]³` uncropped) and on the kept side
/// of its clip planes, or `None` when it misses, the box lies behind or the planes cut
/// all of it: a clipped part holds no sample of this volume's interval, and
/// [`empty_distance`] jumps rays out of it.
#[inline]
pub fn ray_box(vol: &PreparedVolume, ray: &Ray) -> Option<(f32, f32)> {
    let (t0, t1, _) = box_span(vol, ray)?;
    let (t0, t1) = clip_interval(&vol.clip, ray.origin, ray.dir, (t0.max(0.0), t1));
    (t0 < t1).then_some((t0, t1))
}

/// Where `ray` enters the part of `vol` it keeps — its (cropped) box and the kept side
/// of its clip planes — and the outward unit normal (world) of the face it crosses
/// there: the box face or plane crossed last. `None` when the ray misses that part or
/// starts inside it. Matter cut by such a face ends there, whatever its gradient says,
/// so the march starts the matter there and takes the face's half-space ratio (`march::cut_face`).
/// Twin: traversal.wgsl `entry_face`.
pub fn entry_face(vol: &PreparedVolume, ray: &Ray) -> Option<(f32, Vec3)> {
    let (t0, t1, face) = box_span(vol, ray)?;
    // Normals go from index to world space by the gradient's matrix.
    let mut entry = (t0, (vol.gradient_to_world * face).normalize_or_zero());
    for (c, e) in plane_crossings(&vol.clip, ray.origin, ray.dir).zip(&vol.clip) {
        if let Crossing::Enters(t) = c
            && t > entry.0
        {
            entry = (t, -e.truncate());
        }
    }
    let (t0, t1) = clip_interval(&vol.clip, ray.origin, ray.dir, (t0, t1));
    (t0 > 0.0 && t0 < t1).then_some(entry)
}

/// [`entry_face`] of every visible volume, in scene order. Twin: traversal.wgsl
/// `entry_faces`, which fills the kernel's `faces`.
pub fn entry_faces(scene: &PreparedScene, ray: &Ray) -> Vec<Option<(f32, Vec3)>> {
    scene.volumes.iter().map(|v| entry_face(v, ray)).collect()
}

/// The unclamped `(t_enter, t_exit)` of `ray` through `vol`'s index box and the
/// index-space outward normal of the face it enters by; `None` when it misses.
#[inline]
fn box_span(vol: &PreparedVolume, ray: &Ray) -> Option<(f32, f32, Vec3)> {
    let o = vol.index_from_world.transform_point3(ray.origin);
    let d = vol.index_from_world.transform_vector3(ray.dir);
    let (lo, hi) = (vol.box_lo, vol.box_hi);
    let (mut t0, mut t1, mut face) = (f32::NEG_INFINITY, f32::INFINITY, Vec3::ZERO);
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let (ta, tb) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
        if ta.min(tb) > t0 {
            t0 = ta.min(tb);
            // In by the low face going up, by the high face going down.
            face = Vec3::ZERO;
            face[a] = -d[a].signum();
        }
        t1 = t1.min(ta.max(tb));
    }
    Some((t0, t1, face))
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

/// Extinction of one volume at world point `x`, per mm (0 outside its box or where it
/// is clipped away).
#[inline]
pub fn volume_extinction(vol: &PreparedVolume, x: Vec3) -> f32 {
    let p = vol.to_index(x);
    if !vol.inside(p) || majorant_lookup(&vol.majorant, p) == 0.0 || !vol.keeps(x) {
        return 0.0;
    }
    classify(&vol.lut, vol.sample_s(p), vol.density).sigma
}

/// What a ray finds of one volume at a point ([`volume_value`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VolumeValue {
    /// The unclamped windowed value there.
    At(f32),
    /// An empty brick: no matter there (the majorant grid says so, no fetch made).
    Empty,
    /// Outside the volume's box or clipped away.
    Out,
}

/// One volume's unclamped windowed value at world point `x`, where it may hold matter.
#[inline]
pub fn volume_value(vol: &PreparedVolume, x: Vec3) -> VolumeValue {
    let p = vol.to_index(x);
    if !vol.inside(p) || !vol.keeps(x) {
        return VolumeValue::Out;
    }
    if majorant_lookup(&vol.majorant, p) == 0.0 {
        return VolumeValue::Empty;
    }
    VolumeValue::At(vol.sample_s_unclamped(p))
}

/// The optical depth of one volume along the step `[s0, s1]` (mm along `ray`) whose
/// ends hold the values `a` and `b` ([`volume_value`]), `span` being the part of the ray
/// where the volume keeps matter ([`ray_box`]): the pre-integrated mean extinction of
/// the values at the ends of the step's part inside `span` ([`mean_sigma`]). Where a box
/// face or clip plane cuts the step, the value is sampled there too (once per face a
/// ray crosses), since the matter ends there and not at a sample; so it is wherever an
/// end inside the span reads `Out` (rounding at the face, or a value left from before an
/// empty-space jump that landed on the face). Where an end lies in an empty brick, half
/// the other end's extinction.
#[inline]
pub fn volume_step_depth(
    vol: &PreparedVolume,
    ray: &Ray,
    span: (f32, f32),
    (s0, s1): (f32, f32),
    (a, b): (VolumeValue, VolumeValue),
) -> f32 {
    use VolumeValue::{At, Out};
    let (lo, hi) = (s0.max(span.0), s1.min(span.1));
    if hi <= lo {
        return 0.0;
    }
    let at = |t: f32| At(vol.sample_s_unclamped(vol.to_index(ray.origin + t * ray.dir)));
    let a = match a {
        _ if lo > s0 => at(lo),
        Out => at(lo),
        a => a,
    };
    let b = match b {
        _ if hi < s1 => at(hi),
        Out => at(hi),
        b => b,
    };
    let one = |e: VolumeValue| match e {
        At(s) => sigma_at(&vol.lut, s, vol.density),
        _ => 0.0,
    };
    (hi - lo)
        * match (a, b) {
            (At(a), At(b)) => mean_sigma(&vol.lut, a, b, vol.density),
            _ => 0.5 * (one(a) + one(b)),
        }
}

/// One volume's scattering coefficient (extinction × albedo, per mm, rgb) and extinction
/// (per mm) at world point `x` (0 outside its box).
#[inline]
pub fn volume_scattering(vol: &PreparedVolume, x: Vec3) -> (Vec3, f32) {
    let p = vol.to_index(x);
    if !vol.inside(p) || majorant_lookup(&vol.majorant, p) == 0.0 || !vol.keeps(x) {
        return (Vec3::ZERO, 0.0);
    }
    let m = classify(&vol.lut, vol.sample_s(p), vol.density);
    (Vec3::from(m.albedo) * m.sigma, m.sigma)
}

/// Summed scattering coefficient and extinction of all volumes at world point `x`.
#[inline]
pub fn scattering_at(scene: &PreparedScene, x: Vec3) -> (Vec3, f32) {
    scene.volumes.iter().fold((Vec3::ZERO, 0.0), |(a, s), v| {
        let (va, vs) = volume_scattering(v, x);
        (a + va, s + vs)
    })
}

/// Total extinction of all volumes at world point `x`, per mm: extinctions add.
#[inline]
pub fn extinction_at(scene: &PreparedScene, x: Vec3) -> f32 {
    scene.volumes.iter().map(|v| volume_extinction(v, x)).sum()
}

/// How far (mm) along unit `dir` from world point `x` volume `vol` certainly holds no
/// matter: 0 where its majorant brick is non-zero; inside the box, the distance to leave
/// the current (empty) brick; outside the box or on a clipped side of its planes, the
/// distance to enter the kept part ([`ray_box`]; infinite when the ray never does). A zero brick's dilated bound covers its neighbours too, so a step
/// that lands just past the brick's face is still in empty space.
#[inline]
pub fn empty_distance(vol: &PreparedVolume, x: Vec3, dir: Vec3) -> f32 {
    let p = vol.to_index(x);
    if !vol.inside(p) || !vol.keeps(x) {
        return match ray_box(vol, &Ray { origin: x, dir }) {
            Some((t0, _)) => t0,
            None => f32::INFINITY,
        };
    }
    if majorant_lookup(&vol.majorant, p) > 0.0 {
        return 0.0;
    }
    brick_exit(
        vol.data.dims,
        vol.majorant.bricks,
        p,
        vol.index_from_world.transform_vector3(dir),
    )
}

/// The distance (world mm) from index point `p` to the faces of its majorant brick,
/// clipped to the box, along index-space direction `d` (voxels per mm).
#[inline]
pub fn brick_exit(dims: [u32; 3], bricks: [u32; 3], p: Vec3, d: Vec3) -> f32 {
    let mut t = f32::INFINITY;
    for a in 0..3 {
        let b = ((p[a] / BRICK as f32).floor() as i32).clamp(0, bricks[a] as i32 - 1) as f32;
        let lo = if b == 0.0 { -0.5 } else { b * BRICK as f32 };
        let hi = ((b + 1.0) * BRICK as f32).min(dims[a] as f32 - 0.5);
        if d[a] > 1e-12 {
            t = t.min((hi - p[a]) / d[a]);
        } else if d[a] < -1e-12 {
            t = t.min((lo - p[a]) / d[a]);
        }
    }
    t.max(0.0)
}

/// How far (mm) along `dir` from `x` no visible volume holds matter (0 where any
/// does): the step that empty-space skipping may jump without changing the image.
#[inline]
pub fn empty_skip(scene: &PreparedScene, x: Vec3, dir: Vec3) -> f32 {
    empty_skip_of(&scene.volumes, x, dir)
}

/// [`empty_skip`] over the volumes `vols` only (a shadow ray's crossed volumes).
#[inline]
pub fn empty_skip_of<'v, 'a: 'v>(
    vols: impl IntoIterator<Item = &'v PreparedVolume<'a>>,
    x: Vec3,
    dir: Vec3,
) -> f32 {
    let mut skip = f32::INFINITY;
    for v in vols {
        skip = skip.min(empty_distance(v, x, dir));
        if skip == 0.0 {
            return 0.0;
        }
    }
    skip
}

/// The index of the first sample of the grid `start + (k + jitter)·step` at or beyond
/// `t_target` (clamped to `t_max + step` so it stays finite), and at least `k + 1`,
/// where `k` is the sample just taken.
#[inline]
pub fn next_sample(k: u32, start: f32, t_target: f32, t_max: f32, jitter: f32, step: f32) -> u32 {
    let t = t_target.min(t_max + step);
    (((t - start) / step - jitter).ceil().max(0.0) as u32).max(k + 1)
}

/// The length of a majorant segment (mm): twice the smallest reach of any volume's
/// grid, so the bound looked up at a segment's midpoint holds along all of it.
pub fn segment_length(scene: &PreparedScene) -> f32 {
    2.0 * scene
        .volumes
        .iter()
        .map(|v| v.majorant.reach_mm)
        .fold(f32::INFINITY, f32::min)
}

/// The summed extinction bound (per mm) of all volumes around world point `x`.
pub fn majorant_at(scene: &PreparedScene, x: Vec3) -> f32 {
    scene.volumes.iter().map(|v| volume_majorant(v, x)).sum()
}

/// Volume `vol`'s extinction bound (per mm) around world point `x`: its majorant brick's,
/// 0 beyond every brick's reach.
#[inline]
pub fn volume_majorant(vol: &PreparedVolume, x: Vec3) -> f32 {
    let p = vol.to_index(x);
    if MajorantGrid::out_of_reach(vol.data.dims, p) {
        0.0
    } else {
        vol.majorant.lookup(p)
    }
}
