//! The interactive methods on the CPU against the study's path-traced truths, on the
//! study's scenes (`lumivol_core::truths`): relRMSE, scale-optimal relRMSE, relRMSE
//! against the noise-free truth and the summed radiance over the truth's, at the
//! scenes' default steps. A development tool for
//! the march and the light models that needs no GPU; `lumivol study` is the record. It
//! reads and writes the study's truth cache, so a study run with the same size, spp and
//! ambient reuses its truths (and the other way round).
//!
//!     cargo run --release -p lumivol-core --example accuracy_probe -- \
//!         [--size 96x72] [--spp 512] [--ambient A] [--cache target/study/cache] \
//!         [--scenes synthetic,mni,ct] [--only mni-T1,…] [--methods l1,l2] [--refine N] \
//!         [--dump DIR]
//!
//! Without `--ambient` the scenes keep their own ambient (as `study` without it).
//! `--refine N` (N ≥ 2) adds a row per method for the average of N frames with new jitter
//! (`march::refine`, the viewer's "Refine when still"), named `METHOD xN`, its time that
//! of all N frames: how much of a method's error is the jitter's noise.
//! `--dump DIR` writes `DIR/SCENE-ROW.png` for each row: the method's frame beside its
//! truth, over the error map (max channel |difference| ×4), each ×4 in size.

use std::path::PathBuf;

use lumivol_core::compare::{compare, noise_free_rel_rmse, rel_noise};
use lumivol_core::march::{refine, render};
use lumivol_core::path::PathSettings;
use lumivol_core::prepared::PreparedScene;
use lumivol_core::truths::{cached_truth, study_scenes};
use lumivol_core::{Image, Method, Truth};

struct Args {
    size: (u32, u32),
    spp: u32,
    ambient: Option<f32>,
    cache: PathBuf,
    groups: Vec<String>,
    only: Option<Vec<String>>,
    methods: Vec<Method>,
    refine: u32,
    dump: Option<PathBuf>,
}

