//! `lumivol compare A.exr B.exr [--mask-alpha]`

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use lumivol_core::Image;
use lumivol_core::compare::compare;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The image to judge (linear EXR).
    a: PathBuf,
    /// The reference (linear EXR), e.g. a converged path-traced image.
    b: PathBuf,
    /// Compare only pixels where either image has alpha > 0 (leave the background out).
    #[arg(long)]
    mask_alpha: bool,
}

/// Prints `{"rel_rmse", "psnr_db", "max_abs", "pixels"}` (an infinite PSNR, for equal
/// sRGB images, prints as null).
pub fn run(args: CompareArgs) -> Result<()> {
    let a = Image::load_exr(&args.a)?;
    let b = Image::load_exr(&args.b)?;
    let c = compare(&a, &b, args.mask_alpha)?;
    println!("{}", serde_json::to_string(&c)?);
    Ok(())
}
