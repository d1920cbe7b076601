//! The Monte Carlo ground truth: a volumetric path tracer on the same scene model.
//!
//! Free flights by delta tracking through the summed extinction of all volumes, with a
//! piecewise-constant majorant taken from the volumes' majorant grids; at each real
//! collision a volume is picked by its share of the extinction, the path's throughput
//! takes its albedo, next-event estimation adds the directional light through a
//! ratio-tracked transmittance, and the path bounces by the BRDF (probability
//! `P = m(1−β)`) or by Henyey–Greenstein (probability `1 − P`). The ambient radiance
//! is the environment: a path that leaves every box after at least one bounce collects
//! it. `max_depth = 1` is single scattering with shadows, the limit L1 converges to.

use std::f32::consts::PI;
use std::sync::atomic::{AtomicU32, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::Ray;
use crate::image::Image;
use crate::math::orthonormal_basis;
use crate::phase::hg_sample;
use crate::prepared::PreparedScene;
use crate::rng::{Rng, path_stream};
use crate::sample::sample_volume;
use crate::shading::{facing_normal, phase_split, shade_response};
use crate::traversal::{last_exit, majorant_at, segment_length, union_interval, volume_extinction};

/// Paths longer than this continue only by Russian roulette.
pub const ROULETTE_DEPTH: u32 = 16;

/// Sampling controls of the path tracer.
#[derive(Clone, Copy, Debug)]
pub struct PathSettings {
    /// Paths per pixel.
    pub spp: u32,
    /// Scattering events per path; 0 = unlimited (Russian roulette after
    /// [`ROULETTE_DEPTH`]), 1 = single scattering.
    pub max_depth: u32,
}

/// The estimate and its own noise.
#[derive(Clone, Debug)]
pub struct PathImage {
    /// Mean radiance per pixel; alpha is the fraction of primary paths that collided.
    pub mean: Image,
    /// Standard error of the mean, per channel (rgb and alpha).
    pub std_err: Image,
}

impl PathImage {
    /// The estimate's own noise relative to its signal: `rms(standard error) /
    /// rms(mean)` over the rgb of pixels with alpha > 0 (0 when none has signal).
    pub fn relative_noise(&self) -> f64 {
        let (mut e2, mut m2) = (0.0f64, 0.0f64);
        for (m, e) in self.mean.pixels.iter().zip(&self.std_err.pixels) {
            if m[3] > 0.0 {
                for c in 0..3 {
                    e2 += (e[c] as f64).powi(2);
                    m2 += (m[c] as f64).powi(2);
                }
            }
        }
        if m2 > 0.0 { (e2 / m2).sqrt() } else { 0.0 }
    }
}

/// Renders `scene` by path tracing, rows in parallel; deterministic for a seed.
pub fn render_path(
    scene: &PreparedScene,
    ps: PathSettings,
    width: u32,
    height: u32,
    progress: &(dyn Fn(u32) + Sync),
) -> PathImage {
    let mut mean = Image::new(width, height);
    let mut std_err = Image::new(width, height);
    let done = AtomicU32::new(0);
    mean.pixels
        .par_chunks_mut(width as usize)
        .zip(std_err.pixels.par_chunks_mut(width as usize))
        .enumerate()
        .for_each(|(y, (row, err_row))| {
            for x in 0..width as usize {
                let ray = scene.camera.ray(x as u32, y as u32, width, height);
                let pixel = y as u32 * width + x as u32;
                let (m, e) = pixel_estimate(scene, &ray, ps, pixel);
                row[x] = m;
                err_row[x] = e;
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        });
    PathImage { mean, std_err }
}

/// Mean and standard error over `ps.spp` paths through one pixel.
fn pixel_estimate(
    scene: &PreparedScene,
    ray: &Ray,
    ps: PathSettings,
    pixel: u32,
) -> ([f32; 4], [f32; 4]) {
    let mut sum = [0.0f64; 4];
    let mut sum2 = [0.0f64; 4];
    for s in 0..ps.spp {
        let mut rng = path_stream(scene.settings.seed, pixel, s);
        let (l, hit) = trace_path(scene, ray, ps.max_depth, &mut rng);
        let v = [l.x, l.y, l.z, if hit { 1.0 } else { 0.0 }];
        for c in 0..4 {
            sum[c] += v[c] as f64;
            sum2[c] += (v[c] as f64).powi(2);
        }
    }
    mean_and_error(sum, sum2, ps.spp)
}

/// The mean and its standard error per channel (rgb and alpha) of `n` samples with sums
/// `sum` and sums of squares `sum2` (unbiased variance; no error from one sample).
pub fn mean_and_error(sum: [f64; 4], sum2: [f64; 4], n: u32) -> ([f32; 4], [f32; 4]) {
    let n = n.max(1) as f64;
    let mut m = [0.0f32; 4];
    let mut e = [0.0f32; 4];
    for c in 0..4 {
        let mu = sum[c] / n;
        let var = if n > 1.0 {
            ((sum2[c] - n * mu * mu) / (n - 1.0)).max(0.0)
        } else {
            0.0
        };
        m[c] = mu as f32;
        e[c] = (var / n).sqrt() as f32;
    }
    (m, e)
}

/// One path from the camera: its radiance and whether the primary ray collided.
pub fn trace_path(
    scene: &PreparedScene,
    primary: &Ray,
    max_depth: u32,
    rng: &mut Rng,
) -> (Vec3, bool) {
    let st = &scene.settings;
    let mut ray = *primary;
    let mut throughput = Vec3::ONE;
    let mut radiance = Vec3::ZERO;
    let mut depth = 0u32;
    loop {
        let Some(t) = free_flight(scene, &ray, rng) else {
            if depth > 0 {
                radiance += throughput * scene.ambient;
            }
            return (radiance, depth > 0);
        };
        let x = ray.origin + t * ray.dir;
        let Some(i) = pick_volume(scene, x, rng) else {
            // Extinction vanished between tracking and picking (rounding): pass through.
            ray.origin = x;
            continue;
        };
        let Some(vs) = sample_volume(&scene.volumes[i], x, st.surface_gradient) else {
            ray.origin = x;
            continue;
        };
        depth += 1;
        throughput *= Vec3::from(vs.material.albedo);
        let to_eye = -ray.dir;
        let n = facing_normal(vs.gradient, to_eye);
        let p_surface = if n == Vec3::ZERO {
            0.0
        } else {
            phase_split(vs.surfaceness, vs.material.scatter)
        };
        // Next-event estimation: the directional light through every volume.
        let t_light = ratio_tracking(scene, x, scene.light_dir, rng);
        if t_light > 0.0 {
            let f = shade_response(
                n,
                to_eye,
                scene.light_dir,
                p_surface,
                st.hg_g,
                st.specular,
                st.shininess,
            );
            radiance += throughput * scene.irradiance * (t_light * f);
        }
        let (dir, weight) = bounce(
            ray.dir,
            n,
            p_surface,
            st.hg_g,
            st.specular,
            st.shininess,
            rng,
        );
        throughput *= weight;
        ray = Ray { origin: x, dir };
        if max_depth > 0 && depth >= max_depth {
            // The last bounce only looks for the environment.
            let t_env = ratio_tracking(scene, x, dir, rng);
            radiance += throughput * scene.ambient * t_env;
            return (radiance, true);
        }
        if depth >= ROULETTE_DEPTH {
            let q = throughput.max_element().min(0.95);
            if q <= 0.0 || rng.next_f32() >= q {
                return (radiance, true);
            }
            throughput /= q;
        }
        if throughput == Vec3::ZERO {
            return (radiance, true);
        }
    }
}

/// A new direction after a collision and the throughput weight `f·cos/pdf`: with
/// probability `p_surface` a cosine-sampled reflection about `n` (weight
/// `(1−k_s) + k_s (q+8)/8 · max(n·h,0)^q`, the BRDF times π), else an HG sample about the
/// incoming direction `dir` (weight 1).
fn bounce(
    dir: Vec3,
    n: Vec3,
    p_surface: f32,
    g: f32,
    ks: f32,
    q: f32,
    rng: &mut Rng,
) -> (Vec3, f32) {
    let u = rng.next_f32();
    let (u1, u2) = (rng.next_f32(), rng.next_f32());
    if u < p_surface {
        let r = u1.sqrt();
        let phi = 2.0 * PI * u2;
        let (t, b) = orthonormal_basis(n);
        let wi =
            (r * phi.cos() * t + r * phi.sin() * b + (1.0 - u1).max(0.0).sqrt() * n).normalize();
        let h = (wi - dir).normalize_or_zero();
        let nh = n.dot(h).max(0.0);
        (wi, (1.0 - ks) + ks * (q + 8.0) / 8.0 * nh.powf(q))
    } else {
        (hg_sample(dir, g, u1, u2), 1.0)
    }
}

/// Picks the volume responsible for a collision at `x` with probability `σᵢ/σ`.
fn pick_volume(scene: &PreparedScene, x: Vec3, rng: &mut Rng) -> Option<usize> {
    let sigmas: Vec<f32> = scene
        .volumes
        .iter()
        .map(|v| volume_extinction(v, x))
        .collect();
    let total: f32 = sigmas.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.next_f32() * total;
    for (i, s) in sigmas.iter().enumerate() {
        if u < *s {
            return Some(i);
        }
        u -= s;
    }
    sigmas.iter().rposition(|s| *s > 0.0)
}

/// Delta tracking along `ray` through the volumes: the distance to the first real
/// collision, or `None` when the ray leaves every box.
fn free_flight(scene: &PreparedScene, ray: &Ray, rng: &mut Rng) -> Option<f32> {
    let (t0, t1) = union_interval(scene, ray)?;
    let seg = segment_length(scene);
    let mut t = t0;
    while t < t1 {
        let end = (t + seg).min(t1);
        let mu = majorant_at(scene, ray.origin + 0.5 * (t + end) * ray.dir);
        if mu > 0.0 {
            loop {
                t -= (1.0 - rng.next_f32()).ln() / mu;
                if t >= end {
                    break;
                }
                let sigma: f32 = scene
                    .volumes
                    .iter()
                    .map(|v| volume_extinction(v, ray.origin + t * ray.dir))
                    .sum();
                if rng.next_f32() * mu < sigma {
                    return Some(t);
                }
            }
        }
        t = end;
    }
    None
}

/// Ratio-tracked transmittance from `x` along unit `dir` to the last box exit, an
/// unbiased estimate; Russian roulette once it is small.
fn ratio_tracking(scene: &PreparedScene, x: Vec3, dir: Vec3, rng: &mut Rng) -> f32 {
    let ray = Ray { origin: x, dir };
    let t1 = last_exit(scene, &ray);
    let seg = segment_length(scene);
    let mut tr = 1.0f32;
    let mut t = 0.0;
    while t < t1 {
        let end = (t + seg).min(t1);
        let mu = majorant_at(scene, x + 0.5 * (t + end) * dir);
        if mu > 0.0 {
            let mut s = t;
            loop {
                s -= (1.0 - rng.next_f32()).ln() / mu;
                if s >= end {
                    break;
                }
                let sigma: f32 = scene
                    .volumes
                    .iter()
                    .map(|v| volume_extinction(v, x + s * dir))
                    .sum();
                tr *= (1.0 - sigma / mu).max(0.0);
                if tr < 0.05 {
                    if rng.next_f32() < 0.5 {
                        return 0.0;
                    }
                    tr *= 2.0;
                }
            }
        }
        t = end;
    }
    tr
}
