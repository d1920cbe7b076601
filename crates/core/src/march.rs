//! The front-to-back ray march shared by every interactive method (Phong, L1, L2, …):
//! sample placement, each step's optical depth and shading point, the in-step light
//! attenuation and compositing. What a method adds — its light at a step's light point
//! and its source terms, on the types of [`crate::source`] — lives in
//! the method's own module ([`crate::phong`], [`crate::l1`], [`crate::l2_paper`],
//! [`crate::l2`]). Twin of `shaders/common/march.wgsl`.
//!
//! A sample at `t` stands for the step `[t − Δ, t]` behind it (the first one for
//! `[t_enter, t]`), with the sample's extinction and material. Where the extinction
//! changes by more than [`THICK_STEP_TAU`] optical depths across the step (a surface or
//! a ramp), the step's optical depth is integrated in [`THICK_STEP_CELLS`] cells and the
//! step is shaded where its emission is centred ([`step_depth`]). The light inside the
//! step follows its optical depth analytically ([`in_step_rate`]), so that a point
//! sample of dense matter does not stand for the light at a random depth in it.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::Ray;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::math::step_integral;
use crate::path::{PathImage, mean_and_error};
use crate::prepared::PreparedScene;
use crate::rng::{frame_seed, pixel_jitter};
use crate::sample::{GRADIENT_EPS, VolumeSample, sample_volume};
use crate::shadow::AO_DIRECTIONS;
use crate::source::{LightSample, Source};
use crate::traversal::{
    empty_skip, entry_faces, extinction_at, next_sample, union_interval, volume_extinction,
};

pub use crate::method::Method;

/// A step is integrated in cells when its end samples' extinctions differ by more than
/// this optical depth over its length; a linear step above it is shaded at its emission
/// centre; a step whose previous sample holds less than it counts as entering matter.
pub const THICK_STEP_TAU: f32 = 0.1;

/// Cells (midpoint samples of the summed extinction) of a step integrated in cells.
pub const THICK_STEP_CELLS: usize = 8;

/// A cell holding more than this optical depth behind one of less than half its
/// extinction holds a face the cells do not resolve: it is bisected ([`face_between`]).
pub const FACE_CELL_TAU: f32 = 0.1;

/// The face bisection stops once its bracket holds less than this optical depth.
pub const ENTRY_TAU_TOLERANCE: f32 = 0.02;

/// Most bisection steps when locating a face (a bracket of 1/4096 of the cell it
/// starts from).
pub const ENTRY_MAX_BISECTIONS: u32 = 12;

/// The most optical depth to the light by which a step's front is taken to be brighter
/// than the point its light was taken at (see [`StepShares::lead`]): the half-space
/// extrapolation `e^{lead}` is trusted up to a factor `e`, so that a ratio that does not
/// fit the matter's real shape cannot multiply a shadow ray's transmittance without bound.
pub const MAX_LEAD: f32 = 1.0;

/// Light cosines below this count as grazing in [`in_step_rate`].
pub const GRAZING_COSINE: f32 = 0.05;

/// Most rate of light attenuation inside a step, in units of the step's extinction.
pub const MAX_RATE_RATIO: f32 = 20.0;

/// Running front-to-back composite: radiance and transmittance.
#[derive(Clone, Copy, Debug)]
pub struct Accum {
    /// Radiance gathered so far, linear rgb.
    pub radiance: Vec3,
    /// Transmittance from the eye to the current step.
    pub transmittance: f32,
}

/// Renders `scene` with `method` at `width × height`, rows in parallel. `progress` is
/// called with the number of rows finished so far (from any thread).
pub fn render(
    scene: &PreparedScene,
    method: Method,
    width: u32,
    height: u32,
    progress: &(dyn Fn(u32) + Sync),
) -> Image {
    render_seeded(
        scene,
        method,
        (width, height),
        scene.settings.seed,
        progress,
    )
}

