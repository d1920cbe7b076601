//! The voxel decoding that every volume format shares.
//!
//! Storage: u8, u16, i16 and f32 are kept as loaded (they map to the GPU texture
//! formats r8unorm, r16unorm, r16unorm offset by 32768 and r32float without loss); i8
//! widens to i16, and u32, i32 and f64 convert once to f32 (no filterable GPU format
//! holds them, and f32 keeps 24 bits, more than any scanner delivers).

use std::path::Path;

use crate::error::{Error, Result};
use crate::volume::Voxels;

/// The voxel types the loaders read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl SourceType {
    /// Bytes per voxel in the file.
    pub fn size(self) -> usize {
        match self {
            SourceType::U8 | SourceType::I8 => 1,
            SourceType::U16 | SourceType::I16 => 2,
            SourceType::U32 | SourceType::I32 | SourceType::F32 => 4,
            SourceType::F64 => 8,
        }
    }

    /// The lower-case name used in sidecars and `lumivol info` (`u8`, `f64`, …).
    pub fn name(self) -> &'static str {
        match self {
            SourceType::U8 => "u8",
            SourceType::I8 => "i8",
            SourceType::U16 => "u16",
            SourceType::I16 => "i16",
            SourceType::U32 => "u32",
            SourceType::I32 => "i32",
            SourceType::F32 => "f32",
            SourceType::F64 => "f64",
        }
    }

    /// Parses a name as [`SourceType::name`] writes it.
    pub fn from_name(name: &str) -> Option<SourceType> {
        use SourceType::*;
        [U8, I8, U16, I16, U32, I32, F32, F64]
            .into_iter()
            .find(|t| t.name() == name)
    }
}

/// Decodes `bytes` (exactly `n × size` of them) as voxels of type `ty`. Non-finite
/// floating-point voxels are refused with their count and the first index: the
/// renderer's sums would turn a single NaN into a black or NaN streak.
pub fn decode_voxels(
    path: &Path,
    bytes: &[u8],
    ty: SourceType,
    big_endian: bool,
) -> Result<Voxels> {
    macro_rules! read {
        ($t:ty, $n:expr) => {
            bytes.chunks_exact($n).map(|c| {
                let a: [u8; $n] = c.try_into().unwrap();
                if big_endian {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            })
        };
    }
    let voxels = match ty {
        SourceType::U8 => Voxels::U8(bytes.to_vec()),
        SourceType::I8 => Voxels::I16(bytes.iter().map(|&b| b as i8 as i16).collect()),
        SourceType::U16 => Voxels::U16(read!(u16, 2).collect()),
        SourceType::I16 => Voxels::I16(read!(i16, 2).collect()),
        SourceType::U32 => Voxels::F32(read!(u32, 4).map(|v| v as f32).collect()),
        SourceType::I32 => Voxels::F32(read!(i32, 4).map(|v| v as f32).collect()),
        SourceType::F32 => Voxels::F32(read!(f32, 4).collect()),
        SourceType::F64 => Voxels::F32(read!(f64, 8).map(|v| v as f32).collect()),
    };
    if let Voxels::F32(v) = &voxels {
        check_finite(path, v)?;
    }
    Ok(voxels)
}

fn check_finite(path: &Path, v: &[f32]) -> Result<()> {
    let bad = v.iter().filter(|x| !x.is_finite()).count();
    if bad > 0 {
        let first = v.iter().position(|x| !x.is_finite()).unwrap();
        return Err(Error::format(
            path,
            "voxel data",
            format!(
                "{bad} voxels are NaN or infinite (first at linear index {first}, value {}); \
                 replace them (e.g. with 0) before loading",
                v[first]
            ),
        ));
    }
    Ok(())
}

/// A short name for a volume from its file name (extensions removed).
pub fn volume_name(path: &Path) -> String {
    let n = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    for ext in [
        ".nii.gz",
        ".nii",
        ".nrrd",
        ".nhdr",
        ".raw.json",
        ".json",
        ".raw",
    ] {
        if let Some(stem) = n.strip_suffix(ext) {
            return stem.to_string();
        }
    }
    n
}
