//! The front-to-back ray march shared by every interactive method (Phong, L1, L2, …):
//! sample placement, the step's front, the in-step light attenuation and compositing.
//! What a method adds — its light at the step's front and its source terms — lives in
//! the method's own module ([`crate::phong`], [`crate::l1`], [`crate::l2_paper`],
//! [`crate::l2`]). Twin of `shaders/common/march.wgsl`.
//!
//! A sample at `t` stands for the step `[t − Δ, t]` behind it (the first one for
//! `[t_enter, t]`), with the sample's extinction and material. Where that step is
//! optically thick and the previous sample thin, the step starts at the dense entry
//! instead, found by bisection ([`step_front`]). The light is taken at the step's front
//! and attenuated inside the step analytically ([`in_step_rate`]), so that a point
//! sample of dense matter does not stand for the light at a random depth in it.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::Ray;
use crate::image::Image;
use crate::math::step_integral;
use crate::prepared::PreparedScene;
use crate::rng::pixel_jitter;
use crate::sample::{GRADIENT_EPS, VolumeSample, regradient, sample_volume};
use crate::shading::{facing_normal, phase_split, shade_response};
use crate::traversal::{empty_skip, extinction_at, next_sample, union_interval};

pub use crate::method::Method;

/// A step is thick, and its dense entry is looked for, above this optical depth.
pub const THICK_STEP_TAU: f32 = 0.1;

/// The entry bisection stops once its bracket holds less than this optical depth.
pub const ENTRY_TAU_TOLERANCE: f32 = 0.02;

/// Most bisection steps when locating a dense entry (a bracket of Δ/4096).
pub const ENTRY_MAX_BISECTIONS: u32 = 12;

/// Light cosines below this count as grazing in [`in_step_rate`].
pub const GRAZING_COSINE: f32 = 0.05;

/// Most rate of light attenuation inside a step, in units of the step's extinction.
pub const MAX_RATE_RATIO: f32 = 20.0;

/// What a method's light model gives at a step's front.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Transmittance to the directional light (1 without shadows).
    pub transmittance: f32,
    /// Optical depth to the light (0 without shadows; at least the stop value where the
    /// shadow ray stopped early).
    pub optical_depth: f32,
    /// Fraction of the uniform environment that arrives (1 for an unshadowed ambient).
    pub occlusion: f32,
}

impl LightSample {
    /// Light that arrives unattenuated from the light and the environment.
    pub const UNSHADOWED: LightSample = LightSample {
        transmittance: 1.0,
        optical_depth: 0.0,
        occlusion: 1.0,
    };
}

