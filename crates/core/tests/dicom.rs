//! DICOM series written here with dicom-rs from a known volume: an oblique series
//! with shuffled file names and reversed InstanceNumbers lands where a NIfTI of the
//! same scan does; an RLE-compressed series decodes to the same voxels, and a transfer
//! syntax without a decoder is named; gaps, several series and broken slices are refused
//! by name.

mod common;

use std::path::Path;

use common::*;
use dicom_core::value::{PixelFragmentSequence, Value};
use dicom_core::{DataElement, PrimitiveValue, VR};
use dicom_dictionary_std::{tags, uids};
use dicom_object::InMemDicomObject;
use dicom_object::meta::FileMetaTableBuilder;
use glam::{DMat4, DVec3, Mat4, Vec3};
use lumivol_core::load::{LoadOptions, load_volume, load_volume_with};
use lumivol_core::volume::Voxels;

const DIMS: [usize; 3] = [6, 5, 7];
const SLOPE: f64 = 2.0;
const INTERCEPT: f64 = -1024.0;

/// Rounds to what a DS (decimal string) of 6 decimals holds.
fn ds(v: f64) -> f64 {
    format!("{v:.6}").parse().unwrap()
}

/// An oblique LPS geometry: row and column directions, origin and spacings
/// (between rows, between columns, between slices), all as the DS strings hold them.
struct Geometry {
    row: DVec3,
    col: DVec3,
    origin: DVec3,
    spacing: [f64; 3],
}

fn geometry() -> Geometry {
    let q = glam::DQuat::from_euler(glam::EulerRot::ZXY, 0.5, -0.3, 0.2);
    let r = (q * DVec3::X).to_array().map(ds);
    let c = (q * DVec3::Y).to_array().map(ds);
    Geometry {
        row: DVec3::from(r),
        col: DVec3::from(c),
        origin: DVec3::new(-80.25, 112.5, -33.0),
        spacing: [0.8, 0.7, 2.5],
    }
}

fn raw_value(i: usize, j: usize, k: usize) -> i16 {
    (i * 37 + j * 11 + k * 101) as i16 - 200
}

fn strs(v: &[f64]) -> PrimitiveValue {
    PrimitiveValue::Strs(v.iter().map(|x| format!("{x:.6}")).collect())
}

/// How a test slice stores its pixels.
#[derive(Clone, Copy, PartialEq)]
enum Syntax {
    /// Explicit VR little endian, uncompressed.
    Plain,
    /// RLE Lossless, encoded here (PackBits literal runs, one segment per byte plane).
    Rle,
    /// Claims JPEG 2000, which lumivol's build has no decoder for; the fragment is noise.
    Jpeg2000,
}

/// `bytes` as PackBits literal runs (at most 128 bytes each), in an even number of
/// bytes as RLE Lossless requires (the run count sets the parity).
fn packbits(bytes: &[u8]) -> Vec<u8> {
    let mut runs: Vec<&[u8]> = bytes.chunks(128).collect();
    if (bytes.len() + runs.len()) % 2 == 1 {
        let (a, b) = runs[0].split_at(1);
        runs.splice(0..1, [a, b]);
    }
    let mut out = Vec::new();
    for r in runs {
        out.push((r.len() - 1) as u8);
        out.extend_from_slice(r);
    }
    out
}

/// One RLE Lossless frame of 16-bit pixels: the 64-byte header, then the high-byte and
/// low-byte segments.
fn rle_frame(pixels: &[u16]) -> Vec<u8> {
    let hi = packbits(&pixels.iter().map(|p| (p >> 8) as u8).collect::<Vec<_>>());
    let lo = packbits(&pixels.iter().map(|p| *p as u8).collect::<Vec<_>>());
    let mut header = [0u32; 16];
    header[0] = 2;
    header[1] = 64;
    header[2] = 64 + hi.len() as u32;
    let mut out: Vec<u8> = header.iter().flat_map(|v| v.to_le_bytes()).collect();
    out.extend(hi);
    out.extend(lo);
    out
}

