//! The paper's Table 1 on this machine's GPU: two registered volumes, four
//! transfer-function pairs, frame times of Phong, L1 and L2.
//!
//! - T1: both opaque; T2: one opaque, one translucent; T3: both half opaque, half
//!   scattering (β = 0.5); T4: both translucent.
//! - Scenes: a synthetic 256³ pair (Marschner–Lobb and a noisy shell, u8, different
//!   affines, one axis flipped) and the MNI152 T1 + FA map pair (the `mni` demo).
//! - Sizes: 256×192 by default; `LUMIVOL_BENCH_FULL=1` adds the paper's 1024×768.
//!
//! Prints a markdown table (median GPU time of `LUMIVOL_BENCH_FRAMES`, default 3,
//! after one warm-up frame) and writes it to `target/bench-table1.md`.
//!
//!     WGPU_BACKEND=vulkan cargo bench --bench table1

use std::fmt::Write as _;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use lumivol_core::demo::{MNI_T1_STEP_WINDOW, demo_scene, marschner_lobb, tf_pairs};
use lumivol_core::transfer::TransferFunction;
use lumivol_core::volume::{VolumeData, Voxels};
use lumivol_core::{Method, Scene, SceneVolume};
use lumivol_render::{GpuContext, Renderer, TimeSource};

/// `n³` u8 voxels of `f` on `[−1,1]³` placed by `affine` (index → world mm).
fn synthetic(name: &str, n: u32, affine: Mat4, f: impl Fn(Vec3) -> f32) -> Arc<VolumeData> {
    let c = (n as f32 - 1.0) / 2.0;
    let mut v = Vec::with_capacity((n * n * n) as usize);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let p = (Vec3::new(i as f32, j as f32, k as f32) - c) / c;
                v.push((f(p).clamp(0.0, 1.0) * 255.0) as u8);
            }
        }
    }
    let centred = affine * Mat4::from_translation(Vec3::splat(-c));
    Arc::new(VolumeData::new(name, [n; 3], Voxels::U8(v), centred).unwrap())
}

fn synthetic_pair() -> Vec<Arc<VolumeData>> {
    let a = synthetic(
        "ml-256",
        256,
        Mat4::from_scale(Vec3::splat(0.8)),
        marschner_lobb,
    );
    let shell = |p: Vec3| {
        let ripple = 0.08 * (9.0 * p.x).sin() * (7.0 * p.y).cos() * (8.0 * p.z).sin();
        (1.0 - ((p.length() - 0.7 + ripple) / 0.12).powi(2)).max(0.0)
    };
    let place = Mat4::from_translation(Vec3::new(30.0, 15.0, 10.0))
        * Mat4::from_rotation_z(0.4)
        * Mat4::from_scale(Vec3::new(-0.7, 0.75, 0.7));
    vec![a, synthetic("shell-256", 256, place, shell)]
}

fn scene_with(
    volumes: &[Arc<VolumeData>],
    tfs: [&TransferFunction; 2],
    windows: [[f32; 2]; 2],
) -> Scene {
    let vols = (0..2)
        .map(|i| {
            let mut v = SceneVolume::new(volumes[i].clone(), tfs[i].clone());
            v.window = windows[i];
            v
        })
        .collect();
    Scene::with_auto_camera(vols)
}

fn main() {
    let full = std::env::var("LUMIVOL_BENCH_FULL").is_ok_and(|v| v == "1");
    let frames: u32 = std::env::var("LUMIVOL_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let ctx = GpuContext::new().unwrap_or_else(|e| panic!("{e}"));
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let mni = demo_scene("mni").unwrap();
    let mni_vols: Vec<_> = mni.volumes.iter().map(|v| v.data.clone()).collect();
    let scenes = [
        (
            "synthetic 256³ pair",
            synthetic_pair(),
            [[0.0, 255.0], [0.0, 255.0]],
        ),
        ("MNI T1 + FA", mni_vols, [MNI_T1_STEP_WINDOW, [0.0, 1.0]]),
    ];
    let sizes: &[(u32, u32)] = if full {
        &[(256, 192), (1024, 768)]
    } else {
        &[(256, 192)]
    };
    let mut table = String::new();
    writeln!(
        table,
        "Adapter: {}. Median of {frames} frames after 1 warm-up.\n",
        ctx.adapter_name()
    )
    .unwrap();
    // One column of times, fps and ratio to Phong per method in Method::ALL.
    let names: Vec<&str> = Method::ALL.iter().map(|m| m.label()).collect();
    let cols = |suffix: &str| {
        names
            .iter()
            .map(|n| format!(" {n} {suffix} |"))
            .collect::<String>()
    };
    writeln!(
        table,
        "| scene | TF pair | size |{}{}{}",
        cols("ms"),
        cols("fps"),
        names[1..]
            .iter()
            .map(|n| format!(" {n}/Phong |"))
            .collect::<String>()
    )
    .unwrap();
    writeln!(table, "|---|---|---|{}", "---|".repeat(3 * names.len() - 1)).unwrap();
    let mut source = TimeSource::Wall;
    for (name, vols, windows) in &scenes {
        for (label, a, b) in tf_pairs() {
            renderer
                .set_scene(&scene_with(vols, [&a, &b], *windows))
                .unwrap();
            for &(w, h) in sizes {
                let mut ms = Vec::new();
                for &m in Method::ALL {
                    let (t, s) = renderer.time_frames(m, w, h, 1, frames).unwrap();
                    source = s;
                    let mut t = t;
                    t.sort_by(f64::total_cmp);
                    ms.push(t[t.len() / 2]);
                }
                let mut row = format!("| {name} | {label} | {w}×{h} |");
                row += &ms.iter().map(|t| format!(" {t:.1} |")).collect::<String>();
                row += &ms
                    .iter()
                    .map(|t| format!(" {:.1} |", 1e3 / t))
                    .collect::<String>();
                row += &ms[1..]
                    .iter()
                    .map(|t| format!(" {:.2} |", t / ms[0]))
                    .collect::<String>();
                println!("{row}");
                writeln!(table, "{row}").unwrap();
            }
        }
    }
    writeln!(table, "\nTiming: {source:?}.").unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bench-table1.md"), &table).unwrap();
    println!("\n{table}");
}
