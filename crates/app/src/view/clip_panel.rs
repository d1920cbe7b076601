//! Clip planes and crop boxes in the viewer: the panel that adds, flips, moves, aligns
//! and removes planes, each volume's crop sliders, and the outlines of each plane's cut
//! through the scene and of each crop box drawn over the image.

use eframe::egui;
use glam::Vec3;
use lumivol_core::camera::CameraFrame;
use lumivol_core::clip::{ClipPlane, CropBox, MAX_CLIP_PLANES};

use super::state::ViewerState;

impl ViewerState {
    /// The centre of the visible volumes' bounds and half their diagonal (mm).
    fn scene_centre(&self) -> (Vec3, f32) {
        let (lo, hi) = self.scene.world_bounds().unwrap_or((Vec3::ZERO, Vec3::ONE));
        (0.5 * (lo + hi), 0.5 * (hi - lo).length())
    }

    /// Adds a plane through the scene's centre facing away from the camera (it removes
    /// the near half); nothing past [`MAX_CLIP_PLANES`].
    pub fn add_clip_plane(&mut self) {
        if self.scene.clip_planes.len() < MAX_CLIP_PLANES {
            let (c, _) = self.scene_centre();
            let f = self.scene.camera.frame();
            self.scene.clip_planes.push(ClipPlane::new(c, f.forward));
            self.touch();
        }
    }

    /// Removes plane `i`.
    pub fn remove_clip_plane(&mut self, i: usize) {
        if i < self.scene.clip_planes.len() {
            self.scene.clip_planes.remove(i);
            self.touch();
        }
    }

    /// Keeps the other side of plane `i`.
    pub fn flip_clip_plane(&mut self, i: usize) {
        if let Some(p) = self.scene.clip_planes.get_mut(i) {
            *p = p.flipped();
            self.touch();
        }
    }

    /// Turns plane `i` to face away from the camera, through the same point.
    pub fn align_clip_plane_to_view(&mut self, i: usize) {
        let f = self.scene.camera.frame();
        if let Some(p) = self.scene.clip_planes.get_mut(i) {
            *p = ClipPlane::new(Vec3::from(p.point), f.forward);
            self.touch();
        }
    }

    /// The signed distance (mm) of plane `i` from the scene's centre along its normal.
    pub fn clip_offset(&self, i: usize) -> f32 {
        let (c, _) = self.scene_centre();
        let p = &self.scene.clip_planes[i];
        let n = Vec3::from(p.normal).normalize();
        (Vec3::from(p.point) - c).dot(n)
    }

    /// Moves plane `i` along its normal to `offset` mm from the scene's centre.
    pub fn set_clip_offset(&mut self, i: usize, offset: f32) {
        let (c, _) = self.scene_centre();
        if let Some(p) = self.scene.clip_planes.get_mut(i) {
            let n = Vec3::from(p.normal).normalize();
            let on = Vec3::from(p.point) - (Vec3::from(p.point) - c).dot(n) * n;
            p.point = (on + offset * n).to_array();
            self.touch();
        }
    }

    /// Crops volume `i` to `crop` (or uncrops it).
    pub fn set_crop(&mut self, i: usize, crop: Option<CropBox>) {
        if let Some(v) = self.scene.volumes.get_mut(i) {
            v.crop = crop;
            self.touch();
        }
    }

    /// Whether the planes cut volume `i`.
    pub fn set_clipped(&mut self, i: usize, clipped: bool) {
        if let Some(v) = self.scene.volumes.get_mut(i) {
            v.clipped = clipped;
            self.touch();
        }
    }
}

/// The panel section: one row per plane (offset slider = drag along the normal, flip,
/// align to the view, remove) and a button to add one.
pub fn clip_planes(ui: &mut egui::Ui, state: &mut ViewerState) {
    ui.label("Clip planes (each cuts the volumes marked 'clipped')");
    let (_, reach) = state.scene_centre();
    let mut act: Option<(usize, &str)> = None;
    for i in 0..state.scene.clip_planes.len() {
        ui.horizontal(|ui| {
            let mut off = state.clip_offset(i);
            let slider = egui::Slider::new(&mut off, -reach..=reach).text(format!("plane {i} mm"));
            if ui.add(slider).changed() {
                state.set_clip_offset(i, off);
            }
        });
        ui.horizontal(|ui| {
            if ui.small_button("flip").clicked() {
                act = Some((i, "flip"));
            }
            if ui.small_button("align to view").clicked() {
                act = Some((i, "align"));
            }
            if ui.small_button("remove plane").clicked() {
                act = Some((i, "remove"));
            }
        });
    }
    match act {
        Some((i, "flip")) => state.flip_clip_plane(i),
        Some((i, "align")) => state.align_clip_plane_to_view(i),
        Some((i, "remove")) => state.remove_clip_plane(i),
        _ => {}
    }
    let room = state.scene.clip_planes.len() < MAX_CLIP_PLANES;
    if ui
        .add_enabled(room, egui::Button::new("Add clip plane"))
        .on_hover_text("through the scene's centre, removing the half nearer the camera")
        .clicked()
    {
        state.add_clip_plane();
    }
}

