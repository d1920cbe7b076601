//! The eframe application: panels on the left, the rendered frame in the middle, shown
//! from the renderer's own storage texture without a CPU copy.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use eframe::egui::{self, Color32};
use eframe::egui_wgpu;
use glam::Vec3;
use lumivol_core::scene_file::{is_scene_file, load_scene, save_scene, save_scene_with_volumes};
use lumivol_render::{FrameTimer, RenderTarget, Renderer};

use super::clip_panel::draw_outlines;
use super::loading::Loader;
use super::orbit::OrbitProbe;
use super::panels::{PanelActions, controls, light_from_disc};
use super::recent::{Recent, default_store, recent_menu};
use super::shortcuts::{self, Shortcut, next_screenshot_path};
use super::state::{NOISE_EVERY, StillMode, ViewerState};
use super::tf_editor::{EditorMemory, histogram};

/// Saving a screenshot after a number of frames, then closing (the smoke test).
pub struct ScreenshotPlan {
    pub path: PathBuf,
    pub after_frames: u32,
}

struct Target {
    view: wgpu::TextureView,
    id: egui::TextureId,
    size: [u32; 2],
}

pub struct ViewerApp {
    state: ViewerState,
    rs: egui_wgpu::RenderState,
    renderer: Renderer,
    timer: Option<FrameTimer>,
    target: Option<Target>,
    hist: Option<(usize, [f32; 2], Vec<f32>)>,
    /// The last scene the GPU accepted: a refused volume (device limits) is undone.
    last_good: Option<lumivol_core::Scene>,
    mem: EditorMemory,
    interacting: bool,
    frames: u32,
    plan: Option<ScreenshotPlan>,
    shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    shot_requested: bool,
    pending_shot_path: Option<PathBuf>,
    /// Set by wgpu's device-lost callback; then nothing more is rendered.
    device_lost: Arc<Mutex<Option<String>>>,
    loader: Loader,
    recent: Recent,
    /// `--orbit`: drives the camera and measures the viewer's CPU time per frame.
    orbit: Option<OrbitProbe>,
}

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

impl ViewerApp {
    pub fn new(
        rs: egui_wgpu::RenderState,
        state: ViewerState,
        plan: Option<ScreenshotPlan>,
        orbit: Option<OrbitProbe>,
    ) -> Self {
        let renderer = Renderer::new(&rs.device, &rs.queue);
        let timer = FrameTimer::new(&rs.device, &rs.queue);
        let device_lost = Arc::new(Mutex::new(None));
        let slot = device_lost.clone();
        rs.device.set_device_lost_callback(move |reason, message| {
            *slot.lock().unwrap() = Some(format!("{reason:?}: {message}"));
        });
        ViewerApp {
            state,
            rs,
            renderer,
            timer,
            target: None,
            hist: None,
            last_good: None,
            mem: EditorMemory::default(),
            interacting: false,
            frames: 0,
            plan,
            shot: Arc::new(Mutex::new(None)),
            shot_requested: false,
            pending_shot_path: None,
            device_lost,
            loader: Loader::default(),
            recent: Recent::load(default_store()),
            orbit,
        }
    }

    /// Opens scene files at once and queues volume files (and DICOM folders) for the
    /// background loader.
    fn load_files(&mut self, files: Vec<PathBuf>) {
        let (scenes, volumes): (Vec<_>, Vec<_>) = files.into_iter().partition(|f| is_scene_file(f));
        for s in scenes {
            self.open_scene(&s);
        }
        self.loader.push(volumes);
    }

    /// Adds the volume the loader has finished, or shows its error.
    fn finish_loads(&mut self) {
        while let Some((f, result)) = self.loader.poll() {
            match result {
                Ok(mut v) => {
                    v.name = lumivol_core::decode::volume_name(&f);
                    self.state.add_volume(Arc::new(v));
                    if let Some(last) = self.state.scene.volumes.last_mut() {
                        last.source = Some(f.clone());
                    }
                    self.remember(&f);
                }
                Err(e) => {
                    self.state.error = Some(e.to_string());
                    let _ = self.recent.forget(&f);
                }
            }
        }
    }

