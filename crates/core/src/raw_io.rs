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

use crate::error::{Error, Result};
use crate::load::{SourceType, decode_voxels, volume_name};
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

/// Loads the volume a sidecar describes; the `.raw` file must be exactly
/// `header_bytes + dims product × type size` long.
pub fn load_raw_sidecar(sidecar: &Path) -> Result<VolumeData> {
    let text = std::fs::read_to_string(sidecar).map_err(|e| Error::io(sidecar, e))?;
    let sc: RawSidecar = serde_json::from_str(&text).map_err(|e| {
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
    let big = match sc.endianness.as_deref() {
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
        let n = sidecar.file_name().unwrap().to_string_lossy();
        let stem = n.strip_suffix(".json").unwrap_or(&n);
        if stem.ends_with(".raw") {
            stem.to_string()
        } else {
            format!("{stem}.raw")
        }
    });
    let raw_path = sidecar.parent().unwrap_or(Path::new(".")).join(file_name);
    let n = sc.dims.iter().map(|&d| d as u64).product::<u64>() * ty.size() as u64;
    let expected = sc.header_bytes + n;
    let len = std::fs::metadata(&raw_path)
        .map_err(|e| Error::io(&raw_path, e))?
        .len();
    if len != expected {
        return Err(Error::format(
            &raw_path,
            "size",
            format!(
                "file has {len} bytes but the sidecar {} says {} header bytes + dims {:?} × {} ({} bytes) = {expected}",
                sidecar.display(),
                sc.header_bytes,
                sc.dims,
                ty.name(),
                ty.size()
            ),
        ));
    }
    let all = std::fs::read(&raw_path).map_err(|e| Error::io(&raw_path, e))?;
    let voxels = decode_voxels(&raw_path, &all[sc.header_bytes as usize..], ty, big)?;
    let mut vol = VolumeData::new(volume_name(sidecar), sc.dims, voxels, world_from_index)
        .map_err(|e| e.in_file(sidecar, ""))?;
    vol.source_type = ty.name().to_string();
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