/// Volume `i`'s crop: a box on/off and, per axis of its grid, the first and last voxel
/// kept.
pub fn crop_box(ui: &mut egui::Ui, state: &mut ViewerState, i: usize) {
    let dims = state.scene.volumes[i].data.dims;
    let current = state.scene.volumes[i].crop;
    let mut on = current.is_some();
    if ui
        .checkbox(&mut on, "crop")
        .on_hover_text("keep a box of this volume's own voxel grid")
        .changed()
    {
        state.set_crop(i, on.then(|| CropBox::whole(dims)));
    }
    let Some(mut b) = current else {
        return;
    };
    let mut changed = false;
    for (a, axis) in ["i", "j", "k"].iter().enumerate() {
        let top = dims[a] as f32 - 1.0;
        ui.horizontal(|ui| {
            changed |= ui
                .add(egui::Slider::new(&mut b.min[a], 0.0..=top).text(format!("{axis} from")))
                .changed();
        });
        ui.horizontal(|ui| {
            changed |= ui
                .add(egui::Slider::new(&mut b.max[a], 0.0..=top).text(format!("{axis} to")))
                .changed();
        });
        b.max[a] = b.max[a].max(b.min[a]);
    }
    if changed {
        state.set_crop(i, Some(b));
    }
}

/// The 12 edges (world mm) of volume `vol`'s crop box: the kept cells' faces through
/// its affine.
pub fn crop_edges(vol: &lumivol_core::SceneVolume) -> Vec<[Vec3; 2]> {
    let Some(b) = vol.crop else {
        return Vec::new();
    };
    let (lo, hi) = b.index_bounds(vol.data.dims);
    let m = vol.data.world_from_index;
    let corner = |c: usize| {
        let pick = |bit: usize, a: usize| if c & bit == 0 { lo[a] } else { hi[a] };
        m.transform_point3(Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
    };
    let mut edges = Vec::new();
    for c in 0..8 {
        for bit in [1, 2, 4] {
            if c & bit == 0 {
                edges.push([corner(c), corner(c | bit)]);
            }
        }
    }
    edges
}

/// The polygon (world mm, in order round the plane) where plane `p` cuts the box
/// `[lo, hi]`; empty when it misses.
pub fn plane_box_polygon(p: &ClipPlane, lo: Vec3, hi: Vec3) -> Vec<Vec3> {
    let e = p.equation();
    let n = e.truncate();
    let corner = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let mut pts = Vec::new();
    for a in 0..8 {
        for bit in [1, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            let (pa, pb) = (corner(a), corner(b));
            let (da, db) = (n.dot(pa) + e.w, n.dot(pb) + e.w);
            if (da < 0.0) != (db < 0.0) {
                pts.push(pa + (pb - pa) * (da / (da - db)));
            }
        }
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let c = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
    let u = (pts[0] - c).normalize_or_zero();
    let v = n.cross(u);
    pts.sort_by(|a, b| {
        let ang = |q: &Vec3| (*q - c).dot(v).atan2((*q - c).dot(u));
        ang(a).total_cmp(&ang(b))
    });
    pts
}

/// Where world point `x` lands in `rect` for camera `f` (None behind the eye).
pub fn project(f: &CameraFrame, rect: egui::Rect, x: Vec3) -> Option<egui::Pos2> {
    let d = x - f.origin;
    let z = d.dot(f.forward);
    if z <= 1e-3 {
        return None;
    }
    let aspect = rect.width() / rect.height().max(1.0);
    let u = d.dot(f.right) / (z * f.tan_half_fov * aspect);
    let v = d.dot(f.up) / (z * f.tan_half_fov);
    Some(rect.center() + egui::vec2(u * 0.5 * rect.width(), -v * 0.5 * rect.height()))
}

/// Draws each plane's cut through the scene's bounds (blue) and each visible volume's
/// crop box (amber) over the image in `rect`.
pub fn draw_outlines(painter: &egui::Painter, rect: egui::Rect, state: &ViewerState) {
    let Some((lo, hi)) = state.scene.world_bounds() else {
        return;
    };
    let f = state.scene.camera.frame();
    let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(90, 200, 255));
    for p in &state.scene.clip_planes {
        let poly: Option<Vec<_>> = plane_box_polygon(p, lo, hi)
            .into_iter()
            .map(|x| project(&f, rect, x))
            .collect();
        if let Some(mut pts) = poly.filter(|v| !v.is_empty()) {
            pts.push(pts[0]);
            painter.add(egui::Shape::line(pts, stroke));
        }
    }
    let stroke = egui::Stroke::new(1.0, egui::Color32::from_rgb(255, 200, 60));
    for v in state.scene.volumes.iter().filter(|v| v.visible) {
        for [a, b] in crop_edges(v) {
            if let (Some(a), Some(b)) = (project(&f, rect, a), project(&f, rect, b)) {
                painter.line_segment([a, b], stroke);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivol_core::demo::demo_scene;

    #[test]
    fn planes_are_added_moved_flipped_and_removed() {
        let mut s = ViewerState::new(demo_scene("pair").unwrap());
        for _ in 0..MAX_CLIP_PLANES + 2 {
            s.add_clip_plane();
        }
        assert_eq!(s.scene.clip_planes.len(), MAX_CLIP_PLANES);
        s.set_clip_offset(1, 7.5);
        assert!((s.clip_offset(1) - 7.5).abs() < 1e-3);
        let before = s.scene.clip_planes[1];
        s.flip_clip_plane(1);
        assert!((s.clip_offset(1) + 7.5).abs() < 1e-3, "the plane stays put");
        assert_eq!(s.scene.clip_planes[1].flipped().normal, before.normal);
        s.scene.camera.orbit(0.7, 0.2);
        s.align_clip_plane_to_view(2);
        let n = Vec3::from(s.scene.clip_planes[2].normal).normalize();
        assert!(n.dot(s.scene.camera.frame().forward) > 0.9999);
        s.remove_clip_plane(0);
        assert_eq!(s.scene.clip_planes.len(), MAX_CLIP_PLANES - 1);
        s.set_clipped(0, false);
        assert!(!s.scene.volumes[0].clipped && s.dirty);
        s.scene.validate().unwrap();
    }

    #[test]
    fn a_crop_box_outline_lies_on_the_kept_cells_faces() {
        let mut s = ViewerState::new(demo_scene("pair").unwrap());
        assert!(crop_edges(&s.scene.volumes[0]).is_empty());
        let dims = s.scene.volumes[0].data.dims;
        let mut b = CropBox::whole(dims);
        b.min[2] = 4.0;
        s.set_crop(0, Some(b));
        assert!(s.dirty);
        let v = &s.scene.volumes[0];
        let edges = crop_edges(v);
        assert_eq!(edges.len(), 12);
        let index_from_world = v.data.world_from_index.inverse();
        for [a, b] in edges {
            assert!((a - b).length() > 1.0, "edges have length");
            for q in [a, b] {
                let k = index_from_world.transform_point3(q).z;
                let top = dims[2] as f32 - 0.5;
                assert!((k - 3.5).abs() < 1e-3 || (k - top).abs() < 1e-3, "k = {k}");
            }
        }
        s.scene.validate().unwrap();
    }

    #[test]
    fn a_plane_cuts_a_cube_in_a_hexagon_or_a_square() {
        let (lo, hi) = (Vec3::ZERO, Vec3::ONE);
        let diag = ClipPlane::new(Vec3::splat(0.5), Vec3::ONE);
        let hex = plane_box_polygon(&diag, lo, hi);
        assert_eq!(hex.len(), 6);
        for q in &hex {
            assert!(diag.equation().dot(q.extend(1.0)).abs() < 1e-5);
        }
        // In order round the plane: equal edges of a regular hexagon.
        let edges: Vec<f32> = (0..6).map(|i| hex[i].distance(hex[(i + 1) % 6])).collect();
        assert!(
            edges.iter().all(|e| (e - edges[0]).abs() < 1e-4),
            "{edges:?}"
        );
        let square = plane_box_polygon(&ClipPlane::new(Vec3::splat(0.3), Vec3::Z), lo, hi);
        assert_eq!(square.len(), 4);
        assert!(plane_box_polygon(&ClipPlane::new(Vec3::splat(2.0), Vec3::Z), lo, hi).is_empty());
    }

    #[test]
    fn the_target_projects_to_the_centre() {
        let cam = lumivol_core::Camera::looking_at(Vec3::ZERO, Vec3::Y, 100.0, 30.0);
        let f = cam.frame();
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(200.0, 100.0));
        let c = project(&f, rect, Vec3::ZERO).unwrap();
        assert!((c - rect.center()).length() < 1e-3);
        // A point at the top edge of the view.
        let top = Vec3::new(0.0, 0.0, 100.0 * f.tan_half_fov);
        assert!((project(&f, rect, top).unwrap().y - rect.top()).abs() < 1e-2);
        assert!(project(&f, rect, Vec3::new(0.0, 200.0, 0.0)).is_none());
    }
}