/// The average of `frames` frames of `method`, frame `f` jittered with seed
/// [`frame_seed`]`(seed, f)`, and its per-pixel standard error over the frames: what
/// the viewer's "refine when still" converges to (the twin of
/// `lumivol_render::Renderer::refine`). The average removes the primary samples'
/// wood-grain noise, not the method's own bias. No frames is an error.
pub fn refine(
    scene: &PreparedScene,
    method: Method,
    (w, h): (u32, u32),
    frames: u32,
) -> Result<PathImage> {
    if frames == 0 {
        return Err(Error::invalid(
            "frames",
            "a refinement averages at least 1 frame",
        ));
    }
    let n = w as usize * h as usize;
    let (mut sum, mut sum2) = (vec![[0f64; 4]; n], vec![[0f64; 4]; n]);
    for f in 0..frames {
        let seed = frame_seed(scene.settings.seed, f);
        let img = render_seeded(scene, method, (w, h), seed, &|_| {});
        for ((s, s2), px) in sum.iter_mut().zip(&mut sum2).zip(&img.pixels) {
            for c in 0..4 {
                s[c] += px[c] as f64;
                s2[c] += (px[c] as f64).powi(2);
            }
        }
    }
    let (mut mean, mut std_err) = (Image::new(w, h), Image::new(w, h));
    for (i, (s, s2)) in sum.iter().zip(&sum2).enumerate() {
        (mean.pixels[i], std_err.pixels[i]) = mean_and_error(*s, *s2, frames);
    }
    Ok(PathImage { mean, std_err })
}

/// [`render`] with the jitter of `seed` instead of the scene's own.
fn render_seeded(
    scene: &PreparedScene,
    method: Method,
    (width, height): (u32, u32),
    seed: u32,
    progress: &(dyn Fn(u32) + Sync),
) -> Image {
    let mut img = Image::new(width, height);
    let done = AtomicU32::new(0);
    img.pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let ray = scene.camera.ray(x as u32, y as u32, width, height);
                let jitter = pixel_jitter(seed, x as u32, y as u32);
                *px = march_ray(scene, method, &ray, jitter);
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        });
    img
}

/// One primary ray: radiance rgb and alpha = 1 − transmittance. Samples sit at
/// `t_enter + (k + jitter)·Δ` for `k = 0, 1, …` inside the union of the volumes'
/// intervals; `jitter ∈ [0,1)` is the pixel's offset against wood-grain banding. Samples
/// where no volume can hold matter are jumped over along the same grid (see
/// [`empty_skip`]), which leaves the image unchanged.
pub fn march_ray(scene: &PreparedScene, method: Method, ray: &Ray, jitter: f32) -> [f32; 4] {
    let Some((t0, t1)) = union_interval(scene, ray) else {
        return [0.0; 4];
    };
    let st = &scene.settings;
    let step = st.step_mm;
    let mut acc = Accum {
        radiance: Vec3::ZERO,
        transmittance: 1.0,
    };
    let marched = MarchRay {
        ray: *ray,
        faces: entry_faces(scene, ray),
    };
    let mut samples = Vec::with_capacity(scene.volumes.len());
    let mut sigma_prev = 0.0;
    // The half-space ratio of the last surface entered: deeper samples, whose own
    // gradient has faded, keep attenuating the light as that surface does.
    let mut carry = -ray.dir.dot(scene.light_dir);
    let mut k = 0u32;
    loop {
        let t = t0 + (k as f32 + jitter) * step;
        if t > t1 || acc.transmittance < st.early_termination {
            break;
        }
        let x = ray.origin + t * ray.dir;
        let sigma = gather(scene, x, &mut samples);
        if sigma > 0.0 || sigma_prev > 0.0 {
            let front = (t - step).max(t0);
            let shaded = shade_step(
                scene,
                method,
                &marched,
                (front, t),
                (sigma_prev, sigma),
                carry,
                &mut samples,
            );
            carry = shaded.carry;
            composite(&mut acc, shaded.tau, shaded.emitted);
        }
        // Only an empty sample asks how far the emptiness reaches, so samples with
        // matter pay nothing for the skipping.
        k = match sigma == 0.0 && st.empty_space_skipping {
            true => next_sample(k, t0, t + empty_skip(scene, x, ray.dir), t1, jitter, step),
            false => k + 1,
        };
        sigma_prev = sigma;
    }
    let r = acc.radiance;
    [r.x, r.y, r.z, 1.0 - acc.transmittance]
}

/// A primary ray and, per volume, where it enters the volume's kept part and by which
/// face ([`crate::traversal::entry_face`]): the march needs both to shade matter that a cut ends.
pub struct MarchRay {
    /// The ray (world mm, unit direction).
    pub ray: Ray,
    /// Per visible volume, in scene order: `(t, outward normal)` of its entry face.
    pub faces: Vec<Option<(f32, Vec3)>>,
}

