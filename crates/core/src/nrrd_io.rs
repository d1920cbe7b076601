//! NRRD volumes (Teem's format, 3D Slicer's native one): `.nrrd` with the data
//! attached after the header's blank line, or a `.nhdr` header naming a detached data
//! file. Encodings raw, gzip and ascii; either endianness; placed by `space directions`
//! and `space origin` in a `right-anterior-superior` (RAS) or `left-posterior-superior`
//! (LPS, DICOM's) space, which is turned into the RAS world NIfTI uses — or by
//! `spacings` when there is no space.
//!
//! No maintained Rust crate reads NRRD, so this is a small header parser of its own,
//! after the NRRD0005 specification; every refusal names the file and the field.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;
use glam::{Mat4, Vec3, Vec4};

use crate::decode::{SourceType, decode_voxels, volume_name};
use crate::error::{Error, Result};
use crate::progress::{Progress, read_file};
use crate::volume::{VolumeData, check_affine, check_dims};

/// The longest header read (bytes): a real one is a few hundred.
const MAX_HEADER: usize = 1 << 20;

/// How the voxel bytes are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Raw,
    Gzip,
    Ascii,
}

/// A parsed header: what to read and where it goes.
#[derive(Clone, Debug)]
pub struct NrrdHeader {
    pub ty: SourceType,
    pub dims: [u32; 3],
    pub encoding: Encoding,
    pub big_endian: bool,
    /// Index → RAS world mm.
    pub world_from_index: Mat4,
    /// The detached data file (relative paths resolved against the header's folder).
    pub data_file: Option<PathBuf>,
    /// Bytes to skip before the data (after decompression for gzip); −1: the data are
    /// the file's last bytes (raw only).
    pub byte_skip: i64,
    /// Lines to skip before the data (before decompression).
    pub line_skip: usize,
    /// Where the attached data begin in the header's file.
    pub data_offset: usize,
}

impl NrrdHeader {
    /// Bytes the voxels take when decoded (checked: dims are bounded first).
    fn voxel_bytes(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product::<usize>() * self.ty.size()
    }
}

/// Loads a `.nrrd` or `.nhdr` file and its data.
/// `progress` is told the fraction of the data file read.
pub fn load_nrrd(path: &Path, progress: Option<&Progress>) -> Result<VolumeData> {
    let bytes = read_file(path, progress)?;
    let h = parse_header(path, &bytes)?;
    match &h.data_file {
        None => read_data(path, &h, &bytes[h.data_offset..]),
        Some(data) => {
            let raw = read_file(data, progress)?;
            read_data(data, &h, &raw).map(|mut v| {
                v.name = volume_name(path);
                v
            })
        }
    }
}

/// Parses the header at the start of `bytes` (the file `path`, named in errors).
pub fn parse_header(path: &Path, bytes: &[u8]) -> Result<NrrdHeader> {
    let err = |field: &str, msg: String| Error::format(path, field, msg);
    if !bytes.starts_with(b"NRRD000") || bytes.len() < 8 || !(b'1'..=b'5').contains(&bytes[7]) {
        return Err(err(
            "magic",
            "not a NRRD file: it must begin with NRRD0001 … NRRD0005".into(),
        ));
    }
    let (fields, data_offset) = header_fields(path, bytes)?;
    let get = |k: &str| fields.get(k).map(String::as_str);
    let need = |k: &str| get(k).ok_or_else(|| err(k, format!("the header has no {k:?} field")));
    let ty = parse_type(need("type")?).ok_or_else(|| {
        err("type", format!("unsupported type {:?}; lumivol reads 8-, 16- and 32-bit integers, float and double", need("type").unwrap()))
    })?;
    let dimension = need("dimension")?;
    if dimension != "3" {
        return Err(err(
            "dimension",
            format!("must be 3 (a 3-D volume), got {dimension:?}"),
        ));
    }
    let sizes = numbers::<u32>(need("sizes")?)
        .filter(|s| s.len() == 3)
        .ok_or_else(|| {
            err(
                "sizes",
                format!(
                    "must be three positive integers, got {:?}",
                    get("sizes").unwrap()
                ),
            )
        })?;
    let dims = [sizes[0], sizes[1], sizes[2]];
    check_dims("", dims).map_err(|e| e.in_file(path, ""))?;
    let encoding = match need("encoding")? {
        "raw" => Encoding::Raw,
        "gzip" | "gz" => Encoding::Gzip,
        "ascii" | "text" | "txt" => Encoding::Ascii,
        other => {
            return Err(err(
                "encoding",
                format!("unsupported encoding {other:?}; lumivol reads raw, gzip and ascii"),
            ));
        }
    };
    let big_endian = match (get("endian"), ty.size() > 1 && encoding != Encoding::Ascii) {
        (Some("big"), _) => true,
        (Some("little"), _) | (None, false) => false,
        (None, true) => {
            return Err(err(
                "endian",
                format!("a {}-byte type needs an \"endian\" field", ty.size()),
            ));
        }
        (Some(other), _) => {
            return Err(err(
                "endian",
                format!("must be little or big, got {other:?}"),
            ));
        }
    };
    let world_from_index = placement(path, &fields)?;
    let data_file = match get("data file").or(get("datafile")) {
        None => None,
        Some(f) if f.starts_with("LIST") || f.contains('%') => {
            return Err(err(
                "data file",
                format!("{f:?}: data split over several files is not supported"),
            ));
        }
        Some(f) => Some(path.parent().unwrap_or(Path::new(".")).join(f)),
    };
    let byte_skip = match get("byte skip").or(get("byteskip")) {
        None => 0,
        Some(s) => match s.parse::<i64>() {
            Ok(-1) if encoding == Encoding::Raw => -1,
            Ok(n) if n >= 0 => n,
            _ => {
                return Err(err(
                    "byte skip",
                    format!("must be a non-negative integer (or -1 for raw data), got {s:?}"),
                ));
            }
        },
    };
    let line_skip = match get("line skip").or(get("lineskip")) {
        None => 0,
        Some(s) => s.parse().map_err(|_| {
            err(
                "line skip",
                format!("must be a non-negative integer, got {s:?}"),
            )
        })?,
    };
    if data_file.is_none() && data_offset >= bytes.len() {
        return Err(err(
            "data",
            "the header ends without data and names no \"data file\"".into(),
        ));
    }
    Ok(NrrdHeader {
        ty,
        dims,
        encoding,
        big_endian,
        world_from_index,
        data_file,
        byte_skip,
        line_skip,
        data_offset,
    })
}

