//! Raw volumes: a headerless `.raw` file described by a small JSON sidecar.
//!
//! ```json
//! { "file": "head.raw", "dims": [256, 256, 128], "type": "u16",
//!   "endianness": "little", "spacing_mm": [0.9, 0.9, 1.5], "header_bytes": 0 }
//! ```
//! `file` defaults to the sidecar's name without `.json`; `affine` (4×4 rows, index to
//! world mm) may replace `spacing_mm`.

use std::path::Path;

use glam::{Mat4, Vec3};
use serde::Deserialize;

use crate::decode::{SourceType, decode_voxels, volume_name};
use crate::error::{Error, Result};
use crate::progress::{Progress, read_file};
use crate::volume::{VolumeData, check_affine, check_dims};

/// The sidecar's fields.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSidecar {
    /// The voxel file, relative to the sidecar.
    pub file: Option<String>,
    /// Voxels along x, y, z (x fastest in the file).
    pub dims: [u32; 3],
    /// Voxel type: u8, i8, u16, i16, u32, i32, f32, f64.
    #[serde(rename = "type")]
    pub ty: String,
    /// "little" (default) or "big".
    #[serde(default)]
    pub endianness: Option<String>,
    /// Voxel size in mm (default 1 mm); ignored when `affine` is given.
    pub spacing_mm: Option<[f32; 3]>,
    /// World-from-index affine, 4 rows of 4.
    pub affine: Option<[[f32; 4]; 4]>,
    /// Bytes to skip at the start of the file.
    #[serde(default)]
    pub header_bytes: u64,
}

/// A parsed sidecar: what to read and how.
#[derive(Clone, Debug)]
pub struct RawLayout {
    /// The voxel file (the sidecar's `file`, relative to the sidecar's folder).
    pub raw_path: std::path::PathBuf,
    pub ty: SourceType,
    pub big_endian: bool,
    pub dims: [u32; 3],
    pub world_from_index: Mat4,
    pub header_bytes: u64,
}

impl RawLayout {
    /// The exact length the voxel file must have, or `None` if it overflows.
    pub fn expected_len(&self) -> Option<u64> {
        let n = self
            .dims
            .iter()
            .try_fold(1u64, |a, &d| a.checked_mul(d as u64))?;
        n.checked_mul(self.ty.size() as u64)?
            .checked_add(self.header_bytes)
    }
}

/// Loads the volume a sidecar describes; the `.raw` file must be exactly
/// `header_bytes + dims product × type size` long (checked before it is read).
/// `progress` is told the fraction of the `.raw` file read.
pub fn load_raw_sidecar(sidecar: &Path, progress: Option<&Progress>) -> Result<VolumeData> {
    let text = std::fs::read_to_string(sidecar).map_err(|e| Error::io(sidecar, e))?;
    let layout = parse_raw_sidecar(sidecar, &text)?;
    let raw_path = &layout.raw_path;
    let len = std::fs::metadata(raw_path)
        .map_err(|e| Error::io(raw_path, e))?
        .len();
    check_len(sidecar, &layout, len)?;
    let bytes = read_file(raw_path, progress)?;
    raw_volume(sidecar, &layout, &bytes)
}

/// Parses sidecar `text` (from file `sidecar`, named in errors).
pub fn parse_raw_sidecar(sidecar: &Path, text: &str) -> Result<RawLayout> {
    let sc: RawSidecar = serde_json::from_str(text).map_err(|e| {
        Error::format(
            sidecar,
            format!("line {}, column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    let ty = SourceType::from_name(&sc.ty).ok_or_else(|| {
        Error::format(
            sidecar,
            "type",
            format!(
                "unknown voxel type {:?}; use u8, i8, u16, i16, u32, i32, f32 or f64",
                sc.ty
            ),
        )
    })?;
    let big_endian = match sc.endianness.as_deref() {
        None | Some("little") => false,
        Some("big") => true,
        Some(other) => {
            return Err(Error::format(
                sidecar,
                "endianness",
                format!("must be \"little\" or \"big\", got {other:?}"),
            ));
        }
    };
    check_dims("", sc.dims).map_err(|e| e.in_file(sidecar, ""))?;
    let world_from_index = sidecar_affine(sidecar, &sc)?;
    let file_name = sc.file.clone().unwrap_or_else(|| {
        let n = sidecar
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = n.strip_suffix(".json").unwrap_or(&n);
        if stem.ends_with(".raw") {
            stem.to_string()
        } else {
            format!("{stem}.raw")
        }
    });
    Ok(RawLayout {
        raw_path: sidecar.parent().unwrap_or(Path::new(".")).join(file_name),
        ty,
        big_endian,
        dims: sc.dims,
        world_from_index,
        header_bytes: sc.header_bytes,
    })
}

fn check_len(sidecar: &Path, l: &RawLayout, len: u64) -> Result<()> {
    match l.expected_len() {
        Some(expected) if expected == len => Ok(()),
        expected => Err(Error::format(
            &l.raw_path,
            "size",
            format!(
                "file has {len} bytes but the sidecar {} says {} header bytes + dims {:?} × {} ({} bytes) = {}",
                sidecar.display(),
                l.header_bytes,
                l.dims,
                l.ty.name(),
                l.ty.size(),
                expected.map_or("more than 2^64".to_string(), |e| e.to_string())
            ),
        )),
    }
}

/// The volume from a voxel file's `bytes` laid out as `layout` says.
pub fn raw_volume(sidecar: &Path, layout: &RawLayout, bytes: &[u8]) -> Result<VolumeData> {
    check_len(sidecar, layout, bytes.len() as u64)?;
    let voxels = decode_voxels(
        &layout.raw_path,
        &bytes[layout.header_bytes as usize..],
        layout.ty,
        layout.big_endian,
    )?;
    let mut vol = VolumeData::new(
        volume_name(sidecar),
        layout.dims,
        voxels,
        layout.world_from_index,
    )
    .map_err(|e| e.in_file(sidecar, ""))?;
    vol.source_type = layout.ty.name().to_string();
    Ok(vol)
}

fn sidecar_affine(sidecar: &Path, sc: &RawSidecar) -> Result<Mat4> {
    let m = match (sc.affine, sc.spacing_mm) {
        (Some(rows), _) => Mat4::from_cols_array_2d(&rows).transpose(),
        (None, Some(s)) => {
            if s.iter().any(|v| !(v.is_finite() && *v != 0.0)) {
                return Err(Error::format(
                    sidecar,
                    "spacing_mm",
                    format!("must be finite and non-zero, got {s:?}"),
                ));
            }
            Mat4::from_scale(Vec3::from(s))
        }
        (None, None) => Mat4::IDENTITY,
    };
    check_affine(&m).map_err(|e| e.in_file(sidecar, ""))?;
    Ok(m)
}
