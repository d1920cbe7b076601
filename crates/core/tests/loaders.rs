//! NIfTI-1 and raw loading: datatypes, scaling, affines (sform > qform > pixdim), and
//! every kind of broken file refused with a message naming file and field.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use lumivol_core::load::load_volume;
use lumivol_core::volume::Voxels;

fn err(path: &std::path::Path) -> String {
    load_volume(path).expect_err("must be refused").to_string()
}

/// Encodes one value for a datatype, big-endian when asked.
type Encode = fn(f64, bool) -> Vec<u8>;

#[test]
fn every_datatype_reads_with_scaling_and_endianness() {
    let dir = temp_dir("datatypes");
    let values = [-3.0f64, 0.0, 7.0, 100.0, 12.0, 5.0, 1.0, 2.0];
    let cases: [(i16, i16, Encode); 8] = [
        (2, 8, |v, _| vec![(v + 3.0) as u8]),
        (256, 8, |v, _| vec![(v as i8) as u8]),
        (4, 16, |v, be| {
            if be {
                (v as i16).to_be_bytes().to_vec()
            } else {
                (v as i16).to_le_bytes().to_vec()
            }
        }),
        (512, 16, |v, be| {
            if be {
                ((v + 3.0) as u16).to_be_bytes().to_vec()
            } else {
                ((v + 3.0) as u16).to_le_bytes().to_vec()
            }
        }),
        (8, 32, |v, be| {
            if be {
                (v as i32).to_be_bytes().to_vec()
            } else {
                (v as i32).to_le_bytes().to_vec()
            }
        }),
        (768, 32, |v, be| {
            if be {
                ((v + 3.0) as u32).to_be_bytes().to_vec()
            } else {
                ((v + 3.0) as u32).to_le_bytes().to_vec()
            }
        }),
        (16, 32, |v, be| {
            if be {
                (v as f32).to_be_bytes().to_vec()
            } else {
                (v as f32).to_le_bytes().to_vec()
            }
        }),
        (64, 64, |v, be| {
            if be {
                v.to_be_bytes().to_vec()
            } else {
                v.to_le_bytes().to_vec()
            }
        }),
    ];
    for (dt, bits, enc) in cases {
        for be in [false, true] {
            let unsigned = matches!(dt, 2 | 512 | 768);
            let mut h = Header::new([2, 2, 2], dt, bits);
            h.big_endian = be;
            h.scl_slope = 2.0;
            h.scl_inter = if unsigned { -6.0 } else { 0.0 };
            let bytes: Vec<u8> = values.iter().flat_map(|&v| enc(v, be)).collect();
            let path = dir.join(format!("dt{dt}_{be}.nii"));
            write_nifti(&path, &h, &bytes);
            let vol = load_volume(&path).unwrap_or_else(|e| panic!("datatype {dt}: {e}"));
            for (i, &v) in values.iter().enumerate() {
                let (x, y, z) = (i as i32 % 2, (i as i32 / 2) % 2, i as i32 / 4);
                assert_eq!(
                    vol.voxel(x, y, z),
                    2.0 * v as f32,
                    "datatype {dt} be {be} voxel {i}"
                );
            }
        }
    }
}

#[test]
fn storage_keeps_or_widens_types_as_documented() {
    let dir = temp_dir("storage");
    let path = dir.join("i8.nii.gz");
    write_nifti(&path, &Header::new([2, 1, 1], 256, 8), &[0xff, 0x05]);
    let v = load_volume(&path).unwrap();
    assert!(matches!(v.voxels, Voxels::I16(_)));
    assert_eq!(v.source_type, "i8");
    assert_eq!(v.voxel(0, 0, 0), -1.0);
}