/// How far (mm) past a cut [`cut_face`] looks for the matter the cut exposes.
pub const CUT_PROBE_MM: f32 = 1e-3;

/// Where the step `span = [front, t)` enters matter at a cut, and the cut's outward
/// unit normal: the faces by which it enters volumes' kept parts
/// ([`MarchRay::faces`]) where that volume has matter at `t` (`samples`, taken there)
/// and right behind the face ([`CUT_PROBE_MM`]). The step then starts at the first such
/// face (no cut volume's matter is left out), and the normal is that of the volume with
/// the most extinction at `t` (whose lit layer the step's light is). `None` as well when
/// the matter in front of that face, seen at the step's front (`sigma_prev`) and just in
/// front of the face, holds more than [`THICK_STEP_TAU`] optical depths: the step is
/// then integrated whole. Twin: march.wgsl `cut_face`.
pub fn cut_face(
    scene: &PreparedScene,
    marched: &MarchRay,
    span: (f32, f32),
    sigma_prev: f32,
    samples: &[Option<VolumeSample>],
) -> Option<(f32, Vec3)> {
    let ray = &marched.ray;
    let at = |t: f32| ray.origin + t * ray.dir;
    let (mut start, mut best) = (f32::INFINITY, None::<(f32, Vec3)>);
    let entered = marched.faces.iter().zip(samples).zip(&scene.volumes);
    for ((face, vs), vol) in entered {
        let (Some((te, n)), Some(vs)) = (face, vs) else {
            continue;
        };
        if *te < span.0 || *te >= span.1 || volume_extinction(vol, at(te + CUT_PROBE_MM)) <= 0.0 {
            continue;
        }
        start = start.min(*te);
        let sigma = vs.material.sigma;
        if best.is_none_or(|(s, _)| sigma > s) {
            best = Some((sigma, *n));
        }
    }
    let (_, normal) = best?;
    let gap = start - span.0;
    let thick = |sigma: f32| sigma * gap > THICK_STEP_TAU;
    if gap > 0.0 && (thick(sigma_prev) || thick(extinction_at(scene, at(start - CUT_PROBE_MM)))) {
        return None;
    }
    Some((start, normal))
}

/// Samples every volume at `x` into `samples` (one entry per volume) and returns the
/// total extinction, per mm: extinctions add.
#[inline]
pub fn gather(scene: &PreparedScene, x: Vec3, samples: &mut Vec<Option<VolumeSample>>) -> f32 {
    samples.clear();
    let mut sigma = 0.0;
    for vol in &scene.volumes {
        let vs = sample_volume(vol, x, scene.settings.surface_gradient);
        sigma += vs.map_or(0.0, |v| v.material.sigma);
        samples.push(vs);
    }
    sigma
}

/// A step whose extinction changes across it, integrated in [`THICK_STEP_CELLS`] cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepDepth {
    /// Optical depth of the whole step (midpoint rule over the cells).
    pub tau: f32,
    /// Optical depth from the step's front to where its emission is centred.
    pub tau_centre: f32,
    /// Where that is, mm along the ray (σ taken constant in each cell).
    pub centre: f32,
    /// The midpoint of the cell holding it, where the extinction is certainly positive
    /// (`t` itself when every cell was empty and the end sample was not).
    pub cell_mid: f32,
}

