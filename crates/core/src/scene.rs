//! The scene model: volumes placed in world millimetres by their affines, each with a
//! value window, a transfer function and a density scale, plus camera, light and
//! quality settings.

use std::sync::Arc;

use glam::Vec3;

use crate::camera::Camera;
use crate::clip::{ClipPlane, CropBox, validate_planes};
use crate::display::Display;
use crate::error::{Error, Result};
use crate::light::Light;
use crate::settings::RenderSettings;
use crate::transfer::TransferFunction;
use crate::volume::VolumeData;

/// One volume as the scene shows it.
#[derive(Clone, Debug)]
pub struct SceneVolume {
    /// A short label (file stem or demo name).
    pub name: String,
    /// The voxels and their placement; shared so a scene can be cloned cheaply.
    pub data: Arc<VolumeData>,
    /// Physical values `[lo, hi]` mapped to `s ∈ [0,1]`.
    pub window: [f32; 2],
    /// Maps `s` to albedo, opacity per reference length and scatter fraction.
    pub transfer_function: TransferFunction,
    /// Multiplies every extinction of this volume (1 = as the TF says).
    pub density_scale: f32,
    /// Hidden volumes are not rendered and take no memory on the GPU.
    pub visible: bool,
    /// The file it was loaded from, if any (a scene can only be saved with one).
    pub source: Option<std::path::PathBuf>,
    /// Whether the scene's clip planes cut this volume (default true), so that one
    /// volume can be opened while another stays whole.
    pub clipped: bool,
    /// The part of its own voxel grid it keeps (all of it when `None`).
    pub crop: Option<CropBox>,
    /// The DICOM series it was read from, when its folder holds several.
    pub series: Option<String>,
}

/// How a volume that arrives without a transfer function is shown, chosen from its
/// value range (see [`SceneVolume::new_auto`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutoKind {
    /// Hounsfield units: min below −500 and max above 500.
    Ct,
    /// A fraction in `[0, 1]` (FA maps, probabilities, masks).
    Fraction,
    /// Anything else: treated like an MRI intensity.
    Intensity,
}

impl AutoKind {
    /// The kind of a volume whose values span `[lo, hi]`.
    pub fn of([lo, hi]: [f32; 2]) -> Self {
        if lo < -500.0 && hi > 500.0 {
            AutoKind::Ct
        } else if lo >= 0.0 && hi <= 1.01 {
            AutoKind::Fraction
        } else {
            AutoKind::Intensity
        }
    }

    /// The window its presets are made for: [−1000, 2000] HU, [0, 1], or an intensity's
    /// [min, 99.5th percentile] of `data` (whose values span `range`).
    pub fn window(self, data: &VolumeData, range: [f32; 2]) -> [f32; 2] {
        match self {
            AutoKind::Ct => [-1000.0, 2000.0],
            AutoKind::Fraction => [0.0, 1.0],
            AutoKind::Intensity => {
                let p = percentile(data, 0.995);
                [range[0], if p > range[0] { p } else { range[0] + 1.0 }]
            }
        }
    }

    /// The volume's modality as a user names it.
    pub fn label(self) -> &'static str {
        match self {
            AutoKind::Ct => "CT",
            AutoKind::Fraction => "fraction (FA, masks)",
            AutoKind::Intensity => "MRI",
        }
    }

    /// The presets made for this modality, the default first (the others of
    /// [`crate::transfer::PRESETS`] still apply, with a window of their own).
    pub fn presets(self) -> &'static [&'static str] {
        match self {
            AutoKind::Ct => &["ct-skin-bone", "ct-bone"],
            AutoKind::Fraction => &["fa"],
            AutoKind::Intensity => &["mri-t1"],
        }
    }
}

