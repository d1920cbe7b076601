//! The JSON scene file: volumes by path (relative to the scene file), transfer
//! functions by preset name or as points, camera, light and settings.
//!
//! ```json
//! {
//!   "volumes": [
//!     { "path": "t1.nii.gz", "transfer_function": "mri-t1", "window": [0, 110],
//!       "crop": { "min": [0, 0, 0], "max": [90, 60, 90] } },
//!     { "path": "fa.nii.gz", "density_scale": 0.5,
//!       "transfer_function": { "points": [
//!         { "s": 0.2, "color": [1, 0.5, 0.1], "opacity": 0.0, "scatter": 0.5 },
//!         { "s": 0.6, "color": [1, 0.8, 0.2], "opacity": 0.6, "scatter": 0.2 } ] } }
//!   ],
//!   "camera": { "position": [300, -400, 200], "target": [0, -18, 18] },
//!   "light": { "direction": [0.4, 0.8, 0.6], "irradiance": [3, 3, 3] },
//!   "settings": { "step_mm": 0.5 },
//!   "clip_planes": [ { "point": [0, -18, 18], "normal": [0, 1, 0] } ],
//!   "display": { "exposure": 0.5, "tone_map": "filmic" }
//! }
//! ```
//! Clip planes keep matter where `(p − point)·normal ≥ 0` (world mm); they cut every
//! volume except those with `"clipped": false`. A volume's `crop` keeps voxel indices
//! `min ..= max` of its own grid.
//! Everything but `volumes[].path` is optional: a missing window, transfer function or
//! camera is chosen as for volumes given on the command line.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::camera::Camera;
use crate::clip::{ClipPlane, CropBox, validate_planes};
use crate::decode::volume_name;
use crate::display::Display;
use crate::error::{Error, Result};
use crate::light::Light;
use crate::load::{LoadOptions, load_volume_with};
use crate::scene::{Scene, SceneVolume, check_density, check_window};
use crate::settings::RenderSettings;
use crate::transfer::TransferFunction;

/// A transfer function in a scene file: a preset's name or explicit points.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TfSpec {
    /// One of [`crate::transfer::PRESETS`].
    Preset(String),
    /// Control points (and optionally the reference length).
    Points(TransferFunction),
}

/// One volume entry.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeSpec {
    /// The volume file, relative to the scene file.
    pub path: PathBuf,
    /// A label; defaults to the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Physical values mapped to `s ∈ [0,1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<[f32; 2]>,
    /// Preset name or points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer_function: Option<TfSpec>,
    /// Extinction multiplier (default 1).
    #[serde(default = "one")]
    pub density_scale: f32,
    /// Whether it is drawn (default true).
    #[serde(default = "yes")]
    pub visible: bool,
    /// Whether the clip planes cut it (default true).
    #[serde(default = "yes")]
    pub clipped: bool,
    /// For a DICOM folder holding several series: the SeriesInstanceUID to read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<String>,
    /// The part of its voxel grid it keeps (voxel indices `min ..= max`); all of it
    /// when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crop: Option<CropBox>,
}

fn one() -> f32 {
    1.0
}
fn yes() -> bool {
    true
}

/// The whole file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// At least one volume.
    pub volumes: Vec<VolumeSpec>,
    /// The camera; framed automatically when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<Camera>,
    /// The light; defaults when absent.
    #[serde(default)]
    pub light: Light,
    /// Quality settings; defaults when absent.
    #[serde(default)]
    pub settings: RenderSettings,
    /// Clip planes (world mm), at most [`crate::clip::MAX_CLIP_PLANES`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clip_planes: Vec<ClipPlane>,
    /// Exposure (stops) and tone map of PNG output and the viewer.
    #[serde(default)]
    pub display: Display,
}

/// Whether `path` names a scene file (`.json`) rather than a raw volume's sidecar
/// (`.raw.json`).
pub fn is_scene_file(path: &Path) -> bool {
    let n = path.to_string_lossy().to_ascii_lowercase();
    n.ends_with(".json") && !n.ends_with(".raw.json")
}

/// Reads, loads and validates a scene file. Syntax and type errors give the line and
/// column; value errors name the field (`volumes[1].transfer_function.points[2].s`).
pub fn load_scene(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file = parse_scene(path, &text)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut volumes = Vec::new();
    for (i, spec) in file.volumes.iter().enumerate() {
        volumes.push(load_spec(path, base, i, spec)?);
    }
    let mut scene = Scene::with_auto_camera(volumes);
    if let Some(cam) = file.camera {
        scene.camera = cam;
    }
    scene.light = file.light;
    scene.settings = file.settings;
    scene.clip_planes = file.clip_planes;
    scene.display = file.display;
    scene.validate().map_err(|e| e.in_file(path, ""))?;
    Ok(scene)
}

/// Parses the text of a scene file (no volumes are loaded).
pub fn parse_scene(path: &Path, text: &str) -> Result<SceneFile> {
    serde_json::from_str(text).map_err(|e| {
        let msg = e.to_string();
        // serde_json ends its message with " at line L column C"; keep the cause only.
        let cause = msg.split(" at line ").next().unwrap_or(&msg).to_string();
        Error::format(
            path,
            format!("line {}, column {}", e.line(), e.column()),
            cause,
        )
    })
}

