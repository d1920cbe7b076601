//! What the viewer shows and edits, apart from any GPU: the scene, the selection, the
//! method and the edits the panels make. Kept free of wgpu so the UI logic is tested
//! headlessly.

use std::sync::{Arc, Weak};

use lumivol_core::scene::{AutoKind, percentile};
use lumivol_core::transfer::{ControlPoint, PRESETS, TransferFunction};
use lumivol_core::{Method, Scene, SceneVolume, VolumeData};

/// The viewer's state.
pub struct ViewerState {
    /// The scene being shown.
    pub scene: Scene,
    /// The volume whose transfer function the editor shows.
    pub selected: usize,
    /// Shading model.
    pub method: Method,
    /// Fraction of the viewport's pixels rendered when still (1 = full resolution).
    pub render_scale: f32,
    /// Set when anything that changes the image changed; the app clears it after
    /// rendering.
    pub dirty: bool,
    /// Set when the set of volumes or their voxels changed (new upload needed).
    pub volumes_changed: bool,
    /// The last error (bad file, device limit), shown in the window.
    pub error: Option<String>,
    /// The last GPU frame time (ms) and the size it was rendered at.
    pub frame_ms: Option<(f64, u32, u32)>,
    /// The light sits at the camera and follows it (VTK's default headlight) instead of
    /// staying fixed in the world.
    pub headlight: bool,
    /// What the still view does after its first frame: nothing more, refine the
    /// chosen method, or path-trace towards the ground truth.
    pub still: StillMode,
    /// Samples per pixel the still view has accumulated: paths, or refining frames
    /// (0: none yet).
    pub still_samples: u32,
    /// The accumulation's relative noise (rms standard error / rms mean), refreshed
    /// every [`NOISE_EVERY`] samples per pixel.
    pub still_noise: Option<f64>,
    /// Each shown volume's value range, found once: the panels ask for it every frame
    /// and it takes a pass over the voxels.
    ranges: Vec<(Weak<VolumeData>, [f32; 2])>,
}

/// What the viewer renders while the view is still; dragging always shows one frame of
/// the chosen method at the reduced resolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StillMode {
    /// One frame of the chosen method.
    Frame,
    /// The chosen method's frames with new jitter, averaged, one a frame up to
    /// [`REFINE_FRAME_LIMIT`]: its wood-grain noise averages away (its bias stays).
    Refine,
    /// The path tracer, one path per pixel a frame up to [`PATH_SPP_LIMIT`]: the view
    /// converges to the ground truth.
    Path,
}

impl StillMode {
    /// The most samples per pixel the still view accumulates in this mode.
    pub fn limit(self) -> u32 {
        match self {
            StillMode::Frame => 0,
            StillMode::Refine => REFINE_FRAME_LIMIT,
            StillMode::Path => PATH_SPP_LIMIT,
        }
    }
}

/// Paths per pixel after which the viewer's path tracing stops refining.
pub const PATH_SPP_LIMIT: u32 = 4096;

/// Jittered frames after which the viewer's refinement of a method stops: the jitter's
/// noise is then below a tenth of one frame's (1/√256 = 1/16).
pub const REFINE_FRAME_LIMIT: u32 = 256;

/// How often (samples per pixel) the viewer reads the accumulation back for its noise.
pub const NOISE_EVERY: u32 = 16;

impl ViewerState {
    /// A state showing `scene`.
    pub fn new(scene: Scene) -> Self {
        ViewerState {
            scene,
            selected: 0,
            method: Method::L2,
            render_scale: 0.4,
            dirty: true,
            volumes_changed: true,
            error: None,
            frame_ms: None,
            headlight: false,
            still: StillMode::Frame,
            still_samples: 0,
            still_noise: None,
            ranges: Vec::new(),
        }
    }

    /// Marks the image out of date.
    pub fn touch(&mut self) {
        self.dirty = true;
    }

    /// Adds a loaded volume with an automatic preset; frames the camera on the first one.
    pub fn add_volume(&mut self, data: Arc<VolumeData>) {
        let was_empty = self.scene.volumes.is_empty();
        self.scene.volumes.push(SceneVolume::new_auto(data));
        self.selected = self.scene.volumes.len() - 1;
        if was_empty {
            self.scene.frame_all();
        }
        self.volumes_changed = true;
        self.dirty = true;
    }

    /// Removes volume `i` (nothing happens for an index out of range).
    pub fn remove_volume(&mut self, i: usize) {
        if i < self.scene.volumes.len() {
            self.scene.volumes.remove(i);
            self.selected = self
                .selected
                .min(self.scene.volumes.len().saturating_sub(1));
            self.volumes_changed = true;
            self.dirty = true;
        }
    }

    /// Swaps volume `i` with the one before it.
    pub fn move_up(&mut self, i: usize) {
        if i > 0 && i < self.scene.volumes.len() {
            self.scene.volumes.swap(i, i - 1);
            if self.selected == i {
                self.selected = i - 1;
            }
            self.volumes_changed = true;
            self.dirty = true;
        }
    }

