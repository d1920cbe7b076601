//! The transfer-function editor: a histogram of the volume behind its opacity curve, the
//! TF's colour ramp, β as a curve of its own, and a colour swatch per control point.
//! In either curve, click empty space to add a point, drag to move it, right-click to
//! delete it; the selected point's colour and β are also edited below.

use eframe::egui::{self, Color32, Pos2, Rect, Sense, Stroke, pos2, vec2};

use lumivol_core::transfer::ControlPoint;

use super::state::ViewerState;

/// Per-widget memory: which point is selected/dragged.
#[derive(Clone, Copy, Default)]
pub struct EditorMemory {
    pub selected_point: Option<usize>,
}

/// A histogram of `bins` counts over the window, log-scaled to [0, 1].
pub fn histogram(vol: &lumivol_core::SceneVolume, bins: usize) -> Vec<f32> {
    let d = &vol.data;
    let [lo, hi] = vol.window;
    let mut h = vec![0u64; bins];
    let step = (d.voxels.len() / 2_000_000).max(1);
    for i in (0..d.voxels.len()).step_by(step) {
        let v = d.voxels.get(i) * d.value_scale + d.value_offset;
        let s = (v - lo) / (hi - lo);
        if (0.0..=1.0).contains(&s) {
            h[((s * (bins - 1) as f32) as usize).min(bins - 1)] += 1;
        }
    }
    let max = h.iter().copied().max().unwrap_or(1).max(1) as f32;
    h.iter()
        .map(|&c| (1.0 + c as f32).ln() / (1.0 + max).ln())
        .collect()
}

/// Which of a control point's values a curve shows and edits.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Curve {
    /// Opacity per reference length (the extinction), over the histogram.
    Opacity,
    /// β, the scatter fraction: how much of the light a sample scatters rather than
    /// reflects at a surface.
    Beta,
}

impl Curve {
    fn value(self, p: &ControlPoint) -> f32 {
        match self {
            Curve::Opacity => p.opacity,
            Curve::Beta => p.scatter,
        }
    }

    fn hint(self) -> &'static str {
        match self {
            Curve::Opacity => "opacity · click: add point · drag: move · right-click: delete",
            Curve::Beta => {
                "β (scatter fraction) · click: add point · drag: move · right-click: delete"
            }
        }
    }
}

/// Draws and edits volume `vol`'s transfer function: the opacity curve over the
/// histogram, the TF's colour ramp, β as its own curve, and a colour swatch per point.
pub fn tf_editor(
    ui: &mut egui::Ui,
    state: &mut ViewerState,
    vol: usize,
    hist: &[f32],
    mem: &mut EditorMemory,
) {
    curve_editor(ui, state, vol, Curve::Opacity, hist, mem);
    colour_ramp(ui, state, vol);
    curve_editor(ui, state, vol, Curve::Beta, &[], mem);
    swatches(ui, state, vol, mem);
    point_look(ui, state, vol, mem);
}