/// The optical depth of the step `[front, t]` whose end samples have extinctions
/// `sigmas = (σ_prev, σ)` (per mm), integrated in [`THICK_STEP_CELLS`] cells when they
/// differ by more than [`THICK_STEP_TAU`] over the step (`None` otherwise, and when
/// neither the cells nor the end sample hold matter). The centre is the median of the
/// step's emission when the light's optical depth grows `ratio` times as fast as the
/// view's ([`emission_median`]), or a face ([`face_between`], `tau_centre` the view's
/// depth in front of it, [`Face::depth`]): the first
/// cell at or before the median holding more than [`FACE_CELL_TAU`] behind one of less
/// than half its extinction, or, when all cells are empty, the end sample's.
pub fn step_depth(
    scene: &PreparedScene,
    ray: &Ray,
    (front, t): (f32, f32),
    (sigma_prev, sigma): (f32, f32),
    ratio: f32,
) -> Option<StepDepth> {
    let length = t - front;
    if (sigma - sigma_prev).abs() * length <= THICK_STEP_TAU {
        return None;
    }
    let h = length / THICK_STEP_CELLS as f32;
    let mut cum = [0.0f32; THICK_STEP_CELLS + 1];
    for j in 0..THICK_STEP_CELLS {
        let x = ray.origin + (front + (j as f32 + 0.5) * h) * ray.dir;
        cum[j + 1] = cum[j] + extinction_at(scene, x) * h;
    }
    let tau = cum[THICK_STEP_CELLS];
    if tau <= 0.0 {
        // The matter starts behind the last cell's midpoint (or there is none).
        if sigma <= 0.0 {
            return None;
        }
        let face = face_between(scene, ray, (t - 0.5 * h, t), (0.0, sigma));
        return Some(StepDepth {
            tau: sigma * (t - face.at),
            tau_centre: face.depth,
            centre: face.at,
            cell_mid: t,
        });
    }
    let median = emission_median(tau, ratio);
    let mut j = 0;
    while j + 1 < THICK_STEP_CELLS && cum[j + 1] <= median {
        j += 1;
    }
    // A face the cells do not resolve, at or before the emission's median: find it,
    // and start the step's light there.
    let mut before = sigma_prev;
    for f in 0..=j {
        let sigma_cell = (cum[f + 1] - cum[f]) / h;
        if sigma_cell * h > FACE_CELL_TAU && before < 0.5 * sigma_cell {
            let mid = front + (f as f32 + 0.5) * h;
            // The bracket starts at the previous cell's midpoint (the front for the
            // first cell), whose extinction `before` is, with the cells' depth to it.
            let (lo, to_lo) = match f {
                0 => (front, 0.0),
                _ => (mid - h, cum[f] - 0.5 * h * before),
            };
            let face = face_between(scene, ray, (lo, mid), (before, sigma_cell));
            return Some(StepDepth {
                tau: cum[f] + sigma_cell * (mid + 0.5 * h - face.at) + (tau - cum[f + 1]),
                tau_centre: to_lo + face.depth,
                centre: face.at,
                cell_mid: mid,
            });
        }
        before = sigma_cell;
    }
    let cell_mid = front + (j as f32 + 0.5) * h;
    let cell_tau = cum[j + 1] - cum[j];
    let within = ((median - cum[j]) / cell_tau).clamp(0.0, 1.0);
    Some(StepDepth {
        tau,
        tau_centre: median,
        centre: front + (j as f32 + within) * h,
        cell_mid,
    })
}

/// A face located by [`face_between`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Where the summed extinction first reaches half the cell's, mm along the ray.
    pub at: f32,
    /// The view's optical depth from the bracket's near end to the last probe in front
    /// of the face: the trapezoid rule through the probes that fell below half, about 0
    /// for a sharp face and the outer half of a ramp for a soft one. The light taken at
    /// the face has already crossed that matter, so the step's lead counts it.
    pub depth: f32,
}

/// Where, between `lo` and `hi` (mm along `ray`), the summed extinction first reaches
/// half of `sigma` (per mm), with `sigma_lo` the extinction at `lo`: bisected until the
/// bracket holds less than [`ENTRY_TAU_TOLERANCE`] optical depths, at most
/// [`ENTRY_MAX_BISECTIONS`] times, and the bracket's far end returned, so that the point
/// holds matter (`hi` itself when `σ(hi) ≥ σ/2` is all that is known). For a linear
/// ramp of σ this is the equivalent sharp face.
pub fn face_between(
    scene: &PreparedScene,
    ray: &Ray,
    (lo, hi): (f32, f32),
    (sigma_lo, sigma): (f32, f32),
) -> Face {
    let (mut lo, mut hi, mut sigma_lo) = (lo, hi, sigma_lo);
    let mut depth = 0.0;
    for _ in 0..ENTRY_MAX_BISECTIONS {
        if (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let s = extinction_at(scene, ray.origin + mid * ray.dir);
        if s >= 0.5 * sigma {
            hi = mid;
        } else {
            depth += 0.5 * (sigma_lo + s) * (mid - lo);
            (lo, sigma_lo) = (mid, s);
        }
    }
    Face { at: hi, depth }
}

/// A step whose extinction is taken to change linearly between its end samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearStep {
    /// Optical depth of the step (the trapezoid rule).
    pub tau: f32,
    /// Optical depth from the front to where the step's emission is centred.
    pub tau_centre: f32,
    /// Where that is, mm from the step's front.
    pub centre: f32,
}

