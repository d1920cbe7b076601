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
use lumivol_core::path::{PathImage, PathSettings, render_path};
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

/// A `w × h` texture of `format` that a kernel can write and a test can read back.
fn storage_texture(ctx: &GpuContext, w: u32, h: u32, format: wgpu::TextureFormat) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test target"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// A target over all of a `w × h` texture's `view`.
fn target(
    view: &wgpu::TextureView,
    format: wgpu::TextureFormat,
    w: u32,
    h: u32,
) -> RenderTarget<'_> {
    RenderTarget {
        view,
        format,
        width: w,
        height: h,
    }
}

/// Records `record` into a fresh encoder, submits it and returns what `record` returned.
fn submit<T>(ctx: &GpuContext, record: impl FnOnce(&mut wgpu::CommandEncoder) -> T) -> T {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let out = record(&mut enc);
    ctx.queue.submit([enc.finish()]);
    out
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
    let tex = storage_texture(&ctx, w, h, wgpu::TextureFormat::Rgba8Unorm);
    let view = tex.create_view(&Default::default());
    let mut cpu_images = Vec::new();
    for tone_map in [ToneMap::Filmic, ToneMap::Clamp] {
        let mut scene = demo_scene("pair").unwrap();
        scene.display = Display {
            exposure: 1.0,
            tone_map,
        };
        renderer.set_scene(&scene).unwrap();
        let frame = target(&view, wgpu::TextureFormat::Rgba8Unorm, w, h);
        submit(&ctx, |enc| {
            renderer.render(enc, &frame, Method::L1).unwrap()
        });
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

/// Refusals that name the limit: a brick pool over the renderer's memory budget
/// (checked before any upload) and more volumes than there are slots. The renderer
/// keeps its scene.
#[test]
fn over_the_limits_is_a_clear_error() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let pair = demo_scene("pair").unwrap();
    renderer.set_scene(&pair).unwrap();
    let before = renderer.render_image(Method::Phong, 16, 8).unwrap();
    let held = renderer.gpu_bytes();
    let budget = renderer.volume_bytes() + (1 << 20);
    renderer.set_memory_budget(budget);
    // A 64³ f32 volume of no constant brick needs 8 slots of 33³ texels: 1.1 MB more.
    let mut big = pair.clone();
    big.volumes.push(SceneVolume::new(
        Arc::new(marschner_lobb_volume(64, 1.0)),
        TransferFunction::preset("opaque").unwrap(),
    ));
    let e = renderer.set_scene(&big).unwrap_err().to_string();
    assert!(
        e.contains("over the budget") && e.contains(&budget.to_string()),
        "{e}"
    );
    assert_eq!(renderer.gpu_bytes(), held);

    let ml = Arc::new(marschner_lobb_volume(8, 1.0));
    let too_many = (0..65)
        .map(|_| SceneVolume::new(ml.clone(), TransferFunction::preset("opaque").unwrap()))
        .collect();
    let e = renderer
        .set_scene(&Scene::with_auto_camera(too_many))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at most 64"), "{e}");
    // The previous scene is untouched.
    assert_eq!(renderer.render_image(Method::Phong, 16, 8).unwrap(), before);
}

/// A volume longer than the device's 3-D texture limit (64 × 64 × (limit + 4): 4100
/// voxels on lavapipe, whose limit is 4096) renders, because the brick pool addresses
/// it by brick; GPU = CPU for a local and a shadowed method, seen near its top end,
/// where the voxels past the limit are. Its field is a column of balls along z in air,
/// so most of its 2 × 2 × 129 bricks are constant and share one slot.
#[test]
fn a_volume_beyond_the_texture_limit_renders_like_the_cpu() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let limit = ctx.device.limits().max_texture_dimension_3d;
    if limit + 4 > lumivol_core::volume::MAX_DIM {
        // No volume may pass such a limit (16384 on NVIDIA): the loaders' own cap is lower.
        eprintln!("skipped: this device's 3-D texture limit {limit} is at the voxel cap");
        return;
    }
    let dims = [64, 64, limit + 4];
    let mut v = Vec::with_capacity(dims.iter().map(|&d| d as usize).product());
    for z in 0..dims[2] {
        // A ball of radius 30 every 256 voxels, and one across the limit, each falling
        // off from its centre.
        let dz = ((z % 256) as f32 - 128.0)
            .abs()
            .min((z as f32 - limit as f32).abs());
        for y in 0..64 {
            for x in 0..64 {
                let r = Vec3::new(x as f32 - 31.5, y as f32 - 31.5, dz).length();
                v.push((255.0 * (1.0 - r / 30.0)).clamp(0.0, 255.0) as u8);
            }
        }
    }
    let data = VolumeData::new("tall", dims, Voxels::U8(v), Mat4::IDENTITY).unwrap();
    let mut sv = SceneVolume::new(Arc::new(data), TransferFunction::preset("opaque").unwrap());
    sv.window = [0.0, 255.0];
    let mut scene = Scene::with_auto_camera(vec![sv]);
    // Close to the ball across the limit: 80 mm of the image's height.
    scene.camera = lumivol_core::Camera::looking_at(
        Vec3::new(32.0, 32.0, limit as f32 - 20.0),
        Vec3::new(1.0, 0.4, -0.2),
        150.0,
        30.0,
    );
    renderer.set_scene(&scene).unwrap();
    let (stored, total) = renderer.pool_bricks();
    assert_eq!(total, 2 * 2 * (limit + 4).div_ceil(32));
    assert!(stored < total / 2, "{stored} of {total} bricks stored");
    let prepared = PreparedScene::new(&scene);
    for m in [Method::Phong, Method::L1] {
        let gpu = renderer.render_image(m, 96, 64).unwrap();
        let cpu = render(&prepared, m, 96, 64, &|_| {});
        let c = compare(&gpu, &cpu, true).unwrap();
        println!("tall / {}: {c:?}", m.name());
        assert!(
            c.rel_rmse < REL_RMSE && c.max_abs < MAX_ABS && c.pixels > 500,
            "{}: {c:?}",
            m.name()
        );
    }
}