/// One volume's source radiance at a sample, per unit of its extinction, split by how
/// each part fades inside the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Source {
    /// Light from the directional light at the step's front (fades at the in-step rate).
    pub light: Vec3,
    /// Multiply scattered light at the front (fades at `ms_rate` × the in-step rate).
    pub ms: Vec3,
    /// Its rate, relative to the direct light's.
    pub ms_rate: Vec3,
    /// Light from the environment (does not fade inside the step).
    pub ambient: Vec3,
}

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
    let mut img = Image::new(width, height);
    let done = AtomicU32::new(0);
    img.pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let ray = scene.camera.ray(x as u32, y as u32, width, height);
                let jitter = pixel_jitter(scene.settings.seed, x as u32, y as u32);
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
        if sigma > 0.0 {
            let front_min = (t - step).max(t0);
            let front = step_front(scene, ray, front_min, t, sigma, sigma_prev);
            let emitted;
            (emitted, carry) = shade_step(
                scene,
                method,
                ray,
                front,
                front > front_min,
                t,
                sigma,
                carry,
                &mut samples,
            );
            composite(&mut acc, sigma, emitted, t - front);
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

/// Where the step ending at sample `t` (extinction `sigma`) starts: `front_min`
/// (`t − Δ`, or the ray's entry), unless the step is optically thick
/// (`σ·(t − front_min) >` [`THICK_STEP_TAU`]) and the previous sample thin
/// (`sigma_prev < σ/2`). Then the dense entry — where the summed extinction first
/// reaches `σ/2` — is bisected to within [`ENTRY_TAU_TOLERANCE`] of optical depth.
pub fn step_front(
    scene: &PreparedScene,
    ray: &Ray,
    front_min: f32,
    t: f32,
    sigma: f32,
    sigma_prev: f32,
) -> f32 {
    if sigma * (t - front_min) <= THICK_STEP_TAU || sigma_prev >= 0.5 * sigma {
        return front_min;
    }
    let (mut lo, mut hi) = (front_min, t);
    for _ in 0..ENTRY_MAX_BISECTIONS {
        if (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if extinction_at(scene, ray.origin + mid * ray.dir) >= 0.5 * sigma {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The radiance emitted towards the eye by the step `[front, t]` (mm along `ray`) of
/// total extinction `sigma`, before the view transmittance in front of it: each
/// volume's [`Source`] weighted by its extinction and integrated over the step with
/// [`step_integral`]. A moved front (a dense entry) is shaded with the gradients there.
/// `carry` is the ratio [`in_step_rate`] falls back on; the one returned with the
/// radiance is the entry's own half-space ratio after a dense entry, else `carry`.
#[allow(clippy::too_many_arguments)]
pub fn shade_step(
    scene: &PreparedScene,
    method: Method,
    ray: &Ray,
    front: f32,
    moved: bool,
    t: f32,
    sigma: f32,
    carry: f32,
    samples: &mut [Option<VolumeSample>],
) -> (Vec3, f32) {
    let xf = ray.origin + front * ray.dir;
    let x = ray.origin + t * ray.dir;
    let to_eye = -ray.dir;
    let st = &scene.settings;
    let mut dominant: Option<VolumeSample> = None;
    for (vol, vs) in scene.volumes.iter().zip(samples.iter_mut()) {
        let Some(vs) = vs else { continue };
        if moved {
            regradient(vol, xf, st.surface_gradient, vs);
        }
        if dominant.is_none_or(|d| vs.material.sigma > d.material.sigma) {
            dominant = Some(*vs);
        }
    }
    let length = t - front;
    let light = light_sample(scene, method, xf, sigma);
    let (rate, carry) = match (method.shadows(), dominant) {
        (true, Some(d)) => {
            let ratio = surface_ratio(&d, ray.dir, scene.light_dir);
            let rate = in_step_rate(d.surfaceness, ratio, sigma, carry);
            (rate, ratio.filter(|_| moved).unwrap_or(carry))
        }
        _ => (0.0, carry),
    };
    let shares = step_shares(sigma, rate, length);
    let mut emitted = Vec3::ZERO;
    for (i, vs) in samples.iter().enumerate() {
        let Some(vs) = vs else { continue };
        let s = source(scene, method, i, x, vs, to_eye, &light);
        emitted += emit(vs, &s, &shares);
    }
    (emitted, carry)
}

/// What every volume of one step shares: the step's total extinction `sigma` (per mm),
/// in-step `rate` (per mm) and `length` (mm), and the two integrals all volumes use,
/// computed once per step: `∫e^{−σu}` (ambient) and `∫e^{−(σ+k)u}` (light).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepShares {
    /// Total extinction of the step, per mm.
    pub sigma: f32,
    /// In-step rate `k` of the light's attenuation, per mm.
    pub rate: f32,
    /// Step length, mm.
    pub length: f32,
    /// `∫₀ᴸ e^{−σu} du`, mm.
    pub ambient: f32,
    /// `∫₀ᴸ e^{−(σ+k)u} du`, mm (the ambient's when `k = 0`, as for Phong).
    pub light: f32,
}

/// The [`StepShares`] of a step.
#[inline]
pub fn step_shares(sigma: f32, rate: f32, length: f32) -> StepShares {
    let ambient = step_integral(sigma, length);
    let light = match rate == 0.0 {
        true => ambient,
        false => step_integral(sigma + rate, length),
    };
    StepShares {
        sigma,
        rate,
        length,
        ambient,
        light,
    }
}

/// What volume sample `vs` with source `s` emits over the step of `shares`:
/// `σᵢ·(light·∫e^{−(σ+k)u} + ms·∫e^{−(σ+κk)u} + ambient·∫e^{−σu})`; the per-channel
/// multiple-scattering integrals only where there is multiply scattered light (L2).
#[inline]
pub fn emit(vs: &VolumeSample, s: &Source, shares: &StepShares) -> Vec3 {
    let mut e = s.light * shares.light;
    if s.ms != Vec3::ZERO {
        let share = |kappa: f32| step_integral(shares.sigma + kappa * shares.rate, shares.length);
        e += s.ms * Vec3::new(share(s.ms_rate.x), share(s.ms_rate.y), share(s.ms_rate.z));
    }
    vs.material.sigma * (e + s.ambient * shares.ambient)
}

/// The method's light at world point `x` (a step's front) with extinction `sigma` there.
#[inline]
pub fn light_sample(scene: &PreparedScene, method: Method, x: Vec3, sigma: f32) -> LightSample {
    match method {
        Method::Phong => crate::phong::light_sample(scene, x, sigma),
        Method::L1 => crate::l1::light_sample(scene, x, sigma),
        Method::L2Paper => crate::l2_paper::light_sample(scene, x, sigma),
        Method::L2 => crate::l2::light_sample(scene, x, sigma),
    }
}

/// The method's [`Source`] for volume `index`'s sample `vs` at world point `x`.
#[inline]
pub fn source(
    scene: &PreparedScene,
    method: Method,
    index: usize,
    x: Vec3,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    match method {
        Method::Phong => crate::phong::source(scene, index, x, vs, to_eye, light),
        Method::L1 => crate::l1::source(scene, index, x, vs, to_eye, light),
        Method::L2Paper => crate::l2_paper::source(scene, index, x, vs, to_eye, light),
        Method::L2 => crate::l2::source(scene, index, x, vs, to_eye, light),
    }
}

/// The half-space ratio of a surface sample `vs` seen along `dir` and lit from
/// `to_light`: with outward normal `n = −∇s/|∇s|`, a point `u` mm into the matter lies
/// `u·(−d·n)` deep and sees the light through `u·(−d·n)/(l·n)` mm of it, so the ratio is
/// `(−d·n)/max(l·n, GRAZING_COSINE)`, at most [`MAX_RATE_RATIO`]; 0 where the ray does
/// not go deeper, and 0 where the light comes from behind the surface (`l·n ≤ 0`): there
/// the matter is lit through, not a half-space, and its light is held over the step
/// rather than taken to fade at the grazing cap. `None` without a usable gradient.
#[inline]
pub fn surface_ratio(vs: &VolumeSample, dir: Vec3, to_light: Vec3) -> Option<f32> {
    let len = vs.gradient.length();
    if len <= GRADIENT_EPS {
        return None;
    }
    let n = -vs.gradient / len;
    let into = -dir.dot(n);
    let lit = n.dot(to_light);
    Some(match into <= 0.0 || lit <= 0.0 {
        true => 0.0,
        false => (into / lit.max(GRAZING_COSINE)).min(MAX_RATE_RATIO),
    })
}

/// How fast (per mm along the view ray) the optical depth to the light grows inside a
/// step of extinction `sigma`: `σ·(m·r + (1 − m)·r_fallback)`, with `ratio` the
/// [`surface_ratio`] of the dominant volume's sample (surfaceness `m`; the fallback
/// where it has none) and `fallback` the ratio of the last surface the ray entered, or
/// `−d·l` before any (the matter taken to lie towards the light). Never negative: light
/// that would grow along the step is held constant, so `T_l` never exceeds its value at
/// the front.
#[inline]
pub fn in_step_rate(surfaceness: f32, ratio: Option<f32>, sigma: f32, fallback: f32) -> f32 {
    let m = surfaceness;
    let r = ratio.unwrap_or(fallback);
    (sigma * (m * r + (1.0 - m) * fallback)).max(0.0)
}

/// The local source every method starts from, per unit extinction:
/// `a ⊙ E·T_l·R` towards the light and `a ⊙ L_amb·occlusion` from the environment, where
/// `R` is [`shade_response`] (BRDF weighted by `P = m(1−β)`, HG by `1−P`).
#[inline]
pub fn shade_sample(
    scene: &PreparedScene,
    vs: &VolumeSample,
    to_eye: Vec3,
    light: &LightSample,
) -> Source {
    let st = &scene.settings;
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(
        n,
        to_eye,
        scene.light_dir,
        p,
        st.hg_g,
        st.specular,
        st.shininess,
    );
    let a = Vec3::from(vs.material.albedo);
    Source {
        light: a * scene.irradiance * (light.transmittance * r),
        ambient: a * scene.ambient * light.occlusion,
        ..Source::default()
    }
}

/// Front-to-back compositing of one step of length `length` (mm) with total extinction
/// `sigma` (per mm) that emits `emitted` towards the eye: exact for any step length.
#[inline]
pub fn composite(acc: &mut Accum, sigma: f32, emitted: Vec3, length: f32) {
    if sigma <= 0.0 {
        return;
    }
    acc.radiance += acc.transmittance * emitted;
    acc.transmittance *= (-sigma * length).exp();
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
                composite(&mut acc, 0.3, emitted, len);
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
