//! `lumivol bench …`: frame times per method, one JSON line each.

use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use lumivol_core::march::{Method, render};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;
use lumivol_render::{GpuContext, OutputFormat, Renderer, TimeSource};
use serde_json::json;

use crate::inputs::SceneArgs;
use crate::render_cmd::{Backend, rayon_threads};

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Comma-separated methods to time, in order (default: all of phong, l1, l2-paper, l2);
    /// `path` times the path tracer per path per pixel (all orders, one path a frame).
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// Where to render.
    #[arg(long, value_enum, default_value = "gpu")]
    backend: Backend,
    /// Image size in pixels.
    #[arg(long, default_value = "512x384", value_parser = crate::inputs::parse_size)]
    size: (u32, u32),
    /// Timed frames per method.
    #[arg(long, default_value_t = 10)]
    frames: u32,
    /// Untimed frames before them (pipeline creation, caches).
    #[arg(long, default_value_t = 2)]
    warmup: u32,
    /// Primary step in mm (overrides settings.step_mm).
    #[arg(long)]
    step_mm: Option<f32>,
    /// Turn empty-space skipping off (same image; to measure what it saves).
    #[arg(long)]
    no_empty_skip: bool,
}

/// Median, minimum and maximum of `ms`.
pub fn stats(ms: &[f64]) -> (f64, f64, f64) {
    let mut v = ms.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (median, v[0], v[n - 1])
}

pub fn run(args: BenchArgs) -> Result<()> {
    let methods: Vec<Option<Method>> = match args.methods.is_empty() {
        true => Method::ALL.iter().map(|&m| Some(m)).collect(),
        false => args
            .methods
            .iter()
            .map(|m| match m.trim() {
                "path" => Ok(None),
                name => Method::from_name(name).map(Some).ok_or_else(|| {
                    anyhow::anyhow!(
                        "--methods: unknown method {m:?}; use {}, path",
                        Method::names()
                    )
                }),
            })
            .collect::<Result<Vec<_>>>()?,
    };
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut scene = args.scene.scene()?;
    if let Some(s) = args.step_mm {
        scene.settings.step_mm = s;
        scene.settings.validate()?;
        scene.check_samples_per_ray()?;
    }
    if args.no_empty_skip {
        scene.settings.empty_space_skipping = false;
    }
    let (w, h) = args.size;
    let volumes = scene.volumes.iter().filter(|v| v.visible).count();
    // The voxels as loaded (u8, u16, i16 or f32), the yardstick for the GPU's memory.
    let voxel_bytes: u64 = scene
        .volumes
        .iter()
        .filter(|v| v.visible)
        .map(|v| (v.data.voxels.len() * v.data.voxels.bytes_per_voxel()) as u64)
        .sum();
    let mut gpu = match args.backend {
        Backend::Gpu => {
            let ctx = GpuContext::new()?;
            let mut r = Renderer::new(&ctx.device, &ctx.queue);
            r.set_scene(&scene)?;
            Some((ctx, r))
        }
        Backend::Cpu => None,
    };
    // CPU time of `set_scene` (medians of 5): after a camera move (the uniform only) and
    // after a transfer-function edit (every volume's tables rebuilt, textures kept).
    let updates = match &mut gpu {
        Some((_, r)) => Some(scene_update_ms(r, &scene)?),
        None => None,
    };
    let prepared = PreparedScene::new(&scene);

    for method in methods {
        // The first frame's pipeline build (a march on the GPU only).
        let mut pipeline_ms = None;
        let (times, source, adapter) = match (&mut gpu, method) {
            (Some((ctx, r)), None) => {
                let t = r.time_path_frames(w, h, args.warmup, args.frames)?;
                (t, "wall", ctx.adapter_name())
            }
            (None, None) => {
                let ps = PathSettings {
                    spp: 1,
                    max_depth: 0,
                };
                let t = time_cpu(args.warmup, args.frames, || {
                    render_path(&prepared, ps, w, h, &|_| {});
                });
                (t, "wall", format!("cpu ({} threads)", rayon_threads()))
            }
            (Some((ctx, r)), Some(method)) => {
                pipeline_ms = Some(r.prepare(method, OutputFormat::Rgba32Float)?);
                let (t, s) = r.time_frames(method, w, h, args.warmup, args.frames)?;
                (
                    t,
                    if s == TimeSource::Timestamp {
                        "gpu_timestamp"
                    } else {
                        "wall"
                    },
                    ctx.adapter_name(),
                )
            }
            (None, Some(method)) => {
                let t = time_cpu(args.warmup, args.frames, || {
                    render(&prepared, method, w, h, &|_| {});
                });
                (t, "wall", format!("cpu ({} threads)", rayon_threads()))
            }
        };
        let (median, min, max) = stats(&times);
        let round = |v: f64| (v * 1000.0).round() / 1000.0;
        println!(
            "{}",
            json!({
                "method": method.map_or("path", |m| m.name()),
                // The path tracer's frame is one path per pixel (all orders).
                "spp_per_frame": method.is_none().then_some(1),
                "backend": if gpu.is_some() { "gpu" } else { "cpu" },
                "adapter": adapter,
                "size": [w, h],
                "volumes": volumes,
                "frames": args.frames,
                "ms_median": round(median),
                "ms_min": round(min),
                "ms_max": round(max),
                "timing": source,
                "empty_space_skipping": scene.settings.empty_space_skipping,
                "view_update_ms": updates.map(|u| round(u.0)),
                "gpu_bytes": gpu.as_ref().map(|(_, r)| r.gpu_bytes()),
                "voxel_bytes": voxel_bytes,
                // The brick pool: its atlas, page tables, the loaded bytes of the bricks
                // it stores, and its bricks stored / in all.
                "atlas_bytes": gpu.as_ref().map(|(_, r)| r.volume_bytes()),
                "page_bytes": gpu.as_ref().map(|(_, r)| r.page_bytes()),
                "stored_voxel_bytes": gpu.as_ref().map(|(_, r)| r.stored_voxel_bytes()),
                "bricks_stored": gpu.as_ref().map(|(_, r)| r.pool_bricks().0),
                "bricks": gpu.as_ref().map(|(_, r)| r.pool_bricks().1),
                "content_update_ms": updates.map(|u| round(u.1)),
                "light_update_ms": updates.map(|u| round(u.2)),
                // The world grid: its cells and the most volumes one of them lists.
                "grid_cells": gpu.as_ref().and_then(|(_, r)| r.world_grid()).map(|g| g.cell_count()),
                "grid_most_here": gpu.as_ref().and_then(|(_, r)| r.world_grid()).map(|g| g.most_here()),
                "pipeline_ms": pipeline_ms.map(round),
            })
        );
    }
    Ok(())
}

