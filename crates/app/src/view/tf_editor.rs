//! The transfer-function editor: a histogram of the volume behind its opacity curve,
//! with draggable control points. Click empty space to add a point, drag to move it,
//! right-click to delete it; the selected point's colour and β are edited below.

use eframe::egui::{self, Color32, Pos2, Rect, Sense, Stroke, pos2, vec2};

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

/// Draws and edits volume `vol`'s transfer function.
pub fn tf_editor(
    ui: &mut egui::Ui,
    state: &mut ViewerState,
    vol: usize,
    hist: &[f32],
    mem: &mut EditorMemory,
) {
    let size = vec2(ui.available_width(), 140.0);
    let (resp, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let resp = resp.on_hover_text("click: add point · drag: move · right-click: delete");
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
    for w in pts.windows(2) {
        painter.line_segment(
            [
                to_screen(w[0].s, w[0].opacity),
                to_screen(w[1].s, w[1].opacity),
            ],
            Stroke::new(2.0, Color32::WHITE),
        );
    }
    let nearest = |p: Pos2| {
        pts.iter()
            .enumerate()
            .map(|(i, q)| (i, to_screen(q.s, q.opacity).distance(p)))
            .filter(|(_, d)| *d < 10.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    for (i, p) in pts.iter().enumerate() {
        let c = Color32::from_rgb(
            (p.color[0] * 255.0) as u8,
            (p.color[1] * 255.0) as u8,
            (p.color[2] * 255.0) as u8,
        );
        painter.circle_filled(to_screen(p.s, p.opacity), 5.0, c);
        let ring = if mem.selected_point == Some(i) {
            Color32::YELLOW
        } else {
            Color32::BLACK
        };
        painter.circle_stroke(to_screen(p.s, p.opacity), 5.0, Stroke::new(1.5, ring));
    }
    if let Some(pos) = resp.interact_pointer_pos() {
        let (s, o) = from_screen(pos);
        if resp.drag_started() {
            mem.selected_point = nearest(pos);
        }
        if resp.dragged() {
            if let Some(i) = mem.selected_point {
                state.move_point(vol, i, s, o);
            }
        } else if resp.clicked() {
            mem.selected_point = match nearest(pos) {
                Some(i) => Some(i),
                None => state.add_point(vol, s, o),
            };
        } else if resp.secondary_clicked()
            && let Some(i) = nearest(pos)
        {
            state.delete_point(vol, i);
            mem.selected_point = None;
        }
    }
    point_look(ui, state, vol, mem);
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