#[path = "support/random_scene.rs"]
mod random_scene;

/// Random scenes (1–3 volumes, to keep the CPU reference quick; 16 and 64 volumes are
/// tested below — random affines and TFs, cameras sometimes inside) render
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

/// `n` small Marschner–Lobb volumes (`voxels`³, 1 mm), each rotated about z by its
/// own angle and placed by `place(i)`.
fn many_volumes(n: usize, voxels: u32, place: impl Fn(usize) -> Vec3) -> Scene {
    let tf = TransferFunction::preset("translucent").unwrap();
    let ml = marschner_lobb_volume(voxels, 1.0);
    let vols = (0..n)
        .map(|i| {
            let mut d = ml.clone();
            let a = i as f32 * std::f32::consts::TAU / n as f32;
            d.world_from_index =
                Mat4::from_translation(place(i)) * Mat4::from_rotation_z(a) * d.world_from_index;
            let mut v = SceneVolume::new(Arc::new(d), tf.clone());
            v.window = [0.3, 0.8];
            v
        })
        .collect();
    Scene::with_auto_camera(vols)
}

/// GPU = CPU for `methods` on `scene` at 32 × 24.
fn assert_gpu_equals_cpu(renderer: &mut Renderer, scene: &Scene, methods: &[Method]) {
    renderer.set_scene(scene).unwrap();
    let prepared = PreparedScene::new(scene);
    for &m in methods {
        let c = compare(
            &renderer.render_image(m, 32, 24).unwrap(),
            &render(&prepared, m, 32, 24, &|_| {}),
            true,
        )
        .unwrap();
        println!("{} volumes / {}: {c:?}", scene.volumes.len(), m.name());
        assert!(
            c.rel_rmse < REL_RMSE && c.pixels > 100,
            "{} volumes / {}: {c:?}",
            scene.volumes.len(),
            m.name()
        );
    }
}

/// Sixteen intersecting volumes with different affines on a ring, each overlapping its
/// neighbours and all meeting near the centre: GPU = CPU through one pipeline per
/// method.
#[test]
fn sixteen_intersecting_volumes_gpu_equals_cpu() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let scene = many_volumes(16, 12, |i| {
        let a = i as f32 * std::f32::consts::TAU / 16.0;
        Vec3::new(5.0 * a.cos(), 5.0 * a.sin(), 0.0)
    });
    assert_gpu_equals_cpu(
        &mut renderer,
        &scene,
        &[Method::Phong, Method::L1, Method::L2],
    );
}