/// Wall times (ms) of `frames` calls of `frame` after `warmup` untimed ones.
fn time_cpu(warmup: u32, frames: u32, mut frame: impl FnMut()) -> Vec<f64> {
    let mut t = Vec::new();
    for i in 0..warmup + frames {
        let start = Instant::now();
        frame();
        if i >= warmup {
            t.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    t
}

/// Median CPU time (ms) of `set_scene` for a camera move and for a transfer-function
/// edit of every volume; leaves `scene` set.
fn scene_update_ms(r: &mut Renderer, scene: &lumivol_core::Scene) -> Result<(f64, f64, f64)> {
    let time = |r: &mut Renderer, s: &lumivol_core::Scene| -> Result<f64> {
        let start = Instant::now();
        r.set_scene(s)?;
        Ok(start.elapsed().as_secs_f64() * 1e3)
    };
    let mut view = Vec::new();
    for i in 0..5 {
        let mut moved = scene.clone();
        moved.camera.position[0] += 1.0 + i as f32;
        view.push(time(r, &moved)?);
    }
    // A light move also finds the world grid's sets towards the light again.
    let mut light = Vec::new();
    for i in 0..5 {
        let mut moved = scene.clone();
        let d = scene.light.dir();
        let turned = glam::Quat::from_rotation_y(0.05 * (i + 1) as f32) * d;
        moved.light.direction = turned.to_array();
        light.push(time(r, &moved)?);
    }
    let mut content = Vec::new();
    for i in 0..5 {
        let mut edited = scene.clone();
        for v in &mut edited.volumes {
            v.density_scale *= 1.0 + 1e-3 * (i + 1) as f32;
        }
        content.push(time(r, &edited)?);
    }
    r.set_scene(scene)?;
    Ok((stats(&view).0, stats(&content).0, stats(&light).0))
}