/// The [`LinearStep`] of a step of `length` mm whose ends have extinctions
/// `(σ_prev, σ)` (per mm, `σ > 0`): `τ = ½(σ_prev + σ)L` (second order in the step,
/// where the end sample alone, `σL`, puts every entry's matter half a step towards the
/// eye), centred at the [`emission_median`] for the light's `ratio`, placed on the
/// linear ramp `τ(u) = σ_prev·u + (σ − σ_prev)u²/(2L)`.
#[inline]
pub fn linear_step((a, b): (f32, f32), length: f32, ratio: f32) -> LinearStep {
    let tau = 0.5 * (a + b) * length;
    let tau_centre = emission_median(tau, ratio);
    let disc = (a * a + 2.0 * (b - a) * tau_centre / length).max(0.0);
    LinearStep {
        tau,
        tau_centre,
        centre: (2.0 * tau_centre / (a + disc.sqrt())).min(length),
    }
}

/// The optical depth (from a step's front) that halves the emission of a step of
/// optical depth `tau` whose light fades `ratio` times as fast as the view:
/// `−ln(½(1 + e^{−(1+r)τ}))/(1+r)`, `τ/2` for a thin step and `ln 2/(1+r)` for an
/// opaque one.
#[inline]
pub fn emission_median(tau: f32, ratio: f32) -> f32 {
    let a = 1.0 + ratio.max(0.0);
    -(0.5 * (1.0 + (-a * tau).exp())).ln() / a
}

/// What a step sends towards the eye, and what it leaves of the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadedStep {
    /// Radiance emitted towards the eye, before the view transmittance in front of it.
    pub emitted: Vec3,
    /// The step's optical depth along the view.
    pub tau: f32,
    /// The half-space ratio later steps fall back on (see [`in_step_rate`]).
    pub carry: f32,
}