#[test]
fn affine_priority_sform_then_qform_then_pixdim() {
    let dir = temp_dir("affine");
    let mut h = Header::new([4, 4, 4], 2, 8);
    h.srow = [
        [-2.0, 0.0, 0.0, 10.0],
        [0.0, 3.0, 0.0, -5.0],
        [0.0, 0.0, 1.5, 2.0],
    ];
    h.pixdim = [-1.0, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0];
    // qform: 90° about z (quaternion b=c=0, d=sin 45°), qfac −1 flips k.
    h.qform_code = 1;
    h.quatern = [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2];
    h.qoffset = [1.0, 2.0, 3.0];
    let data = vec![0u8; 64];
    let p = dir.join("s.nii");
    write_nifti(&p, &h, &data);
    let m = load_volume(&p).unwrap().world_from_index;
    assert!(
        (m.transform_point3(Vec3::new(1.0, 1.0, 1.0)) - Vec3::new(8.0, -2.0, 3.5)).length() < 1e-5
    );

    h.sform_code = 0;
    write_nifti(&p, &h, &data);
    let m = load_volume(&p).unwrap().world_from_index;
    // i → +y·0.5, j → −x·0.5, k → −z·0.5, then the offset.
    let w = m.transform_point3(Vec3::new(1.0, 2.0, 4.0));
    assert!(
        (w - Vec3::new(1.0 - 1.0, 2.0 + 0.5, 3.0 - 2.0)).length() < 1e-5,
        "{w}"
    );

    h.qform_code = 0;
    write_nifti(&p, &h, &data);
    let m = load_volume(&p).unwrap().world_from_index;
    assert_eq!(m, Mat4::from_scale(Vec3::splat(0.5)));
}

