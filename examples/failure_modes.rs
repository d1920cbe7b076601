//! The failure-mode gallery: scenes where the interactive methods depart from the
//! path-traced ground truth, rendered as strips (ground truth, Phong, L1, L2, and
//! 4 × |L2 − ground truth|) into `docs/failure-modes/`, with a markdown table of relRMSE
//! on stdout.
//!
//!     cargo run --release -p lumivol-core --example failure_modes [SPP]

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lumivol_core::compare::compare;
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::volume::{VolumeData, Voxels};
use lumivol_core::{Image, Scene, SceneVolume};

const W: u32 = 128;
const H: u32 = 96;

fn field(
    name: &str,
    n: u32,
    spacing: f32,
    centre: Vec3,
    f: impl Fn(Vec3) -> f32,
) -> Arc<VolumeData> {
    let c = (n as f32 - 1.0) / 2.0;
    let mut v = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                v.push(f((Vec3::new(i as f32, j as f32, k as f32) - c) * spacing));
            }
        }
    }
    let affine = Mat4::from_translation(centre)
        * Mat4::from_scale(Vec3::splat(spacing))
        * Mat4::from_translation(Vec3::splat(-c));
    Arc::new(VolumeData::new(name, [n; 3], Voxels::F32(v), affine).unwrap())
}

fn tf(color: [f32; 3], opacity: f32, scatter: f32) -> TransferFunction {
    let p = |s, o| ControlPoint {
        s,
        color,
        opacity: o,
        scatter,
    };
    TransferFunction::new(
        vec![p(0.0, 0.0), p(0.3, 0.0), p(0.5, opacity), p(1.0, opacity)],
        1.0,
    )
    .unwrap()
}

fn scene(vols: Vec<(Arc<VolumeData>, TransferFunction)>) -> Scene {
    let vols = vols
        .into_iter()
        .map(|(d, t)| {
            let mut v = SceneVolume::new(d, t);
            v.window = [0.0, 1.0];
            v
        })
        .collect();
    let mut s = Scene::with_auto_camera(vols);
    // No ambient: the methods' unshadowed ambient term is a known error of its own
    // (docs/method.md); without it each case shows its own failure.
    s.light.ambient = [0.0; 3];
    // Closer than the automatic framing, which fits the boxes' bounding sphere.
    let t = Vec3::from(s.camera.target);
    s.camera.position = (t + 0.6 * (Vec3::from(s.camera.position) - t)).to_array();
    s
}

fn hash(i: u32) -> f32 {
    let v = i.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let v = ((v >> ((v >> 28) + 4)) ^ v).wrapping_mul(277_803_737);
    ((v >> 22) ^ v) as f32 / u32::MAX as f32
}

/// The cases: (file name, what it shows, scene).
fn cases() -> Vec<(&'static str, &'static str, Scene)> {
    let warm = [0.9, 0.75, 0.6];
    let thin = scene(vec![(
        field("thin shell", 64, 1.0, Vec3::ZERO, |p| {
            (1.0 - (p.length() - 24.0).abs()).max(0.0)
        }),
        tf(warm, 0.9, 0.3),
    )]);
    let noisy = scene(vec![(
        field("noise", 48, 1.0, Vec3::ZERO, |p| {
            let i =
                ((p.x + 24.0) as u32) + 48 * (((p.y + 24.0) as u32) + 48 * ((p.z + 24.0) as u32));
            (1.0 - p.length() / 22.0).clamp(0.0, 1.0) * (0.6 + 0.4 * hash(i))
        }),
        tf(warm, 0.3, 0.5),
    )]);
    let mut backlit = scene(vec![(
        field("blob", 48, 1.0, Vec3::ZERO, |p| {
            (1.2 - p.length() / 18.0).clamp(0.0, 1.0)
        }),
        tf([0.9; 3], 0.05, 1.0),
    )]);
    backlit.settings.hg_g = 0.9;
    // The forward peak is ~15 per sr: a dimmer light keeps the image below white.
    backlit.light.irradiance = [0.15; 3];
    let to_eye =
        (Vec3::from(backlit.camera.position) - Vec3::from(backlit.camera.target)).normalize();
    backlit.light.direction = (-to_eye + 0.15 * Vec3::Z).normalize().to_array();
    let mut boundary = scene(vec![
        (
            field("dense slab", 32, 1.0, Vec3::new(-16.0, 0.0, 0.0), |_| 1.0),
            tf([0.8, 0.8, 0.9], 0.6, 0.8),
        ),
        (
            field("haze", 32, 1.0, Vec3::new(16.0, 0.0, 0.0), |_| 0.6),
            tf([0.9, 0.7, 0.5], 0.04, 1.0),
        ),
    ]);
    boundary.light.direction = [-1.0, 0.1, 0.3];
    vec![
        ("thin", "a one-voxel-thick opaque shell", thin),
        ("noisy", "noisy matter: gradients point anywhere", noisy),
        (
            "anisotropic",
            "strong forward scattering (g = 0.9), lit from behind",
            backlit,
        ),
        (
            "boundary",
            "two abutting boxes, light entering through the dense one",
            boundary,
        ),
    ]
}

fn main() {
    let spp: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(256);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/failure-modes");
    std::fs::create_dir_all(&dir).unwrap();
    let labels: String = Method::ALL
        .iter()
        .map(|m| format!(" {} |", m.label()))
        .collect();
    println!(
        "| case | what |{labels} ground-truth noise |\n|---|---|{}---|",
        "---|".repeat(Method::ALL.len())
    );
    for (name, what, scene) in cases() {
        let p = PreparedScene::new(&scene);
        let gt = render_path(&p, PathSettings { spp, max_depth: 0 }, W, H, &|_| {});
        let imgs: Vec<Image> = Method::ALL
            .iter()
            .map(|&m| render(&p, m, W, H, &|_| {}))
            .collect();
        let err: Vec<f64> = imgs
            .iter()
            .map(|i| compare(i, &gt.mean, true).unwrap().rel_rmse)
            .collect();
        let noise = {
            let (e2, m2) = gt.std_err.pixels.iter().zip(&gt.mean.pixels).fold(
                (0.0f64, 0.0f64),
                |(e, m), (se, mu)| {
                    (
                        e + se[..3].iter().map(|v| (*v as f64).powi(2)).sum::<f64>(),
                        m + mu[..3].iter().map(|v| (*v as f64).powi(2)).sum::<f64>(),
                    )
                },
            );
            (e2 / m2.max(1e-30)).sqrt()
        };
        let l2 = Method::ALL.iter().position(|&m| m == Method::L2).unwrap();
        let diff = imgs[l2].error_map(&gt.mean, 4.0);
        let strip: Vec<&Image> = std::iter::once(&gt.mean)
            .chain(&imgs)
            .chain(std::iter::once(&diff))
            .collect();
        Image::hstack(&strip)
            .save(&dir.join(format!("{name}.png")))
            .unwrap();
        let cols: String = err
            .iter()
            .map(|e| format!(" {:.1} % |", 100.0 * e))
            .collect();
        println!("| {name} | {what} |{cols} {:.1} % |", 100.0 * noise);
    }
}