/// All 64 slots: an 8 × 8 tiling of disjoint volumes, GPU = CPU for a local and a
/// shadowed method.
#[test]
fn sixty_four_volumes_gpu_equals_cpu() {
    let ctx = context();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let scene = many_volumes(64, 8, |i| {
        Vec3::new(12.0 * (i % 8) as f32, 12.0 * (i / 8) as f32, 0.0)
    });
    assert_gpu_equals_cpu(&mut renderer, &scene, &[Method::Phong, Method::L1]);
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
    // A refining frame of several dispatches (on llvmpipe) joins each pixel's average
    // once, in the dispatch where its ray ends.
    let gpu = renderer
        .render_refined_image(Method::L2, 2, 64, 48)
        .unwrap();
    let cpu = lumivol_core::march::refine(&prepared, Method::L2, (64, 48), 2).unwrap();
    let c = compare(&gpu.mean, &cpu.mean, true).unwrap();
    assert!(c.rel_rmse < REL_RMSE, "refined: {c:?}");
}

/// A frame is split into dispatches that each stay inside llvmpipe's loop budget, so
/// even a translucent scene at a fine shadow step renders whole. Where one sample's
/// shadow ray alone passes the budget (here shadow steps of a millionth of the diagonal,
/// which far steps grow to at most 4 of: hundreds of thousands per ray), no split helps:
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
/// rewritten), and a transfer-function change is not mistaken for one: it rebuilds the
/// tables of the volume it changed and no other.
#[test]
fn view_changes_match_a_fresh_upload() {
    let ctx = context();
    let mut warm = Renderer::new(&ctx.device, &ctx.queue);
    let scene = demo_scene("pair").unwrap();
    warm.set_scene(&scene).unwrap();
    assert_eq!(
        warm.tables_built(),
        2,
        "the first scene builds every volume's"
    );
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
    let mut hidden = retuned.clone();
    hidden.volumes[0].visible = false;
    let mut rewindowed = retuned.clone();
    rewindowed.volumes[1].window[1] *= 1.1;
    let mut denser = rewindowed.clone();
    denser.volumes[0].density_scale *= 1.5;
    // New voxels (scaled values) under the same TF: their own tables and brick ranges,
    // never the old ones' (whose bounds would leave matter out).
    let mut copied = denser.clone();
    let mut voxels = (*copied.volumes[1].data).clone();
    voxels.value_scale *= 1.3;
    copied.volumes[1].data = Arc::new(voxels);
    let mut swapped = copied.clone();
    swapped.volumes.swap(0, 1);
    // What each change costs in tables: none for a view change, one for each volume
    // whose window, TF, density or voxels changed or that is shown again, none for
    // hiding one or for reordering (each keeps its own, wherever it now sits).
    let changes = [
        (&moved, 0),
        (&cropped, 0),
        (&retuned, 1),
        (&hidden, 0),
        (&retuned, 1),
        (&rewindowed, 1),
        (&denser, 1),
        (&copied, 1),
        (&swapped, 0),
    ];
    for (i, (s, built)) in changes.into_iter().enumerate() {
        warm.set_scene(s).unwrap();
        assert_eq!(warm.tables_built(), built, "change {i}");
        let mut fresh = Renderer::new(&ctx.device, &ctx.queue);
        fresh.set_scene(s).unwrap();
        for m in [Method::Phong, Method::L2] {
            let same =
                warm.render_image(m, 32, 24).unwrap() == fresh.render_image(m, 32, 24).unwrap();
            assert!(
                same,
                "change {i}, {m:?}: the warm renderer's image is not a fresh one's"
            );
        }
    }
}

/// The summed rgb radiance of an estimate over all pixels, and that sum's variance
/// (the squared standard errors add).
fn summed(p: &PathImage) -> (f64, f64) {
    let (mut s, mut v) = (0.0, 0.0);
    for (m, e) in p.mean.pixels.iter().zip(&p.std_err.pixels) {
        for c in 0..3 {
            s += m[c] as f64;
            v += (e[c] as f64).powi(2);
        }
    }
    (s, v)
}