/// One curve of volume `vol`'s TF through its control points, editable.
fn curve_editor(
    ui: &mut egui::Ui,
    state: &mut ViewerState,
    vol: usize,
    curve: Curve,
    hist: &[f32],
    mem: &mut EditorMemory,
) {
    let height = if curve == Curve::Opacity { 140.0 } else { 70.0 };
    let size = vec2(ui.available_width(), height);
    let (resp, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let resp = resp.on_hover_text(curve.hint());
    let r = resp.rect;
    let to_screen = |s: f32, o: f32| pos2(r.left() + s * r.width(), r.bottom() - o * r.height());
    let from_screen = |p: Pos2| {
        (
            (p.x - r.left()) / r.width(),
            (r.bottom() - p.y) / r.height(),
        )
    };
    painter.rect_filled(r, 2.0, Color32::from_gray(24));
    let n = hist.len().max(1) as f32;
    for (i, h) in hist.iter().enumerate() {
        let x0 = r.left() + i as f32 / n * r.width();
        let bar = Rect::from_min_max(
            pos2(x0, r.bottom() - h * r.height()),
            pos2(x0 + r.width() / n, r.bottom()),
        );
        painter.rect_filled(bar, 0.0, Color32::from_gray(60));
    }
    let Some(v) = state.scene.volumes.get(vol) else {
        return;
    };
    let pts: Vec<_> = v.transfer_function.points.clone();
    let line = match curve {
        Curve::Opacity => Color32::WHITE,
        Curve::Beta => Color32::from_rgb(120, 200, 255),
    };
    for w in pts.windows(2) {
        painter.line_segment(
            [
                to_screen(w[0].s, curve.value(&w[0])),
                to_screen(w[1].s, curve.value(&w[1])),
            ],
            Stroke::new(2.0, line),
        );
    }
    let nearest = |p: Pos2| {
        pts.iter()
            .enumerate()
            .map(|(i, q)| (i, to_screen(q.s, curve.value(q)).distance(p)))
            .filter(|(_, d)| *d < 10.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    for (i, p) in pts.iter().enumerate() {
        let at = to_screen(p.s, curve.value(p));
        painter.circle_filled(at, 5.0, swatch_colour(p.color));
        let ring = if mem.selected_point == Some(i) {
            Color32::YELLOW
        } else {
            Color32::BLACK
        };
        painter.circle_stroke(at, 5.0, Stroke::new(1.5, ring));
    }
    if let Some(pos) = resp.interact_pointer_pos() {
        let (s, o) = from_screen(pos);
        if resp.drag_started() {
            mem.selected_point = nearest(pos);
        }
        if resp.dragged() {
            if let Some(i) = mem.selected_point {
                set_curve_point(state, vol, curve, i, s, o);
            }
        } else if resp.clicked() {
            mem.selected_point = match nearest(pos) {
                Some(i) => Some(i),
                None => add_curve_point(state, vol, curve, s, o),
            };
        } else if resp.secondary_clicked()
            && let Some(i) = nearest(pos)
        {
            state.delete_point(vol, i);
            mem.selected_point = None;
        }
    }
}

/// Moves point `i` to `s` and sets the curve's value there.
fn set_curve_point(
    state: &mut ViewerState,
    vol: usize,
    curve: Curve,
    i: usize,
    s: f32,
    value: f32,
) {
    let Some(p) = state.scene.volumes[vol]
        .transfer_function
        .points
        .get(i)
        .copied()
    else {
        return;
    };
    match curve {
        Curve::Opacity => state.move_point(vol, i, s, value),
        Curve::Beta => {
            state.move_point(vol, i, s, p.opacity);
            state.set_point_look(vol, i, p.color, value);
        }
    }
}

/// Adds a point at `s` whose curve value is `value` (the others interpolated).
fn add_curve_point(
    state: &mut ViewerState,
    vol: usize,
    curve: Curve,
    s: f32,
    value: f32,
) -> Option<usize> {
    match curve {
        Curve::Opacity => state.add_point(vol, s, value),
        Curve::Beta => {
            let opacity = state.scene.volumes[vol]
                .transfer_function
                .eval(s.clamp(0.0, 1.0))
                .opacity;
            let i = state.add_point(vol, s, opacity)?;
            let color = state.scene.volumes[vol].transfer_function.points[i].color;
            state.set_point_look(vol, i, color, value);
            Some(i)
        }
    }
}

/// The TF's colour along `s`, as the renderer interpolates it.
fn colour_ramp(ui: &mut egui::Ui, state: &ViewerState, vol: usize) {
    let (r, painter) = ui.allocate_painter(vec2(ui.available_width(), 12.0), Sense::hover());
    let r = r.rect;
    let tf = &state.scene.volumes[vol].transfer_function;
    const STEPS: usize = 64;
    for k in 0..STEPS {
        let s = (k as f32 + 0.5) / STEPS as f32;
        let x0 = r.left() + k as f32 / STEPS as f32 * r.width();
        let cell = Rect::from_min_max(
            pos2(x0, r.top()),
            pos2(x0 + r.width() / STEPS as f32 + 0.5, r.bottom()),
        );
        painter.rect_filled(cell, 0.0, swatch_colour(tf.eval(s).color));
    }
}

/// A colour button per control point, in order of `s`; picking one selects the point.
fn swatches(ui: &mut egui::Ui, state: &mut ViewerState, vol: usize, mem: &mut EditorMemory) {
    let pts = state.scene.volumes[vol].transfer_function.points.clone();
    ui.horizontal_wrapped(|ui| {
        ui.label("colours");
        for (i, p) in pts.iter().enumerate() {
            let mut c = p.color;
            let resp = ui
                .color_edit_button_rgb(&mut c)
                .on_hover_text(format!("point {i}: s {:.2}", p.s));
            if resp.changed() {
                state.set_point_look(vol, i, c, p.scatter);
            }
            if resp.clicked() || resp.changed() {
                mem.selected_point = Some(i);
            }
        }
    });
}

fn swatch_colour(c: [f32; 3]) -> Color32 {
    let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0) as u8;
    Color32::from_rgb(b(c[0]), b(c[1]), b(c[2]))
}

/// Colour and β of the selected point.
fn point_look(ui: &mut egui::Ui, state: &mut ViewerState, vol: usize, mem: &mut EditorMemory) {
    let Some(i) = mem.selected_point else {
        ui.weak("select a point to edit its colour and β");
        return;
    };
    let Some(p) = state
        .scene
        .volumes
        .get(vol)
        .and_then(|v| v.transfer_function.points.get(i))
        .copied()
    else {
        mem.selected_point = None;
        return;
    };
    let (mut color, mut beta) = (p.color, p.scatter);
    ui.horizontal(|ui| {
        ui.label(format!("point {i}: s {:.2}, α {:.2}", p.s, p.opacity));
        let c = ui.color_edit_button_rgb(&mut color).changed();
        let b = ui
            .add(egui::Slider::new(&mut beta, 0.0..=1.0).text("β"))
            .changed();
        if c || b {
            state.set_point_look(vol, i, color, beta);
        }
    });
}