/// Writes slice `k` of a series to `path`.
fn write_slice(path: &Path, g: &Geometry, series: &str, k: usize, skip: &[u32]) {
    write_slice_as(path, g, series, k, skip, Syntax::Plain)
}

/// Writes slice `k` of a series to `path`, its pixels stored as `syntax` says.
fn write_slice_as(path: &Path, g: &Geometry, series: &str, k: usize, skip: &[u32], syntax: Syntax) {
    let normal = g.row.cross(g.col);
    let ipp = g.origin + normal * (k as f64 * g.spacing[2]);
    let [nx, ny, nz] = DIMS;
    let pixels: Vec<u16> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| raw_value(i, j, k) as u16))
        .collect();
    let us = |v: u16| PrimitiveValue::from(v);
    let mut elements = vec![
        DataElement::new(
            tags::SOP_CLASS_UID,
            VR::UI,
            PrimitiveValue::from(uids::CT_IMAGE_STORAGE),
        ),
        DataElement::new(
            tags::SOP_INSTANCE_UID,
            VR::UI,
            PrimitiveValue::from(format!("{series}.{k}")),
        ),
        DataElement::new(tags::MODALITY, VR::CS, PrimitiveValue::from("CT")),
        DataElement::new(
            tags::SERIES_INSTANCE_UID,
            VR::UI,
            PrimitiveValue::from(series),
        ),
        DataElement::new(
            tags::SERIES_DESCRIPTION,
            VR::LO,
            PrimitiveValue::from("test head"),
        ),
        DataElement::new(
            tags::INSTANCE_NUMBER,
            VR::IS,
            PrimitiveValue::from(format!("{}", nz - k)),
        ),
        DataElement::new(tags::IMAGE_POSITION_PATIENT, VR::DS, strs(&ipp.to_array())),
        DataElement::new(
            tags::IMAGE_ORIENTATION_PATIENT,
            VR::DS,
            strs(&[g.row.to_array(), g.col.to_array()].concat()),
        ),
        DataElement::new(tags::PIXEL_SPACING, VR::DS, strs(&g.spacing[..2])),
        DataElement::new(tags::SAMPLES_PER_PIXEL, VR::US, us(1)),
        DataElement::new(
            tags::PHOTOMETRIC_INTERPRETATION,
            VR::CS,
            PrimitiveValue::from("MONOCHROME2"),
        ),
        DataElement::new(tags::ROWS, VR::US, us(ny as u16)),
        DataElement::new(tags::COLUMNS, VR::US, us(nx as u16)),
        DataElement::new(tags::BITS_ALLOCATED, VR::US, us(16)),
        DataElement::new(tags::BITS_STORED, VR::US, us(16)),
        DataElement::new(tags::HIGH_BIT, VR::US, us(15)),
        DataElement::new(tags::PIXEL_REPRESENTATION, VR::US, us(1)),
        DataElement::new(tags::RESCALE_INTERCEPT, VR::DS, strs(&[INTERCEPT])),
        DataElement::new(tags::RESCALE_SLOPE, VR::DS, strs(&[SLOPE])),
    ];
    let fragment = match syntax {
        Syntax::Plain => None,
        Syntax::Rle => Some(rle_frame(&pixels)),
        Syntax::Jpeg2000 => Some((0..97u32).map(|i| (i * 73 % 251) as u8).collect()),
    };
    elements.push(match fragment {
        None => DataElement::new(tags::PIXEL_DATA, VR::OW, PrimitiveValue::U16(pixels.into())),
        Some(f) => DataElement::new(
            tags::PIXEL_DATA,
            VR::OB,
            Value::from(PixelFragmentSequence::new(vec![], vec![f])),
        ),
    });
    elements.retain(|e| {
        !skip.contains(&e.header().tag.element().into()) || e.header().tag.group() != 0x0020
    });
    let obj = InMemDicomObject::from_element_iter(elements);
    let file = obj
        .with_meta(FileMetaTableBuilder::new().transfer_syntax(match syntax {
            Syntax::Plain => uids::EXPLICIT_VR_LITTLE_ENDIAN,
            Syntax::Rle => uids::RLE_LOSSLESS,
            Syntax::Jpeg2000 => uids::JPEG2000,
        }))
        .unwrap();
    file.write_to_file(path).unwrap();
}