    fn remember(&mut self, f: &Path) {
        if let Err(e) = self.recent.add(f) {
            self.state.error = Some(format!("recent files: {e}"));
        }
    }

    fn open_scene(&mut self, p: &Path) {
        match load_scene(p) {
            Ok(scene) => {
                self.state.scene = scene;
                self.state.selected = 0;
                self.state.volumes_changed = true;
                self.state.touch();
                self.remember(p);
            }
            Err(e) => {
                self.state.error = Some(e.to_string());
                let _ = self.recent.forget(p);
            }
        }
    }

    fn handle_actions(&mut self, act: PanelActions) {
        if act.open_files
            && let Some(files) = rfd::FileDialog::new()
                .add_filter("Volumes", &["nii", "gz", "nrrd", "nhdr", "raw", "json"])
                .pick_files()
        {
            self.loader.push(files);
        }
        if act.open_folder
            && let Some(dir) = rfd::FileDialog::new().pick_folder()
        {
            self.loader.push([dir]);
        }
        if act.load_scene
            && let Some(p) = rfd::FileDialog::new()
                .add_filter("Scene", &["json"])
                .pick_file()
        {
            self.open_scene(&p);
        }
        if act.save_scene
            && let Some(p) = rfd::FileDialog::new()
                .add_filter("Scene", &["json"])
                .save_file()
        {
            // A name the loaders would take for a raw sidecar could not be opened again.
            let saved = match is_scene_file(&p) {
                true => save_scene_with_volumes(&self.state.scene, &p).map_err(|e| e.to_string()),
                false => Err(format!(
                    "{}: a scene file's name ends in .json (and not .raw.json)",
                    p.display()
                )),
            };
            if let Err(e) = saved {
                self.state.error = Some(e);
            }
        }
        if act.screenshot
            && let Some(p) = rfd::FileDialog::new()
                .add_filter("PNG", &["png"])
                .save_file()
        {
            self.pending_shot_path = Some(p);
        }
        if act.reset_camera {
            self.state.scene.frame_all();
            self.state.touch();
        }
    }

    fn ensure_target(&mut self, w: u32, h: u32) {
        if self.target.as_ref().is_some_and(|t| t.size == [w, h]) {
            return;
        }
        let texture = self.rs.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewer frame"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let mut r = self.rs.renderer.write();
        let id = match &self.target {
            Some(t) => {
                r.update_egui_texture_from_wgpu_texture(
                    &self.rs.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    t.id,
                );
                t.id
            }
            None => r.register_native_texture(&self.rs.device, &view, wgpu::FilterMode::Linear),
        };
        drop(r);
        self.target = Some(Target {
            view,
            id,
            size: [w, h],
        });
        self.state.touch();
    }

