//! `lumivol info VOLUME…`

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use lumivol_core::load::{LoadOptions, load_volume_with};
use serde_json::json;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Volume files (.nii, .nii.gz, .nrrd, .nhdr, .raw with a sidecar, or the sidecar
    /// .json) and folders holding a DICOM series.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// The SeriesInstanceUID to read from DICOM folders that hold several series.
    #[arg(long, value_name = "UID")]
    series: Option<String>,
}

/// Prints one JSON object per file; a file that fails is reported on stderr and makes
/// the exit code 1, the others are still printed.
pub fn run(args: InfoArgs) -> Result<()> {
    let mut failed = 0;
    let opts = LoadOptions {
        dicom_series: args.series.clone(),
        ..Default::default()
    };
    for f in &args.files {
        match load_volume_with(f, &opts) {
            Ok(v) => {
                let (lo, hi) = v.world_bounds();
                let m = v.world_from_index.transpose().to_cols_array_2d();
                let obj = json!({
                    "file": f.display().to_string(),
                    "dims": v.dims,
                    "datatype": v.source_type,
                    "storage": v.voxels.type_name(),
                    "spacing_mm": v.spacing_mm().to_array(),
                    "value_range": v.value_range(),
                    "affine": m,
                    "world_bounds_mm": { "min": lo.to_array(), "max": hi.to_array() },
                });
                println!("{obj}");
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} files could not be read", args.files.len());
    }
    Ok(())
}
