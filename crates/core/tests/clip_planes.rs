//! Clip planes and crop boxes on the CPU: clipped or cropped matter neither emits nor
//! shadows, for every method and the path tracer, and a cut face renders as the ground
//! truth says.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use lumivol_core::clip::{ClipPlane, CropBox};
use lumivol_core::compare::{compare, rel_noise};
use lumivol_core::demo::demo_scene;
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::{Image, Scene};

fn cpu(scene: &Scene, method: Method, w: u32, h: u32) -> Image {
    render(&PreparedScene::new(scene), method, w, h, &|_| {})
}

fn path(scene: &Scene, spp: u32, w: u32, h: u32) -> lumivol_core::path::PathImage {
    let ps = PathSettings { spp, max_depth: 1 };
    render_path(&PreparedScene::new(scene), ps, w, h, &|_| {})
}

/// A plane that keeps all of the scene leaves every method's image as it was, bit for
/// bit; one that keeps none of it leaves nothing (alpha 0 everywhere), path tracer too.
#[test]
fn planes_beyond_the_scene_keep_all_or_nothing() {
    let scene = demo_scene("pair").unwrap();
    let (lo, _) = scene.world_bounds().unwrap();
    let mut all = scene.clone();
    all.clip_planes = vec![ClipPlane::new(lo - 1.0, Vec3::new(1.0, 0.5, 0.2))];
    let mut none = scene.clone();
    none.clip_planes = vec![ClipPlane::new(lo - 1.0, Vec3::new(-1.0, -0.5, -0.2))];
    for &m in Method::ALL {
        let (a, b) = (cpu(&scene, m, 48, 32), cpu(&all, m, 48, 32));
        assert!(
            a.pixels == b.pixels,
            "{}: a plane outside changed it",
            m.name()
        );
        assert!(rms(&a) > 0.01, "{}: the scene has signal", m.name());
        let empty = cpu(&none, m, 48, 32);
        assert!(empty.pixels.iter().all(|p| p[3] == 0.0), "{}", m.name());
    }
    assert!(
        path(&none, 4, 48, 32)
            .mean
            .pixels
            .iter()
            .all(|p| p[3] == 0.0)
    );
}

/// Two balls in one volume, one between the light and the other. A plane between them
/// removes the blocker: the lit ball then looks as it does alone (every method within
/// 0.5 % relRMSE, the path tracer within its noise), while the unclipped blocker
/// darkens it by far more, so the test can tell a shadow that is still cast.
#[test]
fn clipped_matter_casts_no_shadow() {
    let (shadowed, reference) = two_balls();
    let mut clipped = shadowed.clone();
    clipped.clip_planes = vec![ClipPlane::new(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z)];
    let (w, h) = (48, 48);
    for &m in Method::ALL {
        let r = cpu(&reference, m, w, h);
        let c = compare(&cpu(&clipped, m, w, h), &r, false).unwrap();
        println!("{}: clipped against alone {c:?}", m.name());
        assert!(c.rel_rmse < 0.005, "{}: {c:?}", m.name());
        if m != Method::Phong {
            let s = compare(&cpu(&shadowed, m, w, h), &r, false).unwrap();
            assert!(s.rel_rmse > 0.1, "{}: the blocker's shadow {s:?}", m.name());
        }
    }
    let (pc, pr) = (path(&clipped, 64, w, h), path(&reference, 64, w, h));
    let noise = rel_noise(&pr.mean, &pr.std_err).hypot(rel_noise(&pc.mean, &pc.std_err));
    let c = compare(&pc.mean, &pr.mean, false).unwrap();
    println!("path: clipped against alone {c:?}, noise {noise:.4}");
    assert!(c.rel_rmse < 1.3 * noise, "path {c:?} against noise {noise}");
}

