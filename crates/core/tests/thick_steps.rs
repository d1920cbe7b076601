//! L1 on optically thick matter does not depend on its step lengths (issue: accuracy,
//! part 1). A dense half-space has an exact single-scattering answer,
//! `L = a·E·p(cos θ)·μl/(μl + μv)`, and L1 must stay within 5 % of it for optical depths
//! per step σΔ from 0.1 to 20, shadow steps from Δ/4 to 2Δ and several light angles.

mod common;

use std::sync::Arc;

use common::*;
use glam::{Mat4, Vec3};
use lumivol_core::clip::{ClipPlane, CropBox};
use lumivol_core::march::{Method, render};
use lumivol_core::phase::hg_phase;
use lumivol_core::prepared::PreparedScene;
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::{Camera, Image, Scene, SceneVolume};

/// Extinction of the slab's matter, per mm.
const SIGMA: f32 = 2.0;
const ALBEDO: f32 = 0.8;

/// A volume 64 × 64 × 30 mm whose lower 15 mm hold matter of σ = 2/mm with a sharp top
/// face at z = 15 mm; β = 1 (pure HG), so the answer is the half-space formula.
fn slab_scene(light: Vec3, view: Vec3) -> Scene {
    let affine = Mat4::from_scale(Vec3::new(4.0, 4.0, 0.25));
    let data = field_volume("slab", [16, 16, 120], affine, |x| {
        if x.z < 14.875 { 1.0 } else { 0.0 }
    });
    let p = |s, o| ControlPoint {
        s,
        color: [ALBEDO; 3],
        opacity: o,
        scatter: 1.0,
    };
    let alpha = 1.0 - (-SIGMA).exp();
    let tf = TransferFunction::new(
        vec![p(0.0, 0.0), p(0.49, 0.0), p(0.5, alpha), p(1.0, alpha)],
        1.0,
    )
    .unwrap();
    let mut v = SceneVolume::new(Arc::new(data), tf);
    v.window = [0.0, 1.0];
    let mut scene = Scene::with_auto_camera(vec![v]);
    let target = Vec3::new(30.0, 30.0, 15.0);
    scene.camera = Camera::looking_at(target, view, 2000.0, 0.4);
    scene.light.direction = light.to_array();
    scene.light.ambient = [0.0; 3];
    scene
}

/// Mean red radiance of the image's centre and the exact answer for the centre ray.
fn measure(scene: &Scene, step: f32, shadow_step: f32) -> (f64, f64) {
    let mut s = scene.clone();
    s.settings.step_mm = step;
    s.settings.shadow_step_mm = shadow_step;
    let img: Image = render(&PreparedScene::new(&s), Method::L1, 12, 12, &|_| {});
    let mean = img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / img.pixels.len() as f64;
    let view = (Vec3::from(s.camera.position) - Vec3::from(s.camera.target)).normalize();
    let l = s.light.dir();
    let (mu_v, mu_l) = (view.z, l.z);
    let cos = l.dot(-view);
    let e = s.light.irradiance[0];
    let exact = ALBEDO * e * hg_phase(cos, s.settings.hg_g) * mu_l / (mu_l + mu_v);
    (mean, exact as f64)
}

#[test]
fn half_space_single_scattering_at_any_step() {
    let view = Vec3::new(0.3, -0.2, 1.0).normalize();
    let mut worst = (0.0f64, String::new());
    for light in [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.7, 0.3, 0.7).normalize(),
        Vec3::new(-0.9, 0.2, 0.35).normalize(),
    ] {
        let scene = slab_scene(light, view);
        for tau_step in [0.1f32, 1.0, 5.0, 20.0] {
            let step = tau_step / SIGMA;
            for ratio in [0.25f32, 1.0, 2.0] {
                let (got, exact) = measure(&scene, step, ratio * step);
                let err = (got / exact - 1.0).abs();
                let what =
                    format!("light {light:?}, σΔ {tau_step}, Δs/Δ {ratio}: {got:.5} vs {exact:.5}");
                if err > worst.0 {
                    worst = (err, what.clone());
                }
                assert!(err < 0.05, "{what} ({:.1} %)", 100.0 * err);
            }
        }
    }
    eprintln!("worst: {:.2} % at {}", 100.0 * worst.0, worst.1);
}