/// Writes a whole series into `dir` under shuffled names.
fn write_series(dir: &Path, series: &str, prefix: &str) {
    write_series_as(dir, series, prefix, Syntax::Plain)
}

/// [`write_series`] with the pixels stored as `syntax` says.
fn write_series_as(dir: &Path, series: &str, prefix: &str, syntax: Syntax) {
    let g = geometry();
    let order = [4usize, 0, 6, 2, 5, 1, 3];
    for (k, o) in order.iter().enumerate() {
        let name = dir.join(format!("{prefix}{:03}", o * 7 + 3));
        write_slice_as(&name, &g, series, k, &[], syntax);
    }
}

/// dicom-pixeldata's native decoders read RLE Lossless: the compressed series gives the
/// uncompressed one's voxels and placement exactly. JPEG 2000 (no decoder in this build)
/// is refused naming the slice and the transfer syntax.
#[test]
fn compressed_slices_decode_or_name_their_transfer_syntax() {
    let d = temp_dir("dicom-compressed");
    let (plain, rle, j2k) = (d.join("plain"), d.join("rle"), d.join("j2k"));
    for (dir, syntax) in [
        (&plain, Syntax::Plain),
        (&rle, Syntax::Rle),
        (&j2k, Syntax::Jpeg2000),
    ] {
        std::fs::create_dir_all(dir).unwrap();
        write_series_as(dir, "1.2.3.9", "IM", syntax);
    }
    let (a, b) = (load_volume(&plain).unwrap(), load_volume(&rle).unwrap());
    assert_eq!(a.dims, b.dims);
    assert_eq!(a.world_from_index, b.world_from_index);
    let n = a.dims.iter().product::<u32>() as usize;
    assert!(
        (0..n).all(|i| a.voxels.get(i) == b.voxels.get(i)),
        "RLE voxels differ"
    );
    assert_eq!(b.source_type, "i16");
    let e = load_volume(&j2k).unwrap_err().to_string();
    println!("JPEG 2000: {e}");
    assert!(e.contains(uids::JPEG2000) && e.contains("IM"), "{e}");
}

/// The series' index → RAS world affine, from the geometry.
fn expected_affine() -> Mat4 {
    let g = geometry();
    let n = g.row.cross(g.col);
    let lps = DMat4::from_cols(
        (g.row * g.spacing[1]).extend(0.0),
        (g.col * g.spacing[0]).extend(0.0),
        (n * g.spacing[2]).extend(0.0),
        g.origin.extend(1.0),
    );
    (DMat4::from_scale(DVec3::new(-1.0, -1.0, 1.0)) * lps).as_mat4()
}

#[test]
fn an_oblique_shuffled_series_lands_where_its_nifti_does() {
    let d = temp_dir("dicom");
    let series = d.join("series");
    std::fs::create_dir_all(&series).unwrap();
    write_series(&series, "1.2.826.0.1.3680043.2.1125.1", "IM");
    std::fs::write(series.join("README.txt"), "not DICOM").unwrap();
    let v = load_volume(&series).unwrap();
    assert_eq!(v.dims, [6, 5, 7]);
    let [nx, ny, _] = DIMS;
    for k in 0..DIMS[2] {
        for j in 0..ny {
            for i in 0..nx {
                let want = raw_value(i, j, k) as f32 * SLOPE as f32 + INTERCEPT as f32;
                assert_eq!(
                    v.voxel(i as i32, j as i32, k as i32),
                    want,
                    "voxel {i},{j},{k}"
                );
            }
        }
    }
    assert!(
        matches!(v.voxels, Voxels::I16(_)),
        "CT in HU is kept as i16"
    );
    assert_eq!(v.source_type, "i16");
    // The NIfTI of the same scan: f32 HU, the same RAS sform.
    let a = expected_affine();
    let mut h = Header::new([6, 5, 7], 16, 32);
    let rows = a.transpose().to_cols_array_2d();
    h.srow = [rows[0], rows[1], rows[2]];
    let mut bytes = Vec::new();
    for k in 0..DIMS[2] {
        for j in 0..ny {
            for i in 0..nx {
                let hu = raw_value(i, j, k) as f32 * SLOPE as f32 + INTERCEPT as f32;
                bytes.extend_from_slice(&hu.to_le_bytes());
            }
        }
    }
    write_nifti(&d.join("same.nii"), &h, &bytes);
    let n = load_volume(&d.join("same.nii")).unwrap();
    let mut worst = 0.0f32;
    for k in 0..7 {
        for j in 0..5 {
            for i in 0..6 {
                let p = Vec3::new(i as f32, j as f32, k as f32);
                let (pd, pn) = (
                    v.world_from_index.transform_point3(p),
                    n.world_from_index.transform_point3(p),
                );
                worst = worst.max(pd.distance(pn));
                assert_eq!(v.voxel(i, j, k), n.voxel(i, j, k));
            }
        }
    }
    println!("DICOM against NIfTI: worst voxel centre {worst:e} mm apart");
    assert!(worst < 1e-3, "{worst} mm");
}

