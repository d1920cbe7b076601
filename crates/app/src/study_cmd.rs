//! `lumivol study`: every method and quality setting against converged ground truth,
//! speed against accuracy — a CSV, charts with the Pareto front, and image strips.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lumivol_core::compare::{Comparison, compare, noise_free_rel_rmse, rel_noise};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::truths::{cached_truth_by, ct_path, study_scenes};
use lumivol_core::{Image, Method, Scene, Truth};
use lumivol_render::{GpuContext, Renderer};

#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Scenes: synthetic (demo pair), mni (MNI T1 + FA with T1–T4), ct (head CT, from
    /// --data when present).
    #[arg(long, default_value = "synthetic,mni,ct", value_delimiter = ',')]
    scenes: Vec<String>,
    /// Image size.
    #[arg(long, default_value = "256x192", value_parser = crate::inputs::parse_size)]
    size: (u32, u32),
    /// Paths per pixel of the ground truths.
    #[arg(long, default_value_t = 1024)]
    gt_spp: u32,
    /// Timed GPU frames per setting (median).
    #[arg(long, default_value_t = 3)]
    frames: u32,
    /// Where the CSV, charts, strips and the ground-truth cache go.
    #[arg(long, default_value = "target/study")]
    out: PathBuf,
    /// The shared data folder (for the CT).
    #[arg(long, default_value = "../shared/data")]
    data: PathBuf,
    /// A tiny run (48×32, 16 spp, one step) that checks the pipeline end to end.
    #[arg(long)]
    quick: bool,
    /// Ambient radiance for every scene (overrides the scenes' light.ambient); 0 isolates
    /// the methods from their unshadowed ambient term.
    #[arg(long)]
    ambient: Option<f32>,
    /// Which path tracer renders the ground truths: auto (the GPU's on a hardware
    /// adapter; the CPU's on a software one such as lavapipe, where the 2-thread CPU
    /// tracer is the faster, see `bench --methods path`), gpu or cpu. A GPU truth the
    /// driver cuts short falls back to the CPU. The CSV's truth_backend_* columns say
    /// which rendered each truth (cached truths keep theirs).
    #[arg(long, value_enum, default_value_t = TruthBackend::Auto)]
    truth_backend: TruthBackend,
}

/// The tracer of the ground truths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum TruthBackend {
    Auto,
    Gpu,
    Cpu,
}

impl TruthBackend {
    /// Whether truths go to the GPU on an adapter of type `device`.
    fn gpu(self, device: wgpu::DeviceType) -> bool {
        match self {
            TruthBackend::Auto => device != wgpu::DeviceType::Cpu,
            TruthBackend::Gpu => true,
            TruthBackend::Cpu => false,
        }
    }
}

/// Added to the scene's seed for the path tracer's own rows, so that they do not reuse
/// the ground truth's random streams.
const PATH_ROW_SEED: u32 = 7919;

/// One measured point.
struct Row {
    scene: String,
    method: String,
    step_mm: f32,
    shadow_step_mm: f32,
    scatter_samples: u32,
    ms: f64,
    rel_ms: f64,
    psnr_ms: f64,
    rel_ss: f64,
    psnr_ss: f64,
    /// Scale-optimal relRMSE against multiple / single scattering.
    scaled_ms: f64,
    scaled_ss: f64,
    /// Per-channel relRMSE against the method's own truth (multiple for the path tracer).
    channels: [f64; 3],
    /// relRMSE against the noise-free multiple / single-scattering truths (the truths'
    /// own Monte Carlo noise taken out with their standard errors).
    free_ms: f64,
    free_ss: f64,
    /// The tracers that rendered the multiple / single-scattering truths (`cpu`, `gpu`).
    truth_backends: [String; 2],
}

impl Row {
    fn new(
        scene: &str,
        method: String,
        settings: (f32, f32, u32),
        ms: f64,
        (a, b): (&Comparison, &Comparison),
        own: &Comparison,
        free: (f64, f64),
    ) -> Row {
        Row {
            scene: scene.to_string(),
            method,
            step_mm: settings.0,
            shadow_step_mm: settings.1,
            scatter_samples: settings.2,
            ms,
            rel_ms: a.rel_rmse,
            psnr_ms: a.psnr_db,
            rel_ss: b.rel_rmse,
            psnr_ss: b.psnr_db,
            scaled_ms: a.scaled_rel_rmse,
            scaled_ss: b.scaled_rel_rmse,
            channels: own.channel_rel_rmse,
            free_ms: free.0,
            free_ss: free.1,
            truth_backends: Default::default(),
        }
    }
}

