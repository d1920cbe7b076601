//! The control panel: method and quality, light, clip planes, and the volume list with
//! each volume's window, preset, density, clipping and transfer function.

use eframe::egui;
use glam::Vec3;
use lumivol_core::Method;
use lumivol_core::display::ToneMap;
use lumivol_core::scene::AutoKind;

use super::clip_panel::{clip_planes, crop_box};
use super::state::{StillMode, ViewerState, presets};
use super::tf_editor::{EditorMemory, tf_editor};

/// What the panel asks the app to do that needs more than the state (files, GPU).
#[derive(Default)]
pub struct PanelActions {
    pub open_files: bool,
    pub open_folder: bool,
    pub save_scene: bool,
    pub load_scene: bool,
    pub screenshot: bool,
    pub reset_camera: bool,
}

/// The whole control panel.
pub fn controls(
    ui: &mut egui::Ui,
    state: &mut ViewerState,
    hist: &[f32],
    mem: &mut EditorMemory,
) -> PanelActions {
    let mut act = PanelActions::default();
    egui::ScrollArea::vertical().show(ui, |ui| {
        method_and_quality(ui, state);
        ui.separator();
        light(ui, state);
        ui.separator();
        clip_planes(ui, state);
        ui.separator();
        ui.horizontal_wrapped(|ui| {
            act.open_files = ui.button("Add volumes…").clicked();
            act.open_folder = ui
                .button("Add DICOM folder…")
                .on_hover_text("a folder holding one DICOM series")
                .clicked();
            act.load_scene = ui.button("Open scene…").clicked();
            act.save_scene = ui.button("Save scene…").clicked();
            act.screenshot = ui.button("Screenshot…").clicked();
            act.reset_camera = ui.button("Reset camera").clicked();
        });
        ui.separator();
        volumes(ui, state);
        if state.selected < state.scene.volumes.len() {
            ui.separator();
            let i = state.selected;
            ui.label(format!(
                "Transfer function: {}",
                state.scene.volumes[i].name
            ));
            tf_editor(ui, state, i, hist, mem);
        }
    });
    act
}

/// What the still view does: one frame, the method refined with new jitter, or the
/// path tracer; and how far its accumulation has come.
fn still_mode(ui: &mut egui::Ui, state: &mut ViewerState) {
    let options = [
        (
            StillMode::Frame,
            "One frame",
            "The method above, one frame, as while you drag.",
        ),
        (
            StillMode::Refine,
            "Refine when still",
            "Averages frames of the method above with new jitter while the view is still: its wood-grain noise goes, its bias stays.",
        ),
        (
            StillMode::Path,
            "Path trace when still (ground truth)",
            "The view converges to the path tracer's image while it is still; the method above shows while you drag.",
        ),
    ];
    ui.horizontal_wrapped(|ui| {
        for (mode, label, hint) in options {
            let r = ui.radio_value(&mut state.still, mode, label);
            if r.on_hover_text(hint).changed() {
                state.touch();
            }
        }
    });
    let what = match state.still {
        StillMode::Frame => return,
        StillMode::Refine => format!("refine: {} frames", state.still_samples),
        StillMode::Path => format!("path: {} spp", state.still_samples),
    };
    match state.still_noise {
        Some(n) => ui.label(format!("{what}, noise {:.1} %", 100.0 * n)),
        None => ui.label(what),
    };
}

fn method_and_quality(ui: &mut egui::Ui, state: &mut ViewerState) {
    ui.horizontal(|ui| {
        for &m in Method::ALL {
            if ui.selectable_label(state.method == m, m.label()).clicked() {
                state.set_method(m);
            }
        }
    });
    still_mode(ui, state);
    let st = &mut state.scene.settings;
    let mut changed = false;
    changed |= ui
        .add(
            egui::Slider::new(&mut st.step_mm, 0.1..=4.0)
                .logarithmic(true)
                .text("step mm"),
        )
        .changed();
    changed |= ui
        .add(
            egui::Slider::new(&mut st.shadow_step_mm, 0.25..=8.0)
                .logarithmic(true)
                .text("shadow step mm"),
        )
        .changed();
    // Only the methods that take scatter samples offer the slider.
    let samples = egui::Slider::new(&mut st.max_scatter_samples, 0..=15).text("scatter samples");
    changed |= ui
        .add_enabled(state.method.uses_scatter_samples(), samples)
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut st.hg_g, -0.99..=0.99).text("HG g"))
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut state.render_scale, 0.125..=1.0).text("resolution"))
        .changed();
    if changed {
        state.touch();
    }
    match state.frame_ms {
        Some((ms, w, h)) => ui.label(format!("GPU frame {ms:.1} ms at {w}×{h}")),
        None => ui.label("GPU frame: –"),
    };
}

