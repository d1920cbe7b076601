//! The interactive models — Phong, L1 and L2 — as one front-to-back ray march over all
//! volumes. Each function here has a same-named twin in `shaders/` (see
//! `docs/method.md`); keep the two in step.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::Ray;
use crate::gradient::{gradient_world, surfaceness};
use crate::image::Image;
use crate::majorant::majorant_lookup;
use crate::phase::hg_phase;
use crate::prepared::{PreparedScene, PreparedVolume};
use crate::rng::pixel_jitter;
use crate::shading::{facing_normal, phase_split, shade_response};
use crate::transfer::{Material, classify};
use crate::traversal::{empty_skip, extinction_at, last_exit, next_sample, union_interval};
use crate::volume::inside_box;

/// The paper's largest number of scatter samples per sample point.
pub const MAX_SCATTER_SAMPLES: u32 = 15;

/// Below this world gradient magnitude (per mm) a gradient has no usable direction.
pub const GRADIENT_EPS: f32 = 1e-6;

/// Which interactive model shades the samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Local shading, no shadows: the light arrives unattenuated everywhere.
    Phong,
    /// Phong's source term lit through a shadow ray to the light.
    L1,
    /// L1 plus the gradient-guided scatter approximation.
    L2,
}

impl Method {
    /// All interactive methods, cheapest first.
    pub const ALL: [Method; 3] = [Method::Phong, Method::L1, Method::L2];

    /// The name used on the command line and in output (`phong`, `l1`, `l2`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Phong => "phong",
            Method::L1 => "l1",
            Method::L2 => "l2",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }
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
    let step = scene.settings.step_mm;
    let to_eye = -ray.dir;
    let mut radiance = Vec3::ZERO;
    let mut transmittance = 1.0f32;
    let mut k = 0u32;
    loop {
        let t = t0 + (k as f32 + jitter) * step;
        if t > t1 || transmittance < scene.settings.early_termination {
            break;
        }
        let x = ray.origin + t * ray.dir;
        let (sigma, source) = sample_point(scene, method, x, to_eye);
        composite(&mut radiance, &mut transmittance, sigma, source, step);
        // Only an empty sample asks how far the emptiness reaches, so samples with
        // matter pay nothing for the skipping.
        k = match sigma == 0.0 && scene.settings.empty_space_skipping {
            true => next_sample(k, t0, t + empty_skip(scene, x, ray.dir), t1, jitter, step),
            false => k + 1,
        };
    }
    [radiance.x, radiance.y, radiance.z, 1.0 - transmittance]
}

/// Front-to-back compositing of one step of length `step` (mm) with total extinction
/// `sigma` (per mm) and extinction-weighted source `source = Σσᵢ Sᵢ`: the step's opacity
/// `1 − exp(−σΔ)` is exact for any step length (opacity correction).
#[inline]
pub fn composite(
    radiance: &mut Vec3,
    transmittance: &mut f32,
    sigma: f32,
    source: Vec3,
    step: f32,
) {
    if sigma <= 0.0 {
        return;
    }
    let alpha = 1.0 - (-sigma * step).exp();
    *radiance += *transmittance * alpha * source / sigma;
    *transmittance *= 1.0 - alpha;
}

/// Everything one volume contributes at one sample point.
#[derive(Clone, Copy, Debug)]
pub struct VolumeSample {
    /// Albedo, extinction and scatter fraction from the transfer function.
    pub material: Material,
    /// World gradient of `s`, per mm.
    pub gradient: Vec3,
    /// Surfaceness `m` from the gradient magnitude.
    pub surfaceness: f32,
}

/// Samples volume `vol` at world point `x`: `None` outside its box, in an empty brick,
/// or where its extinction is zero (nothing to shade).
#[inline]
pub fn sample_volume(vol: &PreparedVolume, x: Vec3, surface_gradient: f32) -> Option<VolumeSample> {
    let p = vol.to_index(x);
    if !inside_box(vol.data.dims, p) || majorant_lookup(vol, p) == 0.0 {
        return None;
    }
    let material = classify(&vol.lut, vol.sample_s(p), vol.density);
    if material.sigma <= 0.0 {
        return None;
    }
    let gradient = gradient_world(vol, p);
    Some(VolumeSample {
        material,
        gradient,
        surfaceness: surfaceness(gradient.length(), surface_gradient),
    })
}

/// Total extinction and the extinction-weighted source `Σσᵢ Sᵢ` at world point `x`
/// seen from direction `to_eye`. The shadow ray is cast once per point and only when
/// some volume has matter there.
pub fn sample_point(scene: &PreparedScene, method: Method, x: Vec3, to_eye: Vec3) -> (f32, Vec3) {
    let st = &scene.settings;
    let mut sigma = 0.0;
    let mut source = Vec3::ZERO;
    let mut cached_light = None;
    for (i, vol) in scene.volumes.iter().enumerate() {
        let Some(vs) = sample_volume(vol, x, st.surface_gradient) else {
            continue;
        };
        let t_light = light_at(scene, method, x, &mut cached_light);
        let mut s = shade_sample(scene, &vs, to_eye, t_light);
        if method == Method::L2 {
            let lit = vs.material.scatter > 0.0 && t_light > 0.0;
            let n = if lit {
                scatter_count(st.max_scatter_samples, vs.surfaceness)
            } else {
                0
            };
            let extra = scatter_l2(scene, i, x, &vs, n);
            s += Vec3::from(vs.material.albedo)
                * vs.material.scatter
                * scene.irradiance
                * t_light
                * extra;
        }
        sigma += vs.material.sigma;
        source += vs.material.sigma * s;
    }
    (sigma, source)
}