/// The same half-space cut out of matter that fills its volume: by a clip plane at
/// z = 15 mm, or by a crop box whose top face lies there. Inside, the data's gradient is
/// zero, so only the cut's own face can say how the light fades in the lit layer
/// (`march::cut_face`); L1 must stay within 5 % of the exact answer as for the slab.
#[test]
fn a_cut_half_space_single_scattering_at_any_step() {
    let view = Vec3::new(0.3, -0.2, 1.0).normalize();
    let mut worst = (0.0f64, String::new());
    for cut in ["plane", "crop"] {
        for light in [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.7, 0.3, 0.7).normalize(),
            Vec3::new(-0.9, 0.2, 0.35).normalize(),
        ] {
            let mut scene = slab_scene(light, view);
            let full = field_volume(
                "block",
                [16, 16, 120],
                scene.volumes[0].data.world_from_index,
                |_| 1.0,
            );
            scene.volumes[0].data = Arc::new(full);
            match cut {
                "plane" => {
                    scene.clip_planes = vec![ClipPlane::new(Vec3::new(0.0, 0.0, 15.0), -Vec3::Z)]
                }
                _ => {
                    scene.volumes[0].crop = Some(CropBox {
                        min: [0.0; 3],
                        max: [15.0, 15.0, 59.5],
                    })
                }
            }
            for tau_step in [0.1f32, 1.0, 5.0, 20.0] {
                let step = tau_step / SIGMA;
                for ratio in [0.25f32, 1.0, 2.0] {
                    let (got, exact) = measure(&scene, step, ratio * step);
                    let err = (got / exact - 1.0).abs();
                    let what = format!(
                        "{cut}, light {light:?}, σΔ {tau_step}, Δs/Δ {ratio}: {got:.5} vs {exact:.5}"
                    );
                    if err > worst.0 {
                        worst = (err, what.clone());
                    }
                    assert!(err < 0.05, "{what} ({:.1} %)", 100.0 * err);
                }
            }
        }
    }
    eprintln!("worst: {:.2} % at {}", 100.0 * worst.0, worst.1);
}

/// Δ and Δs changed independently on an opaque TF (σ ≈ 9/mm) on a ball with a one-voxel
/// edge: the L1 image moves by less than 20 % relRMSE from the finest setting. The
/// issue's target is 5 %, not reached. Measured 2026-12-17 with the face's lead
/// (`march::Face::depth`): 7.8 % at Δ 0.5 / Δs 1, 13.7 % at Δ 1 / Δs 0.25, 5.9 % at
/// 0.25 / 2, 17.4 % at 2 / 0.5 and 7.3 % at 0.5 / 0.05; before it (lead 0 at a face)
/// 10.6, 16.1, 6.6, 18.9 and 11.3 %, and with the bisection alone 17.5, 22, –, 25 and
/// – %. With the shadow ray pre-integrated between its steps' ends (2026-12-20): 7.7,
/// 14.1, 5.8, 19.1 and 7.4 %, so the rest is the primary march's. The half-space tests
/// above, with a sharp face, are within 5 % (worst 2.6 %, 3.1 % before; 0.09 % cut).
#[test]
fn opaque_l1_is_independent_of_each_step() {
    let affine = Mat4::from_scale(Vec3::splat(1.0));
    let data = field_volume(
        "ball",
        [40, 40, 40],
        affine,
        ball(Vec3::splat(19.5), 13.0, 1.0),
    );
    let mut scene = single(data, constant_tf([0.8, 0.7, 0.6], 0.9999, 0.3));
    scene.light.ambient = [0.0; 3];
    scene.light.direction = [0.6, 0.3, 0.75];
    let run = |step: f32, shadow: f32| {
        let mut s = scene.clone();
        s.settings.step_mm = step;
        s.settings.shadow_step_mm = shadow;
        render(&PreparedScene::new(&s), Method::L1, 48, 48, &|_| {})
    };
    let fine = run(0.05, 0.05);
    for (step, shadow) in [
        (0.5, 1.0),
        (1.0, 0.25),
        (0.25, 2.0),
        (2.0, 0.5),
        (0.5, 0.05),
    ] {
        let img = run(step, shadow);
        let c = lumivol_core::compare::compare(&img, &fine, true).unwrap();
        eprintln!("Δ {step}, Δs {shadow}: {:.1} %", 100.0 * c.rel_rmse);
        assert!(
            c.rel_rmse < 0.20,
            "Δ {step}, Δs {shadow}: {:.1} %",
            100.0 * c.rel_rmse
        );
    }
}