fn light(ui: &mut egui::Ui, state: &mut ViewerState) {
    ui.label("Light (drag the sphere; Ctrl+drag in the view)");
    let frame = state.scene.camera.frame();
    let (resp, painter) =
        ui.allocate_painter(egui::vec2(90.0, 90.0), egui::Sense::click_and_drag());
    let c = resp.rect.center();
    let rad = 40.0;
    painter.circle_filled(c, rad, egui::Color32::from_gray(45));
    let l = state.scene.light.dir();
    let (u, v, w) = (l.dot(frame.right), l.dot(frame.up), l.dot(-frame.forward));
    let dot = c + egui::vec2(u, -v) * rad;
    painter.circle_filled(
        dot,
        5.0,
        if w >= 0.0 {
            egui::Color32::YELLOW
        } else {
            egui::Color32::DARK_GRAY
        },
    );
    if let Some(p) = resp.interact_pointer_pos()
        && (resp.dragged() || resp.clicked())
    {
        let d = (p - c) / rad;
        let dir = light_from_disc(d.x, -d.y, w < 0.0, frame.right, frame.up, -frame.forward);
        state.scene.light.direction = dir.to_array();
        state.headlight = false;
        state.touch();
    }
    if ui
        .checkbox(&mut state.headlight, "headlight")
        .on_hover_text("the light sits at the camera and follows it (VTK's default)")
        .changed()
    {
        state.touch();
    }
    let mut e = state.scene.light.irradiance[0];
    let mut a = state.scene.light.ambient[0];
    if ui
        .add(egui::Slider::new(&mut e, 0.0..=10.0).text("irradiance"))
        .changed()
    {
        state.scene.light.irradiance = [e; 3];
        state.touch();
    }
    if ui
        .add(egui::Slider::new(&mut a, 0.0..=1.0).text("ambient"))
        .changed()
    {
        state.scene.light.ambient = [a; 3];
        state.touch();
    }
    display(ui, state);
}

/// Exposure and tone map of the view (and of PNG screenshots of it).
fn display(ui: &mut egui::Ui, state: &mut ViewerState) {
    let d = &mut state.scene.display;
    let mut changed = ui
        .add(egui::Slider::new(&mut d.exposure, -4.0..=4.0).text("exposure (stops)"))
        .changed();
    let mut filmic = d.tone_map == ToneMap::Filmic;
    if ui
        .checkbox(&mut filmic, "filmic tone map")
        .on_hover_text("ACES fit; off: clamp to white")
        .changed()
    {
        d.tone_map = if filmic {
            ToneMap::Filmic
        } else {
            ToneMap::Clamp
        };
        changed = true;
    }
    if changed {
        state.touch();
    }
}

/// The direction towards the light for a point `(u, v)` on the gizmo's unit disc:
/// the hemisphere towards the viewer (or away, `behind`), in the camera's frame.
pub fn light_from_disc(u: f32, v: f32, behind: bool, right: Vec3, up: Vec3, to_eye: Vec3) -> Vec3 {
    let len = (u * u + v * v).sqrt();
    let (u, v) = if len > 0.999 {
        (u / len * 0.999, v / len * 0.999)
    } else {
        (u, v)
    };
    let w = (1.0 - u * u - v * v).max(0.0).sqrt();
    (u * right + v * up + if behind { -w } else { w } * to_eye).normalize()
}

