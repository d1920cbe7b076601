//! Built-in scenes that need no files.
//!
//! - `mni` (the default): the MNI152 T1 template and the FA map in MNI space (shipped
//!   in `assets/mni` and compiled into the binary), the paper's MRI + DTI case: a clip
//!   plane opens the T1's near half so that the FA's white-matter tracts show inside
//!   it, as in the poster's Figure 2.
//! - `pair`: a Marschner–Lobb field and an ellipsoidal shell, two procedural volumes
//!   with different spacings, a rotation, one flipped axis and an offset, intersecting
//!   in world space.
//! - `tiles-N`, N = 1, 2, 4, …, 64: one 64³ Marschner–Lobb field cut into N disjoint
//!   volumes side by side across the view ([`tiles_scene`]), the same image for every
//!   N: what frame time costs per volume when each pixel meets about one.

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Mat4, Vec3};

use crate::error::{Error, Result};
use crate::scene::{Scene, SceneVolume};
use crate::transfer::{ControlPoint, TransferFunction};
use crate::volume::{VolumeData, Voxels};

/// The names [`demo_scene`] knows; the first is the default.
pub const DEMOS: &[&str] = &["mni", "pair", "tiles-N"];

/// The volume counts of the `tiles-N` demo ([`tiles_scene`]).
pub const TILE_COUNTS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];

/// The built-in scene `name`.
pub fn demo_scene(name: &str) -> Result<Scene> {
    match name {
        "pair" => Ok(pair_scene()),
        #[cfg(feature = "io")]
        "mni" => mni_scene(),
        #[cfg(not(feature = "io"))]
        "mni" => Err(Error::invalid(
            "--demo",
            "the mni demo's data needs lumivol-core's io feature",
        )),
        other if other.starts_with("tiles-") => {
            let n = other["tiles-".len()..].parse::<u32>().ok();
            match n.filter(|n| TILE_COUNTS.contains(n)) {
                Some(n) => Ok(tiles_scene(n)),
                None => Err(Error::invalid(
                    "--demo",
                    format!("{other:?}: the tiles demo takes N in {TILE_COUNTS:?}"),
                )),
            }
        }
        other => Err(Error::invalid(
            "--demo",
            format!("unknown demo {other:?}; known demos: {}", DEMOS.join(", ")),
        )),
    }
}

/// The Marschner–Lobb test signal on `[−1,1]³` (f_M = 6, α = 0.25), values in `[0,1]`.
pub fn marschner_lobb(p: Vec3) -> f32 {
    let (fm, alpha) = (6.0, 0.25);
    let r = (p.x * p.x + p.y * p.y).sqrt();
    let rho_r = (2.0 * PI * fm * (PI * r / 2.0).cos()).cos();
    (1.0 - (PI * p.z / 2.0).sin() + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))
}

/// `n³` voxels of the Marschner–Lobb field at `spacing` mm, centred on the origin and
/// turned 25° about z. f32 voxels.
pub fn marschner_lobb_volume(n: u32, spacing: f32) -> VolumeData {
    let mut v = Vec::with_capacity((n * n * n) as usize);
    let c = (n as f32 - 1.0) / 2.0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let p = (Vec3::new(i as f32, j as f32, k as f32) - c) / c;
                v.push(marschner_lobb(p));
            }
        }
    }
    let affine = Mat4::from_rotation_z(25f32.to_radians())
        * Mat4::from_scale(Vec3::splat(spacing))
        * Mat4::from_translation(Vec3::splat(-c));
    VolumeData::new("marschner-lobb", [n; 3], Voxels::F32(v), affine).expect("valid demo volume")
}

