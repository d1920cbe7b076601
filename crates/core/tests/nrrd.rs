//! NRRD: attached and detached data, raw, gzip and ascii, either endianness, RAS and LPS
//! spaces placed in the RAS world a NIfTI of the same scan uses; and refusals that name
//! the file and the field.

mod common;

use common::*;
use glam::{Mat4, Vec3, Vec4};
use lumivol_core::load::load_volume;
use lumivol_core::volume::VolumeData;

const DIMS: [u32; 3] = [5, 4, 3];

fn values() -> Vec<u16> {
    (0..60u16).map(|i| i * 7 + 1).collect()
}

/// An oblique RAS placement: a rotation, unequal spacings and an origin.
fn ras_affine() -> Mat4 {
    Mat4::from_translation(Vec3::new(-20.0, 31.5, 4.25))
        * Mat4::from_rotation_z(0.4)
        * Mat4::from_rotation_x(-0.2)
        * Mat4::from_scale(Vec3::new(0.9, 1.1, 2.5))
}

fn vec_text(v: Vec4) -> String {
    format!("({},{},{})", v.x, v.y, v.z)
}

/// The `space directions` and `space origin` lines of `affine` in `space` (LPS negates x
/// and y).
fn space_lines(affine: Mat4, lps: bool) -> String {
    let f = if lps {
        Vec4::new(-1.0, -1.0, 1.0, 1.0)
    } else {
        Vec4::ONE
    };
    let (c0, c1, c2, o) = (
        affine.x_axis * f,
        affine.y_axis * f,
        affine.z_axis * f,
        affine.w_axis * f,
    );
    let space = if lps {
        "left-posterior-superior"
    } else {
        "right-anterior-superior"
    };
    format!(
        "space: {space}\nspace directions: {} {} {}\nspace origin: {}\n",
        vec_text(c0),
        vec_text(c1),
        vec_text(c2),
        vec_text(o)
    )
}