    /// Shows or hides volume `i`.
    pub fn set_visible(&mut self, i: usize, visible: bool) {
        if let Some(v) = self.scene.volumes.get_mut(i) {
            v.visible = visible;
            self.volumes_changed = true;
            self.dirty = true;
        }
    }

    /// Replaces volume `i`'s transfer function by preset `name`.
    pub fn set_preset(&mut self, i: usize, name: &str) {
        if let (Some(v), Ok(tf)) = (
            self.scene.volumes.get_mut(i),
            TransferFunction::preset(name),
        ) {
            v.transfer_function = tf;
            self.dirty = true;
        }
    }

    /// Volume `i`'s minimum and maximum physical value ([`VolumeData::value_range`]),
    /// remembered per voxel data (volumes that were removed are forgotten).
    pub fn value_range(&mut self, i: usize) -> [f32; 2] {
        let data = &self.scene.volumes[i].data;
        let known = self
            .ranges
            .iter()
            .find(|(w, _)| w.strong_count() > 0 && std::ptr::eq(w.as_ptr(), Arc::as_ptr(data)));
        if let Some((_, r)) = known {
            return *r;
        }
        let r = data.value_range();
        self.ranges.retain(|(w, _)| w.strong_count() > 0);
        self.ranges.push((Arc::downgrade(data), r));
        r
    }

    /// Gives volume `i` preset `name` made for its modality, with the window that
    /// preset is made for ([`AutoKind::window`]).
    pub fn set_modality_preset(&mut self, i: usize, name: &str) {
        self.set_preset(i, name);
        if i < self.scene.volumes.len() {
            let range = self.value_range(i);
            let v = &mut self.scene.volumes[i];
            v.window = AutoKind::of(range).window(&v.data, range);
        }
    }

    /// Sets volume `i`'s window to the 0.5th–99.5th percentiles of its values.
    pub fn auto_window(&mut self, i: usize) {
        if let Some(v) = self.scene.volumes.get_mut(i) {
            let lo = percentile(&v.data, 0.005);
            let hi = percentile(&v.data, 0.995);
            v.window = [lo, if hi > lo { hi } else { lo + 1.0 }];
            self.dirty = true;
        }
    }

    /// The scene as rendered: with the headlight on, the light comes from the camera.
    pub fn render_scene(&self) -> Scene {
        let mut scene = self.scene.clone();
        if self.headlight {
            scene.light.direction = (-scene.camera.frame().forward).to_array();
        }
        scene
    }

    /// Switches the shading model.
    pub fn set_method(&mut self, m: Method) {
        if self.method != m {
            self.method = m;
            self.dirty = true;
        }
    }

    fn tf_mut(&mut self, vol: usize) -> Option<&mut TransferFunction> {
        self.scene
            .volumes
            .get_mut(vol)
            .map(|v| &mut v.transfer_function)
    }

    /// Adds a control point at `s` with `opacity`, its colour and β interpolated from the
    /// curve there; returns its index.
    pub fn add_point(&mut self, vol: usize, s: f32, opacity: f32) -> Option<usize> {
        let tf = self.tf_mut(vol)?;
        let mut p = tf.eval(s.clamp(0.0, 1.0));
        p.s = s.clamp(0.0, 1.0);
        p.opacity = opacity.clamp(0.0, 1.0);
        let at = tf.points.partition_point(|q| q.s <= p.s);
        tf.points.insert(at, p);
        self.dirty = true;
        Some(at)
    }

    /// Moves point `idx` to `(s, opacity)`, keeping the points sorted: `s` is held
    /// between its neighbours.
    pub fn move_point(&mut self, vol: usize, idx: usize, s: f32, opacity: f32) {
        let Some(tf) = self.tf_mut(vol) else { return };
        if idx >= tf.points.len() {
            return;
        }
        let lo = if idx > 0 { tf.points[idx - 1].s } else { 0.0 };
        let hi = tf.points.get(idx + 1).map_or(1.0, |p| p.s);
        let p = &mut tf.points[idx];
        p.s = s.clamp(lo, hi);
        p.opacity = opacity.clamp(0.0, 1.0);
        self.dirty = true;
    }

    /// Deletes point `idx`; the last point stays (a TF needs one).
    pub fn delete_point(&mut self, vol: usize, idx: usize) {
        let Some(tf) = self.tf_mut(vol) else { return };
        if tf.points.len() > 1 && idx < tf.points.len() {
            tf.points.remove(idx);
            self.dirty = true;
        }
    }

    /// Sets point `idx`'s colour and scatter fraction.
    pub fn set_point_look(&mut self, vol: usize, idx: usize, color: [f32; 3], scatter: f32) {
        let Some(tf) = self.tf_mut(vol) else { return };
        if let Some(p) = tf.points.get_mut(idx) {
            *p = ControlPoint {
                color: color.map(|c| c.clamp(0.0, 1.0)),
                scatter: scatter.clamp(0.0, 1.0),
                ..*p
            };
            self.dirty = true;
        }
    }
}

