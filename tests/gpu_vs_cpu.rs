//! The GPU kernels against their CPU twins on lavapipe (or any adapter): for every
//! method and several small scenes, the same image within a stated tolerance.
//!
//! Tolerance: relRMSE < 1 % over pixels with signal and max |Δ| < 0.05 (linear radiance,
//! where the brightest pixels are about 0.5). The two sides run the same arithmetic on
//! the same samples with the same jitter; they differ only in the texture unit's
//! trilinear filter and in f32 rounding of `exp`, `pow` and `sqrt`. Measured on llvmpipe
//! (2026-12-13): f32 volumes agree to about 10⁻⁶ relRMSE; u8 volumes (r8unorm, filtered
//! with 8-bit fixed-point weights) to 0.03–0.5 %, with single pixels up to 0.013 where a
//! sample moves across a steep transfer-function edge. Since 2026-12-17 the renderer
//! stores u8 volumes as r16unorm where its probe finds the 8-bit filter rounding
//! (llvmpipe: `Renderer::widens_u8`), and every scene here then agrees to 10⁻⁶–10⁻³
//! (the nested u8 shell 5·10⁻⁶). The bounds leave room for other GPUs' filters.
//!
//! Run serially (one device); with no adapter the test fails and says how to install one.

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lumivol_core::clip::{ClipPlane, CropBox};
use lumivol_core::compare::compare;
use lumivol_core::demo::{demo_scene, marschner_lobb_volume, shell_volume};
use lumivol_core::march::{Method, render};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::transfer::TransferFunction;
use lumivol_core::volume::{VolumeData, Voxels};
use lumivol_core::{Scene, SceneVolume};
use lumivol_render::{GpuContext, RenderTarget, Renderer, read_texture};

const REL_RMSE: f64 = 0.01;
const MAX_ABS: f64 = 0.05;

/// The nested scene's bound: its u8 shell under the opaque step TF (σ from 0 to 9.2/mm
/// over 13 grey levels) puts a face inside a step's cells, whose bisection and optical
/// depth follow the texture unit's 8-bit filter weights. Measured 2026-12-14 with the
/// cells: L1 1.9 %, l2-paper 1.2 %, L2 0.85 % (0.57, 0.36, 0.25 % with the previous
/// march), largest pixel difference 0.063 (0.036); moving the CPU's volumes by
/// 0.004 mm alone moves its L1 by 1.6 %. It applies only where u8 volumes stay
/// r8unorm; where the renderer widens them the nested scene takes the common bound.
const NESTED_REL_RMSE: f64 = 0.025;
const NESTED_MAX_ABS: f64 = 0.1;

