//! Transmittance towards the light and towards the environment, shared by every method
//! with shadows. Twin of `shaders/common/shadow.wgsl`.
//!
//! Both march through the summed extinction of all volumes (world mm, per-mm
//! extinction), jump over empty bricks, and stop once the optical depth passes the
//! caller's limit. The shadow ray pre-integrates each step between the values at its
//! ends; the environment's rays take midpoint samples of segments that double from a
//! first one scaled by the starting point's extinction.

use glam::Vec3;
use smallvec::SmallVec;

use crate::camera::Ray;
use crate::prepared::PreparedScene;
use crate::source::LightSample;
pub use crate::source::{AO_COUNT, AO_DIRECTIONS, AO_SERIES_COUNT};
use crate::traversal::{
    VolumeValue, empty_skip_of, last_exit, ray_box, scattering_at, segment_length, volume_majorant,
    volume_step_depth, volume_value,
};

/// Optical depth of the first shadow sub-step in matter of the starting point's
/// extinction: the ray starts with steps of `SHADOW_START_TAU/σ` that double until they
/// reach the shadow step, so the thin lit layer of dense matter is resolved.
pub const SHADOW_START_TAU: f32 = 0.25;

/// Optical depth beyond which a transmittance counts as zero: `−ln(10⁻³)`.
pub const TAU_OPAQUE: f32 = 6.9;

/// How many shadow steps one step of the shadow ray may span: once its optical depth has
/// passed [`TAU_OPAQUE`] (only L2's ray goes on, for its diffuse light), and far from its
/// start where the majorant allows ([`longer_step`]).
pub const DIFFUSE_STEP_FACTOR: f32 = 4.0;

/// How far (world mm) the ambient-occlusion rays look; the rest of the way counts as
/// clear. Fixed in mm, so no step setting changes it.
pub const AO_REACH_MM: f32 = 63.0;

/// The longest first segment (world mm) of an ambient-occlusion ray: each segment is
/// twice the last, so from a point in clear space (or thin matter) a ray reaches
/// [`AO_REACH_MM`] with 6 samples (1, 2, 4, …, 32 mm).
pub const AO_FIRST_SEGMENT_MM: f32 = 1.0;

/// The most segments an ambient-occlusion ray takes: enough to reach [`AO_REACH_MM`]
/// from the shortest first segment, [`AO_MIN_FIRST_SEGMENT_MM`].
pub const AO_MAX_SEGMENTS: u32 = 12;

/// The shortest first segment (world mm): `AO_REACH_MM / (2^AO_MAX_SEGMENTS − 1)`, so
/// matter denser than `SHADOW_START_TAU` over it (16/mm) starts coarser.
pub const AO_MIN_FIRST_SEGMENT_MM: f32 = AO_REACH_MM / ((1u32 << AO_MAX_SEGMENTS) - 1) as f32;

/// One volume a shadow ray crosses: where along the ray it keeps matter, and its value
/// at the ray's last point.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ShadowSpan {
    /// The volume's place in the scene.
    volume: usize,
    /// The ray's interval (mm) inside the volume's kept part ([`ray_box`]).
    span: (f32, f32),
    /// The volume's unclamped windowed value at the last point ([`volume_value`]).
    end: VolumeValue,
}

/// The spans of the volumes a shadow ray crosses, on the stack for 8 or fewer.
type Spans = SmallVec<[ShadowSpan; 8]>;

/// The [`ShadowSpan`] of each volume a shadow ray starting at `ray.origin` crosses, in
/// order of entry (scene order among equal entries, as the kernel's insertion sort
/// leaves them), and the ray's last exit (mm; 0 when it meets no volume). The ray's
/// steps visit these only: a volume it never enters holds none of its matter and bounds
/// none of its steps (the kernel loops over these, not over all volumes). Summed in
/// the kernel's order, the two depths add the same terms in the same order; what is
/// left between them is each term's own rounding (filtering, `exp`).
fn shadow_spans(scene: &PreparedScene, ray: &Ray) -> (Spans, f32) {
    let mut spans: Spans = (scene.volumes.iter().enumerate())
        .filter_map(|(volume, v)| {
            ray_box(v, ray).map(|span| ShadowSpan {
                volume,
                span,
                end: volume_value(v, ray.origin),
            })
        })
        .collect();
    // Stable, and `>` on f32 as the kernel's (so −0 and +0 entries stay in scene order).
    spans.sort_by(|a, b| (a.span.0.partial_cmp(&b.span.0)).unwrap_or(std::cmp::Ordering::Equal));
    let exit = spans.iter().fold(0.0f32, |m, s| m.max(s.span.1));
    (spans, exit)
}

