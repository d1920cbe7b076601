//! `lumivol view`: the egui viewer on one wgpu device shared with `lumivol-render`.

mod app;
mod clip_panel;
mod loading;
mod orbit;
mod panels;
mod recent;
mod shortcuts;
mod state;
mod tf_editor;

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Result, anyhow};
use clap::Args;
use eframe::{egui, egui_wgpu};
use lumivol_render::{device_features, device_limits};

use crate::inputs::SceneArgs;
use app::{ScreenshotPlan, ViewerApp};
use state::ViewerState;

#[derive(Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Save a screenshot of the window to this PNG after `--frames` frames, then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 3)]
    pub frames: u32,
    /// The shading model to start with: phong, l1, l2-paper, l2, or path (path-trace the
    /// still view, L2 while dragging).
    #[arg(long, default_value = "l2", value_parser = crate::render_cmd::parse_method)]
    pub method: crate::render_cmd::MethodArg,
    /// Start with "Refine when still": the still view averages frames of the method
    /// with new jitter (not with `--method path`, which path-traces it).
    #[arg(long)]
    pub refine: bool,
    /// Measure the viewer's own CPU time per frame: orbit the camera by 1° a frame, as
    /// a left-drag does (half resolution, doubled steps), for this many frames after 5
    /// warm-up frames, print one JSON line of the times and exit.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub orbit: Option<u32>,
    /// With `--orbit`: also change the selected volume's transfer function every frame,
    /// as dragging one of its points does.
    #[arg(long, requires = "orbit")]
    pub edit: bool,
}

impl Default for ViewArgs {
    fn default() -> Self {
        ViewArgs {
            scene: SceneArgs::default(),
            screenshot: None,
            frames: 3,
            method: crate::render_cmd::MethodArg::Interactive(lumivol_core::Method::L2),
            refine: false,
            orbit: None,
            edit: false,
        }
    }
}

/// Opens the viewer window.
pub fn run(args: ViewArgs) -> Result<()> {
    if args.refine && crate::render_cmd::to_method(args.method).is_none() {
        return Err(anyhow!(
            "--refine: the path tracer refines itself; drop --refine or pick phong, l1, l2-paper or l2"
        ));
    }
    let scene = args.scene.scene()?;
    let mut state = ViewerState::new(scene);
    // `--method path` starts path tracing the still view, with L2 while dragging.
    match crate::render_cmd::to_method(args.method) {
        Some(m) if args.refine => (state.method, state.still) = (m, state::StillMode::Refine),
        Some(m) => state.method = m,
        None => state.still = state::StillMode::Path,
    }
    let plan = args.screenshot.map(|path| ScreenshotPlan {
        path,
        after_frames: args.frames.max(1),
    });
    let orbit = args.orbit.map(|n| orbit::OrbitProbe::new(n, args.edit));
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| wgpu::DeviceDescriptor {
        label: Some("lumivol viewer"),
        required_features: device_features(adapter),
        required_limits: device_limits(adapter),
        ..Default::default()
    });
    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("lumivol")
            .with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    options.wgpu_options.wgpu_setup = setup.into();
    eframe::run_native(
        "lumivol",
        options,
        Box::new(move |cc| {
            let rs = cc
                .wgpu_render_state
                .clone()
                .ok_or("the wgpu renderer did not start")?;
            Ok(Box::new(ViewerApp::new(rs, state, plan, orbit)))
        }),
    )
    .map_err(|e| {
        anyhow!(
            "could not open the viewer: {e}. It needs a display and a GPU adapter; without a GPU \
             install Mesa's software Vulkan driver (apt-get install -y mesa-vulkan-drivers)"
        )
    })
}