    /// Renders when something changed: coarser while the user drags, full when still.
    fn render(&mut self, w: u32, h: u32) {
        if !self.state.dirty && !self.refining() {
            return;
        }
        if let Some(why) = self.device_lost.lock().unwrap().clone() {
            self.state.error = Some(format!(
                "the GPU device was lost ({why}); the scene is kept: save it and restart lumivol"
            ));
            self.state.dirty = false;
            return;
        }
        if self.state.dirty && !self.upload() {
            return;
        }
        let Some(t) = &self.target else { return };
        let mut enc = self.rs.device.create_command_encoder(&Default::default());
        let frame = RenderTarget {
            view: &t.view,
            format: FORMAT,
            width: w,
            height: h,
        };
        let method = self.state.method;
        // Accumulating: the still view's paths or refining frames.
        let still = match self.interacting {
            true => StillMode::Frame,
            false => self.state.still,
        };
        let accumulating = still != StillMode::Frame;
        let result = match (&self.timer, still) {
            (_, StillMode::Path) => self.renderer.accumulate_path(&mut enc, &frame, 1, 0),
            (_, StillMode::Refine) => self.renderer.refine(&mut enc, &frame, method),
            (Some(timer), StillMode::Frame) => self
                .renderer
                .render_timed(&mut enc, &frame, method, timer)
                .map(|()| 0),
            (None, StillMode::Frame) => self.renderer.render(&mut enc, &frame, method).map(|()| 0),
        };
        match result {
            Ok(n) => self.state.still_samples = n,
            Err(e) => {
                self.state.error = Some(e.to_string());
                // A refused frame would be refused again on every repaint.
                self.state.still = StillMode::Frame;
            }
        }
        self.rs.queue.submit([enc.finish()]);
        if accumulating {
            self.still_noise();
        } else if let Some(timer) = &self.timer
            && let Ok(ms) = timer.read_ms(&self.rs.device)
        {
            self.state.frame_ms = Some((ms, w, h));
        }
        // A driver's loop limit (llvmpipe) can cut rays short; say so rather than show
        // a silently wrong frame.
        match self.renderer.last_frame_cut_rays() {
            Ok(0) => {}
            Ok(rays) => {
                self.state.error = Some(format!(
                    "{rays} rays of this frame were cut short by the driver's loop limit: \
                     the image is incomplete; use a longer step or shadow step"
                ));
                // Cut paths bias the estimate: stop adding them.
                if accumulating {
                    self.state.still = StillMode::Frame;
                }
            }
            Err(e) => self.state.error = Some(e.to_string()),
        }
        self.state.dirty = false;
        self.frames += 1;
    }

    /// Whether the still view accumulates and has not reached its limit yet.
    fn refining(&self) -> bool {
        !self.interacting && self.state.still_samples < self.state.still.limit()
    }

    /// The still view's samples per pixel if it accumulates in `mode`, else 0.
    fn samples_in(&self, mode: StillMode) -> u32 {
        match self.state.still == mode {
            true => self.state.still_samples,
            false => 0,
        }
    }

    /// Sets the scene on the renderer (which restarts any path tracing); on a refusal
    /// shows the error, goes back to the last scene that worked and returns false.
    fn upload(&mut self) -> bool {
        let mut scene = self.state.render_scene();
        if self.interacting {
            scene.settings.step_mm *= 2.0;
            scene.settings.shadow_step_mm *= 2.0;
        }
        self.state.still_samples = 0;
        self.state.still_noise = None;
        let t = std::time::Instant::now();
        let set = self.renderer.set_scene(&scene);
        if let Some(o) = &mut self.orbit {
            o.uploaded(
                t.elapsed().as_secs_f64() * 1e3,
                self.renderer.tables_built(),
            );
        }
        if let Err(e) = set {
            self.state.error = Some(e.to_string());
            if let Some(good) = self.last_good.clone() {
                self.state.scene = good;
                self.state.selected = self
                    .state
                    .selected
                    .min(self.state.scene.volumes.len().saturating_sub(1));
            }
            self.state.dirty = false;
            return false;
        }
        self.last_good = Some(self.state.scene.clone());
        self.state.volumes_changed = false;
        true
    }

    /// Reads the still view's accumulation back for its noise every few samples per
    /// pixel.
    fn still_noise(&mut self) {
        if !self.state.still_samples.is_multiple_of(NOISE_EVERY) {
            return;
        }
        match self.renderer.read_path() {
            Ok(p) => self.state.still_noise = p.map(|p| p.relative_noise()),
            Err(e) => self.state.error = Some(e.to_string()),
        }
    }