fn context() -> GpuContext {
    GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

fn scenes() -> Vec<(&'static str, Scene)> {
    let ml = Arc::new(marschner_lobb_volume(64, 1.0));
    let tf = |name| TransferFunction::preset(name).unwrap();
    let ml_vol = |tf_name| {
        let mut v = SceneVolume::new(ml.clone(), tf(tf_name));
        v.window = [0.3, 0.8];
        v
    };
    let one = Scene::with_auto_camera(vec![ml_vol("translucent")]);
    let pair = demo_scene("pair").unwrap();
    // A small shell entirely inside the Marschner–Lobb cube.
    let inner = Arc::new(shell_volume(
        [24, 20, 28],
        Vec3::new(1.0, 1.2, 0.8),
        Vec3::new(3.0, -2.0, 1.0),
    ));
    let mut iv = SceneVolume::new(inner, tf("opaque"));
    iv.window = [0.0, 220.0];
    let nested = Scene::with_auto_camera(vec![ml_vol("translucent"), iv]);
    // Two volumes far apart, one with a rotated affine.
    let far = {
        let mut d = (*ml).clone();
        d.world_from_index = Mat4::from_translation(Vec3::new(90.0, 0.0, 0.0))
            * Mat4::from_rotation_y(0.6)
            * d.world_from_index;
        Arc::new(d)
    };
    let mut fv = SceneVolume::new(far, tf("mri-t1"));
    fv.window = [0.2, 0.9];
    let disjoint = Scene::with_auto_camera(vec![ml_vol("ct-bone"), fv]);
    // The same field stored as i16 with negative values (CT-like) and as u16: the
    // r16unorm textures and their texel maps (i16 stored offset by 32768).
    let sixteen = |name: &str, signed: bool, window: [f32; 2]| {
        let Voxels::F32(v) = &ml.voxels else {
            unreachable!("the Marschner-Lobb volume is f32")
        };
        let voxels = match signed {
            true => Voxels::I16(v.iter().map(|x| (x * 3000.0 - 1000.0) as i16).collect()),
            false => Voxels::U16(v.iter().map(|x| (x * 60000.0) as u16).collect()),
        };
        let d = VolumeData::new(name, ml.dims, voxels, ml.world_from_index).unwrap();
        let mut sv = SceneVolume::new(Arc::new(d), tf("translucent"));
        sv.window = window;
        Scene::with_auto_camera(vec![sv])
    };
    // Two oblique planes through the pair; the shell is not clipped but cropped in its
    // own (flipped-x, anisotropic) grid.
    let mut clipped = pair.clone();
    let (lo, hi) = clipped.world_bounds().unwrap();
    let c = 0.5 * (lo + hi);
    clipped.clip_planes = vec![
        ClipPlane::new(c, Vec3::new(1.0, -0.4, 0.3)),
        ClipPlane::new(c + Vec3::Z * 5.0, Vec3::new(0.2, 0.3, -1.0)),
    ];
    clipped.volumes[1].clipped = false;
    let d = clipped.volumes[1].data.dims.map(|n| n as f32);
    clipped.volumes[1].crop = Some(CropBox {
        min: [0.3 * d[0], 0.0, 0.1 * d[2]],
        max: [d[0], 0.7 * d[1], 0.65 * d[2]],
    });
    let i16_scene = sixteen("ml-i16", true, [-100.0, 1400.0]);
    let u16_scene = sixteen("ml-u16", false, [18000.0, 48000.0]);
    vec![
        ("one volume", one),
        ("pair (spacings, flipped x)", pair),
        ("pair, clipped and cropped", clipped),
        ("nested", nested),
        ("disjoint", disjoint),
        ("i16 with negative values", i16_scene),
        ("u16", u16_scene),
    ]
}

#[test]
fn gpu_equals_cpu_for_every_method() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let (w, h) = (96, 64);
    let mut failures = Vec::new();
    for (name, scene) in scenes() {
        renderer.set_scene(&scene).unwrap();
        let prepared = PreparedScene::new(&scene);
        for &method in Method::ALL {
            let gpu = renderer.render_image(method, w, h).unwrap();
            let cpu = render(&prepared, method, w, h, &|_| {});
            let c = compare(&gpu, &cpu, true).unwrap();
            println!("{name} / {}: {c:?}", method.name());
            assert!(c.pixels > 200, "{name}: the scene should cover the image");
            let (bound, max_abs) = match name {
                "nested" if !renderer.widens_u8() => (NESTED_REL_RMSE, NESTED_MAX_ABS),
                _ => (REL_RMSE, MAX_ABS),
            };
            if !(c.rel_rmse < bound && c.max_abs < max_abs) {
                failures.push(format!("{name} / {}: {c:?}", method.name()));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "GPU differs from CPU:\n{}",
        failures.join("\n")
    );
}

/// The viewer's 8-bit target holds what the PNG holds: the GPU's exposure, tone map
/// and sRGB encoding against the CPU's `Image::displayed` and `to_srgb8`, within 1.5
/// levels on average, for both tone maps (which differ by over 20 levels somewhere).
#[test]
fn display_targets_match_the_cpu_tone_map() {
    use lumivol_core::display::{Display, ToneMap};
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let (w, h) = (96, 64);
    let tex = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("display target"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = tex.create_view(&Default::default());
    let mut cpu_images = Vec::new();
    for tone_map in [ToneMap::Filmic, ToneMap::Clamp] {
        let mut scene = demo_scene("pair").unwrap();
        scene.display = Display {
            exposure: 1.0,
            tone_map,
        };
        renderer.set_scene(&scene).unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let frame = RenderTarget {
            view: &view,
            format: wgpu::TextureFormat::Rgba8Unorm,
            width: w,
            height: h,
        };
        renderer.render(&mut enc, &frame, Method::L1).unwrap();
        ctx.queue.submit([enc.finish()]);
        let gpu = read_texture(&ctx.device, &ctx.queue, &tex).unwrap();
        let cpu_linear = render(&PreparedScene::new(&scene), Method::L1, w, h, &|_| {});
        let cpu = cpu_linear.displayed(&scene.display).to_srgb8();
        let gpu_rgb = gpu.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]);
        let diff: f64 = gpu_rgb
            .zip(&cpu)
            .map(|(g, c)| (g as f64 - *c as f64).abs())
            .sum::<f64>()
            / cpu.len() as f64;
        println!("{tone_map:?}: mean |GPU - CPU| {diff:.3} levels");
        assert!(diff < 1.5, "{tone_map:?}: {diff} levels");
        cpu_images.push(cpu);
    }
    let apart = cpu_images[0]
        .iter()
        .zip(&cpu_images[1])
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    assert!(
        apart > 20,
        "filmic and clamp differ: {apart} levels at most"
    );
}

/// Refusals that name the limit: a volume over max_texture_dimension_3d (checked before
/// any upload) and more volumes than there are slots. The renderer keeps its scene.
#[test]
fn over_the_limits_is_a_clear_error() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let pair = demo_scene("pair").unwrap();
    renderer.set_scene(&pair).unwrap();
    let before = renderer.render_image(Method::Phong, 16, 8).unwrap();
    let limit = ctx.device.limits().max_texture_dimension_3d;
    let n = limit + 1;
    let long = VolumeData::new(
        "long",
        [n, 1, 1],
        Voxels::U8(vec![1; n as usize]),
        Mat4::IDENTITY,
    )
    .unwrap();
    // The first volumes are already uploaded; the last is refused.
    let mut big = pair.clone();
    big.volumes.push(SceneVolume::new(
        Arc::new(long),
        TransferFunction::preset("opaque").unwrap(),
    ));
    let e = renderer.set_scene(&big).unwrap_err().to_string();
    assert!(
        e.contains("max_texture_dimension_3d") && e.contains(&limit.to_string()),
        "{e}"
    );

    let ml = Arc::new(marschner_lobb_volume(8, 1.0));
    let nine = (0..9)
        .map(|_| SceneVolume::new(ml.clone(), TransferFunction::preset("opaque").unwrap()))
        .collect();
    let e = renderer
        .set_scene(&Scene::with_auto_camera(nine))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at most 8"), "{e}");
    // The previous scene is untouched.
    assert_eq!(renderer.render_image(Method::Phong, 16, 8).unwrap(), before);
}