/// The share of signal pixels (alpha > 0 on either side) whose rgb means differ by
/// less than 4 combined standard errors in every channel.
fn share_within_4_sigma(a: &PathImage, b: &PathImage) -> f64 {
    let (mut n, mut ok) = (0usize, 0usize);
    for i in 0..a.mean.pixels.len() {
        let (ma, mb) = (a.mean.pixels[i], b.mean.pixels[i]);
        if ma[3] <= 0.0 && mb[3] <= 0.0 {
            continue;
        }
        n += 1;
        let within = (0..3).all(|c| {
            let d = (ma[c] - mb[c]).abs() as f64;
            let se = ((a.std_err.pixels[i][c] as f64).powi(2)
                + (b.std_err.pixels[i][c] as f64).powi(2))
            .sqrt();
            d <= 4.0 * se
        });
        ok += within as usize;
    }
    ok as f64 / n.max(1) as f64
}

/// How far the GPU path tracer may be from the CPU's when both trace the same streams:
/// paths part only where the texture filter or f32 rounding flips a decision. Measured
/// on llvmpipe (2026-12-18) on the four scenes below: 4·10⁻⁷ … 6·10⁻⁵ with single
/// scattering, 3·10⁻⁵ … 1.8·10⁻³ with all orders.
const SAME_STREAMS_REL_RMSE: f64 = 0.01;

/// The GPU path tracer against the CPU's in distribution, with independent streams
/// (the CPU's seed differs), on the fixed scenes with one volume, the flipped and
/// anisotropic pair, the nested and the disjoint pair, single scattering and all
/// orders: the summed radiance within 4 combined standard errors and within 1 %, and
/// at least 99 % of signal pixels within 4 combined standard errors (measured on
/// llvmpipe at 32×24 and 256 spp, 2026-12-18: sums −0.86 … +0.66 %, at most 2.3
/// standard errors; every signal pixel within 4). With the same seed the two trace
/// the same streams and give nearly the same image ([`SAME_STREAMS_REL_RMSE`]).
#[test]
fn gpu_path_tracer_agrees_with_the_cpu_in_distribution() {
    let ctx = context();
    let (w, h, spp) = (32, 24, 256);
    let keep = [
        "one volume",
        "pair (spacings, flipped x)",
        "nested",
        "disjoint",
    ];
    for (name, scene) in scenes().into_iter().filter(|(n, _)| keep.contains(n)) {
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
        renderer.set_scene(&scene).unwrap();
        for max_depth in [1, 0] {
            let gpu = renderer.render_path_image(spp, max_depth, w, h).unwrap();
            let ps = PathSettings { spp, max_depth };
            let cpu_path = |seed: u32| {
                let mut s = scene.clone();
                s.settings.seed = seed;
                render_path(&PreparedScene::new(&s), ps, w, h, &|_| {})
            };
            let cpu = cpu_path(scene.settings.seed ^ 0x9e37_79b9);
            let ((sg, vg), (sc, vc)) = (summed(&gpu), summed(&cpu));
            let se = (vg + vc).sqrt();
            let share = share_within_4_sigma(&gpu, &cpu);
            println!(
                "{name}, max_depth {max_depth}: sums GPU {sg:.3} CPU {sc:.3} ({:+.2} %, {:.1} SE), \
                 {:.2} % of pixels within 4 SE",
                100.0 * (sg / sc - 1.0),
                (sg - sc).abs() / se,
                100.0 * share
            );
            assert!((sg - sc).abs() <= 4.0 * se, "{name} {max_depth}: sums");
            assert!((sg - sc).abs() <= 0.01 * sc, "{name} {max_depth}: sums");
            assert!(share >= 0.99, "{name} {max_depth}: {share}");
            let same = cpu_path(scene.settings.seed);
            let c = compare(&gpu.mean, &same.mean, false).unwrap();
            println!(
                "{name}, max_depth {max_depth}, same streams: relRMSE {:.2e}",
                c.rel_rmse
            );
            assert!(
                c.rel_rmse < SAME_STREAMS_REL_RMSE,
                "{name} {max_depth}: {c:?}"
            );
        }
    }
}

