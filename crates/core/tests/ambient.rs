//! The interactive ambient against the path tracer's environment: fitting media
//! (`lumivol_core::media`, none a study scene) lit by the environment alone, L1 against
//! single scattering. Forward-scattering matter sends the eye the environment behind it
//! (`source::seen_occlusion`); the plain mean over directions made it up to 2.6× too
//! bright. Surfaces gather the environment over their cosine lobe. On a dense
//! half-space, whose answer is exact, the environment's light fades over each step as
//! the direct light does (`march::fade_ambient`), so it does not depend on the step.

mod common;

use std::sync::Arc;

use common::field_volume;
use glam::{Mat4, Vec3};
use lumivol_core::clip::ClipPlane;
use lumivol_core::compare::noise_free_rel_rmse;
use lumivol_core::march::{Method, render};
use lumivol_core::media::{MsShape, ms_medium};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::phase::hg_phase;
use lumivol_core::prepared::PreparedScene;
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::{Camera, Scene, SceneVolume};

/// L1 on a fitting medium lit by a unit environment alone, against the single-scattering
/// path tracer (32×32, 96 spp): relRMSE with the truth's noise taken out, and the
/// summed radiance over the truth's.
fn l1_under_the_environment(shape: MsShape, albedo: f32, g: f32, beta: f32) -> (f64, f64) {
    let mut scene = ms_medium(shape, albedo, g, beta);
    scene.light.irradiance = [0.0; 3];
    scene.light.ambient = [1.0; 3];
    let prepared = PreparedScene::new(&scene);
    let (w, h) = (32, 32);
    let ps = PathSettings {
        spp: 96,
        max_depth: 1,
    };
    let truth = render_path(&prepared, ps, w, h, &|_| {});
    let img = render(&prepared, Method::L1, w, h, &|_| {});
    let err = noise_free_rel_rmse(&img, &truth.mean, &truth.std_err, true).unwrap();
    let sum = |im: &lumivol_core::Image| im.pixels.iter().map(|p| p[0] as f64).sum::<f64>();
    let ratio = sum(&img) / sum(&truth.mean);
    println!(
        "{} a={albedo} g={g} β={beta}: L1 {:.1} %, brightness {ratio:.3}",
        shape.name(),
        100.0 * err
    );
    (err, ratio)
}

#[test]
fn l1_ambient_matches_single_scattering_of_the_environment() {
    // (shape, albedo, g, β, relRMSE bound). Measured (noise taken out, clamped at 0):
    // 23.0, 15.8, 0.0, 2.6 %, brightness 1.03–1.09 (before the fourteen directions, their fine
    // start and the fade over the step: 22.9, 19.9, 3.8, 4.0 %, 1.04–1.06); with the
    // plain mean over directions the first was 124 % and 2.57× too bright.
    let media = [
        (MsShape::Ball, 0.8, 0.7, 1.0, 0.30),
        (MsShape::NoiseBall, 0.5, 0.7, 1.0, 0.30),
        (MsShape::Ball, 0.8, 0.3, 1.0, 0.20),
        (MsShape::Ball, 0.8, 0.0, 1.0, 0.20),
    ];
    for (shape, albedo, g, beta, bound) in media {
        let (err, ratio) = l1_under_the_environment(shape, albedo, g, beta);
        assert!(err <= bound, "{} g={g}: L1 {err}", shape.name());
        assert!(
            (0.9..=1.12).contains(&ratio),
            "{} g={g}: brightness {ratio}",
            shape.name()
        );
    }
}

#[test]
fn surface_ambient_follows_the_cosine_lobe() {
    // The opaque blob with β = 0 (surfaces), its folds seeing each other. Measured
    // (noise taken out): 16.6 % relRMSE, brightness 1.073, with the cosine lobe's first
    // moment faded over each step (`march::fade_ambient`); the plain mean over the six
    // directions of before, unfaded, gave 32.3 % and 0.73, and the lobe unfaded over
    // those six 1.53 (the twelfth session, 40×40 at 256 spp).
    let (err, ratio) = l1_under_the_environment(MsShape::Blob, 0.8, 0.0, 0.0);
    assert!(err <= 0.25, "relRMSE {err}");
    assert!((0.9..1.15).contains(&ratio), "brightness {ratio}");
}

/// Extinction (per mm) and albedo of the half-space below.
const SIGMA: f32 = 2.0;
const ALBEDO: f32 = 0.8;

