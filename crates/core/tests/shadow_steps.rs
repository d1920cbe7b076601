//! The shadow ray's optical depth does not depend on its step: dense matter thinner than
//! a step, a clip plane inside one and a jump onto a cut count as they do at a 0.01 mm
//! step or exactly
//! (`shadow::shadow_depth`, pre-integrated between each step's end values).

mod common;

use common::*;
use glam::{Mat4, Vec3};
use std::sync::Arc;

use lumivol_core::camera::Ray;
use lumivol_core::clip::ClipPlane;
use lumivol_core::prepared::PreparedScene;
use lumivol_core::shadow::{TAU_OPAQUE, shadow_depth};
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::traversal::{extinction_at, ray_box};
use lumivol_core::{Scene, SceneVolume};

/// 33 × 33 × 33 voxels of 1 mm whose value rises 1/32 per mm along x.
fn ramp_volume() -> lumivol_core::VolumeData {
    field_volume("ramp", [33; 3], Mat4::IDENTITY, |x| x.x / 32.0)
}

/// Optical depth from `x` towards the light at shadow step `ds` (mm).
fn depth(scene: &mut PreparedScene, x: Vec3, ds: f32) -> f32 {
    scene.settings.shadow_step_mm = ds;
    let sigma = extinction_at(scene, x);
    shadow_depth(scene, x, scene.light_dir, sigma, 1e9)
}

/// A layer 0.64 mm thick (the TF's opacity plateau of 0.99 at s = 0.495…0.505, σ 4.6/mm
/// over 0.32 mm of a 1/32-per-mm ramp, with ramps either side) between the starting points and the light, crossed at several slants
/// and offsets: at shadow steps 0.25 to 2 mm the depth stays within 3 % of the 0.01 mm
/// one. The midpoint samples the shadow ray took before gave 0 to 2.9× the depth at a
/// 1 mm step and 0 to 5.8× at 2 mm here (measured 2026-12-20).
#[test]
fn a_thin_dense_layer_shadows_alike_at_any_shadow_step() {
    let p = |s, o| ControlPoint {
        s,
        color: [0.8; 3],
        opacity: o,
        scatter: 1.0,
    };
    let tf = TransferFunction::new(
        vec![
            p(0.0, 0.0),
            p(0.49, 0.0),
            p(0.495, 0.99),
            p(0.505, 0.99),
            p(0.51, 0.0),
            p(1.0, 0.0),
        ],
        1.0,
    )
    .unwrap();
    let mut scene = single(ramp_volume(), tf);
    let mut worst = 0.0f32;
    for light in [Vec3::X, Vec3::new(1.0, 0.4, 0.2), Vec3::new(0.5, -0.6, 0.6)] {
        scene.light.direction = light.normalize().to_array();
        let mut prepared = PreparedScene::new(&scene);
        for k in 0..16 {
            // 6 mm in front of the layer (x = 16 mm) along the light, at offsets that
            // put the steps' ends anywhere against it.
            let on_layer = Vec3::new(16.0, 12.0 + 0.37 * k as f32, 12.0 + 0.71 * k as f32);
            let x = on_layer - (6.0 + 0.113 * k as f32) * light.normalize();
            let exact = depth(&mut prepared, x, 0.01);
            assert!(exact > 1.0, "the layer must shadow {x}: {exact}");
            for ds in [0.25, 1.0, 2.0] {
                let got = depth(&mut prepared, x, ds);
                let err = (got / exact - 1.0).abs();
                worst = worst.max(err);
                assert!(err < 0.03, "light {light}, {x}, Δs {ds}: {got} vs {exact}");
            }
        }
    }
    eprintln!("worst {:.2} %", 100.0 * worst);
}

/// A constant volume of 33³ voxels of 1 mm whose TF gives extinction `sigma` (per mm).
fn block(sigma: f32) -> SceneVolume {
    let data = field_volume("block", [33; 3], Mat4::IDENTITY, |_| 1.0);
    let mut v = SceneVolume::new(
        Arc::new(data),
        constant_tf([0.8; 3], 1.0 - (-sigma).exp(), 1.0),
    );
    v.window = [0.0, 1.0];
    v
}

/// The optical depth of `scene`'s volume `i` along the whole kept part of the shadow ray
/// from `x`, if its extinction is `sigma` everywhere there.
fn exact_depth(scene: &PreparedScene, i: usize, x: Vec3, sigma: f32) -> f32 {
    let ray = Ray {
        origin: x,
        dir: scene.light_dir,
    };
    ray_box(&scene.volumes[i], &ray).map_or(0.0, |(t0, t1)| sigma * (t1 - t0))
}

/// The worst relative error of the depth from `x` at shadow steps of 0.1 to 4 mm
/// against `exact`, each held under 2 %.
fn within_2_percent(prepared: &mut PreparedScene, x: Vec3, exact: f32, light: Vec3) -> f32 {
    let mut worst = 0.0f32;
    for ds in [0.1, 0.3, 0.5, 1.0, 2.0, 4.0] {
        let got = depth(prepared, x, ds);
        let err = (got / exact - 1.0).abs();
        worst = worst.max(err);
        assert!(err < 0.02, "light {light}, {x}, Δs {ds}: {got} vs {exact}");
    }
    worst
}