#[test]
fn gaps_several_series_and_broken_slices_are_refused_by_name() {
    let d = temp_dir("dicom-broken");
    let err = |p: &Path| load_volume(p).unwrap_err().to_string();
    // A missing slice.
    let gap = d.join("gap");
    std::fs::create_dir_all(&gap).unwrap();
    write_series(&gap, "1.2.3.1", "IM");
    std::fs::remove_file(gap.join("IM003")).unwrap();
    let e = err(&gap);
    assert!(
        e.contains("ImagePositionPatient") && e.contains("missing"),
        "{e}"
    );
    // Two series: listed with their sizes; --series picks one.
    let two = d.join("two");
    std::fs::create_dir_all(&two).unwrap();
    write_series(&two, "1.2.3.1", "A");
    write_series(&two, "1.2.3.2", "B");
    std::fs::remove_file(two.join("B003")).unwrap();
    std::fs::remove_file(two.join("B031")).unwrap();
    let e = err(&two);
    for needle in [
        "2 series", "1.2.3.1", "7 slices", "1.2.3.2", "5 slices", "--series",
    ] {
        assert!(e.contains(needle), "{e:?} lacks {needle:?}");
    }
    let pick = LoadOptions {
        dicom_series: Some("1.2.3.1".into()),
        ..Default::default()
    };
    assert_eq!(load_volume_with(&two, &pick).unwrap().dims, [6, 5, 7]);
    // A scene file names the series, and saving the scene keeps it.
    let scene_path = d.join("two.json");
    std::fs::write(
        &scene_path,
        r#"{ "volumes": [ { "path": "two", "series": "1.2.3.2" } ] }"#,
    )
    .unwrap();
    let scene = lumivol_core::scene_file::load_scene(&scene_path).unwrap();
    assert_eq!(scene.volumes[0].data.dims, [6, 5, 5]);
    let saved = d.join("saved.json");
    lumivol_core::scene_file::save_scene(&scene, &saved).unwrap();
    let back = lumivol_core::scene_file::load_scene(&saved).unwrap();
    assert_eq!(back.volumes[0].series.as_deref(), Some("1.2.3.2"));
    assert_eq!(back.volumes[0].data.dims, [6, 5, 5]);
    let wrong = LoadOptions {
        dicom_series: Some("9.9".into()),
        ..Default::default()
    };
    assert!(
        load_volume_with(&two, &wrong)
            .unwrap_err()
            .to_string()
            .contains("no series \"9.9\"")
    );
    // A slice without ImageOrientationPatient (0020,0037).
    let bad = d.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    write_series(&bad, "1.2.3.1", "IM");
    write_slice(&bad.join("IM003"), &geometry(), "1.2.3.1", 0, &[0x0037]);
    let e = err(&bad);
    assert!(
        e.contains("IM003") && e.contains("ImageOrientationPatient"),
        "{e}"
    );
    // A folder without DICOM files.
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "x").unwrap();
    assert!(err(&empty).contains("no DICOM"), "{}", err(&empty));
}