fn scenes(args: &StudyArgs) -> Result<Vec<(String, Scene)>> {
    let scenes = study_scenes(&args.scenes, &args.data)?;
    if args.scenes.iter().any(|g| g == "ct") && !scenes.iter().any(|(n, _)| n == "ct") {
        eprintln!(
            "study: {} not found, skipping the CT scene",
            ct_path(&args.data).display()
        );
    }
    Ok(scenes)
}

/// A path-traced ground truth: its mean, its per-pixel standard error, its relative
/// noise and the tracer that rendered it.
struct GroundTruth {
    mean: Image,
    std_err: Image,
    noise: f64,
    backend: String,
}

impl GroundTruth {
    fn new(mean: Image, std_err: Image, backend: String) -> GroundTruth {
        let noise = rel_noise(&mean, &std_err);
        GroundTruth {
            mean,
            std_err,
            noise,
            backend,
        }
    }

    /// relRMSE of `img` against the noise-free truth.
    fn noise_free(&self, img: &Image) -> Result<f64> {
        Ok(noise_free_rel_rmse(img, &self.mean, &self.std_err, true)?)
    }
}

/// The path-traced ground truth (cached), by the GPU's tracer when `gpu` holds the
/// renderer (with the scene set), else by the CPU's.
fn ground_truth(
    scene: &Scene,
    name: &str,
    depth: u32,
    args: &StudyArgs,
    spp: u32,
    gpu: Option<&mut Renderer>,
) -> Result<GroundTruth> {
    let (w, h) = size(args);
    let rows = "{msg} [{bar:30}] {pos}/{len} rows, {eta} left";
    let (len, template) = match gpu {
        Some(_) => (spp, "{msg} [{bar:30}] {pos}/{len} spp (GPU), {eta} left"),
        None => (h, rows),
    };
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template(template).unwrap());
    let orders = match depth {
        0 => "∞".to_string(),
        d => d.to_string(),
    };
    bar.set_message(format!("ground truth {name}, depth {orders}"));
    let settings = PathSettings {
        spp,
        max_depth: depth,
    };
    let cpu = || {
        let prepared = PreparedScene::new(scene);
        render_path(&prepared, settings, w, h, &|n| bar.set_position(n as u64))
    };
    let render = || -> Result<_> {
        let Some(renderer) = gpu else {
            return Ok((cpu(), "cpu".to_string()));
        };
        match renderer.render_path_image_with(spp, depth, (w, h), &|n| bar.set_position(n as u64)) {
            Ok(img) => Ok((img, "gpu".to_string())),
            Err(e @ lumivol_render::RenderError::RaysCut { .. }) => {
                bar.suspend(|| eprintln!("study: {name}: {e}; the CPU renders this truth"));
                bar.set_length(h as u64);
                bar.set_style(ProgressStyle::with_template(rows).unwrap());
                Ok((cpu(), "cpu".to_string()))
            }
            Err(e) => Err(e.into()),
        }
    };
    let t = cached_truth_by(
        scene,
        name,
        settings,
        (w, h),
        &args.out.join("cache"),
        render,
    )?;
    bar.finish_and_clear();
    Ok(GroundTruth::new(t.image.mean, t.image.std_err, t.backend))
}

fn size(args: &StudyArgs) -> (u32, u32) {
    if args.quick { (48, 32) } else { args.size }
}

/// The primary step (mm) whose images go into the strip: the default (0.5 mm), or the
/// only step of a quick run.
fn strip_step(quick: bool) -> f32 {
    if quick { 1.0 } else { 0.5 }
}

/// The quality sweep: (method, primary step, shadow step, scatter samples).
fn sweep(quick: bool) -> Vec<(Method, f32, f32, u32)> {
    let steps: &[f32] = if quick { &[1.0] } else { &[1.0, 0.5, 0.25] };
    let mut v = Vec::new();
    for &m in Method::ALL {
        for &s in steps {
            let counts: &[u32] = if m.uses_scatter_samples() && !quick {
                &[5, 15]
            } else {
                &[15]
            };
            for &n in counts {
                v.push((m, s, 2.0 * s, n));
            }
        }
    }
    v
}

