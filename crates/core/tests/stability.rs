//! Numerical stability where methods fail: random scenes (property tests) and named
//! edge cases. Every image must be finite, alpha in [0, 1], radiance under the bound
//! derived from the light and albedo (no energy created by L2's scatter weights).

#[path = "../../../tests/support/random_scene.rs"]
mod random_scene;

use lumivol_core::march::{Method, render};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::{Image, Scene};
use proptest::prelude::*;
use random_scene::{build, radiance_bound, scene_spec};

fn check(scene: &Scene, img: &Image, what: &str) -> Result<(), TestCaseError> {
    let bound = radiance_bound(scene);
    for (i, p) in img.pixels.iter().enumerate() {
        prop_assert!(
            p.iter().all(|v| v.is_finite()),
            "{what}: pixel {i} not finite: {p:?}"
        );
        prop_assert!(
            (0.0..=1.0).contains(&p[3]),
            "{what}: pixel {i} alpha {}",
            p[3]
        );
        prop_assert!(
            p[..3].iter().all(|v| *v >= 0.0 && *v <= bound),
            "{what}: pixel {i} {p:?} over bound {bound}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_render_finite_bounded_images(spec in scene_spec()) {
        let scene = build(&spec);
        let prepared = PreparedScene::new(&scene);
        for &m in Method::ALL {
            let img = render(&prepared, m, 16, 12, &|_| {});
            check(&scene, &img, m.name())?;
        }
    }
}

/// The generator makes scenes that are seen: most random cameras see some matter, so
/// the property above is not passing on empty images.
#[test]
fn random_scenes_are_mostly_visible() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut seen, n) = (0, 40);
    for _ in 0..n {
        let scene = build(&scene_spec().new_tree(&mut runner).unwrap().current());
        let img = render(&PreparedScene::new(&scene), Method::L1, 12, 9, &|_| {});
        if img.pixels.iter().any(|p| p[3] > 0.01) {
            seen += 1;
        }
    }
    println!("{seen} of {n} random scenes have visible matter");
    assert!(seen * 2 > n, "{seen} of {n}");
}

mod edge_cases {
    use std::sync::Arc;

    use glam::{Mat4, Vec3};
    use lumivol_core::camera::Camera;
    use lumivol_core::compare::compare;
    use lumivol_core::demo::{demo_scene, marschner_lobb_volume};
    use lumivol_core::march::{Method, render};
    use lumivol_core::prepared::PreparedScene;
    use lumivol_core::transfer::TransferFunction;
    use lumivol_core::volume::{VolumeData, Voxels};
    use lumivol_core::{Image, Scene, SceneVolume};

    use super::random_scene::radiance_bound;

    fn all_methods(scene: &Scene) -> Vec<Image> {
        let p = PreparedScene::new(scene);
        Method::ALL
            .iter()
            .map(|&m| render(&p, m, 24, 16, &|_| {}))
            .collect()
    }

    fn assert_sane(scene: &Scene, what: &str) -> Vec<Image> {
        let bound = radiance_bound(scene);
        let imgs = all_methods(scene);
        for (img, m) in imgs.iter().zip(Method::ALL) {
            for p in &img.pixels {
                assert!(p.iter().all(|v| v.is_finite()), "{what} {m:?}: {p:?}");
                assert!(
                    (0.0..=1.0).contains(&p[3]) && p[..3].iter().all(|v| (0.0..=bound).contains(v)),
                    "{what} {m:?}: {p:?}"
                );
            }
        }
        imgs
    }

    fn has_signal(img: &Image) -> bool {
        img.pixels.iter().any(|p| p[3] > 0.05)
    }

    #[test]
    fn henyey_greenstein_at_and_near_the_delta_limits() {
        for g in [-1.0, -0.999, 0.0, 0.999, 1.0] {
            let mut s = demo_scene("pair").unwrap();
            s.settings.hg_g = g;
            let imgs = assert_sane(&s, &format!("g = {g}"));
            assert!(has_signal(&imgs[2]));
        }
    }

    #[test]
    fn constant_volume_has_no_gradient_anywhere() {
        let d = VolumeData::new(
            "flat",
            [16; 3],
            Voxels::F32(vec![0.6; 4096]),
            Mat4::IDENTITY,
        )
        .unwrap();
        let mut v = SceneVolume::new(
            Arc::new(d),
            TransferFunction::preset("translucent").unwrap(),
        );
        v.window = [0.0, 1.0];
        let s = Scene::with_auto_camera(vec![v]);
        let imgs = assert_sane(&s, "constant");
        assert!(imgs.iter().all(has_signal));
    }

