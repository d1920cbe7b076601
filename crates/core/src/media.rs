//! The media L2's multiple-scattering scales are fitted on (`examples/fit_ms.rs`) and
//! tested on (`tests/multiple_scattering.rs`): none of them is a study scene. Each is a
//! 40³ volume with one grey albedo, lit from a slant, ambient off.

use std::sync::Arc;

use glam::{Mat4, Vec3};

use crate::scene::{Scene, SceneVolume};
use crate::transfer::{ControlPoint, TransferFunction};
use crate::volume::{VolumeData, Voxels};

/// The shape and density of a fitting medium.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MsShape {
    /// A homogeneous ball 32 mm across, σ ≈ 0.51/mm (16 optical depths across).
    Ball,
    /// The same ball with its density modulated by a product of sines (0..1).
    NoiseBall,
    /// A ball 12 mm across at the same σ (6 optical depths across).
    SmallBall,
    /// A ball 128 mm across (4 mm voxels), σ ≈ 0.06/mm with a mild modulation: large and
    /// thin, about 7 optical depths across, like a translucent head.
    LargeBall,
    /// A lumpy opaque blob with folds, a 4 mm boundary ramp and σ ≈ 4/mm past it:
    /// surfaces that see each other.
    Blob,
}

impl MsShape {
    /// A short name for printing.
    pub fn name(self) -> &'static str {
        match self {
            MsShape::Ball => "ball",
            MsShape::NoiseBall => "noise ball",
            MsShape::SmallBall => "small ball",
            MsShape::LargeBall => "large ball",
            MsShape::Blob => "blob",
        }
    }

    /// The scalar field (0..1) at voxel index `p`.
    fn field(self, p: Vec3) -> f32 {
        let c = Vec3::splat(19.5);
        let noise = (p.x * 0.45).sin() * (p.y * 0.37).cos() * (p.z * 0.29 + 1.0).sin();
        let ball = |r: f32| ((r - p.distance(c)) + 0.5).clamp(0.0, 1.0);
        match self {
            MsShape::Ball => ball(16.0),
            MsShape::NoiseBall => ball(16.0) * (0.5 + 0.5 * noise),
            MsShape::SmallBall => ball(6.0),
            MsShape::LargeBall => ball(16.0) * (0.75 + 0.25 * noise),
            MsShape::Blob => {
                let d = p - c;
                let lumps = (d.x * 0.5).sin() * (d.y * 0.43).sin()
                    + (d.z * 0.61 + 0.7).sin() * (d.x * 0.3).cos();
                ((13.0 + 3.5 * lumps - d.length()) * 0.25 + 0.5).clamp(0.0, 1.0)
            }
        }
    }
}

/// The scene of one fitting medium: `shape` with grey `albedo`, HG asymmetry `g` and
/// scatter fraction `beta` (β = 1: pure volume scattering; β = 0: surfaces where the
/// gradient is strong).
pub fn ms_medium(shape: MsShape, albedo: f32, g: f32, beta: f32) -> Scene {
    let n = 40u32;
    let mut v = Vec::with_capacity((n * n * n) as usize);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                v.push(shape.field(Vec3::new(i as f32, j as f32, k as f32)));
            }
        }
    }
    let voxel_mm = if shape == MsShape::LargeBall {
        4.0
    } else {
        1.0
    };
    let affine = Mat4::from_scale(Vec3::splat(voxel_mm));
    let data = VolumeData::new("medium", [n; 3], Voxels::F32(v), affine).expect("valid medium");
    let p = |s, o| ControlPoint {
        s,
        color: [albedo; 3],
        opacity: o,
        scatter: beta,
    };
    let points = match shape {
        MsShape::Ball | MsShape::NoiseBall | MsShape::SmallBall => {
            vec![p(0.0, 0.0), p(0.05, 0.02), p(1.0, 0.4)]
        }
        MsShape::LargeBall => vec![p(0.0, 0.0), p(0.05, 0.003), p(1.0, 0.06)],
        MsShape::Blob => vec![p(0.0, 0.0), p(0.4, 0.0), p(0.6, 0.98), p(1.0, 0.98)],
    };
    let tf = TransferFunction::new(points, 1.0).expect("valid TF");
    let mut sv = SceneVolume::new(Arc::new(data), tf);
    sv.window = [0.0, 1.0];
    let mut scene = Scene::with_auto_camera(vec![sv]);
    scene.light.direction = [0.6, 0.3, 0.75];
    scene.light.ambient = [0.0; 3];
    scene.settings.hg_g = g;
    scene
}

/// Every fitting medium as `(shape, albedo, g, β)`: the two 32 mm balls over albedo
/// {0.5, 0.8, 0.95} × g {0, 0.3, 0.7}; the small and the large ball at g = 0.3; the
/// blob with β = 0 (g = 0) and β = 0.5 (g = 0.3), over the same albedos.
pub fn ms_fit_media() -> Vec<(MsShape, f32, f32, f32)> {
    let mut media = Vec::new();
    for shape in [MsShape::Ball, MsShape::NoiseBall] {
        for albedo in [0.5f32, 0.8, 0.95] {
            for g in [0.0f32, 0.3, 0.7] {
                media.push((shape, albedo, g, 1.0));
            }
        }
    }
    for albedo in [0.5f32, 0.8, 0.95] {
        media.push((MsShape::SmallBall, albedo, 0.3, 1.0));
        media.push((MsShape::LargeBall, albedo, 0.3, 1.0));
        media.push((MsShape::Blob, albedo, 0.0, 0.0));
        media.push((MsShape::Blob, albedo, 0.3, 0.5));
    }
    media
}