pub fn run(args: StudyArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let gt_spp = if args.quick { 16 } else { args.gt_spp };
    let (w, h) = size(&args);
    let ctx = GpuContext::new()?;
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
    let mut rows = Vec::new();
    let mut summary = Vec::new();
    for (name, mut scene) in scenes(&args)? {
        if let Some(a) = args.ambient {
            scene.light.ambient = [a; 3];
        }
        let on_gpu = args.truth_backend.gpu(ctx.adapter.get_info().device_type);
        if on_gpu {
            renderer.set_scene(&scene)?;
        }
        let mut truth = |depth| {
            let gpu = on_gpu.then_some(&mut renderer);
            ground_truth(&scene, &name, depth, &args, gt_spp, gpu)
        };
        let (truth_ms, truth_ss) = (truth(0)?, truth(1)?);
        let backends = [truth_ms.backend.clone(), truth_ss.backend.clone()];
        let first_row = rows.len();
        let (gt_ms, noise_ms) = (&truth_ms.mean, truth_ms.noise);
        let (gt_ss, noise_ss) = (&truth_ss.mean, truth_ss.noise);
        let mut defaults = Vec::new();
        for (m, step, shadow, n) in sweep(args.quick) {
            let mut s = scene.clone();
            s.settings.step_mm = step;
            s.settings.shadow_step_mm = shadow;
            s.settings.max_scatter_samples = n;
            renderer.set_scene(&s)?;
            let (mut t, _) = renderer.time_frames(m, w, h, 1, args.frames.max(1))?;
            t.sort_by(f64::total_cmp);
            let img = renderer.render_image(m, w, h)?;
            let (a, b) = (compare(&img, gt_ms, true)?, compare(&img, gt_ss, true)?);
            let own = if m.truth() == Truth::Multiple { &a } else { &b };
            let free = (truth_ms.noise_free(&img)?, truth_ss.noise_free(&img)?);
            rows.push(Row::new(
                &name,
                m.name().into(),
                (step, shadow, n),
                t[t.len() / 2],
                (&a, &b),
                own,
                free,
            ));
            if step == strip_step(args.quick) && n == scene.settings.max_scatter_samples {
                defaults.push((m, img));
            }
        }
        // The path tracer itself at few samples, on the CPU and on the GPU (the same
        // seed, so the same streams): its error and time, and the equal-error figure
        // on either device.
        let mut path_scene = scene.clone();
        path_scene.settings.seed = scene.settings.seed.wrapping_add(PATH_ROW_SEED);
        renderer.set_scene(&path_scene)?;
        // Untimed: builds the path kernel's pipeline.
        let mut gpu_paths =
            cut_paths_left_out(renderer.render_path_image(1, 0, w, h), &name)?.is_some();
        for (device, spp) in ["cpu", "gpu"]
            .into_iter()
            .flat_map(|d| [(d, 1u32), (d, 4), (d, 16)])
        {
            let start = Instant::now();
            let r = match device {
                "cpu" => render_path(
                    &PreparedScene::new(&path_scene),
                    PathSettings { spp, max_depth: 0 },
                    w,
                    h,
                    &|_| {},
                ),
                _ if !gpu_paths => continue,
                _ => match cut_paths_left_out(renderer.render_path_image(spp, 0, w, h), &name)? {
                    Some(r) => r,
                    None => {
                        gpu_paths = false;
                        continue;
                    }
                },
            };
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let (a, b) = (
                compare(&r.mean, gt_ms, true)?,
                compare(&r.mean, gt_ss, true)?,
            );
            let free = (truth_ms.noise_free(&r.mean)?, truth_ss.noise_free(&r.mean)?);
            rows.push(Row::new(
                &name,
                format!("path-{spp}spp ({device})"),
                (0.0, 0.0, 0),
                ms,
                (&a, &b),
                &a,
                free,
            ));
        }
        for r in &mut rows[first_row..] {
            r.truth_backends = backends.clone();
        }
        strip(
            gt_ms,
            gt_ss,
            &defaults,
            &args.out.join(format!("strip-{name}.png")),
        )?;
        chart(&rows, &name, &args.out.join(format!("chart-{name}.png")))?;
        summary.push(format!(
            "{name}: ground-truth noise {:.2} % (multiple), {:.2} % (single); rendered by the {} / {} tracer",
            100.0 * noise_ms,
            100.0 * noise_ss,
            backends[0],
            backends[1]
        ));
        summary.push(equal_error(&rows, &name));
    }
    write_csv(&rows, &args.out.join("study.csv"))?;
    for s in summary {
        println!("{s}");
    }
    println!("wrote {}", args.out.join("study.csv").display());
    Ok(())
}