/// The header's `field: value` lines (keys lower-cased; `key:=value` pairs and comments
/// skipped) and where the data begin: after the blank line, or at the end.
fn header_fields(path: &Path, bytes: &[u8]) -> Result<(HashMap<String, String>, usize)> {
    let mut fields = HashMap::new();
    let mut pos = 0;
    let mut first = true;
    while pos < bytes.len() {
        if pos > MAX_HEADER {
            return Err(Error::format(
                path,
                "header",
                format!("no blank line within {MAX_HEADER} bytes: not a NRRD header"),
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let line = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| Error::format(path, "header", format!("line at byte {pos} is not text")))?
            .trim_end_matches('\r');
        pos = end + 1;
        if first {
            first = false;
            continue;
        }
        if line.is_empty() {
            return Ok((fields, pos.min(bytes.len())));
        }
        if line.starts_with('#') || line.contains(":=") {
            continue;
        }
        let Some((k, v)) = line.split_once(": ") else {
            return Err(Error::format(
                path,
                "header",
                format!("line {line:?} is not \"field: value\""),
            ));
        };
        fields.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
    }
    Ok((fields, bytes.len()))
}

fn parse_type(t: &str) -> Option<SourceType> {
    use SourceType::*;
    Some(match t {
        "signed char" | "int8" | "int8_t" => I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => I16,
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => U16,
        "int" | "signed int" | "int32" | "int32_t" => I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => U32,
        "float" => F32,
        "double" => F64,
        _ => return None,
    })
}

fn numbers<T: std::str::FromStr>(s: &str) -> Option<Vec<T>> {
    s.split_whitespace().map(|v| v.parse().ok()).collect()
}

/// `(x,y,z)` → a vector.
fn vector(s: &str) -> Option<Vec3> {
    let inner = s.trim().strip_prefix('(')?.strip_suffix(')')?;
    let v: Vec<f32> = inner
        .split(',')
        .map(|c| c.trim().parse().ok())
        .collect::<Option<_>>()?;
    (v.len() == 3).then(|| Vec3::new(v[0], v[1], v[2]))
}

/// Index → RAS world from `space`, `space directions` and `space origin`, or from
/// `spacings` (and no origin) when the header has no space.
fn placement(path: &Path, f: &HashMap<String, String>) -> Result<Mat4> {
    let err = |field: &str, msg: String| Error::format(path, field, msg);
    let m = match f.get("space").map(String::as_str) {
        Some(space) => {
            let flip = match space {
                "right-anterior-superior" | "RAS" => Vec3::ONE,
                "left-posterior-superior" | "LPS" => Vec3::new(-1.0, -1.0, 1.0),
                other => {
                    return Err(err(
                        "space",
                        format!(
                            "unsupported space {other:?}; lumivol reads right-anterior-superior and left-posterior-superior"
                        ),
                    ));
                }
            };
            let dirs_text = f.get("space directions").ok_or_else(|| {
                err(
                    "space directions",
                    "a header with a space needs \"space directions\"".into(),
                )
            })?;
            let dirs: Vec<Vec3> = split_vectors(dirs_text)
                .and_then(|v| v.iter().map(|s| vector(s)).collect())
                .filter(|v: &Vec<Vec3>| v.len() == 3)
                .ok_or_else(|| {
                    err(
                        "space directions",
                        format!("must be three vectors (x,y,z), got {dirs_text:?}"),
                    )
                })?;
            let origin = match f.get("space origin") {
                None => Vec3::ZERO,
                Some(o) => vector(o).ok_or_else(|| {
                    err(
                        "space origin",
                        format!("must be a vector (x,y,z), got {o:?}"),
                    )
                })?,
            };
            Mat4::from_cols(
                (dirs[0] * flip).extend(0.0),
                (dirs[1] * flip).extend(0.0),
                (dirs[2] * flip).extend(0.0),
                Vec4::from((origin * flip, 1.0)),
            )
        }
        None => match f.get("spacings") {
            None => Mat4::IDENTITY,
            Some(s) => {
                let v = numbers::<f32>(s)
                    .filter(|v| v.len() == 3 && v.iter().all(|x| x.is_finite() && *x != 0.0))
                    .ok_or_else(|| {
                        err(
                            "spacings",
                            format!("must be three finite non-zero numbers, got {s:?}"),
                        )
                    })?;
                Mat4::from_scale(Vec3::new(v[0], v[1], v[2]))
            }
        },
    };
    check_affine(&m).map_err(|e| e.in_file(path, "space directions"))?;
    Ok(m)
}

/// `(a,b,c) (d,e,f) (g,h,i)` → the three `(…)` groups.
fn split_vectors(s: &str) -> Option<Vec<&str>> {
    let mut out = Vec::new();
    let mut rest = s.trim();
    while !rest.is_empty() {
        let close = rest.find(')')?;
        out.push(&rest[..=close]);
        rest = rest[close + 1..].trim_start();
    }
    Some(out)
}

/// Decodes the data bytes `raw` (from file `path`) as header `h` describes them.
pub fn read_data(path: &Path, h: &NrrdHeader, raw: &[u8]) -> Result<VolumeData> {
    let err = |field: &str, msg: String| Error::format(path, field, msg);
    let mut raw = raw;
    for _ in 0..h.line_skip {
        let nl = raw.iter().position(|&b| b == b'\n').ok_or_else(|| {
            err(
                "line skip",
                format!("fewer than {} lines before the data", h.line_skip),
            )
        })?;
        raw = &raw[nl + 1..];
    }
    let n = h.voxel_bytes();
    let bytes: Vec<u8> = match h.encoding {
        Encoding::Raw => {
            let start = if h.byte_skip == -1 {
                raw.len().saturating_sub(n)
            } else {
                h.byte_skip as usize
            };
            raw.get(start..).unwrap_or(&[]).to_vec()
        }
        Encoding::Gzip => {
            // Read one byte more than needed: a longer stream is as wrong as a shorter one,
            // and nothing is allocated beyond what the stream really holds.
            let want = n as u64 + h.byte_skip as u64 + 1;
            let mut out = Vec::new();
            MultiGzDecoder::new(raw)
                .take(want)
                .read_to_end(&mut out)
                .map_err(|e| err("data", format!("gzip data are corrupt: {e}")))?;
            out.drain(..(h.byte_skip as usize).min(out.len()));
            out
        }
        Encoding::Ascii => return ascii_volume(path, h, raw),
    };
    if bytes.len() != n {
        return Err(err(
            "data",
            format!(
                "{} bytes of voxel data where sizes {:?} × {} bytes need {n}",
                bytes.len(),
                h.dims,
                h.ty.size()
            ),
        ));
    }
    let voxels = decode_voxels(path, &bytes, h.ty, h.big_endian)?;
    finish(path, h, voxels)
}

fn ascii_volume(path: &Path, h: &NrrdHeader, raw: &[u8]) -> Result<VolumeData> {
    let n = h.voxel_bytes() / h.ty.size();
    let text = std::str::from_utf8(raw)
        .map_err(|_| Error::format(path, "data", "ascii data are not text".to_string()))?;
    let mut v = Vec::new();
    for (i, word) in text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|w| !w.is_empty())
        .enumerate()
    {
        if i >= n {
            return Err(Error::format(
                path,
                "data",
                format!("more than the {n} values sizes {:?} hold", h.dims),
            ));
        }
        let x: f64 = word.parse().map_err(|_| {
            Error::format(path, "data", format!("value {i} is not a number: {word:?}"))
        })?;
        v.push(x as f32);
    }
    if v.len() != n {
        return Err(Error::format(
            path,
            "data",
            format!("{} values where sizes {:?} need {n}", v.len(), h.dims),
        ));
    }
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    let voxels = decode_voxels(path, &bytes, SourceType::F32, false)?;
    let mut vol = finish(path, h, voxels)?;
    vol.source_type = h.ty.name().to_string();
    Ok(vol)
}

fn finish(path: &Path, h: &NrrdHeader, voxels: crate::volume::Voxels) -> Result<VolumeData> {
    let mut vol = VolumeData::new(volume_name(path), h.dims, voxels, h.world_from_index)
        .map_err(|e| e.in_file(path, ""))?;
    vol.source_type = h.ty.name().to_string();
    Ok(vol)
}
