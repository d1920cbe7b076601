//! The CPU renderers against each other and against the path tracer.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use lumivol_core::compare::compare;
use lumivol_core::demo::demo_scene;
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::{Image, Scene};

fn cpu(scene: &Scene, method: Method, w: u32, h: u32) -> Image {
    render(&PreparedScene::new(scene), method, w, h, &|_| {})
}

/// Halving every step (primary and shadow) from the defaults changes an L1 image by less
/// than 6 % relRMSE (measured 2026-12-14: 4.99 %, and 5.00 % once backlit surfaces hold
/// their light over a step; the demo pair's thin shell is where L1's remaining step
/// dependence lives), and halving again changes it by less than 0.7 times that (the
/// jittered march converges): each step's opacity is `1 − exp(−σΔ)`, so only discretisation error
/// remains. Without opacity correction (α per sample fixed) the same halving would
/// double the optical depth and change the image by tens of percent.
#[test]
fn halving_steps_barely_changes_l1() {
    let mut a = demo_scene("pair").unwrap();
    let mut b = a.clone();
    a.settings.step_mm = 0.5;
    a.settings.shadow_step_mm = 1.0;
    b.settings.step_mm = 0.25;
    b.settings.shadow_step_mm = 0.5;
    let mut q = b.clone();
    q.settings.step_mm = 0.125;
    q.settings.shadow_step_mm = 0.25;
    let (ia, ib, iq) = (
        cpu(&a, Method::L1, 96, 64),
        cpu(&b, Method::L1, 96, 64),
        cpu(&q, Method::L1, 96, 64),
    );
    let c1 = compare(&ia, &ib, true).unwrap();
    let c2 = compare(&ib, &iq, true).unwrap();
    println!("step halving: {c1:?} then {c2:?}");
    assert!(c1.rel_rmse < 0.06, "{c1:?}");
    assert!(
        c2.rel_rmse < 0.7 * c1.rel_rmse,
        "converges: {c1:?} then {c2:?}"
    );
    assert!(rms(&ib) > 0.01, "the image has signal");
}

/// A homogeneous, half-scattering sphere: L1 at a fine step equals the single-scattering
/// path tracer: its error is the tracer's own noise plus at most 1.5 % bias.
/// Phong (no shadows) on the same scene must miss that bound, so the test can tell
/// shadowed from unshadowed light.
#[test]
fn l1_matches_single_scatter_path_tracing_on_a_sphere() {
    let scene = fine_step_sphere();
    let (w, h) = (32, 24);
    let l1 = cpu(&scene, Method::L1, w, h);
    let phong = cpu(&scene, Method::Phong, w, h);
    let pt = render_path(
        &PreparedScene::new(&scene),
        PathSettings {
            spp: 1024,
            max_depth: 1,
        },
        w,
        h,
        &|_| {},
    );
    let noise = {
        let s: f64 = pt
            .std_err
            .pixels
            .iter()
            .flat_map(|p| &p[..3])
            .map(|v| (*v as f64).powi(2))
            .sum();
        (s / (3 * pt.std_err.pixels.len()) as f64).sqrt() / rms(&pt.mean)
    };
    // E[relRMSE²] = bias² + noise²: allow 30 % slack on the noise and 1.5 % of bias.
    let bound = (1.3 * noise * noise + 0.015f64.powi(2)).sqrt();
    let e_l1 = compare(&l1, &pt.mean, true).unwrap();
    let e_phong = compare(&phong, &pt.mean, true).unwrap();
    println!("noise {noise:.4}, bound {bound:.4}, L1 {e_l1:?}, Phong {e_phong:?}");
    assert!(
        e_l1.rel_rmse < bound,
        "L1 {} vs bound {bound}",
        e_l1.rel_rmse
    );
    assert!(
        e_phong.rel_rmse > bound,
        "Phong {} should miss {bound}",
        e_phong.rel_rmse
    );
    // Alpha: L1's 1 − T against the tracer's hit fraction.
    let da: f32 = l1
        .pixels
        .iter()
        .zip(&pt.mean.pixels)
        .map(|(a, b)| (a[3] - b[3]).abs())
        .fold(0.0, f32::max);
    assert!(da < 0.1, "alpha differs by {da}");
}