#[path = "support/random_scene.rs"]
mod random_scene;

/// Random scenes (1–3 volumes — each volume count is its own pipeline, and llvmpipe
/// compiles the 8-volume L2 kernel slowly; 8 volumes are tested below — random affines
/// and TFs, cameras sometimes inside) render
/// the same on the GPU as on the CPU: relRMSE < 1 % or, for nearly black images, max
/// |Δ| < 2·10⁻³ of the radiance bound. f32 volumes, so the texture filter is exact
/// enough that only rounding remains. Scenes whose densest matter changes the optical
/// depth by more than 10⁻³ per f32 ulp of position are set aside: there (a case CI drew
/// had 1815/mm at 111 mm, 0.024 per ulp) a few ulps of rounding move a shadow ray's
/// start through the lit layer, and no two f32 implementations agree.
#[test]
fn random_scenes_gpu_equals_cpu() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    let ctx = context();
    // The runner takes a Fn closure: the renderer lives in a RefCell.
    let renderer = std::cell::RefCell::new(Renderer::new(&ctx.device, &ctx.queue));
    // A fixed seed: CI runs the same 16 cases every time (LUMIVOL_PROPTEST_RANDOM=1 draws
    // new ones and LUMIVOL_PROPTEST_CASES=N sets their number, for a search by hand).
    let cases = std::env::var("LUMIVOL_PROPTEST_CASES").map_or(16, |c| c.parse().unwrap());
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = match std::env::var_os("LUMIVOL_PROPTEST_RANDOM") {
        Some(_) => TestRunner::new(config),
        None => TestRunner::new_with_rng(
            config.clone(),
            proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm),
        ),
    };
    let result = runner.run(&random_scene::scene_spec_up_to(3), |spec| {
        let scene = random_scene::build(&spec);
        // f32 positions cannot resolve a mean free path of a few ulps: there the two
        // sides' different rounding moves a shadow ray's start across the lit layer.
        prop_assume!(random_scene::optical_depth_per_ulp(&scene) < 1e-3);
        let mut renderer = renderer.borrow_mut();
        renderer.set_scene(&scene).unwrap();
        let prepared = PreparedScene::new(&scene);
        let bound = random_scene::radiance_bound(&scene) as f64;
        for &m in Method::ALL {
            let gpu = renderer.render_image(m, 16, 12).unwrap();
            let cpu = render(&prepared, m, 16, 12, &|_| {});
            let c = compare(&gpu, &cpu, true).unwrap();
            prop_assert!(
                c.rel_rmse < REL_RMSE || c.max_abs < 2e-3 * bound,
                "{}: {c:?} (bound {bound})",
                m.name()
            );
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// All 8 slots at once: eight volumes with different affines, GPU = CPU (l2-paper, whose
/// 8-volume kernel llvmpipe compiles slowly, is left to the other tests).
#[test]
fn eight_volumes_gpu_equals_cpu() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let tf = TransferFunction::preset("translucent").unwrap();
    let vols = (0..8)
        .map(|i| {
            let mut d = marschner_lobb_volume(12, 1.0);
            let a = i as f32 * std::f32::consts::TAU / 8.0;
            d.world_from_index =
                Mat4::from_translation(Vec3::new(9.0 * a.cos(), 9.0 * a.sin(), 0.0))
                    * Mat4::from_rotation_z(a)
                    * d.world_from_index;
            let mut v = SceneVolume::new(Arc::new(d), tf.clone());
            v.window = [0.3, 0.8];
            v
        })
        .collect();
    let scene = Scene::with_auto_camera(vols);
    renderer.set_scene(&scene).unwrap();
    let prepared = PreparedScene::new(&scene);
    for m in [Method::Phong, Method::L1, Method::L2] {
        let c = compare(
            &renderer.render_image(m, 32, 24).unwrap(),
            &render(&prepared, m, 32, 24, &|_| {}),
            true,
        )
        .unwrap();
        assert!(
            c.rel_rmse < REL_RMSE && c.pixels > 100,
            "{}: {c:?}",
            m.name()
        );
    }
}

/// Rays whose shadow rays take tens of thousands of sub-steps in all (the pair at a
/// 0.1 mm shadow step: up to 43 000 per ray) render the same on the GPU. llvmpipe ends
/// every loop of an invocation once their iterations together pass 65535 (for the 8
/// lanes of a SIMD group together); the renderer splits such frames into dispatches
/// that each stay inside it. Before, rays were cut short silently: L1 relRMSE 38 % here.
#[test]
fn long_shadow_rays_gpu_equals_cpu() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let mut scene = demo_scene("pair").unwrap();
    scene.settings.shadow_step_mm = 0.1;
    renderer.set_scene(&scene).unwrap();
    let prepared = PreparedScene::new(&scene);
    for m in [Method::L1, Method::L2] {
        let gpu = renderer.render_image(m, 64, 48).unwrap();
        let cpu = render(&prepared, m, 64, 48, &|_| {});
        let c = compare(&gpu, &cpu, true).unwrap();
        assert!(c.rel_rmse < REL_RMSE, "{}: {c:?}", m.name());
    }
}

/// A frame is split into dispatches that each stay inside llvmpipe's loop budget, so
/// even a translucent scene at a fine shadow step renders whole. Where one sample's
/// shadow ray alone passes the budget (here up to a million shadow sub-steps), no split helps:
/// the frame is an error that says so, not a silently wrong image. Steps that would make
/// a ray take over a million samples are refused when the scene is set.
#[test]
fn rays_a_driver_cuts_short_are_an_error() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let mut scene = demo_scene("pair").unwrap();
    let (lo, hi) = scene.world_bounds().unwrap();
    let diagonal = (hi - lo).length();
    scene.settings.step_mm = diagonal / 40.0;
    scene.settings.shadow_step_mm = diagonal / 1_000_000.0;
    scene.settings.empty_space_skipping = false;
    renderer.set_scene(&scene).unwrap();
    let name = ctx.device.adapter_info().name;
    match renderer.render_image(Method::L2, 8, 8) {
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("cut short") && e.contains("65535"), "{e}");
            assert!(name.contains("llvmpipe"), "{name} cut rays short: {e}");
        }
        // Hardware GPUs have no such limit; llvmpipe must have cut these rays.
        Ok(_) => assert!(!name.contains("llvmpipe"), "llvmpipe cut no ray"),
    }
    for (field, step) in [("step_mm", 1e-9), ("shadow_step_mm", 1e-9)] {
        let mut absurd = demo_scene("pair").unwrap();
        match field {
            "step_mm" => absurd.settings.step_mm = step,
            _ => absurd.settings.shadow_step_mm = step,
        }
        let e = renderer.set_scene(&absurd).unwrap_err().to_string();
        assert!(
            e.contains(&format!("settings.{field}")) && e.contains("samples"),
            "{e}"
        );
    }
}