/// A GPU path-traced image, or `None` (with a warning) where the driver's loop limit cut
/// some of its paths short: on llvmpipe a long path (many bounces through dense,
/// bright matter) can pass the 65535 loop iterations one dispatch may take, and the
/// study then leaves the GPU path rows of that scene out rather than stop.
fn cut_paths_left_out(
    r: std::result::Result<lumivol_core::path::PathImage, lumivol_render::RenderError>,
    scene: &str,
) -> Result<Option<lumivol_core::path::PathImage>> {
    match r {
        Ok(img) => Ok(Some(img)),
        Err(e @ lumivol_render::RenderError::RaysCut { .. }) => {
            eprintln!("warning: {scene}: the GPU path rows are left out: {e}");
            Ok(None)
        }
        Err(e) => Err(e.into()),
    }
}

/// Labels only the powers of ten of a log axis ("10", "100", "1000" ms), so that the
/// labels never run into each other.
fn decade_label(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-6 {
        format!("{}", 10f64.powi(e.round() as i32))
    } else {
        String::new()
    }
}

/// How many path-tracer samples reach L2's error at its default setting (step 0.5 mm, 15
/// scatter samples), from the 16-spp point and error ∝ 1/√spp, and the time ratio: for
/// the path tracer on the CPU and on the GPU (the same device as L2). Its time per spp
/// is the marginal one, `(t₁₆ − t₄)/12`, so that what a render pays once (the majorant
/// grids on the CPU, the readback on the GPU) is not counted per sample.
fn equal_error(rows: &[Row], scene: &str) -> String {
    let l2 = rows.iter().find(|r| {
        r.scene == scene
            && r.method == Method::L2.name()
            && r.scatter_samples == 15
            && r.step_mm == strip_step(false)
    });
    let figure = |device: &str| {
        let row = |spp: u32| {
            rows.iter()
                .find(|r| r.scene == scene && r.method == format!("path-{spp}spp ({device})"))
        };
        match (l2, row(4), row(16)) {
            (Some(l2), Some(p4), Some(p)) if l2.rel_ms > 0.0 => {
                let spp = 16.0 * (p.rel_ms / l2.rel_ms).powi(2);
                let ms = (p.ms - p4.ms).max(0.0) / 12.0 * spp;
                format!(
                    "{scene}: L2 (default) relRMSE {:.1} % in {:.1} ms (GPU); the path tracer reaches it at about {spp:.1} spp, {ms:.1} ms ({device}): path time / L2 time = {:.1}",
                    100.0 * l2.rel_ms,
                    l2.ms,
                    ms / l2.ms
                )
            }
            _ => format!(
                "{scene}: no equal-error figure on the {device} (needs the default-setting L2 row and the path rows at 4 and 16 spp)"
            ),
        }
    };
    format!("{}\n{}", figure("cpu"), figure("gpu"))
}

fn write_csv(rows: &[Row], path: &Path) -> Result<()> {
    let mut s = String::from(
        "scene,method,step_mm,shadow_step_mm,scatter_samples,ms,relrmse_multiple,psnr_multiple_db,relrmse_single,psnr_single_db,scaled_relrmse_multiple,scaled_relrmse_single,relrmse_own_r,relrmse_own_g,relrmse_own_b,relrmse_multiple_noise_free,relrmse_single_noise_free,truth_backend_multiple,truth_backend_single\n",
    );
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{:.3},{:.5},{:.2},{:.5},{:.2},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{}\n",
            r.scene,
            r.method,
            r.step_mm,
            r.shadow_step_mm,
            r.scatter_samples,
            r.ms,
            r.rel_ms,
            r.psnr_ms,
            r.rel_ss,
            r.psnr_ss,
            r.scaled_ms,
            r.scaled_ss,
            r.channels[0],
            r.channels[1],
            r.channels[2],
            r.free_ms,
            r.free_ss,
            r.truth_backends[0],
            r.truth_backends[1]
        );
    }
    std::fs::write(path, s).with_context(|| format!("{}", path.display()))
}