/// Shades the step `span = [front, t]` (mm along `ray`) whose end samples have
/// extinctions `sigmas = (σ_prev, σ)`; `samples` hold the volumes at `t`. A step
/// integrated in cells ([`step_depth`]) is shaded at its emission centre, with the
/// volumes sampled there and its optical depth spread evenly over it; any other is a
/// [`linear_step`] lit at its emission centre and shaded with the volumes at `t`, or at
/// the centre when it is optically thick or leaves matter (`σ = 0` at `t`). Each volume's [`Source`] is weighted by
/// its extinction and integrated over the step with [`step_shares`]. `carry` is the
/// ratio [`in_step_rate`] falls back on; the one returned is the step's own half-space
/// ratio when the ray enters matter there (the previous sample thin), else `carry`.
pub fn shade_step(
    scene: &PreparedScene,
    method: Method,
    marched: &MarchRay,
    span: (f32, f32),
    sigmas: (f32, f32),
    carry: f32,
    samples: &mut Vec<Option<VolumeSample>>,
) -> ShadedStep {
    let ray = &marched.ray;
    let empty = ShadedStep {
        emitted: Vec3::ZERO,
        tau: 0.0,
        carry,
    };
    // A step that enters matter at a cut starts at the cut, with the matter behind it
    // (not a ramp from the empty side), and attenuates the light as the cut's
    // half-space does; deeper steps fall back on that.
    let face = cut_face(scene, marched, span, sigmas.0, samples);
    let (span, sigmas) = match face {
        Some((te, _)) => {
            let behind = extinction_at(scene, ray.origin + (te + CUT_PROBE_MM) * ray.dir);
            ((te, span.1), (behind, sigmas.1))
        }
        None => (span, sigmas),
    };
    let (front, t) = span;
    let length = t - front;
    let cut = face
        .filter(|_| method.shadows())
        .map(|(_, n)| half_space_ratio(n, ray.dir, scene.light_dir));
    let carry = cut.unwrap_or(carry);
    let hint = match cut {
        Some(c) => c,
        None => light_ratio(method, dominant(samples), ray.dir, scene.light_dir, carry),
    };
    let depth = step_depth(scene, ray, span, sigmas, hint);
    let (x, xl, sigma, tau, rtau) = match depth {
        Some(d) => {
            let xl = ray.origin + d.centre * ray.dir;
            let sigma = gather(scene, xl, samples);
            if sigma > 0.0 {
                (xl, xl, sigma, d.tau, d.tau_centre)
            } else {
                // The centre fell in front of the matter in its cell: its light is the
                // light at the matter's face, and the matter is shaded in the cell.
                let x = ray.origin + d.cell_mid * ray.dir;
                (x, xl, gather(scene, x, samples), d.tau, 0.0)
            }
        }
        None => {
            let r = linear_step(sigmas, length, hint);
            let xl = ray.origin + (front + r.centre) * ray.dir;
            let (mut x, mut sigma, mut rtau) = (ray.origin + t * ray.dir, sigmas.1, r.tau_centre);
            // An optically thick step emits near its front, and a step that leaves
            // matter holds it only there: shade it there.
            if r.tau > THICK_STEP_TAU || sigmas.1 <= 0.0 {
                let s = gather(scene, xl, samples);
                match s > 0.0 {
                    true => (x, sigma) = (xl, s),
                    false => (sigma, rtau) = (gather(scene, x, samples), 0.0),
                }
            }
            (x, xl, sigma, r.tau, rtau)
        }
    };
    if sigma <= 0.0 || tau <= 0.0 {
        return empty;
    }
    let sigma_step = tau / length;
    let light = method.light_sample(scene, xl, sigma);
    let dom = dominant(samples);
    let (rate, next_carry) = match (method.shadows(), dom) {
        (true, Some(d)) => {
            let ratio = surface_ratio(&d, ray.dir, scene.light_dir);
            let rate = match cut {
                Some(c) => sigma_step * c,
                None => in_step_rate(d.surfaceness, ratio, sigma_step, carry),
            };
            let entering = depth.is_some() && sigmas.0 * length <= THICK_STEP_TAU;
            let entered = ratio.filter(|_| entering && cut.is_none());
            (rate, entered.unwrap_or(carry))
        }
        _ => (0.0, carry),
    };
    // The light was taken `rtau` optical depths into the step: `rate/σ` times that is
    // how much more of it arrived at the step's front, as far as MAX_LEAD trusts it.
    let lead = (rate / sigma_step * rtau).min(MAX_LEAD);
    let shares = step_shares(sigma_step, rate, length, lead);
    let mut light = light;
    if method.shadows() && scene.ambient != Vec3::ZERO {
        let below = match face {
            Some((_, n)) => Some((n, 1.0)),
            None => dom.and_then(|d| outward_normal(&d).map(|n| (n, d.surfaceness))),
        };
        fade_ambient(&mut light, below, ray.dir, &shares, rtau);
    }
    let to_eye = -ray.dir;
    let mut emitted = Vec3::ZERO;
    for (i, vs) in samples.iter().enumerate() {
        let Some(vs) = vs else { continue };
        let s = method.source(scene, i, x, vs, to_eye, &light);
        emitted += emit(vs, &s, &shares);
    }
    ShadedStep {
        emitted: emitted * (sigma_step / sigma),
        tau,
        carry: next_carry,
    }
}

/// What every volume of one step shares: the step's total extinction `sigma` (per mm),
/// in-step `rate` (per mm) and `length` (mm), how many optical depths `lead` the light
/// was taken behind the front, and the two integrals all volumes use, computed once per
/// step: `∫e^{−σu}` (ambient) and `e^{lead}∫e^{−(σ+k)u}` (light).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepShares {
    /// Total extinction of the step, per mm.
    pub sigma: f32,
    /// In-step rate `k` of the light's attenuation, per mm.
    pub rate: f32,
    /// Step length, mm.
    pub length: f32,
    /// Optical depth to the light between the step's front and where its light was
    /// taken (`k·u*`).
    pub lead: f32,
    /// `∫₀ᴸ e^{−σu} du`, mm.
    pub ambient: f32,
    /// `e^{lead}∫₀ᴸ e^{−(σ+k)u} du`, mm (the ambient's when `k = 0`, as for Phong).
    pub light: f32,
}