#[test]
fn broken_nifti_files_are_refused_with_file_and_field() {
    let dir = temp_dir("broken");
    let h = Header::new([8, 8, 8], 16, 32);
    let good: Vec<u8> = (0..512).flat_map(|i| (i as f32).to_le_bytes()).collect();

    let full = {
        let mut b = h.bytes();
        b.extend_from_slice(&good);
        b
    };
    let p = dir.join("truncated.nii");
    std::fs::write(&p, &full[..full.len() - 100]).unwrap();
    let e = err(&p);
    assert!(e.contains("truncated.nii") && e.contains("bytes"), "{e}");

    let p = dir.join("truncated.nii.gz");
    write_maybe_gz(&p, &full[..full.len() - 100]);
    let e = err(&p);
    assert!(
        e.contains("truncated.nii.gz") && e.contains("voxel data"),
        "{e}"
    );

    let p = dir.join("short-header.nii");
    std::fs::write(&p, &full[..200]).unwrap();
    assert!(err(&p).contains("header"));

    // Flip bytes in the middle of the deflate stream.
    let p = dir.join("corrupt.nii.gz");
    write_maybe_gz(&p, &full);
    let mut gz = std::fs::read(&p).unwrap();
    let mid = gz.len() / 2;
    for b in &mut gz[mid..mid + 16] {
        *b ^= 0x5a;
    }
    std::fs::write(&p, &gz).unwrap();
    let e = err(&p);
    assert!(e.contains("corrupt.nii.gz"), "{e}");

    let mut bad = h.clone();
    bad.dim[2] = 0;
    let p = dir.join("zero.nii");
    write_nifti(&p, &bad, &good);
    assert!(err(&p).contains("dim[2]"), "{}", err(&p));

    let mut huge = h.clone();
    huge.dim[1..4].copy_from_slice(&[16000, 16000, 16000]);
    let p = dir.join("huge.nii.gz");
    write_nifti(&p, &huge, &good);
    let e = err(&p);
    assert!(e.contains("huge.nii.gz") && e.contains("dim"), "{e}");

    let mut unk = h.clone();
    unk.datatype = 1792; // complex128
    unk.bitpix = 128;
    let p = dir.join("complex.nii");
    write_nifti(&p, &unk, &good);
    assert!(err(&p).contains("datatype"), "{}", err(&p));

    let mut sing = h.clone();
    sing.srow = [
        [1.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ];
    let p = dir.join("singular.nii");
    write_nifti(&p, &sing, &good);
    let e = err(&p);
    assert!(e.contains("sform") && e.contains("singular"), "{e}");

    let mut nan = good.clone();
    nan[40..44].copy_from_slice(&f32::NAN.to_le_bytes());
    let p = dir.join("nan.nii");
    write_nifti(&p, &h, &nan);
    let e = err(&p);
    assert!(e.contains("NaN") && e.contains("index 10"), "{e}");
}

#[test]
fn raw_with_sidecar_and_its_errors() {
    let dir = temp_dir("raw");
    let data: Vec<u8> = (0..24u16).flat_map(|v| v.to_be_bytes()).collect();
    std::fs::write(dir.join("v.raw"), &data).unwrap();
    std::fs::write(
        dir.join("v.raw.json"),
        r#"{"dims":[2,3,4],"type":"u16","endianness":"big","spacing_mm":[0.5,1,2]}"#,
    )
    .unwrap();
    let v = load_volume(&dir.join("v.raw")).unwrap();
    assert_eq!(v.dims, [2, 3, 4]);
    assert_eq!(v.voxel(1, 2, 3), 23.0);
    assert_eq!(v.spacing_mm(), Vec3::new(0.5, 1.0, 2.0));

    std::fs::write(
        dir.join("w.json"),
        r#"{"file":"v.raw","dims":[2,3,5],"type":"u16"}"#,
    )
    .unwrap();
    let e = err(&dir.join("w.json"));
    assert!(e.contains("v.raw") && e.contains("48 bytes"), "{e}");

    std::fs::write(
        dir.join("t.json"),
        r#"{"file":"v.raw","dims":[2,3,4],"type":"c64"}"#,
    )
    .unwrap();
    assert!(err(&dir.join("t.json")).contains("type"));

    std::fs::write(
        dir.join("s.json"),
        r#"{"file":"v.raw","dims":[2,3,4],"type":"u16","spacing_mm":[1,0,1]}"#,
    )
    .unwrap();
    assert!(err(&dir.join("s.json")).contains("spacing_mm"));

    std::fs::write(dir.join("j.json"), "{\"dims\": [2,3,4],\n \"type\": 7}").unwrap();
    let e = err(&dir.join("j.json"));
    assert!(e.contains("line 2"), "{e}");

    assert!(err(&dir.join("nope.raw")).contains("sidecar"));
    assert!(err(&dir.join("x.vtk")).contains("unknown volume format"));

    // 1e39 parses (as f64) but is infinite as f32.
    for (k, (field, value)) in [
        ("value_scale", "0"),
        ("value_scale", "1e39"),
        ("value_offset", "-1e39"),
    ]
    .into_iter()
    .enumerate()
    {
        let name = format!("bad-{k}.json");
        std::fs::write(
            dir.join(&name),
            format!(r#"{{"file":"v.raw","dims":[2,3,4],"type":"u16","{field}":{value}}}"#),
        )
        .unwrap();
        let e = err(&dir.join(&name));
        assert!(
            e.contains(field) && e.contains("finite"),
            "{field} {value}: {e}"
        );
    }
}

/// A volume written by `write_raw` loads back with the same voxels, type, placement and
/// physical values, for every storage type, and leaves no temporary file.
#[test]
fn written_raw_volumes_load_back_unchanged() {
    use lumivol_core::raw_io::write_raw;
    use lumivol_core::volume::VolumeData;
    let dir = temp_dir("raw-write");
    let affine = Mat4::from_translation(Vec3::new(-3.0, 7.5, 2.0))
        * Mat4::from_rotation_z(0.4)
        * Mat4::from_scale(Vec3::new(-1.25, 0.5, 2.0));
    let n = 2 * 3 * 4;
    let stores = [
        Voxels::U8((0..n).map(|i| (i * 10) as u8).collect()),
        Voxels::U16((0..n).map(|i| (i * 2000) as u16).collect()),
        Voxels::I16((0..n).map(|i| (i as i16 - 12) * 900).collect()),
        Voxels::F32((0..n).map(|i| (i as f32 - 5.5) * 0.37).collect()),
    ];
    for (k, voxels) in stores.into_iter().enumerate() {
        let mut v = VolumeData::new("v", [2, 3, 4], voxels, affine).unwrap();
        v.value_scale = 0.5 + k as f32;
        v.value_offset = -1024.0 * k as f32;
        let raw = dir.join(format!("v{k}.raw"));
        write_raw(&v, &raw).unwrap();
        let back = load_volume(&raw).unwrap();
        assert_eq!(back.dims, v.dims);
        assert_eq!(back.voxels, v.voxels, "store {k}");
        assert_eq!(back.world_from_index, v.world_from_index, "store {k}");
        assert_eq!(back.voxel(1, 2, 3), v.voxel(1, 2, 3), "store {k}");
        assert_eq!(back.value_range(), v.value_range(), "store {k}");
    }
    let left: Vec<_> = std::fs::read_dir(&*dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
