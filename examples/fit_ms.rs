//! Fits L2's three scales (`MS_GAIN`, `MS_GAIN_G`, `MS_INTERREFLECTION` in
//! `lumivol_core::l2`) against the all-orders path tracer on media that are not the
//! study's scenes (`lumivol_core::media`), ambient off:
//! - a homogeneous and a noise-modulated ball (16 optical depths across) and a small ball
//!   (6 across), β = 1, albedo 0.5–0.95, g ∈ {0, 0.3, 0.7}, and a large, thin,
//!   noise-modulated ball (128 mm, 7 across), g = 0.3: volume scattering;
//! - a lumpy opaque blob (β = 0 and β = 0.5), albedo 0.5–0.95: surfaces and their
//!   interreflection in its folds.
//!
//! L2 is linear in the three scales: `L2 = B + (A + A_g·g)·M₁ + K·R₁`, with `B` the
//! render at zero gains, `M₁` the closure at unit scale and `R₁` the interreflection at
//! unit scale. Least squares of `T − B` over every medium's pixels and channels gives
//! the scales; each medium's error with them is printed.
//!
//!     cargo run --release -p lumivol-core --features fit --example fit_ms [-- SPP]

use glam::{DMat3, DVec3};
use lumivol_core::Image;
use lumivol_core::compare::compare;
use lumivol_core::l2::{MsGains, set_gains};
use lumivol_core::march::{Method, render};
use lumivol_core::media::{ms_fit_media, ms_medium};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;

fn l2_at(prepared: &PreparedScene, gains: MsGains, w: u32, h: u32) -> Image {
    set_gains(gains);
    render(prepared, Method::L2, w, h, &|_| {})
}

/// `base + Σ kᵢ·(termᵢ)`, pixel by pixel, alpha from `base`.
fn combine(base: &Image, terms: &[(&Image, f64)]) -> Image {
    let mut out = base.clone();
    for (i, px) in out.pixels.iter_mut().enumerate() {
        for (c, v) in px.iter_mut().take(3).enumerate() {
            *v += terms
                .iter()
                .map(|(t, k)| *k as f32 * (t.pixels[i][c] - base.pixels[i][c]))
                .sum::<f32>();
        }
    }
    out
}

struct Case {
    label: String,
    g: f32,
    truth: Image,
    l1: Image,
    base: Image,
    closure: Image,
    inter: Image,
}

fn main() {
    let spp: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(128);
    let (w, h) = (40, 40);
    let zero = MsGains {
        gain: 0.0,
        gain_g: 0.0,
        interreflection: 0.0,
    };
    let mut cases = Vec::new();
    // Normal equations for (A, A_g, K).
    let mut ata = [[0f64; 3]; 3];
    let mut atb = [0f64; 3];
    for (shape, albedo, g, beta) in ms_fit_media() {
        let scene = ms_medium(shape, albedo, g, beta);
        let prepared = PreparedScene::new(&scene);
        let truth = render_path(&prepared, PathSettings { spp, max_depth: 0 }, w, h, &|_| {}).mean;
        let l1 = render(&prepared, Method::L1, w, h, &|_| {});
        let base = l2_at(&prepared, zero, w, h);
        let closure = l2_at(&prepared, MsGains { gain: 1.0, ..zero }, w, h);
        let inter = l2_at(
            &prepared,
            MsGains {
                interreflection: 1.0,
                ..zero
            },
            w,
            h,
        );
        for i in 0..truth.pixels.len() {
            for c in 0..3 {
                let m = (closure.pixels[i][c] - base.pixels[i][c]) as f64;
                let u = [
                    m,
                    g as f64 * m,
                    (inter.pixels[i][c] - base.pixels[i][c]) as f64,
                ];
                let r = (truth.pixels[i][c] - base.pixels[i][c]) as f64;
                for a in 0..3 {
                    for b in 0..3 {
                        ata[a][b] += u[a] * u[b];
                    }
                    atb[a] += u[a] * r;
                }
            }
        }
        let name = shape.name();
        let label = format!("{name} a={albedo} g={g} β={beta}");
        cases.push(Case {
            label,
            g,
            truth,
            l1,
            base,
            closure,
            inter,
        });
    }
    // The normal equations are well posed: every term is present in some medium.
    let k = DMat3::from_cols_array_2d(&ata).inverse() * DVec3::from_array(atb);
    set_gains(MsGains::FITTED);
    println!(
        "fitted: MS_GAIN = {:.3}, MS_GAIN_G = {:.3}, MS_INTERREFLECTION = {:.3} (compiled: {:?})",
        k[0],
        k[1],
        k[2],
        MsGains::FITTED
    );
    for c in &cases {
        let fit = combine(
            &c.base,
            &[(&c.closure, k[0] + k[1] * c.g as f64), (&c.inter, k[2])],
        );
        let f = MsGains::FITTED;
        let scale = (f.gain + f.gain_g * c.g) as f64;
        let compiled = combine(
            &c.base,
            &[(&c.closure, scale), (&c.inter, f.interreflection as f64)],
        );
        let err = |img: &Image| 100.0 * compare(img, &c.truth, true).unwrap().rel_rmse;
        let sum = |img: &Image| {
            img.pixels
                .iter()
                .map(|p| (p[0] + p[1] + p[2]) as f64)
                .sum::<f64>()
        };
        println!(
            "{}: from all orders, L1 {:.1} %, L2 {:.1} % with the fitted scales, {:.1} % with the compiled ones (summed radiance {:.3} of the truth's)",
            c.label,
            err(&c.l1),
            err(&fit),
            err(&compiled),
            sum(&compiled) / sum(&c.truth)
        );
    }
}