/// Full scale of the strips' error maps: a pixel whose largest channel differs from
/// the truth's by this much radiance (a quarter of the plain encoding's white) takes
/// the colour map's top.
const STRIP_ERROR_FULL_SCALE: f32 = 0.25;

/// The strip of one scene: each method at its default beside the truth it approximates,
/// each labelled (the method's relRMSE against that truth), with a colour-mapped
/// `|method − truth|` (viridis, largest channel, 0 … [`STRIP_ERROR_FULL_SCALE`]; black
/// where neither holds light) under the method and the colour bar at the bottom;
/// upscaled to panels at least 256 pixels wide.
fn strip(gt_ms: &Image, gt_ss: &Image, imgs: &[(Method, Image)], path: &Path) -> Result<()> {
    use plotters::prelude::*;
    register_font();
    let plot = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("{}: {e}", path.display());
    let dims = |i: &Image| (i.width, i.height);
    if let Some(other) = std::iter::once(gt_ss)
        .chain(imgs.iter().map(|(_, i)| i))
        .find(|i| dims(i) != dims(gt_ms))
    {
        anyhow::bail!(
            "{}: an image of {:?} beside a truth of {:?}",
            path.display(),
            dims(other),
            dims(gt_ms)
        );
    }
    let scale = 256u32.div_ceil(gt_ms.width.max(1)).max(1);
    let (pw, ph) = (gt_ms.width * scale, gt_ms.height * scale);
    const LABEL: u32 = 26;
    const BAR: u32 = 44;
    const GAP: u32 = 10;
    let n = imgs.len().max(1) as u32;
    let size = (n * 2 * pw + (n - 1) * GAP, 2 * (LABEL + ph) + BAR);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&BLACK).map_err(plot)?;
    let font = ("sans-serif", 17).into_font().color(&WHITE);
    let text = |t: &str, x: u32, y: u32| root.draw_text(t, &font, (x as i32 + 4, y as i32 + 4));
    let blit = |x0: u32, y0: u32, px: &dyn Fn(u32, u32) -> RGBColor| {
        for y in 0..ph {
            for x in 0..pw {
                root.draw_pixel(
                    ((x0 + x) as i32, (y0 + y) as i32),
                    &px(x / scale, y / scale),
                )?;
            }
        }
        Ok(())
    };
    let colour = |img: &Image| {
        let rgb = img.to_srgb8();
        let w = img.width;
        move |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            RGBColor(rgb[i], rgb[i + 1], rgb[i + 2])
        }
    };
    for (i, (m, img)) in imgs.iter().enumerate() {
        let (gt, which) = match m.truth() {
            Truth::Multiple => (gt_ms, "all orders"),
            Truth::Single => (gt_ss, "single scattering"),
        };
        let err = compare(img, gt, true)?.rel_rmse;
        let x0 = i as u32 * (2 * pw + GAP);
        text(&format!("truth: {which}"), x0, 0).map_err(plot)?;
        text(&format!("{}: {:.1} %", m.label(), 100.0 * err), x0 + pw, 0).map_err(plot)?;
        blit(x0, LABEL, &colour(gt)).map_err(plot)?;
        blit(x0 + pw, LABEL, &colour(img)).map_err(plot)?;
        text(&format!("|{} − truth|", m.name()), x0 + pw, LABEL + ph).map_err(plot)?;
        // The largest channel's difference in units of the full scale.
        let scaled = img.error_map(gt, 1.0 / STRIP_ERROR_FULL_SCALE);
        let error = |x: u32, y: u32| {
            let (a, b) = (img.get(x, y), gt.get(x, y));
            // Where neither holds any light (the background), black, as above it.
            let dark = a[..3].iter().chain(&b[..3]).all(|&v| v == 0.0);
            match dark {
                true => BLACK,
                false => ViridisRGB::get_color(scaled.get(x, y)[0].clamp(0.0, 1.0)),
            }
        };
        blit(x0 + pw, 2 * LABEL + ph, &error).map_err(plot)?;
    }
    // The colour bar, under the first truth.
    let (bx, by, bw) = (4u32, 2 * (LABEL + ph) + 4, pw - 8);
    for x in 0..bw {
        let c = ViridisRGB::get_color(x as f32 / (bw - 1).max(1) as f32);
        root.draw(&Rectangle::new(
            [
                (bx as i32 + x as i32, by as i32),
                (bx as i32 + x as i32 + 1, by as i32 + 14),
            ],
            c.filled(),
        ))
        .map_err(plot)?;
    }
    let label = format!(
        "|method − truth|, largest channel: 0 … {STRIP_ERROR_FULL_SCALE} radiance (display white = 1)"
    );
    text(&label, bx, by + 14).map_err(plot)?;
    root.present().map_err(plot)?;
    Ok(())
}