/// The `tiles-N` demo: a 64³ Marschner–Lobb field (1 mm voxels, f32) cut along x and
/// y into `n` (a [`TILE_COUNTS`] value) volumes of equal size, each with its own voxels
/// and affine, seen along −z so that they tile the view side by side and each pixel
/// meets about one. The pair's transfer function and light.
pub fn tiles_scene(n: u32) -> Scene {
    const N: u32 = 64;
    let field = marschner_lobb_volume(N, 1.0);
    let Voxels::F32(all) = &field.voxels else {
        unreachable!("marschner_lobb_volume is f32")
    };
    // 2^k tiles: x takes the odd halvings, y the even ones (8 × 8 at 64).
    let k = n.trailing_zeros();
    let (nx, ny) = (1u32 << k.div_ceil(2), 1u32 << (k / 2));
    let (w, h) = (N / nx, N / ny);
    let c = (N as f32 - 1.0) / 2.0;
    let mut volumes = Vec::new();
    for ty in 0..ny {
        for tx in 0..nx {
            let mut v = Vec::with_capacity((w * h * N) as usize);
            for z in 0..N {
                for y in ty * h..(ty + 1) * h {
                    let row = ((z * N + y) * N) as usize;
                    v.extend_from_slice(
                        &all[row + (tx * w) as usize..row + ((tx + 1) * w) as usize],
                    );
                }
            }
            let origin = Vec3::new((tx * w) as f32 - c, (ty * h) as f32 - c, -c);
            let data = VolumeData::new(
                format!("tile-{tx}-{ty}"),
                [w, h, N],
                Voxels::F32(v),
                Mat4::from_translation(origin),
            )
            .expect("valid tile");
            let mut sv = SceneVolume::new(Arc::new(data), pair_field_tf());
            sv.window = [0.0, 1.0];
            volumes.push(sv);
        }
    }
    let mut scene = Scene::with_auto_camera(volumes);
    let (lo, hi) = scene.world_bounds().expect("has volumes");
    scene.camera = crate::camera::Camera::framing(lo, hi, Vec3::Z, scene.camera.fov_y_deg);
    scene.camera.up = [0.0, 1.0, 0.0];
    scene.light.direction = [0.5, -0.3, 0.8];
    scene
}

/// An ellipsoidal shell of u8 voxels (peak 220) filling `dims`, placed with its x axis
/// flipped, anisotropic `spacing` (mm) and its centre at `centre` (mm).
pub fn shell_volume(dims: [u32; 3], spacing: Vec3, centre: Vec3) -> VolumeData {
    let mut v = Vec::with_capacity(dims.iter().product::<u32>() as usize);
    let half = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) / 2.0;
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let q = (Vec3::new(i as f32, j as f32, k as f32) + 0.5 - half) / half;
                let d = (q.length() - 0.72) / 0.09;
                v.push((220.0 * (-d * d).exp()) as u8);
            }
        }
    }
    let c = Vec3::new(
        dims[0] as f32 - 1.0,
        dims[1] as f32 - 1.0,
        dims[2] as f32 - 1.0,
    ) / 2.0;
    let affine = Mat4::from_translation(centre)
        * Mat4::from_scale(Vec3::new(-spacing.x, spacing.y, spacing.z))
        * Mat4::from_translation(-c);
    VolumeData::new("shell", dims, Voxels::U8(v), affine).expect("valid demo volume")
}

/// The pair demo's transfer function for the Marschner–Lobb field: a thin orange shell
/// at s = 0.5.
fn pair_field_tf() -> TransferFunction {
    let cp = |s, color, opacity, scatter| ControlPoint {
        s,
        color,
        opacity,
        scatter,
    };
    TransferFunction::new(
        vec![
            cp(0.0, [0.0; 3], 0.0, 0.0),
            cp(0.42, [0.95, 0.6, 0.3], 0.0, 0.3),
            cp(0.5, [0.95, 0.65, 0.35], 0.8, 0.2),
            cp(0.58, [1.0, 0.85, 0.6], 0.0, 0.3),
            cp(1.0, [1.0, 0.85, 0.6], 0.0, 0.3),
        ],
        1.0,
    )
    .expect("valid demo TF")
}

fn pair_scene() -> Scene {
    let ml = Arc::new(marschner_lobb_volume(64, 1.25));
    let shell = Arc::new(shell_volume(
        [56, 48, 60],
        Vec3::new(1.4, 1.6, 1.3),
        Vec3::new(25.0, 10.0, 5.0),
    ));
    let mut a = SceneVolume::new(ml, pair_field_tf());
    a.window = [0.0, 1.0];
    let mut b = SceneVolume::new(
        shell,
        TransferFunction::preset("translucent").expect("preset"),
    );
    b.window = [0.0, 220.0];
    let mut scene = Scene::with_auto_camera(vec![a, b]);
    scene.light.direction = [0.5, -0.3, 0.8];
    scene
}

#[cfg(feature = "io")]
const T1_GZ: &[u8] = include_bytes!("../../../assets/mni/t1.nii.gz");
#[cfg(feature = "io")]
const FA_GZ: &[u8] = include_bytes!("../../../assets/mni/fa.nii.gz");