impl SceneVolume {
    /// A visible volume with `tf`, a window over its full value range and density 1.
    pub fn new(data: Arc<VolumeData>, transfer_function: TransferFunction) -> Self {
        let [lo, hi] = data.value_range();
        SceneVolume {
            name: data.name.clone(),
            window: [lo, if hi > lo { hi } else { lo + 1.0 }],
            data,
            transfer_function,
            density_scale: 1.0,
            visible: true,
            source: None,
            clipped: true,
            crop: None,
            series: None,
        }
    }

    /// The index box `(lo, hi)` holding its matter: its crop's
    /// ([`CropBox::index_bounds`]), or the grid's cells `[−½, n − ½]³`.
    pub fn index_box(&self) -> (Vec3, Vec3) {
        let dims = self.data.dims;
        self.crop.unwrap_or(CropBox::whole(dims)).index_bounds(dims)
    }

    /// A volume with a preset and window chosen from its value range:
    /// CT (min < −500 and max > 500) → `ct-skin-bone` over [−1000, 2000] HU;
    /// a fraction (0 ≤ min, max ≤ 1.01) → `fa` over [0, 1];
    /// otherwise `mri-t1` over [min, 99.5th percentile].
    pub fn new_auto(data: Arc<VolumeData>) -> Self {
        let range = data.value_range();
        let (kind, window) = auto_appearance(&data, range);
        let preset = kind.presets()[0];
        let tf = TransferFunction::preset(preset).expect("built-in preset");
        let mut v = SceneVolume::new(data, tf);
        v.window = window;
        v
    }

    /// Checks window, density and transfer function; errors name `volumes[index]`.
    pub fn validate(&self, index: usize) -> Result<()> {
        check_window(index, self.window)?;
        check_density(index, self.density_scale)?;
        if let Some(c) = &self.crop {
            c.validate(&format!("volumes[{index}].crop"), self.data.dims)?;
        }
        self.transfer_function
            .validate()
            .map_err(|e| prefix(e, &format!("volumes[{index}].transfer_function")))
    }
}

/// The most samples one ray may take along its primary or shadow march.
pub const MAX_SAMPLES_PER_RAY: u32 = 1 << 20;

/// A window must be two finite values with `lo < hi`; the error names `volumes[index].window`.
pub fn check_window(index: usize, [lo, hi]: [f32; 2]) -> Result<()> {
    if lo.is_finite() && hi.is_finite() && hi > lo {
        return Ok(());
    }
    Err(Error::invalid(
        format!("volumes[{index}].window"),
        format!("must be two finite values with lo < hi, got [{lo}, {hi}]"),
    ))
}

/// A density scale must be finite and non-negative.
pub fn check_density(index: usize, d: f32) -> Result<()> {
    if d.is_finite() && d >= 0.0 {
        return Ok(());
    }
    Err(Error::invalid(
        format!("volumes[{index}].density_scale"),
        format!("must be finite and non-negative, got {d}"),
    ))
}

fn prefix(e: Error, p: &str) -> Error {
    match e {
        Error::Invalid { field, message } => Error::invalid(format!("{p}.{field}"), message),
        other => other,
    }
}

/// The preset kind and window for a volume with value range `range`.
pub fn auto_appearance(data: &VolumeData, range: [f32; 2]) -> (AutoKind, [f32; 2]) {
    let kind = AutoKind::of(range);
    (kind, kind.window(data, range))
}

/// The `q`-quantile of the physical values, from a 4096-bin histogram over the range.
pub fn percentile(data: &VolumeData, q: f32) -> f32 {
    let [lo, hi] = data.value_range();
    if hi <= lo {
        return hi;
    }
    const BINS: usize = 4096;
    let mut hist = vec![0u64; BINS];
    let scale = (BINS - 1) as f32 / (hi - lo);
    for i in 0..data.voxels.len() {
        let v = data.voxels.get(i) * data.value_scale + data.value_offset;
        hist[(((v - lo) * scale) as usize).min(BINS - 1)] += 1;
    }
    let target = (q as f64 * data.voxels.len() as f64) as u64;
    let mut acc = 0;
    for (b, &c) in hist.iter().enumerate() {
        acc += c;
        if acc >= target {
            return lo + (b as f32 + 1.0) / scale;
        }
    }
    hi
}