    #[test]
    fn one_voxel_thick_volume() {
        let vals: Vec<f32> = (0..32 * 32).map(|i| (i % 32) as f32 / 31.0).collect();
        let d = VolumeData::new(
            "slab",
            [32, 32, 1],
            Voxels::F32(vals),
            Mat4::from_scale(Vec3::splat(1.5)),
        )
        .unwrap();
        let mut v = SceneVolume::new(Arc::new(d), TransferFunction::preset("opaque").unwrap());
        v.window = [0.0, 1.0];
        let mut s = Scene::with_auto_camera(vec![v]);
        s.camera = Camera::looking_at(
            Vec3::new(23.0, 23.0, 0.0),
            Vec3::new(0.2, 0.1, 1.0),
            80.0,
            40.0,
        );
        let imgs = assert_sane(&s, "slab");
        assert!(has_signal(&imgs[0]), "the slab is seen face on");
    }

    #[test]
    fn camera_inside_a_volume() {
        let mut s = demo_scene("pair").unwrap();
        s.camera = Camera::looking_at(
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.3, -1.0, 0.2),
            5.0,
            60.0,
        );
        let imgs = assert_sane(&s, "inside");
        assert!(imgs.iter().all(has_signal));
    }

    #[test]
    fn light_parallel_to_the_view_and_along_axes() {
        let base = demo_scene("pair").unwrap();
        let view = (Vec3::from(base.camera.position) - Vec3::from(base.camera.target)).normalize();
        for dir in [view, -view, Vec3::X, -Vec3::Y, Vec3::Z] {
            let mut s = base.clone();
            s.light.direction = dir.to_array();
            assert_sane(&s, &format!("light {dir}"));
        }
    }

    #[test]
    fn density_scale_from_a_thousandth_to_a_thousand() {
        for k in [1e-3, 1e-1, 1.0, 1e1, 1e3] {
            let mut s = demo_scene("pair").unwrap();
            for v in &mut s.volumes {
                v.density_scale = k;
            }
            let imgs = assert_sane(&s, &format!("density {k}"));
            if k >= 1.0 {
                assert!(has_signal(&imgs[1]), "density {k}");
            }
        }
    }

    /// Steps from 4 voxels down to 0.05: the L1 image converges. The error against the
    /// finest step falls with the step (measured order printed; the test asserts it is at
    /// least 0.5 between 2 and 0.25 voxels, and that 4 voxels is still finite and sane).
    #[test]
    fn step_sizes_converge() {
        let d = marschner_lobb_volume(32, 1.0);
        let mut v = SceneVolume::new(
            Arc::new(d),
            TransferFunction::preset("translucent").unwrap(),
        );
        v.window = [0.3, 0.8];
        let base = Scene::with_auto_camera(vec![v]);
        let at = |step: f32| {
            let mut s = base.clone();
            s.settings.step_mm = step;
            s.settings.shadow_step_mm = step;
            render(&PreparedScene::new(&s), Method::L1, 32, 24, &|_| {})
        };
        let reference = at(0.05);
        let steps = [4.0f32, 2.0, 1.0, 0.5, 0.25];
        let errs: Vec<f64> = steps
            .iter()
            .map(|&h| compare(&at(h), &reference, true).unwrap().rel_rmse)
            .collect();
        let order = (errs[1] / errs[4]).ln() / (steps[1] / steps[4]).ln() as f64;
        println!("steps {steps:?} relRMSE {errs:?}; order between 2 and 0.25 voxels: {order:.2}");
        assert!(order > 0.5, "order {order}");
        assert!(errs.iter().all(|e| e.is_finite()));
    }
}

/// Temporal stability: turning the light by 0.5° changes an L2 image by less than 1 %
/// relRMSE (the jitter and scatter pattern are fixed, so nothing flickers), and
/// orbiting the camera by 0.5° by less than 10 % (edges move by about a pixel at
/// 96×64; measured values printed).
#[test]
fn small_changes_make_small_differences() {
    use glam::{Quat, Vec3};
    use lumivol_core::compare::compare;
    let base = lumivol_core::demo::demo_scene("pair").unwrap();
    let img = |s: &Scene| render(&PreparedScene::new(s), Method::L2, 96, 64, &|_| {});
    let reference = img(&base);
    let mut lit = base.clone();
    let turn = Quat::from_axis_angle(Vec3::Z, 0.5f32.to_radians());
    lit.light.direction = (turn * base.light.dir()).to_array();
    let dl = compare(&img(&lit), &reference, true).unwrap();
    let mut moved = base.clone();
    moved.camera.orbit(0.5f32.to_radians(), 0.0);
    let dc = compare(&img(&moved), &reference, true).unwrap();
    println!("light 0.5°: {dl:?}; camera 0.5°: {dc:?}");
    assert!(dl.rel_rmse < 0.01, "{dl:?}");
    assert!(dc.rel_rmse < 0.10, "{dc:?}");
}
