//! NIfTI-1 (`.nii`, `.nii.gz`) loading: the header is parsed by the `nifti` crate; the
//! voxels are read here so that sizes are checked before anything is allocated and a
//! short or corrupt file is refused whole.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use flate2::read::MultiGzDecoder;
use glam::{Mat4, Quat, Vec3, Vec4};
use nifti::{Endianness, NiftiHeader};

use crate::decode::{SourceType, decode_voxels, volume_name};
use crate::error::{Error, Result};
use crate::progress::{Progress, ProgressReader};
use crate::volume::{MAX_VOXELS, VolumeData, check_affine, check_dims};

const HEADER_BYTES: usize = 348;

/// Deflate cannot compress better than about 1032:1, so a `.nii.gz` of `c` bytes never
/// holds more than this many times `c` bytes.
const MAX_GZ_RATIO: u64 = 1100;

/// Loads the first 3-D volume of a NIfTI-1 file, placed by its sform (code > 0), else its
/// qform, else its pixdim diagonal.
/// `progress` is told the fraction of the file read.
pub fn load_nifti(path: &Path, progress: Option<&Progress>) -> Result<VolumeData> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let counted = ProgressReader::new(file, file_len, progress.cloned());
    read_nifti(path, BufReader::new(counted), file_len)
}

/// Reads a NIfTI-1 stream of `file_len` bytes (gzip-compressed or not); `path` names it
/// in errors and gives the volume its name.
pub fn read_nifti<'a>(path: &Path, mut raw: impl Read + 'a, file_len: u64) -> Result<VolumeData> {
    let mut magic = [0u8; 2];
    let n = read_fully(&mut raw, &mut magic).map_err(|e| Error::io(path, e))?;
    let gz = n == 2 && magic == [0x1f, 0x8b];
    let chained = std::io::Cursor::new(magic[..n].to_vec()).chain(raw);
    let mut reader: Box<dyn Read + 'a> = if gz {
        Box::new(MultiGzDecoder::new(chained))
    } else {
        Box::new(chained)
    };
    let mut head = [0u8; HEADER_BYTES];
    let got =
        read_fully(&mut reader, &mut head).map_err(|e| stream_error(path, "header", e, gz))?;
    if got < HEADER_BYTES {
        return Err(Error::format(
            path,
            "header",
            format!("file ends after {got} bytes; a NIfTI-1 header has {HEADER_BYTES}"),
        ));
    }
    let h = NiftiHeader::from_reader(&head[..])
        .map_err(|e| Error::format(path, "header", format!("not a NIfTI-1 header: {e}")))?;
    if &h.magic == b"ni1\0" {
        return Err(Error::format(
            path,
            "magic",
            "this is the header of a two-file .hdr/.img pair; convert it to a single .nii",
        ));
    }
    let ty = datatype(path, &h)?;
    let dims = dims(path, &h)?;
    let world_from_index = affine(path, &h)?;
    let nbytes = dims.iter().map(|&d| d as u64).product::<u64>() * ty.size() as u64;
    let offset = vox_offset(path, &h)?;
    check_size(path, file_len, offset + nbytes, gz)?;
    skip(&mut reader, offset - HEADER_BYTES as u64)
        .map_err(|e| stream_error(path, "vox_offset", e, gz))?;
    let mut bytes = vec![0u8; nbytes as usize];
    let got =
        read_fully(&mut reader, &mut bytes).map_err(|e| stream_error(path, "voxel data", e, gz))?;
    if got < bytes.len() {
        return Err(Error::format(
            path,
            "voxel data",
            format!(
                "file ends early: {got} of {nbytes} voxel bytes for dims {dims:?} of {}",
                ty.name()
            ),
        ));
    }
    let big = matches!(h.endianness, Endianness::Big);
    let voxels = decode_voxels(path, &bytes, ty, big)?;
    let mut vol = VolumeData::new(volume_name(path), dims, voxels, world_from_index)
        .map_err(|e| e.in_file(path, ""))?;
    let (scale, offset) = scaling(&h);
    vol.value_scale = scale;
    vol.value_offset = offset;
    vol.source_type = ty.name().to_string();
    Ok(vol)
}

/// Reads until `buf` is full or the stream ends; returns the bytes read.
fn read_fully(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn skip(r: &mut impl Read, n: u64) -> std::io::Result<()> {
    let got = std::io::copy(&mut r.take(n), &mut std::io::sink())?;
    if got < n {
        return Err(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            format!("file ends inside the {n} bytes between header and vox_offset"),
        ));
    }
    Ok(())
}

fn stream_error(path: &Path, field: &str, e: std::io::Error, gz: bool) -> Error {
    if gz
        && matches!(
            e.kind(),
            std::io::ErrorKind::InvalidInput | std::io::ErrorKind::InvalidData
        )
    {
        Error::format(path, field, format!("the gzip stream is corrupt: {e}"))
    } else if e.kind() == std::io::ErrorKind::UnexpectedEof {
        Error::format(path, field, e.to_string())
    } else {
        Error::io(path, e)
    }
}