/// The light transmittance at `x` (1 for Phong), cast once per point: `cached` holds
/// it after the first volume with matter asked.
#[inline]
pub fn light_at(scene: &PreparedScene, method: Method, x: Vec3, cached: &mut Option<f32>) -> f32 {
    *cached.get_or_insert_with(|| match method {
        Method::Phong => 1.0,
        Method::L1 | Method::L2 => shadow_transmittance(scene, x, scene.light_dir),
    })
}

/// The source radiance `S = a ⊙ (E·T_l·R + L_amb)` of one volume's sample, where `R` is
/// [`shade_response`] (BRDF weighted by `P = m(1−β)`, HG by `1−P`) and `T_l` the
/// transmittance to the light (1 for Phong).
#[inline]
pub fn shade_sample(scene: &PreparedScene, vs: &VolumeSample, to_eye: Vec3, t_light: f32) -> Vec3 {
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
    Vec3::from(vs.material.albedo) * (scene.irradiance * (t_light * r) + scene.ambient)
}

/// Transmittance from world point `x` towards the light (unit `to_light`) through all
/// volumes, to the last box exit: `n = ⌈t_exit/Δₛ⌉` equal steps of `t_exit/n ≤ Δₛ`,
/// extinction sampled at each step's midpoint; steps in empty space are jumped (see
/// [`empty_skip`]). Stops once it falls below the early-termination threshold (and
/// returns 0 then).
pub fn shadow_transmittance(scene: &PreparedScene, x: Vec3, to_light: Vec3) -> f32 {
    let ray = Ray {
        origin: x,
        dir: to_light,
    };
    let t_exit = last_exit(scene, &ray);
    if t_exit <= 0.0 {
        return 1.0;
    }
    let n = (t_exit / scene.settings.shadow_step_mm).ceil().max(1.0) as u32;
    let dt = t_exit / n as f32;
    let tau_max = -scene.settings.early_termination.max(1e-30).ln();
    let mut tau = 0.0;
    let mut i = 0;
    while i < n {
        let s = (i as f32 + 0.5) * dt;
        let xi = x + s * to_light;
        let sigma = extinction_at(scene, xi);
        tau += sigma * dt;
        if tau > tau_max {
            return 0.0;
        }
        i = match sigma == 0.0 && scene.settings.empty_space_skipping {
            true => next_sample(i, 0.0, s + empty_skip(scene, xi, to_light), t_exit, 0.5, dt),
            false => i + 1,
        };
    }
    (-tau).exp()
}

/// One point of the fixed scatter pattern: a unit-hemisphere offset around +z and its
/// distance falloff.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatterPoint {
    /// Offset in units of the scatter radius, `z ≥ 0` towards the axis.
    pub offset: Vec3,
    /// `exp(−|offset|)`: nearer points weigh more.
    pub falloff: f32,
}

/// The 15-point pattern, nearest first, so that the first `N` points of a sample that
/// uses fewer still cover the hemisphere: radii `((k+1)/15)^{1/3}` (uniform in volume),
/// directions a Fibonacci hemisphere visited with stride 7 (co-prime to 15).
pub fn scatter_pattern() -> [ScatterPoint; MAX_SCATTER_SAMPLES as usize] {
    let n = MAX_SCATTER_SAMPLES as usize;
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    std::array::from_fn(|k| {
        let j = (k * 7) % n;
        let z = 1.0 - (j as f32 + 0.5) / n as f32;
        let rho = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * j as f32;
        let r = ((k + 1) as f32 / n as f32).cbrt();
        ScatterPoint {
            offset: r * Vec3::new(rho * phi.cos(), rho * phi.sin(), z),
            falloff: (-r).exp(),
        }
    })
}

/// A right-handed orthonormal pair `(t, b)` perpendicular to unit `axis` (Duff et al.
/// 2017, branch-free and continuous except across `z = 0`). Twin of `orthonormal_basis`
/// in `shaders/common/math.wgsl`.
#[inline]
pub fn orthonormal_basis(axis: Vec3) -> (Vec3, Vec3) {
    let sign = if axis.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + axis.z);
    let b = axis.x * axis.y * a;
    (
        Vec3::new(1.0 + sign * axis.x * axis.x * a, sign * b, -sign * axis.x),
        Vec3::new(b, sign + axis.y * axis.y * a, -axis.y),
    )
}

/// How many scatter samples a sample with surfaceness `m` gets: `⌈N_max (1 − m)⌉`, so
/// strong gradients (surfaces, which reflect rather than scatter) get few.
#[inline]
pub fn scatter_count(max_samples: u32, surfaceness: f32) -> u32 {
    ((max_samples as f32 * (1.0 - surfaceness)).ceil() as u32).min(max_samples)
}