fn list(v: String) -> Vec<String> {
    v.split(',').map(String::from).collect()
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        size: (96, 72),
        spp: 512,
        ambient: None,
        cache: PathBuf::from("target/study/cache"),
        groups: list("synthetic,mni,ct".into()),
        only: None,
        methods: Method::ALL.to_vec(),
        refine: 1,
        dump: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        let number = |what: &str| {
            value
                .parse::<f32>()
                .map_err(|_| format!("{what}: {value:?}"))
        };
        match flag.as_str() {
            "--size" => {
                let (w, h) = value.split_once('x').ok_or("--size: not WxH")?;
                a.size = (
                    w.parse().map_err(|_| "--size")?,
                    h.parse().map_err(|_| "--size")?,
                );
            }
            "--spp" => a.spp = value.parse().map_err(|_| "--spp: not a count")?,
            "--ambient" => a.ambient = Some(number("--ambient")?),
            "--cache" => a.cache = PathBuf::from(value),
            "--scenes" => a.groups = list(value),
            "--only" => a.only = Some(list(value)),
            "--methods" => {
                a.methods = list(value)
                    .iter()
                    .map(|n| Method::from_name(n).ok_or(format!("--methods: unknown {n:?}")))
                    .collect::<Result<_, _>>()?
            }
            "--dump" => a.dump = Some(PathBuf::from(value)),
            "--refine" => a.refine = value.parse().map_err(|_| "--refine: not a count")?,
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let ambient_ok = a.ambient.is_none_or(|v| v.is_finite() && v >= 0.0);
    if a.size.0 == 0 || a.size.1 == 0 || a.spp == 0 || a.refine == 0 || !ambient_ok {
        return Err("--size, --spp and --refine must be positive, --ambient finite and ≥ 0".into());
    }
    Ok(a)
}

fn main() {
    if let Err(e) = run() {
        eprintln!("accuracy_probe: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let a = parse()?;
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    println!(
        "scene\tmethod\ttruth\trel_rmse_%\tscaled_%\tnoise_free_%\tbrightness\ttruth_noise_%\tms"
    );
    for (name, mut scene) in study_scenes(&a.groups, &data)? {
        if a.only.as_ref().is_some_and(|o| !o.contains(&name)) {
            continue;
        }
        if let Some(v) = a.ambient {
            scene.light.ambient = [v; 3];
        }
        let truth = |max_depth| {
            let settings = PathSettings {
                spp: a.spp,
                max_depth,
            };
            cached_truth(&scene, &name, settings, a.size, &a.cache, &|_| {})
        };
        let (single, multiple) = (truth(1)?, truth(0)?);
        let prepared = PreparedScene::new(&scene);
        let runs = if a.refine > 1 {
            vec![1, a.refine]
        } else {
            vec![1]
        };
        for (&m, frames) in a
            .methods
            .iter()
            .flat_map(|m| runs.iter().map(move |&f| (m, f)))
        {
            let start = std::time::Instant::now();
            let (img, row) = match frames {
                1 => (
                    render(&prepared, m, a.size.0, a.size.1, &|_| {}),
                    m.name().to_string(),
                ),
                n => (
                    refine(&prepared, m, a.size, n)?.mean,
                    format!("{} x{n}", m.name()),
                ),
            };
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let (label, t) = match m.truth() {
                Truth::Single => ("single", &single),
                Truth::Multiple => ("multiple", &multiple),
            };
            if let Some(dir) = &a.dump {
                let panel = Image::vstack(&[
                    &Image::hstack(&[&img, &t.mean]),
                    &Image::hstack(&[
                        &img.error_map(&t.mean, 4.0),
                        &Image::new(img.width, img.height),
                    ]),
                ]);
                std::fs::create_dir_all(dir)?;
                let file = format!("{name}-{}.png", row.replace(' ', ""));
                panel.upscale(4).save(&dir.join(file))?;
                worst_pixels(&name, &row, &img, t);
            }
            let c = compare(&img, &t.mean, true)?;
            let free = noise_free_rel_rmse(&img, &t.mean, &t.std_err, true)?;
            println!(
                "{name}\t{row}\t{label}\t{:.1}\t{:.1}\t{:.1}\t{:.3}\t{:.1}\t{ms:.0}",
                100.0 * c.rel_rmse,
                100.0 * c.scaled_rel_rmse,
                100.0 * free,
                brightness(&img, &t.mean),
                100.0 * rel_noise(&t.mean, &t.std_err),
            );
        }
    }
    Ok(())
}

/// Prints (stderr) the three pixels with the largest squared error and their share of
/// the total, with the method's and the truth's rgb sums and the truth's
/// standard error there.
fn worst_pixels(name: &str, row: &str, img: &Image, truth: &lumivol_core::path::PathImage) {
    let sum = |p: &[f32; 4]| p[0] + p[1] + p[2];
    let mut errs: Vec<(f32, usize)> = (img.pixels.iter().zip(&truth.mean.pixels))
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f32>())
        .enumerate()
        .map(|(i, e)| (e, i))
        .collect();
    let total: f32 = errs.iter().map(|e| e.0).sum();
    errs.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(e, i) in errs.iter().take(3) {
        let (x, y) = (i as u32 % img.width, i as u32 / img.width);
        eprintln!(
            "{name} {row}: pixel ({x},{y}) {:.1} % of the squared error: {:.4} vs {:.4} ± {:.4}",
            100.0 * e / total.max(1e-30),
            sum(&img.pixels[i]),
            sum(&truth.mean.pixels[i]),
            sum(&truth.std_err.pixels[i]),
        );
    }
}

/// The method's summed radiance over the truth's (rgb, every pixel): above 1 too bright.
fn brightness(img: &Image, truth: &Image) -> f64 {
    let sum = |i: &Image| -> f64 { i.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64).sum() };
    sum(img) / sum(truth).max(1e-30)
}