/// Everything one frame needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Volumes in draw order (order does not change the image: extinctions add).
    pub volumes: Vec<SceneVolume>,
    /// The pinhole camera.
    pub camera: Camera,
    /// The directional light and ambient radiance.
    pub light: Light,
    /// Step lengths and other quality settings.
    pub settings: RenderSettings,
    /// Half-spaces that keep matter of the volumes marked `clipped` (at most
    /// [`crate::clip::MAX_CLIP_PLANES`]).
    pub clip_planes: Vec<ClipPlane>,
    /// Exposure and tone map of PNG output and the viewer (EXR stays linear).
    pub display: Display,
}

impl Scene {
    /// A scene of `volumes` with the default light and settings and a camera that frames
    /// all of them from the front-right-above.
    pub fn with_auto_camera(volumes: Vec<SceneVolume>) -> Self {
        let mut scene = Scene {
            volumes,
            camera: Camera::looking_at(Vec3::ZERO, Vec3::Z, 100.0, 30.0),
            light: Light::default(),
            settings: RenderSettings::default(),
            clip_planes: Vec::new(),
            display: Display::default(),
        };
        scene.frame_all();
        scene
    }

    /// Points the camera at the union of all volumes' world bounds, keeping its view
    /// direction (or the default one).
    pub fn frame_all(&mut self) {
        if let Some((lo, hi)) = self.world_bounds() {
            let dir = Vec3::new(0.35, -1.0, 0.3).normalize();
            self.camera = Camera::framing(lo, hi, dir, self.camera.fov_y_deg);
            self.camera.up = [0.0, 0.0, 1.0];
        }
    }

    /// The largest single-scattering albedo (any channel, 0..1) that a visible volume's
    /// transfer function can give: the largest of its control points' colours, since
    /// the baked table interpolates between them. 0 without visible volumes.
    pub fn max_albedo(&self) -> f32 {
        self.volumes
            .iter()
            .filter(|v| v.visible)
            .flat_map(|v| v.transfer_function.points.iter().flat_map(|p| p.color))
            .fold(0.0f32, f32::max)
            .clamp(0.0, 1.0)
    }

    /// The world-space bounds (mm) of all visible volumes, or `None` when there are none.
    pub fn world_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.volumes
            .iter()
            .filter(|v| v.visible)
            .map(|v| v.data.world_bounds())
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    }

    /// Checks every part; the error names the field (`volumes[1].window`, `light.direction`).
    pub fn validate(&self) -> Result<()> {
        if self.volumes.is_empty() {
            return Err(Error::invalid("volumes", "the scene has no volumes"));
        }
        for (i, v) in self.volumes.iter().enumerate() {
            v.validate(i)?;
        }
        self.camera.validate()?;
        self.light.validate()?;
        self.settings.validate()?;
        validate_planes(&self.clip_planes)?;
        self.display.validate()?;
        self.check_samples_per_ray()
    }

    /// Refuses steps so short against the scene that one ray would take more than
    /// [`MAX_SAMPLES_PER_RAY`] samples: a frame that would not end, not an image.
    pub fn check_samples_per_ray(&self) -> Result<()> {
        let Some((lo, hi)) = self.world_bounds() else {
            return Ok(());
        };
        let diagonal = (hi - lo).length();
        let steps = [
            ("settings.step_mm", self.settings.step_mm),
            ("settings.shadow_step_mm", self.settings.shadow_step_mm),
        ];
        for (name, step) in steps {
            let samples = diagonal / step;
            if samples.is_nan() || samples > MAX_SAMPLES_PER_RAY as f32 {
                return Err(Error::invalid(
                    name,
                    format!(
                        "{step} mm across the scene's {diagonal:.1} mm is {samples:.3e} samples \
                         per ray, over the limit of {MAX_SAMPLES_PER_RAY}"
                    ),
                ));
            }
        }
        Ok(())
    }
}