/// The same two balls cropped in the volume's grid where the plane above cut them
/// (index k ≤ 15.5, the cell face at world z = 0.5): every method and the path tracer
/// render what the plane gives, and a crop of the whole grid changes nothing.
#[test]
fn a_crop_box_removes_what_the_equal_plane_does() {
    let (shadowed, _) = two_balls();
    let mut clipped = shadowed.clone();
    clipped.clip_planes = vec![ClipPlane::new(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z)];
    let mut cropped = shadowed.clone();
    cropped.volumes[0].crop = Some(CropBox {
        min: [0.0; 3],
        max: [31.0, 15.0, 15.5],
    });
    let mut whole = shadowed.clone();
    whole.volumes[0].crop = Some(CropBox::whole(whole.volumes[0].data.dims));
    let (w, h) = (48, 48);
    for &m in Method::ALL {
        let c = compare(&cpu(&cropped, m, w, h), &cpu(&clipped, m, w, h), false).unwrap();
        println!("{}: cropped against clipped {c:?}", m.name());
        assert!(c.rel_rmse < 1e-4, "{}: {c:?}", m.name());
        let (a, b) = (cpu(&shadowed, m, w, h), cpu(&whole, m, w, h));
        assert!(
            a.pixels == b.pixels,
            "{}: a whole-grid crop changed it",
            m.name()
        );
    }
    let (pc, pk) = (path(&clipped, 16, w, h), path(&cropped, 16, w, h));
    let c = compare(&pk.mean, &pc.mean, false).unwrap();
    println!("path: cropped against clipped {c:?}");
    assert!(c.rel_rmse < 1e-3, "path {c:?}");
}

/// Two balls in one volume lit along +z, the blocker above the lit one, and the lit
/// ball alone in the same grid.
fn two_balls() -> (Scene, Scene) {
    let affine = Mat4::from_translation(Vec3::new(-15.5, -7.5, -15.5));
    let lit = ball(Vec3::new(0.0, 0.0, -7.0), 6.0, 1.0);
    let blocker = ball(Vec3::new(0.0, 0.0, 8.0), 6.0, 1.0);
    let both = field_volume("both", [32, 16, 32], affine, |x| lit(x).max(blocker(x)));
    let alone = field_volume("alone", [32, 16, 32], affine, &lit);
    let tf = constant_tf([0.9, 0.8, 0.7], 0.3, 0.5);
    let mut shadowed = single(both, tf.clone());
    shadowed.light.direction = [0.0, 0.0, 1.0];
    shadowed.light.ambient = [0.0; 3];
    shadowed.camera = lumivol_core::Camera::looking_at(Vec3::ZERO, -Vec3::Y, 90.0, 30.0);
    let mut reference = shadowed.clone();
    reference.volumes[0] = single(alone, tf).volumes.remove(0);
    (shadowed, reference)
}

/// A ball cut in half by a plane facing the camera: the cut face is no surface of its
/// own, and L1 at a fine step renders it as the single-scattering path tracer does
/// (its noise plus 2 % bias), the plane a face like the TF's.
#[test]
fn a_cut_ball_matches_the_path_tracer() {
    let mut scene = fine_step_sphere();
    let view = Vec3::from(scene.camera.target) - Vec3::from(scene.camera.position);
    scene.clip_planes = vec![ClipPlane::new(Vec3::new(0.0, 0.0, 2.0), view)];
    let (w, h) = (32, 24);
    let l1 = cpu(&scene, Method::L1, w, h);
    let pt = path(&scene, 4096, w, h);
    let noise = rel_noise(&pt.mean, &pt.std_err);
    let bound = (1.3 * noise * noise + 0.02f64.powi(2)).sqrt();
    let e = compare(&l1, &pt.mean, true).unwrap();
    println!("cut ball: noise {noise:.4}, bound {bound:.4}, L1 {e:?}");
    assert!(e.rel_rmse < bound, "L1 {} vs bound {bound}", e.rel_rmse);
    let mut whole = scene.clone();
    whole.clip_planes.clear();
    let uncut = compare(&cpu(&whole, Method::L1, w, h), &pt.mean, true).unwrap();
    assert!(uncut.rel_rmse > 2.0 * bound, "the cut shows: {uncut:?}");
}
