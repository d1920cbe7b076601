//! `lumivol render …`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use serde_json::json;

use lumivol_render::{GpuContext, Renderer};

use crate::inputs::SceneArgs;

/// A method on the command line: one of [`Method::ALL`] by name, or the path tracer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// An interactive model (Phong, L1, L2, …).
    Interactive(Method),
    /// Monte Carlo path tracing (ground truth).
    Path,
}

/// Parses `--method`: a name from [`Method::ALL`] or `path`.
pub fn parse_method(s: &str) -> Result<MethodArg, String> {
    if s == "path" {
        return Ok(MethodArg::Path);
    }
    Method::from_name(s)
        .map(MethodArg::Interactive)
        .ok_or_else(|| format!("unknown method {s:?}; use one of {}, path", Method::names()))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The CPU reference (rayon).
    Cpu,
    /// The wgpu compute renderer.
    Gpu,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Shading model: phong, l1, l2-paper, l2 (interactive) or path (ground truth).
    #[arg(long, default_value = "l2", value_parser = parse_method)]
    method: MethodArg,
    /// Where to render.
    #[arg(long, value_enum, default_value = "cpu")]
    backend: Backend,
    /// Image size in pixels.
    #[arg(long, default_value = "512x384", value_parser = crate::inputs::parse_size)]
    size: (u32, u32),
    /// Paths per pixel (path method).
    #[arg(long, default_value_t = 64)]
    spp: u32,
    /// Scattering events per path: 0 = unlimited (Russian roulette after 16),
    /// 1 = single scattering (path method).
    #[arg(long, default_value_t = 0)]
    max_depth: u32,
    /// Seed of the jitter and path sampling (overrides the scene's settings.seed).
    #[arg(long)]
    seed: Option<u32>,
    /// Primary step in mm (overrides settings.step_mm).
    #[arg(long)]
    step_mm: Option<f32>,
    /// Shadow step in mm (overrides settings.shadow_step_mm).
    #[arg(long)]
    shadow_step_mm: Option<f32>,
    /// Ambient radiance, the same for r, g and b (overrides light.ambient).
    #[arg(long)]
    ambient: Option<f32>,
    /// Output image: .png (sRGB, through the display exposure and tone map) or .exr
    /// (linear f32 RGBA radiance).
    #[arg(long)]
    out: PathBuf,
    /// Also write the path tracer's per-pixel standard error to this EXR.
    #[arg(long)]
    std_err_out: Option<PathBuf>,
    /// Also write the scene as rendered (its overrides applied) to this scene file
    /// (.json); built-in volumes are written beside it as STEM-I-NAME.raw with a
    /// .raw.json sidecar, so that another program (or `lumivol render SCENE.json`) can
    /// open a demo.
    #[arg(long)]
    save_scene: Option<PathBuf>,
}

pub fn run(args: RenderArgs) -> Result<()> {
    let ext = args
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("png" | "exr")) {
        bail!(
            "--out {}: the file name must end in .png or .exr",
            args.out.display()
        );
    }
    if let Some(p) = &args.save_scene
        && !lumivol_core::scene_file::is_scene_file(p)
    {
        bail!(
            "--save-scene {}: the file name must end in .json (and not .raw.json)",
            p.display()
        );
    }
    if args.method == MethodArg::Path && args.spp == 0 {
        bail!("--spp must be at least 1");
    }
    let mut scene = args.scene.scene()?;
    if let Some(seed) = args.seed {
        scene.settings.seed = seed;
    }
    if let Some(s) = args.step_mm {
        scene.settings.step_mm = s;
    }
    if let Some(s) = args.shadow_step_mm {
        scene.settings.shadow_step_mm = s;
    }
    if let Some(a) = args.ambient {
        scene.light.ambient = [a; 3];
    }
    scene.settings.validate()?;
    scene.light.validate()?;
    scene.check_samples_per_ray()?;
    let (w, h) = args.size;
    let volumes = scene.volumes.iter().filter(|v| v.visible).count();
    if args.backend == Backend::Gpu {
        let ctx = GpuContext::new()?;
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue);
        renderer.set_scene(&scene)?;
        let start = Instant::now();
        let (image, path) = match to_method(args.method) {
            Some(method) => (renderer.render_image(method, w, h)?, None),
            None => {
                let p = renderer.render_path_image(args.spp, args.max_depth, w, h)?;
                (p.mean.clone(), Some(p))
            }
        };
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let mut line = json!({
            "out": args.out.display().to_string(),
            "method": to_method(args.method).map_or("path", |m| m.name()),
            "backend": "gpu",
            "adapter": ctx.adapter_name(),
            "size": [w, h],
            "volumes": volumes,
            "render_ms": (ms * 10.0).round() / 10.0,
        });
        write_outputs(&args, &scene, &image, path.as_ref(), &mut line)?;
        println!("{line}");
        return Ok(());
    }
    let prepared = PreparedScene::new(&scene);
    let bar = progress_bar(h as u64);
    let tick = |rows: u32| bar.set_position(rows as u64);
    let start = Instant::now();
    let (image, path) = match to_method(args.method) {
        None => {
            let ps = PathSettings {
                spp: args.spp,
                max_depth: args.max_depth,
            };
            let r = render_path(&prepared, ps, w, h, &tick);
            (r.mean.clone(), Some(r))
        }
        Some(method) => (render(&prepared, method, w, h, &tick), None),
    };
    let ms = start.elapsed().as_secs_f64() * 1e3;
    bar.finish_and_clear();
    let method = to_method(args.method).map_or("path", |m| m.name());
    let mut line = json!({
            "out": args.out.display().to_string(),
            "method": method,
            "backend": "cpu",
            "size": [w, h],
            "volumes": volumes,
            "render_ms": (ms * 10.0).round() / 10.0,
            "threads": rayon_threads(),
    });
    write_outputs(&args, &scene, &image, path.as_ref(), &mut line)?;
    println!("{line}");
    Ok(())
}

/// Writes the image (and the path tracer's standard error when asked for) and adds the
/// path tracer's fields to the JSON line: the same on both backends.
fn write_outputs(
    args: &RenderArgs,
    scene: &lumivol_core::Scene,
    image: &lumivol_core::Image,
    path: Option<&lumivol_core::path::PathImage>,
    line: &mut serde_json::Value,
) -> Result<()> {
    image.save_displayed(&args.out, &scene.display)?;
    if let Some(p) = &args.std_err_out {
        match path {
            Some(r) => r.std_err.save(p)?,
            None => bail!("--std-err-out is only produced by --method path"),
        }
    }
    if let Some(p) = &args.save_scene {
        lumivol_core::scene_file::save_scene_with_volumes(scene, p)?;
        line["scene"] = json!(p.display().to_string());
    }
    if let Some(r) = path {
        // The tracer's own noise relative to its signal, over pixels with signal.
        line["spp"] = json!(args.spp);
        line["max_depth"] = json!(args.max_depth);
        line["rel_std_err"] = json!(r.relative_noise());
    }
    Ok(())
}

pub fn to_method(m: MethodArg) -> Option<Method> {
    match m {
        MethodArg::Interactive(m) => Some(m),
        MethodArg::Path => None,
    }
}

pub fn rayon_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

fn progress_bar(rows: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(rows), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {pos}/{len} rows, {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}