/// A dense half-space (σ = 2/mm, albedo 0.8) whose top face lies at z = 15 mm, lit by a
/// unit environment alone and seen along `view` (unit, towards the camera): a sharp
/// data face, or matter filling its volume cut by a clip plane there. `scatter` is the
/// TF's β: 1 for pure HG, 0 for surfaces.
fn half_space_under_the_sky(view: Vec3, scatter: f32, cut: bool) -> Scene {
    let affine = Mat4::from_scale(Vec3::new(4.0, 4.0, 0.25));
    let data = field_volume("slab", [16, 16, 120], affine, |x| {
        if cut || x.z < 14.875 { 1.0 } else { 0.0 }
    });
    let p = |s, o| ControlPoint {
        s,
        color: [ALBEDO; 3],
        opacity: o,
        scatter,
    };
    let alpha = 1.0 - (-SIGMA).exp();
    let points = vec![p(0.0, 0.0), p(0.49, 0.0), p(0.5, alpha), p(1.0, alpha)];
    let mut v = SceneVolume::new(Arc::new(data), TransferFunction::new(points, 1.0).unwrap());
    v.window = [0.0, 1.0];
    let mut scene = Scene::with_auto_camera(vec![v]);
    if cut {
        scene.clip_planes = vec![ClipPlane::new(Vec3::new(0.0, 0.0, 15.0), -Vec3::Z)];
    }
    scene.camera = Camera::looking_at(Vec3::new(30.0, 30.0, 15.0), view, 2000.0, 0.4);
    scene.light.irradiance = [0.0; 3];
    scene.light.ambient = [1.0; 3];
    scene
}

/// Single scattering of a unit environment by the HG half-space seen along `view`: light
/// from `ω` (upper hemisphere, `μ = ω·z`) reaches a point `s` mm along the view ray
/// through `s·μ_v/μ` mm of matter, so the view integral gives `μ/(μ + μ_v)`, weighted by
/// the phase function.
fn sky_single_scattering(scene: &Scene, view: Vec3) -> f64 {
    let st = &scene.settings;
    let n = 200;
    let mut sum = 0.0f64;
    for i in 0..n {
        let mu = (i as f32 + 0.5) / n as f32;
        for j in 0..n {
            let phi = (j as f32 + 0.5) / n as f32 * std::f32::consts::TAU;
            let s = (1.0 - mu * mu).sqrt();
            let w = Vec3::new(s * phi.cos(), s * phi.sin(), mu);
            sum += (hg_phase(-w.dot(view), st.hg_g) * mu / (mu + view.z)) as f64;
        }
    }
    ALBEDO as f64 * sum * (std::f64::consts::TAU / (n * n) as f64)
}

/// The mean red radiance of the single-scattering path tracer's 12×12 image (512 spp).
fn path_traced(scene: &Scene) -> f64 {
    let ps = PathSettings {
        spp: 512,
        max_depth: 1,
    };
    let truth = render_path(&PreparedScene::new(scene), ps, 12, 12, &|_| {});
    truth.mean.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / 144.0
}

/// The environment's light on a dense half-space does not depend on the step (issue:
/// accuracy, parts 1 and 3), and is near the truth: σΔ from 0.1 to 20, three view
/// angles. HG matter below a data face and below a cut, against the exact answer; a
/// TF with β = 0 below a data face against the single-scattering path tracer, because
/// its surfaceness lies only where the face's gradient does (about 0.35 mm) and the
/// matter below scatters by HG (a cut through uniform data has no surface at all).
/// Measured (2026-12-21): HG 0.88–1.05 of the exact answer, β = 0 0.90–1.13 of the path
/// tracer's (darker head-on, brighter at grazing), and across the steps at most 1.13× apart. Before the ambient was faded
/// over the step and its rays resolved the lit layer, HG matter was 1.31–3.20× the
/// answer, growing with the step.
#[test]
fn the_environment_on_a_half_space_at_any_step() {
    for (scatter, cut) in [(1.0, false), (1.0, true), (0.0, false)] {
        for mu_v in [1.0f32, 0.6, 0.25] {
            let side = (1.0 - mu_v * mu_v).sqrt();
            let view = Vec3::new(0.8 * side, 0.6 * side, mu_v).normalize();
            let scene = half_space_under_the_sky(view, scatter, cut);
            let exact = match scatter == 0.0 {
                true => path_traced(&scene),
                false => sky_single_scattering(&scene, view),
            };
            let mut ratios = Vec::new();
            for tau_step in [0.1f32, 1.0, 5.0, 20.0] {
                let mut s = scene.clone();
                s.settings.step_mm = tau_step / SIGMA;
                s.settings.shadow_step_mm = 2.0 * s.settings.step_mm;
                let img = render(&PreparedScene::new(&s), Method::L1, 12, 12, &|_| {});
                let mean = img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / 144.0;
                ratios.push(mean / exact);
            }
            let what = format!("β {scatter}, cut {cut}, μv {mu_v}: {ratios:.3?}");
            println!("{what}");
            let (lo, hi) = match scatter == 0.0 {
                true => (0.7, 1.2),
                false => (0.85, 1.1),
            };
            assert!(ratios.iter().all(|r| (lo..hi).contains(r)), "{what}");
            let spread = ratios.iter().cloned().fold(0.0, f64::max)
                / ratios.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(spread < 1.15, "{what}: {spread:.3}x apart across the steps");
        }
    }
}
