//! DICOM series: a folder of single-frame slices (CT, MR, PET) read with dicom-rs
//! (`dicom-object` for the attributes, `dicom-pixeldata` for the pixels of native and
//! compressed transfer syntaxes) and stacked into one volume.
//!
//! Slices are ordered by their position along the slice normal (ImagePositionPatient ·
//! (row × column direction)), not by file name or InstanceNumber. The placement comes
//! from ImageOrientationPatient, ImagePositionPatient and PixelSpacing in DICOM's LPS
//! patient space and is turned into the RAS world that NIfTI uses (x and y negated), so
//! a DICOM series and a NIfTI of the same scan overlap. RescaleSlope/Intercept are
//! applied (dicom-pixeldata's modality LUT).

use std::path::{Path, PathBuf};

use dicom_dictionary_std::tags;
use dicom_object::{DefaultDicomObject, OpenFileOptions};
use dicom_pixeldata::PixelDecoder;
use glam::{DMat4, DVec3, Mat4};

use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::volume::{VolumeData, Voxels, check_dims};

/// The Media Storage SOP Class of a DICOMDIR (an index, not an image).
const MEDIA_STORAGE_DIRECTORY: &str = "1.2.840.10008.1.3.10";

/// Slice positions may differ from even spacing by this fraction of the spacing.
const SPACING_TOLERANCE: f64 = 0.01;

/// One slice's header: what orders and places it.
#[derive(Clone, Debug)]
struct Slice {
    path: PathBuf,
    series: String,
    description: String,
    /// ImagePositionPatient, LPS mm.
    position: DVec3,
    /// Row and column directions (ImageOrientationPatient), LPS.
    row_dir: DVec3,
    col_dir: DVec3,
    /// PixelSpacing: between rows, between columns (mm).
    spacing: [f64; 2],
    rows: u32,
    cols: u32,
}

/// One series of a folder, as listed when the folder holds several.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesInfo {
    pub uid: String,
    pub description: String,
    pub slices: usize,
}

/// Loads the one series in folder `dir`, or the series whose SeriesInstanceUID is
/// `series`. A folder with several series and no choice is an error that lists them.
/// `progress` is told the fraction of the series' slices decoded.
pub fn load_dicom_series(
    dir: &Path,
    series: Option<&str>,
    progress: Option<&Progress>,
) -> Result<VolumeData> {
    let slices = read_headers(dir)?;
    let all = list_series(&slices);
    let uid = match (series, all.as_slice()) {
        (Some(s), _) => {
            if !all.iter().any(|i| i.uid == s) {
                return Err(Error::format(
                    dir,
                    "SeriesInstanceUID",
                    format!("no series {s:?} here; the folder holds: {}", describe(&all)),
                ));
            }
            s.to_string()
        }
        (None, [one]) => one.uid.clone(),
        (None, many) => {
            return Err(Error::format(
                dir,
                "SeriesInstanceUID",
                format!(
                    "the folder holds {} series; pick one with --series UID: {}",
                    many.len(),
                    describe(many)
                ),
            ));
        }
    };
    let mut slices: Vec<Slice> = slices.into_iter().filter(|s| s.series == uid).collect();
    let dims = [slices[0].cols, slices[0].rows, slices.len() as u32];
    check_dims("", dims).map_err(|e| e.in_file(dir, ""))?;
    let affine = order_and_place(dir, &mut slices)?;
    let (voxels, source_type) = read_pixels(&slices, progress)?;
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "dicom".into());
    let mut vol = VolumeData::new(name, dims, voxels, affine)
        .map_err(|e| e.in_file(dir, "ImageOrientationPatient"))?;
    vol.source_type = source_type;
    Ok(vol)
}

fn describe(all: &[SeriesInfo]) -> String {
    all.iter()
        .map(|s| format!("{} ({:?}, {} slices)", s.uid, s.description, s.slices))
        .collect::<Vec<_>>()
        .join("; ")
}

fn list_series(slices: &[Slice]) -> Vec<SeriesInfo> {
    let mut out: Vec<SeriesInfo> = Vec::new();
    for s in slices {
        match out.iter_mut().find(|i| i.uid == s.series) {
            Some(i) => i.slices += 1,
            None => out.push(SeriesInfo {
                uid: s.series.clone(),
                description: s.description.clone(),
                slices: 1,
            }),
        }
    }
    out.sort_by(|a, b| a.uid.cmp(&b.uid));
    out
}