/// Adds to `tau` the optical depth of each crossed volume along the shadow step
/// `[s0, s1]` (mm along `ray`, [`volume_step_depth`]), one volume after another as the
/// kernel does, each volume's value moved on to the step's end; and says whether any of
/// them may hold matter there (when none does, empty-space skipping may jump).
fn shadow_step(
    scene: &PreparedScene,
    ray: &Ray,
    (s0, s1): (f32, f32),
    spans: &mut [ShadowSpan],
    tau: &mut f32,
) -> bool {
    let x = ray.origin + s1 * ray.dir;
    let mut matter = false;
    for sp in spans.iter_mut() {
        let v = &scene.volumes[sp.volume];
        let b = volume_value(v, x);
        *tau += volume_step_depth(v, ray, sp.span, (s0, s1), (sp.end, b));
        matter |= matches!(b, VolumeValue::At(_));
        sp.end = b;
    }
    matter
}

/// Optical depth from world point `x` along unit `dir` to the last box exit (or until it
/// passes `tau_stop`, when the value returned is the first that did). `sigma_start` is
/// the extinction (per mm) at `x`: the first sub-step is `SHADOW_START_TAU/σ` long and
/// the sub-steps double up to the shadow step, and far away they may grow further where
/// the majorant allows ([`longer_step`]). Each step's depth is pre-integrated from
/// the values at its ends (`traversal::volume_step_depth`), so dense matter thinner than a step, and a
/// clip plane or box face inside one, count as much as they would at any step length.
pub fn shadow_depth(
    scene: &PreparedScene,
    x: Vec3,
    dir: Vec3,
    sigma_start: f32,
    tau_stop: f32,
) -> f32 {
    let ray = Ray { origin: x, dir };
    let (mut spans, t_exit) = shadow_spans(scene, &ray);
    let ds = scene.settings.shadow_step_mm;
    let mut h = if sigma_start > 0.0 {
        (SHADOW_START_TAU / sigma_start).min(ds)
    } else {
        ds
    };
    // The longest a grown step may be: fixed for the scene, so found once per ray.
    let grow_cap = (DIFFUSE_STEP_FACTOR * ds).min(segment_length(scene));
    let (mut s, mut tau) = (0.0f32, 0.0f32);
    while s < t_exit {
        let len = h.min(t_exit - s);
        let matter = shadow_step(scene, &ray, (s, s + len), &mut spans, &mut tau);
        if tau >= tau_stop {
            return tau;
        }
        let mut next = s + len;
        if !matter && scene.settings.empty_space_skipping {
            // Every volume is outside, clipped or in an empty brick at the step's end;
            // the values stay, and a volume whose kept part starts where the jump
            // lands reads `Out` there, which `volume_step_depth` fetches at its face.
            next += crossed_empty_skip(scene, &spans, ray.origin + next * dir, dir);
        }
        if next <= s {
            break;
        }
        s = next;
        // Past TAU_OPAQUE only L2's diffuse light is left, which fades at κ < 1 times the
        // rate: steps may grow to DIFFUSE_STEP_FACTOR shadow steps.
        let most = if tau >= TAU_OPAQUE {
            DIFFUSE_STEP_FACTOR * ds
        } else {
            ds
        };
        let (grow, want) = ((SHADOW_STEP_GROWTH * s).min(grow_cap), (2.0 * h).min(most));
        let mu = match grow > want {
            true => crossed_majorant(scene, &spans, ray.origin + (s + 0.5 * grow) * dir),
            false => 0.0,
        };
        h = longer_step(grow, want, mu);
    }
    tau
}

/// How much a shadow step may grow with its distance from the shaded point (mm per mm):
/// far occluders cast soft shadows, so far steps may be longer, as long as
/// [`SHADOW_STEP_TAU`] bounds what they can hold.
pub const SHADOW_STEP_GROWTH: f32 = 0.1;

/// The most optical depth the extinction bound allows in a step longer than the shadow
/// step: with the bound `μ` of the majorant grids around the step, `μ·h ≤` this.
pub const SHADOW_STEP_TAU: f32 = 0.25;