/// The MNI T1 + FA pair as the study and benchmarks use it, whatever the demo's look:
/// `mri-t1` and `fa` presets, FA window [0, 1], the framing camera, light
/// (0.3, −0.6, 0.75), no clip planes. The study swaps in its own TFs and T1 window.
#[cfg(feature = "io")]
pub fn mni_pair() -> Result<Scene> {
    let load = |name: &str, bytes: &'static [u8]| {
        let path = std::path::Path::new(name);
        crate::nifti_io::read_nifti(path, bytes, bytes.len() as u64).map(Arc::new)
    };
    let t1 = load("assets/mni/t1.nii.gz", T1_GZ)?;
    let fa = load("assets/mni/fa.nii.gz", FA_GZ)?;
    // The T1's window comes from its histogram (`mri-t1` over [min, 99.5th
    // percentile]): its brain lies at 120–240 of the u8 range, so grey and white matter
    // differ in opacity and colour instead of both saturating.
    let mut a = SceneVolume::new_auto(t1);
    a.name = "mni-t1".into();
    let mut b = SceneVolume::new(fa, TransferFunction::preset("fa")?);
    b.name = "mni-fa".into();
    b.window = [0.0, 1.0];
    let mut scene = Scene::with_auto_camera(vec![a, b]);
    scene.light.direction = [0.3, -0.6, 0.75];
    Ok(scene)
}

/// The `mni` demo: [`mni_pair`] opened by a clip plane so that the FA's tracts show
/// inside the T1.
#[cfg(feature = "io")]
fn mni_scene() -> Result<Scene> {
    let mut scene = mni_pair()?;
    // FA below 0.3 (grey matter, CSF) stays clear: the tracts show, not a haze.
    scene.volumes[1].window = [0.3, 1.0];
    scene.volumes[1].clipped = false;
    // Closer than the boxes' framing, whose corners are empty; from behind, left, above.
    let centre = Vec3::new(0.0, -18.0, 18.0);
    let dir = Vec3::new(0.35, -1.0, 0.3).normalize();
    scene.camera = crate::camera::Camera::looking_at(centre, dir, 400.0, 30.0);
    // Through the brain's centre, facing away from the camera: the T1's near half goes.
    scene.clip_planes = vec![crate::clip::ClipPlane::new(centre, -dir)];
    Ok(scene)
}

/// The window on the MNI T1 (u8) for the step TFs of [`tf_pairs`]: their edge (s 0.3–0.36)
/// then falls at raw 180–186, the grey/white-matter boundary, so the brain shows its
/// structure; a window of [0, 110] would saturate about 92 % of the brain's voxels.
pub const MNI_T1_STEP_WINDOW: [f32; 2] = [150.0, 250.0];

/// A transfer function over `s`: zero below 0.3, `opacity` and scatter fraction `beta`
/// above 0.36 (the benchmark's and study's building block).
pub fn step_tf(color: [f32; 3], opacity: f32, beta: f32) -> TransferFunction {
    let p = |s, o| ControlPoint {
        s,
        color,
        opacity: o,
        scatter: beta,
    };
    TransferFunction::new(
        vec![p(0.0, 0.0), p(0.3, 0.0), p(0.36, opacity), p(1.0, opacity)],
        1.0,
    )
    .expect("valid TF")
}

/// The paper's four transfer-function pairs for two volumes: T1 both opaque, T2 one
/// opaque and one translucent, T3 both half opaque and half scattering (β = 0.5), T4 both
/// translucent. Each entry: (label, TF of the first volume, TF of the second).
pub fn tf_pairs() -> Vec<(&'static str, TransferFunction, TransferFunction)> {
    let (warm, cool) = ([0.95, 0.8, 0.65], [0.6, 0.75, 0.95]);
    let opaque = |c| step_tf(c, 1.0, 0.0);
    let half = |c| step_tf(c, 0.5, 0.5);
    let translucent = |c| step_tf(c, 0.05, 1.0);
    vec![
        ("T1 both opaque", opaque(warm), opaque(cool)),
        ("T2 opaque + translucent", opaque(warm), translucent(cool)),
        ("T3 both half scattering", half(warm), half(cool)),
        ("T4 both translucent", translucent(warm), translucent(cool)),
    ]
}