fn volumes(ui: &mut egui::Ui, state: &mut ViewerState) {
    ui.label("Volumes");
    let mut action: Option<(usize, &str)> = None;
    for i in 0..state.scene.volumes.len() {
        let v = &state.scene.volumes[i];
        let (lo, hi) = v.data.world_bounds();
        let header = format!("{} {:?} {}", v.name, v.data.dims, v.data.source_type);
        ui.horizontal(|ui| {
            let mut vis = v.visible;
            if ui.checkbox(&mut vis, "").on_hover_text("show").changed() {
                action = Some((i, if vis { "show" } else { "hide" }));
            }
            if ui.selectable_label(state.selected == i, header).clicked() {
                state.selected = i;
            }
            if ui.small_button("up").on_hover_text("move up").clicked() {
                action = Some((i, "up"));
            }
            if ui.small_button("remove").on_hover_text("remove").clicked() {
                action = Some((i, "remove"));
            }
        });
        ui.weak(format!(
            "bounds mm [{:.0} {:.0} {:.0}] – [{:.0} {:.0} {:.0}]",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        ));
        if state.selected == i {
            volume_details(ui, state, i);
        }
    }
    match action {
        Some((i, "show")) => state.set_visible(i, true),
        Some((i, "hide")) => state.set_visible(i, false),
        Some((i, "up")) => state.move_up(i),
        Some((i, "remove")) => state.remove_volume(i),
        _ => {}
    }
}