/// Accumulation is exact: four calls of 8 paths per pixel equal one render of 32 (the
/// same streams in the same order), a reset clears the sums and a new scene restarts
/// them.
#[test]
fn gpu_path_accumulation_is_exact_and_restarts() {
    let ctx = context();
    let (w, h) = (24, 16);
    let scene = demo_scene("pair").unwrap();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    renderer.set_scene(&scene).unwrap();
    let once = renderer.render_path_image(32, 0, w, h).unwrap();
    let tex = storage_texture(&ctx, w, h, wgpu::TextureFormat::Rgba32Float);
    let view = tex.create_view(&Default::default());
    let frame = target(&view, wgpu::TextureFormat::Rgba32Float, w, h);
    let accumulate = |r: &mut Renderer, spp: u32| {
        submit(&ctx, |enc| r.accumulate_path(enc, &frame, spp, 0).unwrap())
    };
    renderer.reset_path();
    assert_eq!(renderer.path_spp(), 0);
    assert!(renderer.read_path().unwrap().is_none());
    let totals: Vec<u32> = (0..4).map(|_| accumulate(&mut renderer, 8)).collect();
    assert_eq!(totals, [8, 16, 24, 32]);
    let four = renderer.read_path().unwrap().unwrap();
    assert_eq!(four.mean, once.mean);
    assert_eq!(four.std_err, once.std_err);
    // The target holds the running mean.
    let shown = read_texture(&ctx.device, &ctx.queue, &tex).unwrap();
    let first: [f32; 4] = bytemuck::pod_read_unaligned(&shown[..16]);
    assert_eq!(first, once.mean.pixels[0]);
    // A reset, then 8: the first 8 streams again.
    let eight = renderer.render_path_image(8, 0, w, h).unwrap();
    renderer.reset_path();
    assert_eq!(accumulate(&mut renderer, 8), 8);
    assert_eq!(renderer.read_path().unwrap().unwrap().mean, eight.mean);
    // Setting a scene (here a moved light) restarts the sums.
    let mut moved = scene.clone();
    moved.light.direction = [0.3, -0.6, 0.7];
    renderer.set_scene(&moved).unwrap();
    assert_eq!(renderer.path_spp(), 0);
    assert_eq!(accumulate(&mut renderer, 8), 8);
    assert_ne!(renderer.read_path().unwrap().unwrap().mean, eight.mean);
    // Absurd sample counts are refused.
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    assert!(renderer.accumulate_path(&mut enc, &frame, 0, 0).is_err());
    assert!(renderer.render_path_image(0, 0, w, h).is_err());
}

