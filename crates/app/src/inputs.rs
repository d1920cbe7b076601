//! What to render: a scene file, a built-in demo, or volume files.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Result, bail};
use clap::Args;
use lumivol_core::clip::{ClipPlane, CropBox};
use lumivol_core::demo::{DEMOS, demo_scene};
use lumivol_core::display::ToneMap;
use lumivol_core::load::{LoadOptions, load_volume_with};
use lumivol_core::scene_file::{is_scene_file, load_scene};
use lumivol_core::{Scene, SceneVolume};

/// The scene arguments shared by `render` (and later `bench` and `view`).
#[derive(Args, Debug, Default)]
pub struct SceneArgs {
    /// A scene file (.json), or volume files (.nii, .nii.gz, .nrrd, .nhdr, .raw with a
    /// sidecar) and folders holding a DICOM series.
    pub inputs: Vec<PathBuf>,
    /// A built-in scene instead of files: mni (default when nothing is given), pair, or
    /// tiles-N (N = 1, 2, 4, …, 64 volumes side by side).
    #[arg(long, value_name = "NAME")]
    pub demo: Option<String>,
    /// A clip plane through world point (px,py,pz) mm keeping the side its normal
    /// (nx,ny,nz) points to; repeatable (at most 4 in all), added to the scene's own.
    /// It cuts every volume except those a scene file marks "clipped": false.
    #[arg(long, value_name = "PX,PY,PZ,NX,NY,NZ", value_parser = ClipPlane::parse, allow_hyphen_values = true)]
    pub clip: Vec<ClipPlane>,
    /// Crops volume N (its place in the scene, from 0) to voxels I0..=I1, J0..=J1,
    /// K0..=K1 of its own grid (so it follows the volume's axes); repeatable, one per
    /// volume, replacing the scene's own crop of that volume.
    #[arg(long, value_name = "N:I0,J0,K0,I1,J1,K1", value_parser = CropBox::parse, allow_hyphen_values = true)]
    pub crop: Vec<(usize, CropBox)>,
    /// The SeriesInstanceUID to read from DICOM folders that hold several series.
    #[arg(long, value_name = "UID")]
    pub series: Option<String>,
    /// Exposure in stops for PNG output and the viewer (radiance × 2^STOPS before the
    /// tone map; overrides the scene's display.exposure). EXR stays linear.
    #[arg(long, value_name = "STOPS", allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// Tone map for PNG output and the viewer: filmic (ACES fit, the default) or clamp.
    #[arg(long, value_name = "MAP", value_parser = parse_tone_map)]
    pub tone_map: Option<ToneMap>,
}

fn parse_tone_map(s: &str) -> std::result::Result<ToneMap, String> {
    match s {
        "filmic" => Ok(ToneMap::Filmic),
        "clamp" => Ok(ToneMap::Clamp),
        other => Err(format!("unknown tone map {other:?}; use filmic or clamp")),
    }
}

impl SceneArgs {
    /// Builds the scene. Volume files get a preset chosen from their value range and a
    /// camera that frames them all.
    pub fn scene(&self) -> Result<Scene> {
        let mut scene = self.unclipped_scene()?;
        scene.clip_planes.extend_from_slice(&self.clip);
        for &(n, b) in &self.crop {
            let count = scene.volumes.len();
            let v = scene.volumes.get_mut(n).ok_or_else(|| {
                anyhow::anyhow!(
                    "--crop {n}:…: the scene has {count} volumes (0 to {})",
                    count - 1
                )
            })?;
            v.crop = Some(b);
        }
        if let Some(e) = self.exposure {
            scene.display.exposure = e;
        }
        if let Some(t) = self.tone_map {
            scene.display.tone_map = t;
        }
        scene.validate()?;
        Ok(scene)
    }

    fn unclipped_scene(&self) -> Result<Scene> {
        match (&self.demo, self.inputs.as_slice()) {
            (Some(_), [_, ..]) => bail!("give either --demo or input files, not both"),
            (Some(name), []) => Ok(demo_scene(name)?),
            (None, []) => Ok(demo_scene(DEMOS[0])?),
            (None, [one]) if is_scene_file(one) => Ok(load_scene(one)?),
            (None, files) => {
                let mut vols = Vec::new();
                for f in files {
                    if is_scene_file(f) {
                        bail!("{}: a scene file must be the only input", f.display());
                    }
                    let opts = LoadOptions {
                        dicom_series: self.series.clone(),
                        ..Default::default()
                    };
                    let mut v = SceneVolume::new_auto(Arc::new(load_volume_with(f, &opts)?));
                    v.source = Some(f.clone());
                    if f.is_dir() {
                        v.series = self.series.clone();
                    }
                    vols.push(v);
                }
                let scene = Scene::with_auto_camera(vols);
                scene.validate()?;
                Ok(scene)
            }
        }
    }
}

/// Parses `WIDTHxHEIGHT` (each side 1 to 16384 pixels).
pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {s:?}"))?;
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|e| format!("{v:?}: {e}"));
    let (w, h) = (parse(w)?, parse(h)?);
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("each side must be 1 to 16384 pixels, got {w}x{h}"));
    }
    Ok((w, h))
}