/// The preset names offered in the panel.
pub fn presets() -> &'static [&'static str] {
    PRESETS
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivol_core::demo::demo_scene;

    fn state() -> ViewerState {
        ViewerState::new(demo_scene("pair").unwrap())
    }

    #[test]
    fn points_stay_sorted_and_valid() {
        let mut s = state();
        let n = s.scene.volumes[0].transfer_function.points.len();
        let i = s.add_point(0, 0.5, 0.4).unwrap();
        assert_eq!(s.scene.volumes[0].transfer_function.points.len(), n + 1);
        s.move_point(0, i, 2.0, -1.0);
        let tf = &s.scene.volumes[0].transfer_function;
        tf.validate().unwrap();
        assert!(tf.points[i].s <= tf.points.get(i + 1).map_or(1.0, |p| p.s));
        assert_eq!(tf.points[i].opacity, 0.0);
        s.delete_point(0, i);
        assert_eq!(s.scene.volumes[0].transfer_function.points.len(), n);
        for _ in 0..10 {
            s.delete_point(0, 0);
        }
        assert_eq!(
            s.scene.volumes[0].transfer_function.points.len(),
            1,
            "one point stays"
        );
    }

    #[test]
    fn value_ranges_are_remembered_per_voxel_data() {
        let mut s = state();
        let (a, b) = (
            s.scene.volumes[0].data.clone(),
            s.scene.volumes[1].data.clone(),
        );
        assert_eq!(s.value_range(0), a.value_range());
        assert_eq!(s.value_range(1), b.value_range());
        assert_eq!(s.value_range(0), a.value_range(), "asked again");
        assert_eq!(s.ranges.len(), 2, "one scan per voxel data");
        // New voxels in the same place are new data: their own range, not the old one.
        let old = a.value_range();
        let mut scaled = (*a).clone();
        scaled.value_scale *= 2.0;
        s.scene.volumes[0].data = Arc::new(scaled);
        drop(a);
        assert_eq!(s.value_range(0), s.scene.volumes[0].data.value_range());
        assert_ne!(s.value_range(0), old);
        assert_eq!(s.ranges.len(), 2, "the dropped data's range is forgotten");
    }

    #[test]
    fn a_modality_preset_brings_its_window() {
        let mut s = ViewerState::new(demo_scene("mni").unwrap());
        let t1 = s.scene.volumes[0].clone();
        let range = t1.data.value_range();
        assert_eq!(AutoKind::of(range), AutoKind::Intensity);
        s.scene.volumes[0].window = [1.0, 2.0];
        s.set_modality_preset(0, "mri-t1");
        assert_eq!(
            s.scene.volumes[0].window,
            AutoKind::Intensity.window(&t1.data, range)
        );
        assert_eq!(
            s.scene.volumes[0].transfer_function,
            TransferFunction::preset("mri-t1").unwrap()
        );
        let fa_range = s.scene.volumes[1].data.value_range();
        assert_eq!(AutoKind::of(fa_range), AutoKind::Fraction);
        s.scene.volumes[1].window = [0.3, 1.0];
        s.set_preset(1, "translucent");
        assert_eq!(
            s.scene.volumes[1].window,
            [0.3, 1.0],
            "other presets keep the window"
        );
        assert_eq!(AutoKind::of([-1024.0, 3000.0]).presets()[0], "ct-skin-bone");
    }

    #[test]
    fn volume_list_edits() {
        let mut s = state();
        let names = |s: &ViewerState| {
            s.scene
                .volumes
                .iter()
                .map(|v| v.name.clone())
                .collect::<Vec<_>>()
        };
        let before = names(&s);
        s.move_up(1);
        assert_eq!(names(&s), vec![before[1].clone(), before[0].clone()]);
        s.set_visible(0, false);
        assert!(!s.scene.volumes[0].visible);
        s.remove_volume(0);
        assert_eq!(s.scene.volumes.len(), 1);
        assert!(s.volumes_changed && s.dirty);
        s.auto_window(0);
        let w = s.scene.volumes[0].window;
        let [lo, hi] = s.scene.volumes[0].data.value_range();
        assert!(
            lo <= w[0] && w[0] < w[1] && w[1] <= hi + 1.0,
            "{w:?} in [{lo}, {hi}]"
        );
        s.headlight = true;
        s.scene.camera.orbit(0.8, 0.1);
        let l = lumivol_core::Light {
            direction: s.render_scene().light.direction,
            ..s.scene.light
        };
        assert!(l.dir().dot(-s.scene.camera.frame().forward) > 0.9999);
        s.set_preset(0, "opaque");
        assert_eq!(
            s.scene.volumes[0].transfer_function,
            TransferFunction::preset("opaque").unwrap()
        );
    }
}