/// The shadow ray's next step: `h` (the shadow step's rule), or the longer `grow`
/// (`SHADOW_STEP_GROWTH·s` from the start, at most `cap`: see [`shadow_depth`]) as far
/// as `SHADOW_STEP_TAU/μ` allows, with `μ` the summed extinction bound of the crossed
/// volumes at the longer step's midpoint: so a step that may hold dense matter is never
/// lengthened. `cap` is the shorter of [`DIFFUSE_STEP_FACTOR`] shadow steps (so a finer
/// shadow step still refines the whole ray, and its depth converges as the step
/// shrinks) and the majorant segment, over which the bound holds.
pub fn longer_step(grow: f32, h: f32, mu: f32) -> f32 {
    if grow <= h {
        return h;
    }
    match mu * grow <= SHADOW_STEP_TAU {
        true => grow,
        false => h.max(SHADOW_STEP_TAU / mu).min(grow),
    }
}

/// The summed extinction bound (per mm) at `x` of the volumes a shadow ray crosses.
fn crossed_majorant(scene: &PreparedScene, spans: &[ShadowSpan], x: Vec3) -> f32 {
    spans
        .iter()
        .map(|sp| volume_majorant(&scene.volumes[sp.volume], x))
        .sum()
}

/// [`crate::traversal::empty_skip`] over the volumes a shadow ray crosses: how far (mm)
/// from `x` along `dir` none of them can hold matter.
fn crossed_empty_skip(scene: &PreparedScene, spans: &[ShadowSpan], x: Vec3, dir: Vec3) -> f32 {
    empty_skip_of(spans.iter().map(|sp| &scene.volumes[sp.volume]), x, dir)
}

/// The light of every shadowed method at world point `x` (extinction `sigma` there): the
/// shadow ray to the light, stopping once its optical depth passes `tau_stop`, and the
/// ambient occlusion at `x`.
#[inline]
pub fn shadowed_light(scene: &PreparedScene, x: Vec3, sigma: f32, tau_stop: f32) -> LightSample {
    let tau = shadow_depth(scene, x, scene.light_dir, sigma, tau_stop);
    let around = ambient_occlusion(scene, x, sigma);
    LightSample {
        transmittance: transmittance(tau),
        optical_depth: tau,
        occlusion: around.openness,
        open_dir: around.open_dir,
        surround_albedo: Vec3::ZERO,
        ambient: around.transmittance,
    }
}

/// `e^{−τ}`, and 0 past [`TAU_OPAQUE`] (where the shadow ray stopped early).
#[inline]
pub fn transmittance(tau: f32) -> f32 {
    if tau >= TAU_OPAQUE { 0.0 } else { (-tau).exp() }
}

/// How the uniform environment reaches world point `x`, as [`surroundings`] estimates
/// it; fully open when the ambient is off, which then costs nothing.
pub fn ambient_occlusion(scene: &PreparedScene, x: Vec3, sigma: f32) -> Surroundings {
    if scene.ambient == Vec3::ZERO {
        return Surroundings::OPEN;
    }
    surroundings(scene, x, sigma, AO_COUNT)
}

/// What light scattered at a world point meets around it (see [`surroundings`]): over
/// the first [`AO_SERIES_COUNT`] directions (L2's series), and the transmittance along
/// every direction marched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surroundings {
    /// How open the surroundings are (0..1): the mean transmittance over the first
    /// [`AO_SERIES_COUNT`] directions, the rest of the way past [`AO_REACH_MM`] taken as
    /// clear. `1 − openness` is the chance that light scattered isotropically there
    /// meets matter again within 63 mm.
    pub openness: f32,
    /// The transmittance's first moment over those directions, `Σ T_k d_k / 6`, so that
    /// the transmittance towards unit `ω` is about `openness + 3·open_dir·ω` (exact for
    /// a linear function of `ω`): it points to where the surroundings are open.
    pub open_dir: Vec3,
    /// The albedo of the matter that light meets first, averaged over the series'
    /// directions (the first [`AO_SERIES_COUNT`]) and
    /// segments with the chance of meeting it there; 0 where it meets none.
    pub albedo: Vec3,
    /// The transmittance along each of [`AO_DIRECTIONS`] (1 past those marched).
    pub transmittance: [f32; AO_COUNT],
}

impl Surroundings {
    /// Nothing around: every direction open.
    pub const OPEN: Surroundings = Surroundings {
        openness: 1.0,
        open_dir: Vec3::ZERO,
        albedo: Vec3::ZERO,
        transmittance: [1.0; AO_COUNT],
    };
}