/// Refining a march method averages frames with new jitter: the GPU's average of four
/// frames equals the CPU's twin ([`lumivol_core::march::refine`]) within the march
/// methods' GPU = CPU bounds; its first frame is the plain frame, bit for bit; the
/// average moves off the single frame; and a change of method or a new scene restarts
/// it.
#[test]
fn refining_averages_jittered_frames_like_the_cpu() {
    let ctx = context();
    let (w, h, frames) = (48, 32, 4);
    let keep = ["one volume", "pair (spacings, flipped x)"];
    let mut failures = Vec::new();
    for (name, scene) in scenes().into_iter().filter(|(n, _)| keep.contains(n)) {
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
        renderer.set_scene(&scene).unwrap();
        let prepared = PreparedScene::new(&scene);
        for &method in Method::ALL {
            let plain = renderer.render_image(method, w, h).unwrap();
            let first = renderer.render_refined_image(method, 1, w, h).unwrap();
            assert_eq!(first.mean, plain, "{name} / {}", method.name());
            let gpu = renderer.render_refined_image(method, frames, w, h).unwrap();
            assert_eq!(renderer.refine_frames(), frames);
            assert_eq!(renderer.path_spp(), 0, "a refinement is not a path trace");
            let cpu = lumivol_core::march::refine(&prepared, method, (w, h), frames).unwrap();
            let c = compare(&gpu.mean, &cpu.mean, true).unwrap();
            let moved = compare(&gpu.mean, &plain, true).unwrap();
            println!(
                "{name} / {}: GPU vs CPU {:.2e} (max {:.3}), off the plain frame {:.2e}",
                method.name(),
                c.rel_rmse,
                c.max_abs,
                moved.rel_rmse
            );
            if !(c.rel_rmse < REL_RMSE && c.max_abs < MAX_ABS) {
                failures.push(format!("{name} / {}: {c:?}", method.name()));
            }
            assert!(moved.rel_rmse > 1e-4, "{name}: the jitter did not change");
            assert!(gpu.std_err.pixels.iter().any(|e| e[0] > 0.0));
        }
        // The same method goes on averaging; another restarts it, and so does a new scene.
        let tex = storage_texture(&ctx, w, h, wgpu::TextureFormat::Rgba32Float);
        let view = tex.create_view(&Default::default());
        let frame = target(&view, wgpu::TextureFormat::Rgba32Float, w, h);
        let refine =
            |r: &mut Renderer, m: Method| submit(&ctx, |enc| r.refine(enc, &frame, m).unwrap());
        let last = *Method::ALL.last().unwrap();
        assert_eq!(refine(&mut renderer, last), frames + 1);
        assert_eq!(refine(&mut renderer, Method::Phong), 1);
        renderer.set_scene(&scene).unwrap();
        assert_eq!(renderer.refine_frames(), 0);
        assert_eq!(refine(&mut renderer, Method::Phong), 1);
    }
    assert!(
        failures.is_empty(),
        "GPU refinement differs from CPU:\n{}",
        failures.join("\n")
    );
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    renderer.set_scene(&demo_scene("pair").unwrap()).unwrap();
    assert!(renderer.render_refined_image(Method::L1, 0, w, h).is_err());
    let pair = demo_scene("pair").unwrap();
    let prepared = PreparedScene::new(&pair);
    assert!(lumivol_core::march::refine(&prepared, Method::L1, (w, h), 0).is_err());
}