fn datatype(path: &Path, h: &NiftiHeader) -> Result<SourceType> {
    let ty = match h.datatype {
        2 => SourceType::U8,
        256 => SourceType::I8,
        4 => SourceType::I16,
        512 => SourceType::U16,
        8 => SourceType::I32,
        768 => SourceType::U32,
        16 => SourceType::F32,
        64 => SourceType::F64,
        other => {
            return Err(Error::format(
                path,
                "datatype",
                format!(
                    "unsupported code {other}; lumivol reads u8 (2), i8 (256), i16 (4), u16 (512), \
                     i32 (8), u32 (768), f32 (16) and f64 (64)"
                ),
            ));
        }
    };
    if h.bitpix as usize != ty.size() * 8 {
        return Err(Error::format(
            path,
            "bitpix",
            format!(
                "{} does not match datatype {} ({} bits)",
                h.bitpix,
                ty.name(),
                ty.size() * 8
            ),
        ));
    }
    Ok(ty)
}

fn dims(path: &Path, h: &NiftiHeader) -> Result<[u32; 3]> {
    let rank = h.dim[0];
    if !(1..=7).contains(&rank) {
        return Err(Error::format(
            path,
            "dim[0]",
            format!("must be 1 to 7, got {rank}"),
        ));
    }
    let mut d = [1u32; 3];
    for (a, slot) in d.iter_mut().enumerate().take((rank as usize).min(3)) {
        let v = h.dim[a + 1] as i16;
        if v <= 0 {
            return Err(Error::format(
                path,
                format!("dim[{}]", a + 1),
                format!("must be positive, got {v}"),
            ));
        }
        *slot = v as u32;
    }
    check_dims("", d).map_err(|e| match e {
        Error::Invalid { message, .. } => Error::format(path, "dim", message),
        other => other,
    })?;
    Ok(d)
}

fn vox_offset(path: &Path, h: &NiftiHeader) -> Result<u64> {
    let o = h.vox_offset;
    if !(o.is_finite() && o >= HEADER_BYTES as f32 && o < 1e9) {
        return Err(Error::format(
            path,
            "vox_offset",
            format!("must be at least 348, got {o}"),
        ));
    }
    Ok(o as u64)
}

/// Refuses, before allocating, a header that asks for more bytes than the file can hold.
fn check_size(path: &Path, file_len: u64, needed: u64, gz: bool) -> Result<()> {
    let capacity = if gz {
        file_len.saturating_mul(MAX_GZ_RATIO)
    } else {
        file_len
    };
    if needed > capacity || needed > MAX_VOXELS * 8 {
        return Err(Error::format(
            path,
            "dim",
            format!(
                "the header asks for {needed} bytes of header and voxels but the {} file has {file_len} bytes",
                if gz { "compressed" } else { "" }
            )
            .replace("  ", " "),
        ));
    }
    Ok(())
}

/// `scl_slope`/`scl_inter`; a slope of 0 (or non-finite) means "no scaling" by the
/// NIfTI standard.
fn scaling(h: &NiftiHeader) -> (f32, f32) {
    if h.scl_slope.is_finite() && h.scl_slope != 0.0 {
        let inter = if h.scl_inter.is_finite() {
            h.scl_inter
        } else {
            0.0
        };
        (h.scl_slope, inter)
    } else {
        (1.0, 0.0)
    }
}

/// The world-from-index affine (mm), by the NIfTI-1 priority sform > qform > pixdim.
pub fn affine(path: &Path, h: &NiftiHeader) -> Result<Mat4> {
    let (field, m) = if h.sform_code > 0 {
        let r = [h.srow_x, h.srow_y, h.srow_z];
        let col = |c: usize| Vec4::new(r[0][c], r[1][c], r[2][c], if c == 3 { 1.0 } else { 0.0 });
        ("sform", Mat4::from_cols(col(0), col(1), col(2), col(3)))
    } else if h.qform_code > 0 {
        ("qform", qform_affine(h))
    } else {
        let s = |a: usize| {
            let v = h.pixdim[a].abs();
            if v > 0.0 && v.is_finite() { v } else { 1.0 }
        };
        ("pixdim", Mat4::from_scale(Vec3::new(s(1), s(2), s(3))))
    };
    check_affine(&m).map_err(|e| match e {
        Error::Invalid { message, .. } => Error::format(path, field, message),
        other => other,
    })?;
    Ok(m)
}

/// The qform: rotation from the quaternion (b, c, d), voxel sizes from pixdim, the
/// third axis flipped when `qfac = pixdim[0] = −1`, offset from `qoffset`.
fn qform_affine(h: &NiftiHeader) -> Mat4 {
    let (b, c, d) = (h.quatern_b, h.quatern_c, h.quatern_d);
    let a = (1.0 - (b * b + c * c + d * d)).max(0.0).sqrt();
    let rot = glam::Mat3::from_quat(Quat::from_xyzw(b, c, d, a).normalize());
    let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
    let size = |i: usize| if h.pixdim[i] > 0.0 { h.pixdim[i] } else { 1.0 };
    let scale = Vec3::new(size(1), size(2), qfac * size(3));
    let lin = rot * glam::Mat3::from_diagonal(scale);
    Mat4::from_cols(
        lin.x_axis.extend(0.0),
        lin.y_axis.extend(0.0),
        lin.z_axis.extend(0.0),
        Vec4::new(h.quatern_x, h.quatern_y, h.quatern_z, 1.0),
    )
}
