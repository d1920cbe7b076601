//! Broken files handed to the command line: each exits 1 with a message that names the
//! file and the field, never a panic (exit 101), and nothing is written.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::process::Command;

use common::{Header, temp_dir, write_maybe_gz, write_nifti};

fn refused(args: &[&str], needles: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_lumivol"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{args:?}: exit {:?}, stderr {err}",
        o.status.code()
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn broken_volume_files() {
    let d = temp_dir("hostile");
    let h = Header::new([4, 4, 4], 16, 32);
    let good: Vec<u8> = (0..64).flat_map(|i| (i as f32).to_le_bytes()).collect();
    let mut full = h.bytes();
    full.extend_from_slice(&good);

    let p = d.join("truncated.nii.gz");
    write_maybe_gz(&p, &full[..full.len() - 40]);
    refused(&["info", s(&p)], &["truncated.nii.gz", "voxel data"]);

    let p = d.join("corrupt.nii.gz");
    write_maybe_gz(&p, &full);
    let mut gz = std::fs::read(&p).unwrap();
    let n = gz.len();
    gz[n / 2] ^= 0xff;
    gz[n / 2 + 1] ^= 0x0f;
    std::fs::write(&p, &gz).unwrap();
    refused(&["info", s(&p)], &["corrupt.nii.gz"]);

    let mut lying = h.clone();
    lying.vox_offset = 100_000.0;
    let p = d.join("lying-offset.nii");
    write_nifti(
        &p,
        &Header {
            vox_offset: 352.0,
            ..lying.clone()
        },
        &good,
    );
    let mut bytes = std::fs::read(&p).unwrap();
    bytes[108..112].copy_from_slice(&100_000f32.to_le_bytes());
    std::fs::write(&p, &bytes).unwrap();
    refused(&["info", s(&p)], &["lying-offset.nii"]);

    let mut huge = h.clone();
    huge.dim[1..4].copy_from_slice(&[16384, 16384, 16384]);
    let p = d.join("overflow.nii");
    write_nifti(&p, &huge, &good);
    refused(&["info", s(&p)], &["overflow.nii", "dim"]);

    for (name, bad) in [("nan.nii", f32::NAN), ("inf.nii", f32::INFINITY)] {
        let mut v = good.clone();
        v[8..12].copy_from_slice(&bad.to_le_bytes());
        let p = d.join(name);
        write_nifti(&p, &h, &v);
        refused(
            &["render", s(&p), "--out", s(&d.join("x.png"))],
            &[name, "voxel data", "NaN or infinite"],
        );
    }

    for (name, srow) in [
        (
            "singular.nii",
            [
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ],
        ),
        (
            "nonfinite.nii",
            [
                [f32::NAN, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ],
        ),
    ] {
        let p = d.join(name);
        write_nifti(&p, &Header { srow, ..h.clone() }, &good);
        refused(&["info", s(&p)], &[name, "sform"]);
    }

    std::fs::write(d.join("v.raw"), vec![0u8; 10]).unwrap();
    std::fs::write(
        d.join("v.raw.json"),
        r#"{"dims":[65536,65536,65536],"type":"u8"}"#,
    )
    .unwrap();
    refused(&["info", s(&d.join("v.raw"))], &["v.raw.json", "dims"]);
    assert!(!d.join("x.png").exists());
}

#[test]
fn broken_scene_files() {
    let d = temp_dir("hostile-scene");
    write_nifti(&d.join("a.nii"), &Header::new([4, 4, 4], 2, 8), &[7u8; 64]);
    let cases = [
        (
            "unsorted.json",
            r#"{"volumes":[{"path":"a.nii","transfer_function":{"points":[{"s":0.6,"color":[1,1,1],"opacity":0.5},{"s":0.1,"color":[1,1,1],"opacity":0.5}]}}]}"#,
            "points[1].s",
        ),
        (
            "nan-point.json",
            r#"{"volumes":[{"path":"a.nii","transfer_function":{"points":[{"s":0.5,"color":[1,1,1],"opacity":-1}]}}]}"#,
            "points[0].opacity",
        ),
        (
            "types.json",
            r#"{"volumes":[{"path":"a.nii","density_scale":"high"}]}"#,
            "line 1",
        ),
        (
            "settings.json",
            r#"{"volumes":[{"path":"a.nii"}],"settings":{"step_mm":0}}"#,
            "settings.step_mm",
        ),
    ];
    for (name, text, field) in cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        refused(
            &["render", s(&p), "--out", s(&d.join("y.png"))],
            &[name, field],
        );
    }
    assert!(!d.join("y.png").exists());
}