/// The world grid's WGSL lookups (`shaders/common/world_grid.wgsl`) called directly on
/// the GPU give their twins' answers (`lumivol_core::world_grid`): each point's cell,
/// its three slot sets, and how far a ray stays in its cell. Rotated, flipped,
/// anisotropic volumes far from the origin, and side-by-side tiles; points in, around
/// and outside the grid.
#[test]
fn world_grid_lookups_equal_the_cpu_twin() {
    use lumivol_core::world_grid::WorldGrid;
    use wgpu::util::DeviceExt;
    let ctx = context();
    let far = Vec3::new(5000.0, -3000.0, 2000.0);
    let mut rng = lumivol_core::rng::Rng::new(5, 9, 0);
    let mut rotated = Vec::new();
    for k in 0..27u32 {
        let at = far + 40.0 * Vec3::new((k % 3) as f32, (k / 3 % 3) as f32, (k / 9) as f32);
        let axis = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
        let m = Mat4::from_translation(at)
            * Mat4::from_axis_angle(axis.normalize(), 6.0 * rng.next_f32())
            * Mat4::from_scale(Vec3::new(0.8, -1.25, 2.0));
        rotated.push((m.inverse(), glam::UVec3::new(16, 12, 9), far));
    }
    let tiles: Vec<_> = (0..64u32)
        .map(|k| {
            let at = Vec3::new((k % 8) as f32 * 8.0, (k / 8) as f32 * 8.0, 0.0);
            (
                Mat4::from_translation(-at),
                glam::UVec3::new(8, 8, 64),
                Vec3::ZERO,
            )
        })
        .collect();
    let light = Vec3::new(-0.4, 0.7, 0.6).normalize();
    for vols in [rotated, tiles] {
        let centre = vols[0].2;
        let placements: Vec<_> = vols.iter().map(|&(m, d, _)| (m, d)).collect();
        let grid = WorldGrid::new(&placements, light);
        assert!(grid.cell_count() > 1);
        let n = 4096;
        let (mut points, mut dirs) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            points.push(
                (centre + Vec3::splat(-40.0) + u * 180.0)
                    .extend(0.0)
                    .to_array(),
            );
            let d = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
            dirs.push(d.normalize().extend(0.0).to_array());
        }
        let cells = lumivol_render::gpu_types::world_cells(&grid);
        let mut uniform = [0u32; 12];
        for a in 0..3 {
            uniform[a] = grid.origin[a].to_bits();
            uniform[4 + a] = grid.per_mm[a].to_bits();
            uniform[8 + a] = grid.dims[a];
        }
        uniform[3] = vols.len() as u32;
        let init = |contents: &[u8], usage| {
            ctx.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: None,
                    contents,
                    usage,
                })
        };
        let s = wgpu::BufferUsages::STORAGE;
        let buffers = [
            init(bytemuck::cast_slice(&uniform), wgpu::BufferUsages::UNIFORM),
            init(bytemuck::cast_slice(&cells), s),
            init(bytemuck::cast_slice(&points), s),
            init(bytemuck::cast_slice(&dirs), s),
        ];
        let out_size = (n * 2 * 16) as u64;
        let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: out_size,
            usage: s | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let read = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: out_size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("world grid probe"),
                source: wgpu::ShaderSource::Wgsl(grid_probe_wgsl().into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: None,
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        let entries: Vec<_> = buffers
            .iter()
            .chain([&out])
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        submit(&ctx, |enc| {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(64), 1, 1);
            drop(pass);
            enc.copy_buffer_to_buffer(&out, 0, &read, 0, out_size);
        });
        let slice = read.slice(..);
        slice.map_async(wgpu::MapMode::Read, |r| r.unwrap());
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .unwrap();
        let got: Vec<[u32; 4]> = bytemuck::cast_slice(&slice.get_mapped_range().unwrap()).to_vec();
        let set = |lo: u32, hi: u32| u64::from(lo) | u64::from(hi) << 32;
        let mut outside = 0;
        for i in 0..n {
            let (x, d) = (Vec3::from_slice(&points[i]), Vec3::from_slice(&dirs[i]));
            let [a, b] = [got[2 * i], got[2 * i + 1]];
            outside += !grid.in_grid(x) as usize;
            assert_eq!(set(a[0], a[1]), grid.volumes_at(x), "here at {x}");
            assert_eq!(set(a[2], a[3]), grid.volumes_in_reach(x), "reach at {x}");
            assert_eq!(
                set(b[0], b[1]),
                grid.volumes_toward_light(x),
                "light at {x}"
            );
            assert_eq!(b[2] as usize, grid.cell_flat(x), "cell of {x}");
            let (gpu, cpu) = (f32::from_bits(b[3]), grid.cell_exit(x, d));
            match cpu.is_finite() {
                true => assert!((gpu - cpu).abs() <= 1e-4 * (1.0 + cpu), "exit {gpu} {cpu}"),
                false => assert!(gpu >= 1e30, "exit {gpu} where the CPU's is {cpu}"),
            }
        }
        assert!(
            outside > 100 && outside < n - 100,
            "{outside} of {n} outside"
        );
    }
}

/// `world_grid.wgsl` with just the bindings it reads, and a kernel that writes what it
/// answers for each point.
fn grid_probe_wgsl() -> String {
    let prefix = r#"
struct GridScene {
    grid_origin: vec3f,
    volume_count: u32,
    grid_per_mm: vec3f,
    pad0: u32,
    grid_dims: vec3u,
    pad1: u32,
}
@group(0) @binding(0) var<uniform> scene: GridScene;
@group(0) @binding(1) var<storage, read> world_cells: array<vec2u>;
@group(0) @binding(2) var<storage, read> points: array<vec4f>;
@group(0) @binding(3) var<storage, read> dirs: array<vec4f>;
@group(0) @binding(4) var<storage, read_write> answers: array<vec4u>;
"#;
    let kernel = r#"
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3u) {
    let i = id.x;
    if i >= arrayLength(&points) {
        return;
    }
    let x = points[i].xyz;
    answers[2u * i] = vec4u(volumes_at(x), volumes_in_reach(x));
    answers[2u * i + 1u] = vec4u(
        volumes_toward_light(x),
        cell_flat(x),
        bitcast<u32>(cell_exit(x, dirs[i].xyz)),
    );
}
"#;
    let source = lumivol_render::shader::module_source;
    let big = (source("bindings").unwrap().lines())
        .find(|l| l.starts_with("const BIG"))
        .expect("bindings.wgsl defines BIG");
    let grid = source("world_grid").unwrap();
    format!("{big}\n{prefix}{grid}{kernel}")
}
