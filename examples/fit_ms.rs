//! Fits L2's multiple-scattering gain (`MS_GAIN`, `MS_GAIN_G` in `lumivol_core::l2`) against the
//! path tracer on media that are not the study's scenes: a homogeneous ball and a
//! heterogeneous (noise-modulated) ball, β = 1, over albedo 0.5–0.95 and g ∈ {0, 0.3,
//! 0.7}, ambient off. L2's extra term `M = L2 − L1` is linear in the gain, so the best
//! scale per medium is `⟨T − L1, M⟩/⟨M, M⟩` against the all-orders truth `T`; the
//! pooled value is printed with each medium's error before and after.
//!
//!     cargo run --release -p lumivol-core --example fit_ms [-- SPP]

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lumivol_core::compare::compare;
use lumivol_core::l2::{MS_GAIN, MS_GAIN_G};
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::{Image, Scene, SceneVolume, VolumeData, Voxels};

fn medium(heterogeneous: bool, albedo: f32, g: f32) -> Scene {
    let n = 40u32;
    let mut v = Vec::new();
    let c = Vec3::splat(19.5);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let p = Vec3::new(i as f32, j as f32, k as f32);
                let inside = ((16.0 - p.distance(c)) + 0.5).clamp(0.0, 1.0);
                let noise = if heterogeneous {
                    0.5 + 0.5 * ((p.x * 0.45).sin() * (p.y * 0.37).cos() * (p.z * 0.29 + 1.0).sin())
                } else {
                    1.0
                };
                v.push(inside * noise);
            }
        }
    }
    let data = VolumeData::new("medium", [n; 3], Voxels::F32(v), Mat4::IDENTITY).unwrap();
    let p = |s, o| ControlPoint {
        s,
        color: [albedo; 3],
        opacity: o,
        scatter: 1.0,
    };
    // Opacity 0.4 per mm at s = 1: σ ≈ 0.51/mm, a ball 16 optical depths across.
    let tf = TransferFunction::new(vec![p(0.0, 0.0), p(0.05, 0.02), p(1.0, 0.4)], 1.0).unwrap();
    let mut sv = SceneVolume::new(Arc::new(data), tf);
    sv.window = [0.0, 1.0];
    let mut scene = Scene::with_auto_camera(vec![sv]);
    scene.light.direction = [0.6, 0.3, 0.75];
    scene.light.ambient = [0.0; 3];
    scene.settings.hg_g = g;
    scene
}

fn dot(a: &Image, b: &Image, c: &Image, d: &Image) -> f64 {
    // Σ (a − b)·(c − d) over rgb.
    a.pixels
        .iter()
        .zip(&b.pixels)
        .zip(c.pixels.iter().zip(&d.pixels))
        .map(|((a, b), (c, d))| {
            (0..3)
                .map(|i| ((a[i] - b[i]) * (c[i] - d[i])) as f64)
                .sum::<f64>()
        })
        .sum()
}

fn main() {
    let spp: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(256);
    let (w, h) = (40, 40);
    // Normal equations of T − L1 ≈ (A + B·g)·M₁, M₁ the term at unit scale.
    let (mut saa, mut sab, mut sbb, mut ra, mut rb) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut cases = Vec::new();
    for heterogeneous in [false, true] {
        for albedo in [0.5f32, 0.8, 0.95] {
            for g in [0.0f32, 0.3, 0.7] {
                let scene = medium(heterogeneous, albedo, g);
                let prepared = PreparedScene::new(&scene);
                let truth =
                    render_path(&prepared, PathSettings { spp, max_depth: 0 }, w, h, &|_| {}).mean;
                let l1 = render(&prepared, Method::L1, w, h, &|_| {});
                let l2 = render(&prepared, Method::L2, w, h, &|_| {});
                let (n, d) = (dot(&truth, &l1, &l2, &l1), dot(&l2, &l1, &l2, &l1));
                let unit = (MS_GAIN + MS_GAIN_G * g) as f64;
                let (n1, d1, gg) = (n / unit, d / (unit * unit), g as f64);
                saa += d1;
                sab += gg * d1;
                sbb += gg * gg * d1;
                ra += n1;
                rb += gg * n1;
                println!(
                    "{} a={albedo} g={g}: best scale of the compiled gain {:.3}; L1 {:.1} %, L2 {:.1} % from all orders",
                    if heterogeneous {
                        "heterogeneous"
                    } else {
                        "homogeneous"
                    },
                    n / d,
                    100.0 * compare(&l1, &truth, true).unwrap().rel_rmse,
                    100.0 * compare(&l2, &truth, true).unwrap().rel_rmse,
                );
                cases.push((g, truth, l1, l2));
            }
        }
    }
    let det = saa * sbb - sab * sab;
    let (a, b) = ((ra * sbb - rb * sab) / det, (saa * rb - sab * ra) / det);
    println!("fitted: MS_GAIN = {a:.3}, MS_GAIN_G = {b:.3} (compiled: {MS_GAIN}, {MS_GAIN_G})");
    for (g, truth, l1, l2) in &cases {
        let k = (a + b * *g as f64) / (MS_GAIN + MS_GAIN_G * g) as f64;
        // L1 + k·(L2 − L1): the errors the pooled scale would give.
        let mut fit = l1.clone();
        for (f, (a, b)) in fit.pixels.iter_mut().zip(l1.pixels.iter().zip(&l2.pixels)) {
            for i in 0..3 {
                f[i] = a[i] + k as f32 * (b[i] - a[i]);
            }
        }
        print!(
            "{:.1} % ",
            100.0 * compare(&fit, truth, true).unwrap().rel_rmse
        );
    }
    println!("(L2 from all orders, each medium, with the fitted constants)");
}