/// The [`StepShares`] of a step.
#[inline]
pub fn step_shares(sigma: f32, rate: f32, length: f32, lead: f32) -> StepShares {
    let ambient = step_integral(sigma, length);
    let light = match rate == 0.0 {
        true => ambient,
        false => lead.exp() * step_integral(sigma + rate, length),
    };
    StepShares {
        sigma,
        rate,
        length,
        lead,
        ambient,
        light,
    }
}

/// What volume sample `vs` with source `s` emits over the step of `shares`:
/// `σᵢ·(light·e^{lead}∫e^{−(σ+k)u} + ms·e^{κ·lead}∫e^{−(σ+κk)u} + ambient·∫e^{−σu})`;
/// the per-channel
/// multiple-scattering integrals only where there is multiply scattered light (L2).
#[inline]
pub fn emit(vs: &VolumeSample, s: &Source, shares: &StepShares) -> Vec3 {
    let mut e = s.light * shares.light;
    if s.ms != Vec3::ZERO {
        let share = |kappa: f32| {
            (kappa * shares.lead).exp()
                * step_integral(shares.sigma + kappa * shares.rate, shares.length)
        };
        e += s.ms * Vec3::new(share(s.ms_rate.x), share(s.ms_rate.y), share(s.ms_rate.z));
    }
    vs.material.sigma * (e + s.ambient * shares.ambient)
}

/// Fades the environment's transmittance along each of [`AO_DIRECTIONS`], taken
/// `rtau` optical depths into the step of `shares`, over the step as the half-space
/// below a face with outward unit normal `n` would, seen along `dir`: matter `u` mm into
/// the step lies `u·(−d·n)` deep and sees the environment along `d_k` through
/// `u·(−d·n)/(d_k·n)` mm of matter, so that direction fades at the rate
/// `w·σ·(−d·n)/(d_k·n)` ([`half_space_ratio`], weighted by `w`: the surfaceness, 1 at a
/// cut), with the lead `e^{λ_k}` back to the step's front as for the light. Each
/// transmittance is scaled by that direction's in-step integral over the step's
/// unfaded one, which [`emit`] applies. `below = None` (no surface): unfaded.
#[inline]
pub fn fade_ambient(
    light: &mut LightSample,
    below: Option<(Vec3, f32)>,
    dir: Vec3,
    shares: &StepShares,
    rtau: f32,
) {
    let Some((n, w)) = below else { return };
    let per_unfaded = 1.0 / shares.ambient;
    for (t, d) in light.ambient.iter_mut().zip(AO_DIRECTIONS) {
        let r = w * half_space_ratio(n, dir, Vec3::from(d));
        if r > 0.0 && *t > 0.0 {
            let lead = (r * rtau).min(MAX_LEAD);
            let faded = step_integral(shares.sigma * (1.0 + r), shares.length);
            *t *= lead.exp() * faded * per_unfaded;
        }
    }
}

/// The outward unit normal `−∇s/|∇s|` of sample `vs`, `None` without a usable gradient.
#[inline]
pub fn outward_normal(vs: &VolumeSample) -> Option<Vec3> {
    let len = vs.gradient.length();
    (len > GRADIENT_EPS).then(|| -vs.gradient / len)
}

/// The volume sample with the largest extinction (the one whose surface shapes the
/// step's light), if any.
#[inline]
pub fn dominant(samples: &[Option<VolumeSample>]) -> Option<VolumeSample> {
    samples.iter().flatten().copied().reduce(|a, b| {
        if b.material.sigma > a.material.sigma {
            b
        } else {
            a
        }
    })
}

/// How many times as fast as the view's the light's optical depth grows at the
/// `dominant` sample ([`in_step_rate`] per unit extinction; `carry` without one, 0 for a
/// method without shadows): where a step's emission is centred depends on it.
#[inline]
pub fn light_ratio(
    method: Method,
    dominant: Option<VolumeSample>,
    dir: Vec3,
    to_light: Vec3,
    carry: f32,
) -> f32 {
    match (method.shadows(), dominant) {
        (false, _) => 0.0,
        (true, None) => carry.max(0.0),
        (true, Some(d)) => {
            in_step_rate(d.surfaceness, surface_ratio(&d, dir, to_light), 1.0, carry)
        }
    }
}

