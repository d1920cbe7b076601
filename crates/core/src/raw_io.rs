//! Raw volumes: a headerless `.raw` file described by a small JSON sidecar.
//!
//! ```json
//! { "file": "head.raw", "dims": [256, 256, 128], "type": "u16",
//!   "endianness": "little", "spacing_mm": [0.9, 0.9, 1.5], "header_bytes": 0 }
//! ```
//! `file` defaults to the sidecar's name without `.json`; `affine` (4×4 rows, index to
//! world mm) may replace `spacing_mm`; `value_scale` and `value_offset` (default 1 and 0)
//! give the physical value `stored × scale + offset`, as NIfTI's slope and intercept do.
//! [`write_raw`] writes a volume in this form.

use std::path::Path;

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::decode::{SourceType, decode_voxels, volume_name};
use crate::error::{Error, Result};
use crate::progress::{Progress, read_file};
use crate::volume::{VolumeData, Voxels, check_affine, check_dims};
use crate::whole_file::write_partial;

/// The sidecar's fields.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSidecar {
    /// The voxel file, relative to the sidecar.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Voxels along x, y, z (x fastest in the file).
    pub dims: [u32; 3],
    /// Voxel type: u8, i8, u16, i16, u32, i32, f32, f64.
    #[serde(rename = "type")]
    pub ty: String,
    /// "little" (default) or "big".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub endianness: Option<String>,
    /// Voxel size in mm (default 1 mm); ignored when `affine` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spacing_mm: Option<[f32; 3]>,
    /// World-from-index affine, 4 rows of 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub affine: Option<[[f32; 4]; 4]>,
    /// Bytes to skip at the start of the file.
    #[serde(default)]
    pub header_bytes: u64,
    /// Physical value per stored unit (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value_scale: Option<f32>,
    /// Physical value of a stored zero (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value_offset: Option<f32>,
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
    /// Physical value per stored unit.
    pub value_scale: f32,
    /// Physical value of a stored zero.
    pub value_offset: f32,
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
    let value_scale = sc.value_scale.unwrap_or(1.0);
    let value_offset = sc.value_offset.unwrap_or(0.0);
    if !(value_scale.is_finite() && value_scale != 0.0) {
        return Err(Error::format(
            sidecar,
            "value_scale",
            format!("must be finite and non-zero, got {value_scale}"),
        ));
    }
    if !value_offset.is_finite() {
        return Err(Error::format(
            sidecar,
            "value_offset",
            format!("must be finite, got {value_offset}"),
        ));
    }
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
        value_scale,
        value_offset,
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
    vol.value_scale = layout.value_scale;
    vol.value_offset = layout.value_offset;
    Ok(vol)
}

/// Writes `volume` as `raw_path` (its voxels as stored, little-endian, x fastest) and the
/// sidecar `raw_path` + `.json` (dims, type, affine, value scale and offset). Both are
/// written to temporary files first and renamed into place only once both are whole,
/// so a failed write leaves no half-written file and no raw beside a stale sidecar.
/// [`load_raw_sidecar`] reads back the same voxels, placement and physical values (the
/// storage type, not a wider type the volume was first read from).
pub fn write_raw(volume: &VolumeData, raw_path: &Path) -> Result<()> {
    let (ty, bytes) = stored_bytes(&volume.voxels);
    let file = raw_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| {
            Error::invalid("raw path", format!("{} names no file", raw_path.display()))
        })?;
    let sidecar = RawSidecar {
        file: Some(file.clone()),
        dims: volume.dims,
        ty: ty.into(),
        endianness: Some("little".into()),
        spacing_mm: None,
        affine: Some(volume.world_from_index.transpose().to_cols_array_2d()),
        header_bytes: 0,
        value_scale: Some(volume.value_scale),
        value_offset: Some(volume.value_offset),
    };
    let text = serde_json::to_string_pretty(&sidecar)
        .map_err(|e| Error::format(raw_path, "sidecar", e.to_string()))?;
    let sidecar_path = raw_path.with_file_name(format!("{file}.json"));
    let raw_tmp = write_partial(raw_path, &bytes)?;
    let sidecar_tmp = match write_partial(&sidecar_path, text.as_bytes()) {
        Ok(t) => t,
        Err(e) => {
            let _ = std::fs::remove_file(&raw_tmp);
            return Err(e);
        }
    };
    std::fs::rename(&raw_tmp, raw_path).map_err(|e| Error::io(raw_path, e))?;
    std::fs::rename(&sidecar_tmp, &sidecar_path).map_err(|e| Error::io(&sidecar_path, e))
}

/// The voxels' type name and little-endian bytes.
fn stored_bytes(voxels: &Voxels) -> (&'static str, Vec<u8>) {
    match voxels {
        Voxels::U8(v) => ("u8", v.clone()),
        Voxels::U16(v) => ("u16", v.iter().flat_map(|x| x.to_le_bytes()).collect()),
        Voxels::I16(v) => ("i16", v.iter().flat_map(|x| x.to_le_bytes()).collect()),
        Voxels::F32(v) => ("f32", v.iter().flat_map(|x| x.to_le_bytes()).collect()),
    }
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
