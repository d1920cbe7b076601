//! Helpers shared by the core crate's integration tests: a NIfTI-1 writer for hand-made
//! (and hand-broken) files, small scenes, and image statistics.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};
use lumivol_core::Image;
use lumivol_core::scene::{Scene, SceneVolume};
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::volume::{VolumeData, Voxels};

/// The NIfTI-1 header fields the tests set; everything else is zero.
#[derive(Clone, Debug)]
pub struct Header {
    pub dim: [i16; 8],
    pub datatype: i16,
    pub bitpix: i16,
    pub pixdim: [f32; 8],
    pub vox_offset: f32,
    pub scl_slope: f32,
    pub scl_inter: f32,
    pub qform_code: i16,
    pub sform_code: i16,
    pub quatern: [f32; 3],
    pub qoffset: [f32; 3],
    pub srow: [[f32; 4]; 3],
    pub big_endian: bool,
}

impl Header {
    /// A 3-D header with an sform of `srow`.
    pub fn new(dims: [i16; 3], datatype: i16, bitpix: i16) -> Self {
        Header {
            dim: [3, dims[0], dims[1], dims[2], 1, 1, 1, 1],
            datatype,
            bitpix,
            pixdim: [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            vox_offset: 352.0,
            scl_slope: 1.0,
            scl_inter: 0.0,
            qform_code: 0,
            sform_code: 1,
            quatern: [0.0; 3],
            qoffset: [0.0; 3],
            srow: [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ],
            big_endian: false,
        }
    }

    /// The 352 bytes of header and empty extension.
    pub fn bytes(&self) -> Vec<u8> {
        let mut b = vec![0u8; 352];
        let be = self.big_endian;
        let mut put = |off: usize, v: &[u8]| b[off..off + v.len()].copy_from_slice(v);
        let i16b = |v: i16| if be { v.to_be_bytes() } else { v.to_le_bytes() };
        let i32b = |v: i32| if be { v.to_be_bytes() } else { v.to_le_bytes() };
        let f32b = |v: f32| if be { v.to_be_bytes() } else { v.to_le_bytes() };
        put(0, &i32b(348));
        for (i, d) in self.dim.iter().enumerate() {
            put(40 + 2 * i, &i16b(*d));
        }
        put(70, &i16b(self.datatype));
        put(72, &i16b(self.bitpix));
        for (i, p) in self.pixdim.iter().enumerate() {
            put(76 + 4 * i, &f32b(*p));
        }
        put(108, &f32b(self.vox_offset));
        put(112, &f32b(self.scl_slope));
        put(116, &f32b(self.scl_inter));
        put(252, &i16b(self.qform_code));
        put(254, &i16b(self.sform_code));
        for i in 0..3 {
            put(256 + 4 * i, &f32b(self.quatern[i]));
            put(268 + 4 * i, &f32b(self.qoffset[i]));
        }
        for (r, row) in self.srow.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                put(280 + 16 * r + 4 * c, &f32b(*v));
            }
        }
        put(344, b"n+1\0");
        b
    }
}

#[path = "../../../../tests/support/scratch.rs"]
mod scratch;
pub use scratch::Scratch;

/// A fresh temporary directory, unique per call, removed when dropped.
pub fn temp_dir(name: &str) -> Scratch {
    Scratch::new(&format!("test-{name}"))
}

/// Writes header + voxel bytes, gzip-compressed when the name ends in `.gz`.
pub fn write_nifti(path: &Path, h: &Header, voxels: &[u8]) {
    let mut all = h.bytes();
    all.resize(h.vox_offset.max(352.0) as usize, 0);
    all.extend_from_slice(voxels);
    write_maybe_gz(path, &all);
}

pub fn write_maybe_gz(path: &Path, bytes: &[u8]) {
    if path.to_string_lossy().ends_with(".gz") {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(bytes).unwrap();
        std::fs::write(path, enc.finish().unwrap()).unwrap();
    } else {
        std::fs::write(path, bytes).unwrap();
    }
}

/// A transfer function with one constant material above `s = 0.05`.
pub fn constant_tf(color: [f32; 3], opacity: f32, scatter: f32) -> TransferFunction {
    let p = |s, o| ControlPoint {
        s,
        color,
        opacity: o,
        scatter,
    };
    TransferFunction::new(vec![p(0.0, 0.0), p(0.05, opacity), p(1.0, opacity)], 1.0).unwrap()
}

/// Opacity rising linearly from 0 at `s = 0` to `opacity` at `s = 1`.
pub fn ramp_tf(color: [f32; 3], opacity: f32, scatter: f32) -> TransferFunction {
    let p = |s, o| ControlPoint {
        s,
        color,
        opacity: o,
        scatter,
    };
    TransferFunction::new(vec![p(0.0, 0.0), p(1.0, opacity)], 1.0).unwrap()
}

/// `n³` f32 voxels of `f(world point)` under `affine`.
pub fn field_volume(
    name: &str,
    dims: [u32; 3],
    affine: Mat4,
    f: impl Fn(Vec3) -> f32,
) -> VolumeData {
    let mut v = Vec::new();
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                v.push(f(
                    affine.transform_point3(Vec3::new(i as f32, j as f32, k as f32))
                ));
            }
        }
    }
    VolumeData::new(name, dims, Voxels::F32(v), affine).unwrap()
}

/// A ball of value 1 (radius `r` mm about `c`) with a one-voxel linear edge.
pub fn ball(c: Vec3, r: f32, edge_mm: f32) -> impl Fn(Vec3) -> f32 {
    move |x: Vec3| ((r - x.distance(c)) / edge_mm + 0.5).clamp(0.0, 1.0)
}

/// A scene of one volume with `tf`, window [0, 1].
pub fn single(data: VolumeData, tf: TransferFunction) -> Scene {
    let mut v = SceneVolume::new(Arc::new(data), tf);
    v.window = [0.0, 1.0];
    Scene::with_auto_camera(vec![v])
}

/// A homogeneous, half-scattering sphere (radius 16 mm, 40³ voxels of 1 mm) lit from
/// above, no ambient, 0.1 mm steps: where L1 must equal single scattering.
pub fn fine_step_sphere() -> Scene {
    let data = field_volume(
        "ball",
        [40; 3],
        Mat4::from_translation(Vec3::splat(-19.5)),
        ball(Vec3::ZERO, 16.0, 1.0),
    );
    let mut scene = single(data, constant_tf([0.9, 0.7, 0.5], 0.08, 0.5));
    scene.light.ambient = [0.0; 3];
    scene.light.direction = [0.6, 0.3, 0.75];
    scene.settings.step_mm = 0.1;
    scene.settings.shadow_step_mm = 0.1;
    scene
}

/// Root mean square of all rgb values.
pub fn rms(img: &Image) -> f64 {
    let s: f64 = img
        .pixels
        .iter()
        .flat_map(|p| &p[..3])
        .map(|v| (*v as f64).powi(2))
        .sum();
    (s / (3 * img.pixels.len()) as f64).sqrt()
}

/// The shared data folder beside the repository, if present.
pub fn shared_data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    d.exists().then_some(d)
}