/// Registers egui's Ubuntu Light as the charts' sans-serif font (once).
pub fn register_font() {
    static FONT: std::sync::Once = std::sync::Once::new();
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Error (relRMSE against multiple scattering) over frame time (log), one colour per
/// method, and the Pareto front of all points.
fn chart(rows: &[Row], scene: &str, path: &Path) -> Result<()> {
    use plotters::prelude::*;
    register_font();
    let pts: Vec<&Row> = rows
        .iter()
        .filter(|r| r.scene == scene && r.rel_ms.is_finite() && r.rel_ms > 0.0)
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (tmin, tmax) = pts
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), r| (a.min(r.ms), b.max(r.ms)));
    let emax = pts.iter().fold(0.0f64, |b, r| b.max(r.rel_ms));
    let root = BitMapBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!("{scene}: error against multiple-scattering ground truth"),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d((tmin * 0.7..tmax * 1.4).log_scale(), 0.0..emax * 1.1)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    c.configure_mesh()
        .y_labels(10)
        .y_label_formatter(&|v| format!("{:.0} %", 100.0 * v))
        .x_labels(4)
        .x_label_formatter(&|v| decade_label(*v))
        .x_desc("frame time, ms (the interactive methods on the GPU; the path tracer on both)")
        .y_desc("relRMSE")
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    const PALETTE: [RGBColor; 6] = [
        RGBColor(80, 120, 200),
        RGBColor(60, 160, 80),
        RGBColor(170, 90, 200),
        RGBColor(220, 90, 40),
        RGBColor(200, 170, 40),
        RGBColor(40, 170, 170),
    ];
    let mut series: Vec<(String, RGBColor)> = Method::ALL
        .iter()
        .enumerate()
        .map(|(i, m)| (m.name().to_string(), PALETTE[i % PALETTE.len()]))
        .collect();
    series.push(("path (cpu)".into(), RGBColor(120, 120, 120)));
    series.push(("path (gpu)".into(), RGBColor(20, 20, 20)));
    for (m, col) in series {
        let points: Vec<(f64, f64)> = pts
            .iter()
            .filter(|r| {
                r.method == m
                    || (m.starts_with("path")
                        && r.method.starts_with("path-")
                        && r.method.ends_with(&m[4..]))
            })
            .map(|r| (r.ms, r.rel_ms))
            .collect();
        c.draw_series(points.iter().map(|&p| Circle::new(p, 5, col.filled())))
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(m)
            .legend(move |(x, y)| Circle::new((x, y), 5, col.filled()));
    }
    let mut sorted: Vec<(f64, f64)> = pts.iter().map(|r| (r.ms, r.rel_ms)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut front = Vec::new();
    let mut best = f64::MAX;
    for p in sorted {
        if p.1 < best {
            best = p.1;
            front.push(p);
        }
    }
    c.draw_series(LineSeries::new(front, BLACK.stroke_width(1)))
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLACK));
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::DeviceType;

    /// `auto` leaves a software rasteriser's truths to the CPU and gives every other
    /// adapter's to its GPU; `gpu` and `cpu` are what they say.
    #[test]
    fn auto_truths_go_to_hardware_gpus_only() {
        let all = [
            DeviceType::Cpu,
            DeviceType::DiscreteGpu,
            DeviceType::IntegratedGpu,
            DeviceType::VirtualGpu,
            DeviceType::Other,
        ];
        for d in all {
            assert_eq!(TruthBackend::Auto.gpu(d), d != DeviceType::Cpu, "{d:?}");
            assert!(TruthBackend::Gpu.gpu(d));
            assert!(!TruthBackend::Cpu.gpu(d));
        }
    }
}