    fn viewport_input(&mut self, ui: &egui::Ui, resp: &egui::Response) {
        let cam = &mut self.state.scene.camera;
        let (mods, scroll) = ui.input(|i| (i.modifiers, i.smooth_scroll_delta.y));
        let d = resp.drag_delta();
        let mut changed = false;
        if resp.dragged_by(egui::PointerButton::Primary) && mods.ctrl {
            if let Some(p) = resp.interact_pointer_pos() {
                let r = resp.rect;
                let (u, v) = (
                    (p.x - r.center().x) / (0.5 * r.width()),
                    (r.center().y - p.y) / (0.5 * r.height()),
                );
                let f = cam.frame();
                self.state.scene.light.direction =
                    light_from_disc(u, v, false, f.right, f.up, -f.forward).to_array();
                self.state.headlight = false;
                changed = true;
            }
        } else if resp.dragged_by(egui::PointerButton::Secondary) || (resp.dragged() && mods.shift)
        {
            let f = cam.frame();
            let dist = Vec3::from(cam.position).distance(Vec3::from(cam.target));
            let k = dist * 2.0 * f.tan_half_fov / resp.rect.height().max(1.0);
            let shift = (-d.x * f.right + d.y * f.up) * k;
            cam.position = (Vec3::from(cam.position) + shift).to_array();
            cam.target = (Vec3::from(cam.target) + shift).to_array();
            changed = true;
        } else if resp.dragged() {
            cam.orbit(-d.x * 0.01, -d.y * 0.01);
            changed = true;
        }
        if resp.hovered() && scroll != 0.0 {
            let t = Vec3::from(cam.target);
            let off = (Vec3::from(cam.position) - t) * (-scroll * 0.002).exp();
            cam.position = (t + off).to_array();
            changed = true;
        }
        if resp.double_clicked() {
            self.state.scene.frame_all();
            changed = true;
        }
        if changed {
            self.state.touch();
        }
    }

    /// `--orbit`: ends the frame's measurement; prints the report and closes once done.
    fn orbit_frame(&mut self, ui: &egui::Ui) {
        let Some(o) = &mut self.orbit else { return };
        o.updated(self.state.frame_ms);
        if o.done() {
            let size = self.target.as_ref().map(|t| t.size);
            println!("{}", o.report(self.state.method.name(), size));
            self.orbit = None;
            ui.send_viewport_cmd(egui::ViewportCommand::Close);
        } else {
            ui.ctx().request_repaint();
        }
    }