/// The half-space ratio of a surface sample `vs` seen along `dir` and lit from
/// `to_light`: with outward normal `n = −∇s/|∇s|`, a point `u` mm into the matter lies
/// `u·(−d·n)` deep and sees the light through `u·(−d·n)/(l·n)` mm of it, so the ratio is
/// `(−d·n)/max(l·n, GRAZING_COSINE)`, at most [`MAX_RATE_RATIO`], 0 where the ray does
/// not go deeper. `None` without a usable gradient.
#[inline]
pub fn surface_ratio(vs: &VolumeSample, dir: Vec3, to_light: Vec3) -> Option<f32> {
    outward_normal(vs).map(|n| half_space_ratio(n, dir, to_light))
}

/// The half-space ratio below a face with outward unit normal `n`, seen along `dir` and
/// lit from `to_light` (see [`surface_ratio`]).
#[inline]
pub fn half_space_ratio(n: Vec3, dir: Vec3, to_light: Vec3) -> f32 {
    let into = -dir.dot(n);
    let lit = n.dot(to_light);
    match into <= 0.0 || lit <= 0.0 {
        true => 0.0,
        false => (into / lit.max(GRAZING_COSINE)).min(MAX_RATE_RATIO),
    }
}

/// How fast (per mm along the view ray) the optical depth to the light grows inside a
/// step of extinction `sigma`: `σ·(m·r + (1 − m)·r_fallback)`, with `ratio` the
/// [`surface_ratio`] of the dominant volume's sample (surfaceness `m`; the fallback
/// where it has none) and `fallback` the ratio of the last surface the ray entered, or
/// `−d·l` before any (the matter taken to lie towards the light). Never negative: light
/// that would grow along the step is held constant.
#[inline]
pub fn in_step_rate(surfaceness: f32, ratio: Option<f32>, sigma: f32, fallback: f32) -> f32 {
    let m = surfaceness;
    let r = ratio.unwrap_or(fallback);
    (sigma * (m * r + (1.0 - m) * fallback)).max(0.0)
}

/// Front-to-back compositing of one step of optical depth `tau` that emits `emitted`
/// towards the eye: exact for any step length.
#[inline]
pub fn composite(acc: &mut Accum, tau: f32, emitted: Vec3) {
    if tau <= 0.0 {
        return;
    }
    acc.radiance += acc.transmittance * emitted;
    acc.transmittance *= (-tau).exp();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composite_is_step_invariant_in_homogeneous_matter() {
        // 10 mm of σ = 0.3/mm with constant source: one step or 100 give the same answer.
        let run = |n: u32| {
            let mut acc = Accum {
                radiance: Vec3::ZERO,
                transmittance: 1.0,
            };
            let len = 10.0 / n as f32;
            for _ in 0..n {
                let emitted = 0.3 * Vec3::splat(2.0) * step_integral(0.3, len);
                composite(&mut acc, 0.3 * len, emitted);
            }
            (acc.radiance.x, acc.transmittance)
        };
        let (a, b) = (run(1), run(100));
        assert!(
            (a.0 - b.0).abs() < 1e-5 && (a.1 - b.1).abs() < 1e-5,
            "{a:?} {b:?}"
        );
        assert!((a.1 - (-3.0f32).exp()).abs() < 1e-6);
    }

    #[test]
    fn in_step_rate_follows_the_half_space() {
        let mut vs = VolumeSample {
            material: crate::transfer::Material {
                albedo: [1.0; 3],
                sigma: 9.0,
                scatter: 0.0,
            },
            // ∇s along −z: the outward normal is +z.
            gradient: Vec3::new(0.0, 0.0, -1.0),
            surfaceness: 1.0,
        };
        let d = Vec3::new(0.6, 0.0, -0.8);
        let l = Vec3::new(0.0, 0.6, 0.8);
        let iso = -d.dot(l);
        let ratio = surface_ratio(&vs, d, l);
        assert!((in_step_rate(vs.surfaceness, ratio, 9.0, iso) - 9.0 * 0.8 / 0.8).abs() < 1e-5);
        vs.surfaceness = 0.0;
        assert!((in_step_rate(vs.surfaceness, ratio, 9.0, iso) - 9.0 * 0.64).abs() < 1e-5);
        // Light that would grow along the step is held.
        assert_eq!(in_step_rate(0.0, None, 9.0, -0.5), 0.0);
    }
}
