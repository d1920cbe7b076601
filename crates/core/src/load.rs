//! Opening volume files by their extension; the voxel decoding that every format
//! shares, and [`crate::decode::volume_name`], are in [`crate::decode`].

use std::path::Path;

use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::volume::VolumeData;

/// Opens a volume by its name (a folder: a DICOM series): `.nii` / `.nii.gz` (NIfTI-1), `.nrrd` / `.nhdr` (NRRD),
/// `.json` (a raw sidecar) or `.raw` (with a sidecar named `X.raw.json` or `X.json`
/// beside it).
pub fn load_volume(path: &Path) -> Result<VolumeData> {
    load_volume_with(path, &LoadOptions::default())
}

/// Choices a file name cannot carry.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// The SeriesInstanceUID to read from a DICOM folder that holds several series.
    pub dicom_series: Option<String>,
    /// Told how much of the file (or of a DICOM series' slices) has been read.
    pub progress: Option<Progress>,
}

/// [`load_volume`], and a folder is read as a DICOM series ([`crate::dicom_io`]).
pub fn load_volume_with(path: &Path, options: &LoadOptions) -> Result<VolumeData> {
    let progress = options.progress.as_ref();
    if path.is_dir() {
        return crate::dicom_io::load_dicom_series(path, options.dicom_series.as_deref(), progress);
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        crate::nifti_io::load_nifti(path, progress)
    } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
        crate::nrrd_io::load_nrrd(path, progress)
    } else if name.ends_with(".json") {
        crate::raw_io::load_raw_sidecar(path, progress)
    } else if name.ends_with(".raw") {
        let with = path.with_file_name(format!(
            "{}.json",
            path.file_name().unwrap().to_string_lossy()
        ));
        let plain = path.with_extension("json");
        match [with, plain].into_iter().find(|p| p.exists()) {
            Some(sidecar) => crate::raw_io::load_raw_sidecar(&sidecar, progress),
            None => Err(Error::format(
                path,
                "sidecar",
                "a .raw volume needs a JSON sidecar beside it (X.raw.json or X.json) \
                 giving dims, type and spacing_mm",
            )),
        }
    } else {
        Err(Error::format(
            path,
            "file name",
            "unknown volume format; lumivol reads .nii, .nii.gz, .nrrd, .nhdr, .raw with a .json sidecar, and folders of DICOM slices",
        ))
    }
}