/// Parses a scene file's text and checks every value that does not need the volumes
/// themselves (transfer functions, windows, density, camera, light, settings).
pub fn check_scene_text(path: &Path, text: &str) -> Result<SceneFile> {
    let file = parse_scene(path, text)?;
    for (i, spec) in file.volumes.iter().enumerate() {
        match &spec.transfer_function {
            Some(TfSpec::Preset(name)) => {
                TransferFunction::preset(name)
                    .map_err(|e| e.in_file(path, &format!("volumes[{i}]")))?;
            }
            Some(TfSpec::Points(tf)) => tf
                .validate()
                .map_err(|e| e.in_file(path, &format!("volumes[{i}].transfer_function")))?,
            None => {}
        }
        if let Some(w) = spec.window {
            check_window(i, w).map_err(|e| e.in_file(path, ""))?;
        }
        check_density(i, spec.density_scale).map_err(|e| e.in_file(path, ""))?;
        if let Some(c) = &spec.crop {
            // The grid is not loaded: check what does not depend on it.
            c.validate(&format!("volumes[{i}].crop"), [u32::MAX; 3])
                .map_err(|e| e.in_file(path, ""))?;
        }
    }
    if let Some(cam) = &file.camera {
        cam.validate().map_err(|e| e.in_file(path, ""))?;
    }
    file.light.validate().map_err(|e| e.in_file(path, ""))?;
    file.settings.validate().map_err(|e| e.in_file(path, ""))?;
    validate_planes(&file.clip_planes).map_err(|e| e.in_file(path, ""))?;
    file.display.validate().map_err(|e| e.in_file(path, ""))?;
    Ok(file)
}

fn load_spec(path: &Path, base: &Path, i: usize, spec: &VolumeSpec) -> Result<SceneVolume> {
    let file = base.join(&spec.path);
    let opts = LoadOptions {
        dicom_series: spec.series.clone(),
        ..Default::default()
    };
    let data = Arc::new(load_volume_with(&file, &opts)?);
    let mut v = SceneVolume::new_auto(data);
    v.name = spec.name.clone().unwrap_or_else(|| volume_name(&file));
    if let Some(w) = spec.window {
        v.window = w;
    }
    match &spec.transfer_function {
        Some(TfSpec::Preset(name)) => {
            v.transfer_function = TransferFunction::preset(name)
                .map_err(|e| e.in_file(path, &format!("volumes[{i}]")))?;
        }
        Some(TfSpec::Points(tf)) => v.transfer_function = tf.clone(),
        None => {}
    }
    v.density_scale = spec.density_scale;
    v.visible = spec.visible;
    v.clipped = spec.clipped;
    v.crop = spec.crop;
    v.series = spec.series.clone();
    v.source = Some(file);
    v.validate(i).map_err(|e| e.in_file(path, ""))?;
    Ok(v)
}

/// Writes `scene` as a scene file at `path` (through a temporary file, so a failed write
/// leaves no half file). Volume paths are written relative to the scene file's folder
/// when they lie below it; transfer functions are written as points. Built-in volumes
/// (no source file) cannot be saved: the error names them ([`save_scene_with_volumes`]
/// writes them out).
pub fn save_scene(scene: &Scene, path: &Path) -> Result<()> {
    write_scene(scene, path, |i, v| {
        Err(Error::invalid(
            format!("volumes[{i}]"),
            format!(
                "{:?} is built in and has no file to refer to; only volumes loaded from files can be saved",
                v.name
            ),
        ))
    })
}

/// As [`save_scene`], but a built-in volume (a demo's, with no source file) is first
/// written beside the scene file as `STEM-I-NAME.raw` and its sidecar
/// ([`crate::raw_io::write_raw`]), so that the scene file holds every volume, e.g. to
/// open a demo in another program.
pub fn save_scene_with_volumes(scene: &Scene, path: &Path) -> Result<()> {
    let base = folder_of(path);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    write_scene(scene, path, |i, v| {
        let label: String = v
            .name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let raw = base.join(format!("{stem}-{i}-{label}.raw"));
        crate::raw_io::write_raw(&v.data, &raw)?;
        Ok(raw)
    })
}

/// The folder a file lies in: `.` for a bare file name, whose parent is empty.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes the scene file, asking `built_in` for the file of each volume without a
/// source.
fn write_scene(
    scene: &Scene,
    path: &Path,
    built_in: impl Fn(usize, &SceneVolume) -> Result<PathBuf>,
) -> Result<()> {
    let base = folder_of(path);
    let base_abs = std::fs::canonicalize(base).unwrap_or_else(|_| base.to_path_buf());
    let mut volumes = Vec::new();
    for (i, v) in scene.volumes.iter().enumerate() {
        let src = match &v.source {
            Some(src) => src.clone(),
            None => built_in(i, v)?,
        };
        let abs = std::fs::canonicalize(&src).unwrap_or_else(|_| src.clone());
        let rel = abs
            .strip_prefix(&base_abs)
            .map(Path::to_path_buf)
            .unwrap_or(abs);
        volumes.push(VolumeSpec {
            path: rel,
            name: Some(v.name.clone()),
            window: Some(v.window),
            transfer_function: Some(TfSpec::Points(v.transfer_function.clone())),
            density_scale: v.density_scale,
            visible: v.visible,
            clipped: v.clipped,
            series: v.series.clone(),
            crop: v.crop,
        });
    }
    let file = SceneFile {
        volumes,
        camera: Some(scene.camera),
        light: scene.light,
        settings: scene.settings,
        clip_planes: scene.clip_planes.clone(),
        display: scene.display,
    };
    let text = serde_json::to_string_pretty(&file)
        .map_err(|e| Error::format(path, "scene", e.to_string()))?;
    crate::whole_file::write_whole(path, text.as_bytes())
}