/// Marches the first `count` of [`AO_DIRECTIONS`] (at least [`AO_SERIES_COUNT`]) from
/// world point `x` (extinction `sigma` there, per mm)
/// with midpoint samples of the summed extinction and albedo over segments that double
/// from [`ao_first_segment`] up to [`AO_REACH_MM`] (at most [`AO_MAX_SEGMENTS`]), each
/// ray stopping once its optical depth passes [`TAU_OPAQUE`].
pub fn surroundings(scene: &PreparedScene, x: Vec3, sigma: f32, count: usize) -> Surroundings {
    let (mut open, mut open_dir, mut met, mut albedo) = (0.0, Vec3::ZERO, 0.0, Vec3::ZERO);
    let mut each = [1.0f32; AO_COUNT];
    let first = ao_first_segment(sigma);
    let count = count.clamp(AO_SERIES_COUNT, AO_COUNT);
    for (k, d) in AO_DIRECTIONS.into_iter().enumerate().take(count) {
        let series = k < AO_SERIES_COUNT;
        let d = Vec3::from(d);
        // `through`: the transmittance before the segment, kept as a product so each
        // segment costs one exponential.
        // Past the last box exit every segment would find nothing.
        let exit = last_exit(scene, &Ray { origin: x, dir: d });
        let (mut s, mut tau, mut through, mut len) = (0.0f32, 0.0f32, 1.0f32, first);
        for _ in 0..AO_MAX_SEGMENTS {
            if s >= exit {
                break;
            }
            let len_here = len.min(AO_REACH_MM - s);
            let (scattering, sigma) = scattering_at(scene, x + (s + 0.5 * len_here) * d);
            if sigma > 0.0 && series {
                // The chance that the first collision falls in this segment.
                let across = (-sigma * len_here).exp();
                let first = through * (1.0 - across);
                met += first;
                albedo += scattering * (first / sigma);
                through *= across;
            }
            tau += sigma * len_here;
            s += len_here;
            len *= 2.0;
            if tau >= TAU_OPAQUE || s >= AO_REACH_MM || s >= exit {
                break;
            }
        }
        let t = transmittance(tau);
        each[k] = t;
        if series {
            open += t;
            open_dir += t * d;
        }
    }
    let n = AO_SERIES_COUNT as f32;
    Surroundings {
        openness: open / n,
        open_dir: open_dir / n,
        albedo: if met > 0.0 { albedo / met } else { Vec3::ZERO },
        transmittance: each,
    }
}

/// The first segment (world mm) of the ambient-occlusion rays from a point of extinction
/// `sigma` (per mm): [`SHADOW_START_TAU`]`/σ` within [`AO_MIN_FIRST_SEGMENT_MM`] and
/// [`AO_FIRST_SEGMENT_MM`], so the rays resolve how deep the point lies in dense matter,
/// as the shadow ray does.
#[inline]
pub fn ao_first_segment(sigma: f32) -> f32 {
    match sigma > 0.0 {
        true => (SHADOW_START_TAU / sigma).clamp(AO_MIN_FIRST_SEGMENT_MM, AO_FIRST_SEGMENT_MM),
        false => AO_FIRST_SEGMENT_MM,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ao_directions_are_antipodal_unit_pairs() {
        for pair in AO_DIRECTIONS.chunks(2) {
            let (a, b) = (Vec3::from(pair[0]), Vec3::from(pair[1]));
            assert!((a.length() - 1.0).abs() < 1e-5 && (a + b).length() < 1e-5);
        }
        let (a, b, c) = (
            Vec3::from(AO_DIRECTIONS[0]),
            Vec3::from(AO_DIRECTIONS[2]),
            Vec3::from(AO_DIRECTIONS[4]),
        );
        assert!(a.dot(b).abs() < 1e-5 && a.dot(c).abs() < 1e-5 && b.dot(c).abs() < 1e-5);
        // Every direction weighs alike: the second moment is isotropic.
        let moment = AO_DIRECTIONS
            .map(Vec3::from)
            .iter()
            .fold(glam::Mat3::ZERO, |m, d| {
                m + glam::Mat3::from_cols(*d * d.x, *d * d.y, *d * d.z)
            });
        let iso = glam::Mat3::IDENTITY * (AO_COUNT as f32 / 3.0);
        assert!(moment.abs_diff_eq(iso, 1e-5), "{moment:?}");
    }
}