/// The paper's gradient-guided scatter estimate for volume `index` at world point `x`
/// (rgb, per unit irradiance reaching `x`) from `n` scatter samples ([`scatter_count`],
/// or 0 where β = 0 or no light arrives): the first `n` points of the fixed pattern placed
/// in the hemisphere towards `−∇s` within `scatter_radius_mm`; each contributes
/// `a_k · exp(−½(σ + σ_k) r_k) · p_HG(cos θ_k)` with `cos θ_k = 1 − ĝ·ĝ_k` (zero when the
/// gradients agree, the paper's literal reading), weighted by `w_k = falloff_k (¼ + m_k)`
/// and normalised by `Σ w_k`, so the estimate never exceeds the largest phase value.
pub fn scatter_l2(scene: &PreparedScene, index: usize, x: Vec3, vs: &VolumeSample, n: u32) -> Vec3 {
    let st = &scene.settings;
    if n == 0 {
        return Vec3::ZERO;
    }
    let vol = &scene.volumes[index];
    let g_len = vs.gradient.length();
    let g_hat = if g_len > GRADIENT_EPS {
        vs.gradient / g_len
    } else {
        Vec3::ZERO
    };
    let axis = if g_len > GRADIENT_EPS {
        -g_hat
    } else {
        scene.light_dir
    };
    let (t, b) = orthonormal_basis(axis);
    let pattern = scatter_pattern();
    let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
    for sp in &pattern[..n as usize] {
        let o = sp.offset * st.scatter_radius_mm;
        let xk = x + o.x * t + o.y * b + o.z * axis;
        let r = o.length();
        match sample_volume(vol, xk, st.surface_gradient) {
            Some(sk) => {
                let w = sp.falloff * (0.25 + sk.surfaceness);
                sum += w * scatter_contribution(vs, g_hat, g_len > GRADIENT_EPS, &sk, r, st.hg_g);
                weight += w;
            }
            None => weight += 0.25 * sp.falloff,
        }
    }
    sum / weight
}

/// `L_k` of scatter sample `sk` at distance `r` (mm) from sample `vs`, before its
/// weight: albedo · two-point transmittance `exp(−½(σ + σ_k) r)` · HG at the paper's
/// gradient angle `cos θ = 1 − ĝ·ĝ_k` (0 when either gradient vanishes).
#[inline]
pub fn scatter_contribution(
    vs: &VolumeSample,
    g_hat: Vec3,
    has_g: bool,
    sk: &VolumeSample,
    r: f32,
    g: f32,
) -> Vec3 {
    let gk = sk.gradient.length();
    let cos = if has_g && gk > GRADIENT_EPS {
        (1.0 - g_hat.dot(sk.gradient / gk)).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let atten = (-0.5 * (vs.material.sigma + sk.material.sigma) * r).exp();
    Vec3::from(sk.material.albedo) * atten * hg_phase(cos, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_for_awkward_axes() {
        for axis in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(1.0, 2.0, -3.0).normalize(),
            Vec3::new(0.0, 1e-8, -1.0).normalize(),
        ] {
            let (t, b) = orthonormal_basis(axis);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
            assert!(t.dot(b).abs() < 1e-5 && t.dot(axis).abs() < 1e-5 && b.dot(axis).abs() < 1e-5);
        }
    }

    #[test]
    fn pattern_fills_the_hemisphere_nearest_first() {
        let p = scatter_pattern();
        for w in p.windows(2) {
            assert!(w[0].offset.length() < w[1].offset.length());
        }
        assert!(
            p.iter()
                .all(|s| s.offset.z >= 0.0 && s.offset.length() <= 1.0 + 1e-6)
        );
        // The first five points already point into different quadrants.
        let quads: std::collections::HashSet<_> = p[..5]
            .iter()
            .map(|s| (s.offset.x > 0.0, s.offset.y > 0.0))
            .collect();
        assert!(quads.len() >= 3, "{quads:?}");
    }

    #[test]
    fn scatter_count_falls_with_surfaceness() {
        assert_eq!(scatter_count(15, 0.0), 15);
        assert_eq!(scatter_count(15, 1.0), 0);
        assert_eq!(scatter_count(15, 0.5), 8);
    }

    #[test]
    fn composite_is_step_invariant_in_homogeneous_matter() {
        // 10 mm of σ = 0.3/mm with constant source: one step or 100 give the same answer.
        let run = |n: u32| {
            let (mut l, mut t) = (Vec3::ZERO, 1.0);
            for _ in 0..n {
                composite(&mut l, &mut t, 0.3, Vec3::splat(0.3 * 2.0), 10.0 / n as f32);
            }
            (l.x, t)
        };
        let (a, b) = (run(1), run(100));
        assert!(
            (a.0 - b.0).abs() < 1e-5 && (a.1 - b.1).abs() < 1e-5,
            "{a:?} {b:?}"
        );
        assert!((a.1 - (-3.0f32).exp()).abs() < 1e-6);
    }
}