fn volume_details(ui: &mut egui::Ui, state: &mut ViewerState, i: usize) {
    let [min, max] = state.value_range(i);
    let span = (max - min).max(1e-6);
    let v = &mut state.scene.volumes[i];
    let mut changed = false;
    let [mut lo, mut hi] = v.window;
    changed |= ui
        .add(egui::Slider::new(&mut lo, min - 0.5 * span..=max).text("window lo"))
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut hi, min..=max + 0.5 * span).text("window hi"))
        .changed();
    if hi <= lo {
        hi = lo + span * 1e-3;
    }
    v.window = [lo, hi];
    changed |= ui
        .add(
            egui::Slider::new(&mut v.density_scale, 0.01..=10.0)
                .logarithmic(true)
                .text("density"),
        )
        .changed();
    let kind = AutoKind::of([min, max]);
    let mut preset = None;
    egui::ComboBox::from_label("preset")
        .selected_text("choose…")
        .show_ui(ui, |ui| {
            ui.weak(format!("for {} (sets its window)", kind.label()));
            for p in kind.presets() {
                if ui.selectable_label(false, *p).clicked() {
                    preset = Some((*p, true));
                }
            }
            ui.separator();
            ui.weak("others (keep the window)");
            for p in presets().iter().filter(|p| !kind.presets().contains(p)) {
                if ui.selectable_label(false, *p).clicked() {
                    preset = Some((*p, false));
                }
            }
        });
    match preset {
        Some((p, true)) => state.set_modality_preset(i, p),
        Some((p, false)) => state.set_preset(i, p),
        None => {}
    }
    if ui
        .button("auto window")
        .on_hover_text("the 0.5th to 99.5th percentile of the values")
        .clicked()
    {
        state.auto_window(i);
    }
    let mut clipped = state.scene.volumes[i].clipped;
    if ui
        .checkbox(&mut clipped, "clipped")
        .on_hover_text("the clip planes cut this volume")
        .changed()
    {
        state.set_clipped(i, clipped);
    }
    crop_box(ui, state, i);
    if changed {
        state.touch();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use lumivol_core::demo::demo_scene;

    struct Ui {
        state: ViewerState,
        mem: EditorMemory,
    }

    fn harness() -> Harness<'static, Ui> {
        let state = ViewerState::new(demo_scene("pair").unwrap());
        Harness::builder()
            .with_size(egui::vec2(420.0, 1400.0))
            .with_max_steps(8)
            .build_ui_state(
                |ui, s: &mut Ui| {
                    controls(ui, &mut s.state, &[0.5; 16], &mut s.mem);
                },
                Ui {
                    state,
                    mem: EditorMemory::default(),
                },
            )
    }

    #[test]
    fn method_buttons_switch_the_method() {
        let mut h = harness();
        h.run();
        h.get_by_label("Phong").click();
        h.run();
        assert_eq!(h.state().state.method, Method::Phong);
        h.get_by_label("L1 shadows").click();
        h.run();
        assert_eq!(h.state().state.method, Method::L1);
        assert!(h.state().state.dirty);
    }

    #[test]
    fn the_still_modes_turn_path_tracing_and_refinement_on_and_show_their_count() {
        let mut h = harness();
        h.run();
        h.state_mut().state.dirty = false;
        h.get_by_label("Path trace when still (ground truth)")
            .click();
        h.run();
        assert_eq!(h.state().state.still, StillMode::Path);
        assert!(h.state().state.dirty);
        h.state_mut().state.still_samples = 48;
        h.state_mut().state.still_noise = Some(0.031);
        h.run();
        h.get_by_label("path: 48 spp, noise 3.1 %");
        h.state_mut().state.dirty = false;
        h.get_by_label("Refine when still").click();
        h.run();
        assert_eq!(h.state().state.still, StillMode::Refine);
        assert!(h.state().state.dirty);
        h.state_mut().state.still_samples = 12;
        h.state_mut().state.still_noise = None;
        h.run();
        h.get_by_label("refine: 12 frames");
        h.get_by_label("One frame").click();
        h.run();
        assert_eq!(h.state().state.still, StillMode::Frame);
        assert!(h.query_by_label_contains("refine:").is_none());
    }

    /// Clicks the curve whose hint contains `hint` at `s` and value `v` (both 0..1).
    fn click_curve(h: &mut Harness<'static, Ui>, hint: &str, s: f32, v: f32) {
        let r = h.get_by_label_contains(hint).rect();
        let p = egui::pos2(r.left() + s * r.width(), r.bottom() - v * r.height());
        h.hover_at(p);
        h.drag_at(p);
        h.drop_at(p);
        h.run();
    }

    #[test]
    fn clicking_the_editor_adds_and_right_click_deletes_a_point() {
        let mut h = harness();
        h.run();
        let n = h.state().state.scene.volumes[0]
            .transfer_function
            .points
            .len();
        // An empty spot: s = 0.25, opacity 0.8.
        click_curve(&mut h, "opacity · click", 0.25, 0.8);
        let tf = &h.state().state.scene.volumes[0].transfer_function;
        assert_eq!(tf.points.len(), n + 1, "a point was added");
        tf.validate().unwrap();
        // On the β curve: a point at s = 0.75 with β 0.9, its opacity as interpolated.
        let before = tf.clone();
        click_curve(&mut h, "β (scatter fraction)", 0.75, 0.9);
        let tf = &h.state().state.scene.volumes[0].transfer_function;
        assert_eq!(tf.points.len(), n + 2, "a β point was added");
        let q = tf
            .points
            .iter()
            .find(|q| (q.s - 0.75).abs() < 0.02)
            .unwrap();
        assert!((q.scatter - 0.9).abs() < 0.03, "β {}", q.scatter);
        assert!((q.opacity - before.eval(q.s).opacity).abs() < 1e-4);
        tf.validate().unwrap();
    }

    #[test]
    fn the_clip_buttons_add_flip_and_remove_planes() {
        let mut h = harness();
        h.run();
        h.get_by_label("Add clip plane").click();
        h.run();
        assert_eq!(h.state().state.scene.clip_planes.len(), 1);
        let n = h.state().state.scene.clip_planes[0].normal;
        h.get_by_label("flip").click();
        h.run();
        let flipped = h.state().state.scene.clip_planes[0].normal;
        assert!(n.iter().zip(flipped).all(|(a, b)| (a + b).abs() < 1e-6));
        h.get_by_label("clipped").click();
        h.run();
        assert!(!h.state().state.scene.volumes[0].clipped);
        h.get_by_label("crop").click();
        h.run();
        let dims = h.state().state.scene.volumes[0].data.dims;
        assert_eq!(
            h.state().state.scene.volumes[0].crop,
            Some(lumivol_core::clip::CropBox::whole(dims))
        );
        assert!(
            h.query_all_by_label("k from").next().is_some(),
            "the crop sliders show"
        );
        h.get_by_label("filmic tone map").click();
        h.run();
        assert_eq!(h.state().state.scene.display.tone_map, ToneMap::Clamp);
        h.get_by_label("headlight").click();
        h.run();
        assert!(h.state().state.headlight);
        h.get_by_label("auto window").click();
        h.run();
        h.get_by_label("remove plane").click();
        h.run();
        assert!(h.state().state.scene.clip_planes.is_empty());
        assert!(h.state().state.dirty);
    }

    #[test]
    fn light_from_disc_points_where_dragged() {
        let d = light_from_disc(0.0, 0.0, false, Vec3::X, Vec3::Y, Vec3::Z);
        assert!((d - Vec3::Z).length() < 1e-6);
        let d = light_from_disc(1.0, 0.0, false, Vec3::X, Vec3::Y, Vec3::Z);
        assert!(d.x > 0.99 && (d.length() - 1.0).abs() < 1e-5);
        assert!(light_from_disc(0.3, 0.2, true, Vec3::X, Vec3::Y, Vec3::Z).z < 0.0);
    }
}