/// The image headers of every DICOM file in `dir` (files that are not DICOM, and
/// DICOMDIR indexes, are passed over).
fn read_headers(dir: &Path) -> Result<Vec<Slice>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let mut slices = Vec::new();
    for path in files {
        if !has_dicom_magic(&path) {
            continue;
        }
        let obj = OpenFileOptions::new()
            .read_until(tags::PIXEL_DATA)
            .open_file(&path)
            .map_err(|e| Error::format(&path, "DICOM", e.to_string()))?;
        if obj
            .meta()
            .media_storage_sop_class_uid()
            .trim_end_matches('\0')
            == MEDIA_STORAGE_DIRECTORY
        {
            continue;
        }
        slices.push(slice_header(&path, &obj)?);
    }
    if slices.is_empty() {
        return Err(Error::format(
            dir,
            "DICOM",
            "the folder holds no DICOM image files (none begins with the DICM preamble)",
        ));
    }
    Ok(slices)
}

/// A Part-10 file: 128 bytes of preamble, then `DICM`.
fn has_dicom_magic(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 132];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head[128..] == b"DICM"
}

fn slice_header(path: &Path, obj: &DefaultDicomObject) -> Result<Slice> {
    let text = |tag, name: &str| -> Result<String> {
        match obj.element_opt(tag) {
            Ok(Some(e)) => Ok(e.to_str().map(|s| s.trim().to_string()).unwrap_or_default()),
            _ => Err(Error::format(
                path,
                name,
                format!("the slice has no {name}"),
            )),
        }
    };
    let floats = |tag, name: &str, n: usize| -> Result<Vec<f64>> {
        let e = obj
            .element_opt(tag)
            .ok()
            .flatten()
            .ok_or_else(|| Error::format(path, name, format!("the slice has no {name}")))?;
        let v = e
            .to_multi_float64()
            .map_err(|err| Error::format(path, name, err.to_string()))?;
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(Error::format(
                path,
                name,
                format!("must be {n} finite numbers, got {v:?}"),
            ));
        }
        Ok(v)
    };
    let int = |tag, name: &str| -> Result<u32> {
        let e = obj
            .element_opt(tag)
            .ok()
            .flatten()
            .ok_or_else(|| Error::format(path, name, format!("the slice has no {name}")))?;
        e.to_int::<u32>()
            .map_err(|err| Error::format(path, name, err.to_string()))
    };
    let series = text(tags::SERIES_INSTANCE_UID, "SeriesInstanceUID")?;
    let description = obj
        .element_opt(tags::SERIES_DESCRIPTION)
        .ok()
        .flatten()
        .and_then(|e| e.to_str().ok().map(|s| s.trim().to_string()))
        .unwrap_or_default();
    let position = floats(tags::IMAGE_POSITION_PATIENT, "ImagePositionPatient", 3)?;
    let o = floats(
        tags::IMAGE_ORIENTATION_PATIENT,
        "ImageOrientationPatient",
        6,
    )?;
    let spacing = floats(tags::PIXEL_SPACING, "PixelSpacing", 2)?;
    if spacing.iter().any(|s| *s <= 0.0) {
        return Err(Error::format(
            path,
            "PixelSpacing",
            format!("must be positive, got {spacing:?}"),
        ));
    }
    let (row_dir, col_dir) = (DVec3::new(o[0], o[1], o[2]), DVec3::new(o[3], o[4], o[5]));
    let unit = |v: DVec3| (v.length() - 1.0).abs() < 1e-3;
    if !unit(row_dir) || !unit(col_dir) || row_dir.dot(col_dir).abs() > 1e-3 {
        return Err(Error::format(
            path,
            "ImageOrientationPatient",
            format!("must be two orthogonal unit vectors, got {o:?}"),
        ));
    }
    Ok(Slice {
        path: path.to_path_buf(),
        series,
        description,
        position: DVec3::new(position[0], position[1], position[2]),
        row_dir: row_dir.normalize(),
        col_dir: col_dir.normalize(),
        spacing: [spacing[0], spacing[1]],
        rows: int(tags::ROWS, "Rows")?,
        cols: int(tags::COLUMNS, "Columns")?,
    })
}