    fn screenshots(&mut self, ui: &egui::Ui) {
        let due = self
            .plan
            .as_ref()
            .is_some_and(|p| self.frames >= p.after_frames);
        if self.plan.is_some() && !due && !self.refining() {
            // The smoke test asks for N rendered frames: render every frame until then
            // (an accumulating view renders every frame by itself, and a touch would restart it).
            self.state.touch();
        }
        if (due || self.pending_shot_path.is_some()) && !self.shot_requested {
            let slot = self.shot.clone();
            ui.ctx()
                .request_screenshot(move |img| *slot.lock().unwrap() = Some(img));
            self.shot_requested = true;
        }
        let taken = self.shot.lock().unwrap().take();
        if let Some(img) = taken {
            self.shot_requested = false;
            let path = self
                .pending_shot_path
                .take()
                .or_else(|| self.plan.as_ref().map(|p| p.path.clone()));
            if let Some(path) = path {
                match save_color_image(&img, &path) {
                    Ok(()) => {
                        // The scene beside it, when its volumes come from files (a
                        // built-in demo has none to name).
                        let json = path.with_extension("json");
                        let scene = save_scene(&self.state.scene, &json)
                            .ok()
                            .map(|()| json.display().to_string());
                        println!(
                            "{}",
                            serde_json::json!({
                                "screenshot": path.display().to_string(),
                                "scene": scene,
                                "method": self.state.method.name(),
                                "frame_ms": self.state.frame_ms.map(|f| f.0),
                                "render_size": self.state.frame_ms.map(|f| [f.1, f.2]),
                                "path_spp": self.samples_in(StillMode::Path),
                                "refine_frames": self.samples_in(StillMode::Refine),
                                "window": [img.size[0], img.size[1]],
                            })
                        )
                    }
                    Err(e) => self.state.error = Some(format!("{}: {e}", path.display())),
                }
                if self.plan.as_ref().is_some_and(|p| p.path == path) {
                    ui.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
        if self.plan.is_some() || self.shot_requested {
            ui.ctx().request_repaint();
        }
    }
}

fn save_color_image(img: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = img.size;
    let rgb: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|c| [c.r(), c.g(), c.b()])
        .collect();
    image::save_buffer(path, &rgb, w as u32, h as u32, image::ColorType::Rgb8)
        .map_err(|e| e.to_string())
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if let Some(o) = &mut self.orbit {
            o.begin(&mut self.state);
        }
        let dropped: Vec<PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if !dropped.is_empty() {
            self.load_files(dropped);
        }
        let sel = self.state.selected;
        let key = self
            .state
            .scene
            .volumes
            .get(sel)
            .map(|v| (Arc::as_ptr(&v.data) as usize, v.window));
        let hist = match (&self.hist, key) {
            (Some((p, w, h)), Some((kp, kw))) if *p == kp && *w == kw => h.clone(),
            (_, Some((kp, kw))) => {
                let h = histogram(&self.state.scene.volumes[sel], 64);
                self.hist = Some((kp, kw, h.clone()));
                h
            }
            _ => Vec::new(),
        };
        self.finish_loads();
        let (mut act, recent) = egui::Panel::left("controls")
            .default_size(340.0)
            .show(ui, |ui| {
                let recent = recent_menu(ui, &self.recent);
                (controls(ui, &mut self.state, &hist, &mut self.mem), recent)
            })
            .inner;
        if let Some(f) = recent {
            self.load_files(vec![f]);
        }
        if !ui.ctx().egui_wants_keyboard_input() {
            for s in ui.input(shortcuts::pressed) {
                match s {
                    Shortcut::Method(m) => self.state.set_method(m),
                    Shortcut::ResetCamera => act.reset_camera = true,
                    Shortcut::Screenshot => {
                        self.pending_shot_path = Some(next_screenshot_path(Path::new(".")))
                    }
                }
            }
        }
        self.handle_actions(act);
        egui::CentralPanel::default()
            .frame(egui::Frame::new().fill(Color32::BLACK))
            .show(ui, |ui| {
                if self.loader.busy() {
                    self.loader.show(ui);
                    ui.ctx().request_repaint();
                }
                if let Some(e) = self.state.error.clone() {
                    ui.horizontal(|ui| {
                        ui.colored_label(Color32::from_rgb(255, 110, 90), e);
                        if ui.button("dismiss").clicked() {
                            self.state.error = None;
                        }
                    });
                }
                let avail = ui.available_size();
                let ppp = ui.pixels_per_point();
                let was = self.interacting;
                self.interacting = ui.ctx().dragged_id().is_some() || self.orbit.is_some();
                if was && !self.interacting {
                    self.state.touch();
                }
                let scale = self.state.render_scale * if self.interacting { 0.5 } else { 1.0 };
                let w = ((avail.x * ppp * scale) as u32).max(8);
                let h = ((avail.y * ppp * scale) as u32).max(8);
                self.ensure_target(w, h);
                if self.state.scene.volumes.iter().any(|v| v.visible) {
                    self.render(w, h);
                    if self.refining() {
                        ui.ctx().request_repaint();
                    }
                }
                if let Some(t) = &self.target {
                    let img = egui::Image::from_texture(egui::load::SizedTexture::new(t.id, avail))
                        .sense(egui::Sense::click_and_drag());
                    let resp = ui.add(img);
                    draw_outlines(ui.painter(), resp.rect, &self.state);
                    self.viewport_input(ui, &resp);
                }
            });
        self.screenshots(ui);
        self.orbit_frame(ui);
    }
}
