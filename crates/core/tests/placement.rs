//! Volumes are placed in world space by their affines, never by their index grids.

mod common;

use common::*;
use glam::Vec3;
use lumivol_core::load::load_volume;
use lumivol_core::volume::VolumeData;

/// Centroids (world mm, and index-grid position as if one voxel were 1 mm) of the
/// voxels whose value exceeds `threshold`.
fn centroids(v: &VolumeData, threshold: f32) -> (Vec3, Vec3) {
    let (mut w, mut g, mut n) = (glam::DVec3::ZERO, glam::DVec3::ZERO, 0.0f64);
    for k in 0..v.dims[2] as i32 {
        for j in 0..v.dims[1] as i32 {
            for i in 0..v.dims[0] as i32 {
                if v.voxel(i, j, k) > threshold {
                    let p = Vec3::new(i as f32, j as f32, k as f32);
                    w += v.world_from_index.transform_point3(p).as_dvec3();
                    g += p.as_dvec3();
                    n += 1.0;
                }
            }
        }
    }
    ((w / n).as_vec3(), (g / n).as_vec3())
}

/// The acceptance test of the loader: the MNI T1 (RAS, 1 mm) and the FA map (LAS,
/// 1.25 mm) overlap in world space (brain centroids within 5 mm), while their index
/// grids would put them tens of millimetres apart. It reads the copies shipped in
/// `assets/mni`, which the `mni` demo compiles in, so it never skips.
#[test]
fn mni_t1_and_fa_overlap_in_world_space() {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/mni");
    let t1 = load_volume(&assets.join("t1.nii.gz")).unwrap();
    let fa = load_volume(&assets.join("fa.nii.gz")).unwrap();
    assert_eq!(t1.dims, [197, 233, 189]);
    assert_eq!(fa.dims, [145, 174, 145]);
    assert!(fa.world_from_index.x_axis.x < 0.0, "FA is LAS: x flipped");
    let (wt, gt) = centroids(&t1, 20.0);
    let (wf, gf) = centroids(&fa, 0.05);
    println!(
        "world centroids T1 {wt} FA {wf}: {:.2} mm; index grids {:.1} mm apart",
        wt.distance(wf),
        gt.distance(gf)
    );
    assert!(wt.distance(wf) < 5.0, "world centroids {wt} {wf}");
    assert!(gt.distance(gf) > 20.0, "index-grid centroids {gt} {gf}");
}

/// An asymmetric blob written as RAS and as LAS (x flipped, other spacing) NIfTI files
/// lands at the same world point from both.
#[test]
fn flipped_axes_land_in_the_same_place() {
    let dir = temp_dir("flips");
    let target = Vec3::new(12.0, -7.0, 5.0);
    let blob = |x: Vec3| {
        let d = x - target;
        // Asymmetric: elongated along x, offset lobe at +y.
        let a = (-(d.x * d.x / 50.0 + d.y * d.y / 10.0 + d.z * d.z / 10.0)).exp();
        let b = (-((d - Vec3::new(0.0, 6.0, 0.0)).length_squared() / 4.0)).exp();
        (200.0 * (a + 0.5 * b)).min(255.0)
    };
    let lobe_centroid = |v: &VolumeData| centroids(v, 60.0).0;
    let mut results = Vec::new();
    for (name, srow) in [
        (
            "ras",
            [
                [1.0, 0.0, 0.0, -20.0],
                [0.0, 1.0, 0.0, -30.0],
                [0.0, 0.0, 1.0, -15.0],
            ],
        ),
        (
            "las",
            [
                [-1.5, 0.0, 0.0, 44.0],
                [0.0, 1.2, 0.0, -30.0],
                [0.0, 0.0, 0.8, -15.0],
            ],
        ),
        (
            "lps",
            [
                [-1.0, 0.0, 0.0, 40.0],
                [0.0, -1.0, 0.0, 20.0],
                [0.0, 0.0, 1.0, -15.0],
            ],
        ),
    ] {
        let mut h = Header::new([48, 48, 48], 2, 8);
        h.srow = srow;
        let mut bytes = Vec::new();
        for k in 0..48 {
            for j in 0..48 {
                for i in 0..48 {
                    let x = Vec3::new(
                        srow[0][0] * i as f32 + srow[0][3],
                        srow[1][1] * j as f32 + srow[1][3],
                        srow[2][2] * k as f32 + srow[2][3],
                    );
                    bytes.push(blob(x) as u8);
                }
            }
        }
        let p = dir.join(format!("{name}.nii.gz"));
        write_nifti(&p, &h, &bytes);
        let v = load_volume(&p).unwrap();
        results.push((name, lobe_centroid(&v), centroids(&v, 60.0).1));
    }
    for (name, c, _) in &results {
        assert!(
            c.distance(results[0].1) < 0.5,
            "{name}: {c} vs {}",
            results[0].1
        );
    }
    assert!(
        results[2].2.distance(results[0].2) > 5.0,
        "index grids differ"
    );
}