/// Sorts `slices` along their normal, checks that they share one grid and are evenly
/// spaced, and returns the index → RAS world affine.
fn order_and_place(dir: &Path, slices: &mut [Slice]) -> Result<Mat4> {
    let first = slices[0].clone();
    let normal = first.row_dir.cross(first.col_dir);
    for s in slices.iter() {
        let same =
            s.row_dir.dot(first.row_dir) > 1.0 - 1e-6 && s.col_dir.dot(first.col_dir) > 1.0 - 1e-6;
        if !same {
            return Err(Error::format(
                &s.path,
                "ImageOrientationPatient",
                format!(
                    "differs from {}'s: the series is not one stack",
                    first.path.display()
                ),
            ));
        }
        if (s.rows, s.cols) != (first.rows, first.cols)
            || (s.spacing[0] - first.spacing[0]).abs() > 1e-6
            || (s.spacing[1] - first.spacing[1]).abs() > 1e-6
        {
            return Err(Error::format(
                &s.path,
                "Rows/Columns/PixelSpacing",
                format!(
                    "{}×{} at {:?} mm where {} has {}×{} at {:?} mm",
                    s.rows,
                    s.cols,
                    s.spacing,
                    first.path.display(),
                    first.rows,
                    first.cols,
                    first.spacing
                ),
            ));
        }
    }
    slices.sort_by(|a, b| normal.dot(a.position).total_cmp(&normal.dot(b.position)));
    let depth: Vec<f64> = slices.iter().map(|s| normal.dot(s.position)).collect();
    let gaps: Vec<f64> = depth.windows(2).map(|w| w[1] - w[0]).collect();
    let spacing = match gaps.as_slice() {
        [] => 1.0,
        g => {
            let mut sorted = g.to_vec();
            sorted.sort_by(f64::total_cmp);
            sorted[sorted.len() / 2]
        }
    };
    for (k, g) in gaps.iter().enumerate() {
        if *g < 1e-4 {
            return Err(Error::format(
                dir,
                "ImagePositionPatient",
                format!(
                    "{} and {} lie at the same position ({:.3} mm along the slice normal): duplicate slices",
                    slices[k].path.display(),
                    slices[k + 1].path.display(),
                    depth[k]
                ),
            ));
        }
        if (g - spacing).abs() > SPACING_TOLERANCE * spacing {
            return Err(Error::format(
                dir,
                "ImagePositionPatient",
                format!(
                    "the gap between {} ({:.3} mm) and {} ({:.3} mm) is {g:.3} mm where the slices are {spacing:.3} mm apart: a slice is missing or the spacing is uneven",
                    slices[k].path.display(),
                    depth[k],
                    slices[k + 1].path.display(),
                    depth[k + 1]
                ),
            ));
        }
    }
    // Columns step along the row direction by the column spacing, rows along the column
    // direction by the row spacing (PixelSpacing is [between rows, between columns]).
    let lps = DMat4::from_cols(
        (first.row_dir * first.spacing[1]).extend(0.0),
        (first.col_dir * first.spacing[0]).extend(0.0),
        (normal * spacing).extend(0.0),
        slices[0].position.extend(1.0),
    );
    let ras = DMat4::from_scale(DVec3::new(-1.0, -1.0, 1.0)) * lps;
    Ok(ras.as_mat4())
}

/// Every slice's rescaled pixels, in order: i16 where all values are integers that fit
/// (CT in HU), else f32; and the stored type's name.
fn read_pixels(slices: &[Slice], progress: Option<&Progress>) -> Result<(Voxels, String)> {
    let mut values: Vec<f32> = Vec::new();
    let mut stored = String::new();
    for (k, s) in slices.iter().enumerate() {
        if let Some(p) = progress {
            p.set(k as f32 / slices.len() as f32);
        }
        let obj = dicom_object::open_file(&s.path)
            .map_err(|e| Error::format(&s.path, "DICOM", e.to_string()))?;
        let ts = obj
            .meta()
            .transfer_syntax()
            .trim_end_matches('\0')
            .to_string();
        let px = obj.decode_pixel_data().map_err(|e| {
            Error::format(&s.path, "PixelData", format!("transfer syntax {ts}: {e}"))
        })?;
        if px.number_of_frames() != 1 || px.samples_per_pixel() != 1 {
            return Err(Error::format(
                &s.path,
                "PixelData",
                format!(
                    "{} frames of {} samples per pixel: lumivol reads single-frame greyscale slices",
                    px.number_of_frames(),
                    px.samples_per_pixel()
                ),
            ));
        }
        let signed = matches!(
            px.pixel_representation(),
            dicom_pixeldata::PixelRepresentation::Signed
        );
        stored = format!("{}{}", if signed { "i" } else { "u" }, px.bits_allocated());
        let v: Vec<f32> = px
            .to_vec()
            .map_err(|e| Error::format(&s.path, "PixelData", e.to_string()))?;
        if v.len() != (s.rows * s.cols) as usize {
            return Err(Error::format(
                &s.path,
                "PixelData",
                format!(
                    "{} pixels where Rows × Columns is {}",
                    v.len(),
                    s.rows * s.cols
                ),
            ));
        }
        values.extend(v);
    }
    let integral = values
        .iter()
        .all(|v| v.fract() == 0.0 && (-32768.0..=32767.0).contains(v));
    let voxels = if integral {
        Voxels::I16(values.iter().map(|&v| v as i16).collect())
    } else {
        Voxels::F32(values)
    };
    Ok((voxels, stored))
}