fn header(ty: &str, encoding: &str, endian: &str, placement: &str) -> String {
    format!(
        "NRRD0004\n# written by lumivol's tests\ntype: {ty}\ndimension: 3\nsizes: 5 4 3\nencoding: {encoding}\n{endian}{placement}key:=value\n"
    )
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn assert_same_volume(v: &VolumeData, affine: Mat4, what: &str) {
    assert_eq!(v.dims, DIMS, "{what}");
    let got: Vec<f32> = (0..60).map(|i| v.voxels.get(i)).collect();
    let want: Vec<f32> = values().iter().map(|&x| x as f32).collect();
    assert_eq!(got, want, "{what}: voxels");
    for corner in [
        Vec3::ZERO,
        Vec3::new(4.0, 3.0, 2.0),
        Vec3::new(4.0, 0.0, 2.0),
    ] {
        let d = v
            .world_from_index
            .transform_point3(corner)
            .distance(affine.transform_point3(corner));
        assert!(d < 1e-3, "{what}: voxel {corner} is {d} mm off");
    }
}

#[test]
fn every_layout_reads_the_same_volume_in_the_same_world() {
    let d = temp_dir("nrrd");
    let le: Vec<u8> = values().iter().flat_map(|v| v.to_le_bytes()).collect();
    let be: Vec<u8> = values().iter().flat_map(|v| v.to_be_bytes()).collect();
    let a = ras_affine();
    // Attached, raw, little-endian, RAS.
    let mut attached =
        header("ushort", "raw", "endian: little\n", &space_lines(a, false)).into_bytes();
    attached.push(b'\n');
    attached.extend_from_slice(&le);
    std::fs::write(d.join("attached.nrrd"), &attached).unwrap();
    // Detached, gzip, big-endian, LPS (Slicer's usual), with a byte skip inside the gzip.
    let mut skipped = vec![9u8; 3];
    skipped.extend_from_slice(&be);
    std::fs::write(d.join("data.raw.gz"), gz(&skipped)).unwrap();
    let nhdr = header(
        "uint16",
        "gzip",
        "endian: big\nbyte skip: 3\n",
        &space_lines(a, true),
    ) + "data file: data.raw.gz\n";
    std::fs::write(d.join("detached.nhdr"), nhdr).unwrap();
    // Attached ascii with CRLF line ends.
    let text: Vec<String> = values().iter().map(|v| v.to_string()).collect();
    let ascii =
        (header("unsigned short", "ascii", "", &space_lines(a, false)) + "\n" + &text.join(" "))
            .replace('\n', "\r\n");
    std::fs::write(d.join("ascii.nrrd"), ascii).unwrap();
    for name in ["attached.nrrd", "detached.nhdr", "ascii.nrrd"] {
        let v = load_volume(&d.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_volume(&v, a, name);
        assert_eq!(v.source_type, "u16", "{name}");
    }
    assert_eq!(
        load_volume(&d.join("detached.nhdr")).unwrap().name,
        "detached"
    );
    // No space: spacings only.
    let mut plain = header("ushort", "raw", "endian: little\n", "spacings: 0.5 2 3\n").into_bytes();
    plain.push(b'\n');
    plain.extend_from_slice(&le);
    std::fs::write(d.join("plain.nrrd"), &plain).unwrap();
    let v = load_volume(&d.join("plain.nrrd")).unwrap();
    assert_same_volume(&v, Mat4::from_scale(Vec3::new(0.5, 2.0, 3.0)), "plain");
    // The same scan as NIfTI (sform = the RAS affine) lands in the same world.
    let mut h = Header::new([5, 4, 3], 512, 16);
    let rows = a.transpose().to_cols_array_2d();
    h.srow = [rows[0], rows[1], rows[2]];
    write_nifti(&d.join("same.nii"), &h, &le);
    let n = load_volume(&d.join("same.nii")).unwrap();
    let nrrd = load_volume(&d.join("detached.nhdr")).unwrap();
    let worst = (0..60u32)
        .map(|i| Vec3::new((i % 5) as f32, ((i / 5) % 4) as f32, (i / 20) as f32))
        .map(|p| {
            n.world_from_index
                .transform_point3(p)
                .distance(nrrd.world_from_index.transform_point3(p))
        })
        .fold(0.0f32, f32::max);
    println!("NIfTI against LPS NRRD: worst voxel centre {worst:e} mm apart");
    assert!(worst < 1e-3, "{worst} mm");
}

#[test]
fn broken_nrrd_files_name_the_file_and_field() {
    let d = temp_dir("nrrd-broken");
    let ok_space = space_lines(ras_affine(), false);
    let data = [0u8; 120];
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        ("magic.nrrd", b"NRRX0004\n".to_vec(), vec!["magic"]),
        ("type.nrrd", (header("int64", "raw", "endian: little\n", "") + "\n").into_bytes(), vec!["type", "int64"]),
        ("dim.nrrd", b"NRRD0004\ntype: uchar\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n".to_vec(), vec!["dimension"]),
        ("sizes.nrrd", b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 -1 4\nencoding: raw\n\n".to_vec(), vec!["sizes"]),
        ("zero.nrrd", b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 0 4\nencoding: raw\n\nx".to_vec(), vec!["dims.y"]),
        ("huge.nrrd", b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4000000 4000000 4000000\nencoding: raw\n\nx".to_vec(), vec!["dims"]),
        ("noendian.nrrd", (header("short", "raw", "", "") + "\n").into_bytes(), vec!["endian"]),
        ("encoding.nrrd", (header("uchar", "bzip2", "", "") + "\n").into_bytes(), vec!["encoding", "bzip2"]),
        ("space.nrrd", (header("uchar", "raw", "", "space: scanner-xyz\n") + "\n").into_bytes(), vec!["space", "scanner-xyz"]),
        ("dirs.nrrd", (header("uchar", "raw", "", "space: RAS\nspace directions: (1,0,0) (0,1,0)\n") + "\n").into_bytes(), vec!["space directions"]),
        ("singular.nrrd", (header("uchar", "raw", "", "space: RAS\nspace directions: (1,0,0) (2,0,0) (0,0,1)\n") + "\nx").into_bytes(), vec!["singular"]),
        ("origin.nrrd", (header("uchar", "raw", "", &ok_space.replace("space origin: (", "space origin: (NaN ")) + "\n").into_bytes(), vec!["space origin"]),
        ("spacings.nrrd", (header("uchar", "raw", "", "spacings: 1 0 1\n") + "\n").into_bytes(), vec!["spacings"]),
        ("nodata.nrrd", header("uchar", "raw", "", "").into_bytes(), vec!["data file"]),
        ("short.nrrd", [(header("ushort", "raw", "endian: little\n", "") + "\n").into_bytes(), data[..100].to_vec()].concat(), vec!["short.nrrd", "100 bytes", "120"]),
        ("gzip.nrrd", [(header("uchar", "gzip", "", "") + "\n").into_bytes(), b"\x1f\x8b\x08\x00garbage".to_vec()].concat(), vec!["gzip"]),
        ("float.nrrd", [(header("float", "raw", "endian: little\n", "") + "\n").into_bytes(), f32::NAN.to_le_bytes().repeat(60)].concat(), vec!["NaN"]),
        ("ascii.nrrd", (header("uchar", "ascii", "", "") + "\n1 2 three").into_bytes(), vec!["three"]),
        ("missing.nhdr", (header("uchar", "raw", "", "") + "data file: nowhere.raw\n").into_bytes(), vec!["nowhere.raw"]),
        ("list.nhdr", (header("uchar", "raw", "", "") + "data file: LIST\n").into_bytes(), vec!["data file", "LIST"]),
        ("line.nrrd", (header("uchar", "raw", "", "") + "garbage line\n\n").into_bytes(), vec!["header", "garbage line"]),
    ];
    for (name, bytes, needles) in cases {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = load_volume(&p).expect_err(name).to_string();
        for n in needles {
            assert!(e.contains(n), "{name}: {e:?} lacks {n:?}");
        }
    }
}