/// Dense matter (σ 2/mm) cut by a clip plane through the volume's middle, with a second
/// volume (σ 0.05/mm, not clipped) filling the same box, so that the shadow ray runs on
/// past the plane and one of its steps holds it. From points 0.1 to 3 mm inside, towards
/// a light that leaves through the plane at a slant, the depth is the two volumes'
/// `σ·length` within 2 % at shadow steps of 0.1 to 4 mm. The midpoint samples counted the
/// dense matter over the whole step that holds the plane, or none of it, by where the
/// sample fell.
#[test]
fn a_clip_plane_inside_a_step_ends_the_shadow_where_it_cuts() {
    let normal = Vec3::new(1.0, 0.2, 0.1).normalize();
    let origin = Vec3::splat(16.0);
    let mut thin = block(0.05);
    thin.clipped = false;
    let mut scene = Scene::with_auto_camera(vec![block(2.0), thin]);
    // The plane keeps the side away from `normal`, where the points are.
    scene.clip_planes = vec![ClipPlane::new(origin, -normal)];
    let mut worst = 0.0f32;
    for light in [normal, Vec3::new(1.0, 0.6, -0.3).normalize()] {
        scene.light.direction = light.to_array();
        let mut prepared = PreparedScene::new(&scene);
        for d in [0.1f32, 0.37, 0.8, 1.5, 3.0] {
            let x = origin - d * normal + Vec3::new(0.0, 0.13 * d, -0.07 * d);
            let exact = exact_depth(&prepared, 0, x, 2.0) + exact_depth(&prepared, 1, x, 0.05);
            worst = worst.max(within_2_percent(&mut prepared, x, exact, light));
        }
    }
    eprintln!("worst {:.2} %", 100.0 * worst);
}

/// The same dense matter alone, the shadow ray starting on the plane's clipped side and
/// going into the kept matter: it finds no matter at first, jumps to the plane by
/// empty-space skipping and counts the kept matter from the plane on, within 2 % at
/// shadow steps of 0.1 to 4 mm, however the jump's landing rounds against the plane.
#[test]
fn a_shadow_ray_that_jumps_onto_a_cut_counts_the_matter_from_the_cut() {
    let normal = Vec3::new(1.0, 0.2, 0.1).normalize();
    let origin = Vec3::splat(16.0);
    let mut scene = Scene::with_auto_camera(vec![block(2.0)]);
    scene.clip_planes = vec![ClipPlane::new(origin, -normal)];
    let mut worst = 0.0f32;
    for light in [-normal, Vec3::new(-1.0, 0.3, 0.4).normalize()] {
        scene.light.direction = light.to_array();
        let mut prepared = PreparedScene::new(&scene);
        for d in [0.3f32, 1.1, 2.7, 5.0] {
            let x = origin + d * normal + Vec3::new(0.0, 0.11 * d, 0.05 * d);
            let exact = exact_depth(&prepared, 0, x, 2.0);
            assert!(
                exact > 1.0,
                "the ray must cross kept matter from {x}: {exact}"
            );
            worst = worst.max(within_2_percent(&mut prepared, x, exact, light));
        }
    }
    eprintln!("worst {:.2} %", 100.0 * worst);
}

/// A 160 mm column of translucent matter (σ 0.01–0.05/mm, its value waving over 40 mm)
/// with, optionally, a plate 4 mm thick (five voxels of value 1, σ 0.69/mm) 98 mm along
/// the ray; the depth stays under `TAU_OPAQUE`, where steps follow the shadow step's rule.
fn column(plate: bool) -> Scene {
    let data = field_volume("column", [17, 17, 161], Mat4::IDENTITY, move |x| {
        let wave = 0.3 + 0.05 * (x.z / 6.4).sin();
        match plate && (98.0..=102.0).contains(&x.z) {
            true => 1.0,
            false => wave,
        }
    });
    let p = |s, o| ControlPoint {
        s,
        color: [0.8; 3],
        opacity: o,
        scatter: 1.0,
    };
    let tf = TransferFunction::new(vec![p(0.0, 0.0), p(0.3, 0.01), p(1.0, 0.5)], 1.0).unwrap();
    let mut scene = single(data, tf);
    scene.light.direction = [0.0, 0.05, 1.0];
    scene
}

/// The optical depth from `x` along `dir` by 0.01 mm midpoint sums of the extinction.
fn fine_depth(scene: &PreparedScene, x: Vec3, dir: Vec3) -> f32 {
    let ray = Ray { origin: x, dir };
    let end = ray_box(&scene.volumes[0], &ray).map_or(0.0, |s| s.1);
    let n = (end / 0.01).ceil() as u32;
    let h = end / n as f32;
    (0..n)
        .map(|k| extinction_at(scene, x + (k as f32 + 0.5) * h * dir) * h)
        .sum()
}

/// Far from its start the shadow ray's steps grow (`shadow::SHADOW_STEP_GROWTH`, up to
/// 4 mm here), but only where the majorant bounds what a step can hold: the smooth
/// column keeps its depth, and a plate 4 mm thick 98 mm away, no thicker than a grown
/// step, still counts in full. Without the bound 15 % of the plate's depth is
/// lost between grown steps' ends (measured 2026-12-21).
#[test]
fn grown_shadow_steps_keep_the_depth_and_do_not_step_over_a_far_plate() {
    for plate in [false, true] {
        let scene = column(plate);
        let mut prepared = PreparedScene::new(&scene);
        let dir = prepared.light_dir;
        for k in 0..8 {
            let x = Vec3::new(8.0 + 0.21 * k as f32, 6.0, 2.0 + 0.37 * k as f32);
            let exact = fine_depth(&prepared, x, dir);
            assert!(
                exact > if plate { 3.5 } else { 1.0 },
                "{plate} {x}: {exact}"
            );
            assert!(exact < TAU_OPAQUE, "{plate} {x}: {exact}");
            let got = depth(&mut prepared, x, 1.0);
            let err = (got / exact - 1.0).abs();
            assert!(err < 0.03, "plate {plate}, {x}: {got} vs {exact}");
        }
    }
}