/// The same world-space blob sampled on two different grids — one plain, one rotated,
/// anisotropic and flipped in x — renders the same: volumes are placed by their
/// affines. Placing the second by its index grid instead moves it visibly.
#[test]
fn volumes_placed_by_affines_overlap() {
    let c = Vec3::new(4.0, -3.0, 2.0);
    // A smooth Gaussian blob under a linear opacity ramp: trilinear sampling on either
    // grid reproduces it to well under a percent, so what remains is placement.
    let blob = move |x: Vec3| (-x.distance_squared(c) / (2.0 * 5.0 * 5.0)).exp();
    let plain = field_volume(
        "a",
        [40; 3],
        Mat4::from_translation(Vec3::splat(-19.5)),
        blob,
    );
    let lin = Mat4::from_rotation_z(0.5) * Mat4::from_scale(Vec3::new(-1.2, 0.9, 1.1));
    let centre = lin.transform_point3(Vec3::new(21.5, 25.5, 20.5));
    let odd = Mat4::from_translation(c - centre) * lin;
    let flipped = field_volume("b", [44, 52, 42], odd, blob);
    let tf = ramp_tf([0.8, 0.8, 0.8], 0.5, 0.3);
    let mut sa = single(plain, tf.clone());
    // A fine step, so that the two grids' different march origins do not matter.
    sa.settings.step_mm = 0.1;
    let mut sb = single(flipped.clone(), tf.clone());
    sb.camera = sa.camera;
    sb.settings = sa.settings;
    let (ia, ib) = (cpu(&sa, Method::L1, 64, 48), cpu(&sb, Method::L1, 64, 48));
    let e = compare(&ib, &ia, true).unwrap();
    println!("same ball, two grids: {e:?}");
    assert!(e.rel_rmse < 0.02, "{e:?}");

    let mut by_index = flipped;
    by_index.world_from_index = Mat4::from_translation(Vec3::splat(-19.5));
    let mut sc = single(by_index, tf);
    sc.camera = sa.camera;
    sc.settings = sa.settings;
    let wrong = compare(&cpu(&sc, Method::L1, 64, 48), &ia, true).unwrap();
    println!("placed by index: {wrong:?}");
    assert!(wrong.rel_rmse > 0.15, "{wrong:?}");
}

/// Two intersecting volumes: where both have matter, extinctions add — the composite
/// of the pair is darker behind than either alone, and the pair's alpha is at least
/// each one's.
#[test]
fn intersecting_volumes_add_extinction() {
    let scene = demo_scene("pair").unwrap();
    let mut only_a = scene.clone();
    only_a.volumes[1].visible = false;
    let mut only_b = scene.clone();
    only_b.volumes[0].visible = false;
    let both = cpu(&scene, Method::Phong, 48, 32);
    let a = cpu(&only_a, Method::Phong, 48, 32);
    let b = cpu(&only_b, Method::Phong, 48, 32);
    for i in 0..both.pixels.len() {
        let m = a.pixels[i][3].max(b.pixels[i][3]);
        // The union interval starts the march elsewhere than either alone: allow for
        // discretisation.
        assert!(
            both.pixels[i][3] >= m - 0.03,
            "pixel {i}: {} < {m}",
            both.pixels[i][3]
        );
    }
    assert!(a.pixels.iter().any(|p| p[3] > 0.5) && b.pixels.iter().any(|p| p[3] > 0.5));
}

#[test]
fn renders_are_deterministic_and_ordered_by_cost_of_light() {
    let scene = demo_scene("pair").unwrap();
    let l2a = cpu(&scene, Method::L2, 48, 32);
    let l2b = cpu(&scene, Method::L2, 48, 32);
    assert_eq!(l2a, l2b);
    let phong = cpu(&scene, Method::Phong, 48, 32);
    let l1 = cpu(&scene, Method::L1, 48, 32);
    // Shadows only remove light; L2's scatter term only adds it back.
    let sum = |i: &Image| {
        i.pixels
            .iter()
            .map(|p| (p[0] + p[1] + p[2]) as f64)
            .sum::<f64>()
    };
    assert!(sum(&l1) < sum(&phong));
    assert!(sum(&l2a) > sum(&l1));
    for img in [&phong, &l1, &l2a] {
        assert!(
            img.pixels
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()) && (0.0..=1.0).contains(&p[3]))
        );
    }
    let path = || {
        let ps = PathSettings {
            spp: 2,
            max_depth: 0,
        };
        render_path(&PreparedScene::new(&scene), ps, 24, 16, &|_| {}).mean
    };
    let (pt, pt2) = (path(), path());
    assert_eq!(pt, pt2);
}

/// Jumping over empty space changes the time, not the image: every jumped sample had
/// zero extinction. (Equal up to f32 rounding of the sample positions.)
#[test]
fn empty_space_skipping_leaves_the_image_unchanged() {
    for scene in [demo_scene("pair").unwrap()] {
        let mut off = scene.clone();
        off.settings.empty_space_skipping = false;
        for &m in Method::ALL {
            let a = cpu(&scene, m, 64, 48);
            let b = cpu(&off, m, 64, 48);
            let c = compare(&a, &b, true).unwrap();
            assert!(c.max_abs < 1e-4, "{m:?}: {c:?}");
        }
    }
}