/// A camera, light, step or crop change on a renderer that has the scene renders exactly
/// what a renderer given the changed scene afresh renders (only the uniforms are
/// rewritten), and a transfer-function change is not mistaken for one.
#[test]
fn view_changes_match_a_fresh_upload() {
    let ctx = context();
    let mut warm = Renderer::new(&ctx.device, &ctx.queue);
    let scene = demo_scene("pair").unwrap();
    warm.set_scene(&scene).unwrap();
    warm.render_image(Method::L2, 32, 24).unwrap();
    let mut moved = scene.clone();
    moved.camera.position[0] += 40.0;
    moved.light.direction = [0.2, -0.5, 0.8];
    moved.settings.step_mm *= 0.5;
    moved.settings.shadow_step_mm *= 2.0;
    let mut cropped = moved.clone();
    let top = cropped.volumes[1].data.dims.map(|n| n as f32 - 1.0);
    cropped.volumes[1].crop = Some(CropBox {
        min: [0.0, 0.0, 0.4 * top[2]],
        max: top,
    });
    let mut retuned = cropped.clone();
    retuned.volumes[0].transfer_function = TransferFunction::preset("translucent").unwrap();
    for s in [&moved, &cropped, &retuned] {
        warm.set_scene(s).unwrap();
        let mut fresh = Renderer::new(&ctx.device, &ctx.queue);
        fresh.set_scene(s).unwrap();
        for m in [Method::Phong, Method::L2] {
            assert_eq!(
                warm.render_image(m, 32, 24).unwrap(),
                fresh.render_image(m, 32, 24).unwrap()
            );
        }
    }
}
