//! Entry points for the fuzz targets in `fuzz/` and their corpus replay test: each feeds
//! arbitrary bytes to a loader or parser, which must return a value or an error — never
//! panic, never allocate what the input merely claims.

use std::path::Path;

/// A NIfTI-1 file (plain or gzip-compressed).
pub fn nifti(data: &[u8]) {
    let _ = crate::nifti_io::read_nifti(Path::new("fuzz.nii"), data, data.len() as u64);
}

/// A raw sidecar and its voxel file: the bytes before the first NUL are the sidecar's
/// JSON, the rest the voxel file.
pub fn raw_sidecar(data: &[u8]) {
    let split = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    let Ok(text) = std::str::from_utf8(&data[..split]) else {
        return;
    };
    let sidecar = Path::new("fuzz.raw.json");
    if let Ok(layout) = crate::raw_io::parse_raw_sidecar(sidecar, text) {
        let _ = crate::raw_io::raw_volume(sidecar, &layout, data.get(split + 1..).unwrap_or(&[]));
    }
}

/// A scene file's text, parsed and checked (without loading its volumes).
pub fn scene_file(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = crate::scene_file::check_scene_text(Path::new("fuzz.json"), text);
    }
}

/// A NRRD file with attached data (header, blank line, data); a detached one stops at
/// its header, since its data file is not in the input.
pub fn nrrd(data: &[u8]) {
    let path = Path::new("fuzz.nrrd");
    if let Ok(h) = crate::nrrd_io::parse_header(path, data)
        && h.data_file.is_none()
    {
        let _ = crate::nrrd_io::read_data(path, &h, &data[h.data_offset..]);
    }
}
