//! `lumivol scale …`: frame time against the number of volumes, on the `tiles-N` demo
//! (one field cut into N volumes side by side, so each pixel meets about one); one JSON
//! line per count and method, and a chart.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use lumivol_core::demo::{TILE_COUNTS, tiles_scene};
use lumivol_core::march::Method;
use lumivol_render::{GpuContext, OutputFormat, Renderer, TimeSource};
use serde_json::json;

use crate::bench_cmd::stats;

#[derive(Args, Debug)]
pub struct ScaleArgs {
    /// Comma-separated methods to time.
    #[arg(long, value_delimiter = ',', default_value = "phong,l1,l2")]
    methods: Vec<String>,
    /// Comma-separated volume counts, each one of 1, 2, 4, 8, 16, 32, 64.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16,32,64")]
    counts: Vec<u32>,
    /// Image size in pixels.
    #[arg(long, default_value = "256x256", value_parser = crate::inputs::parse_size)]
    size: (u32, u32),
    /// Timed frames per count and method.
    #[arg(long, default_value_t = 5)]
    frames: u32,
    /// Untimed frames before them.
    #[arg(long, default_value_t = 1)]
    warmup: u32,
    /// Where to write the chart (PNG): median frame time against the volume count.
    #[arg(long)]
    chart: Option<PathBuf>,
}

/// One count and method: median frame time, ms.
struct Point {
    method: Method,
    volumes: u32,
    ms: f64,
}

pub fn run(args: ScaleArgs) -> Result<()> {
    let methods = args
        .methods
        .iter()
        .map(|m| {
            Method::from_name(m.trim()).ok_or_else(|| {
                anyhow::anyhow!("--methods: unknown method {m:?}; use {}", Method::names())
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(n) = args.counts.iter().find(|n| !TILE_COUNTS.contains(n)) {
        bail!("--counts: {n} is not one of {TILE_COUNTS:?}");
    }
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let ctx = GpuContext::new()?;
    let mut r = Renderer::new(&ctx.device, &ctx.queue);
    let (w, h) = args.size;
    let mut points = Vec::new();
    for &n in &args.counts {
        r.set_scene(&tiles_scene(n))?;
        for &method in &methods {
            let pipeline_ms = r.prepare(method, OutputFormat::Rgba32Float)?;
            let (t, source) = r.time_frames(method, w, h, args.warmup, args.frames)?;
            let (median, min, max) = stats(&t);
            let round = |v: f64| (v * 1000.0).round() / 1000.0;
            println!(
                "{}",
                json!({
                    "demo": format!("tiles-{n}"),
                    "volumes": n,
                    "method": method.name(),
                    "adapter": ctx.adapter_name(),
                    "size": [w, h],
                    "frames": args.frames,
                    "ms_median": round(median),
                    "ms_min": round(min),
                    "ms_max": round(max),
                    "timing": if source == TimeSource::Timestamp { "gpu_timestamp" } else { "wall" },
                    "pipeline_ms": round(pipeline_ms),
                    "gpu_bytes": r.gpu_bytes(),
                })
            );
            points.push(Point {
                method,
                volumes: n,
                ms: median,
            });
        }
    }
    if let Some(path) = &args.chart {
        chart(&points, &ctx.adapter_name(), (w, h), path)?;
    }
    Ok(())
}

/// Median frame time (ms, log) against the volume count (log 2), a line per method.
fn chart(points: &[Point], adapter: &str, (w, h): (u32, u32), path: &Path) -> Result<()> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    crate::study_cmd::register_font();
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.ms), b.max(p.ms)));
    // The count on a log-2 axis: x = log2(volumes), labelled 1, 2, 4, …
    let most = (points.iter().map(|p| p.volumes).max().unwrap_or(1) as f64).log2();
    let root = BitMapBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!("Frame time against volume count (tiles-N demo, {w}×{h}, {adapter})"),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.3..most + 0.3, (decade_below(lo)..hi * 1.4).log_scale())
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_labels(most as usize + 1)
        .x_label_formatter(&|v| format!("{:.0}", v.exp2()))
        .y_labels(12)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("volumes (disjoint, side by side: each pixel meets about one)")
        .y_desc("median frame time, ms")
        .draw()
        .map_err(|e| err(&e))?;
    const PALETTE: [RGBColor; 4] = [
        RGBColor(80, 120, 200),
        RGBColor(60, 160, 80),
        RGBColor(170, 90, 200),
        RGBColor(220, 90, 40),
    ];
    for (i, &m) in Method::ALL.iter().enumerate() {
        let line: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.method == m)
            .map(|p| ((p.volumes as f64).log2(), p.ms))
            .collect();
        if line.is_empty() {
            continue;
        }
        let col = PALETTE[i % PALETTE.len()];
        c.draw_series(LineSeries::new(line.clone(), col.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(m.name())
            .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], col));
        c.draw_series(line.iter().map(|&p| Circle::new(p, 4, col.filled())))
            .map_err(|e| err(&e))?;
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The power of ten at or below `v` (so that the log axis starts at a labelled decade).
fn decade_below(v: f64) -> f64 {
    10f64.powf(v.log10().floor())
}
