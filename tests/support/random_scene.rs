//! Random small scenes for property tests, shared by the CPU stability tests and the
//! GPU = CPU property test: 1–8 volumes with random affines (flips, shears, spacings
//! from 0.05 to 20 mm), random transfer functions, camera (sometimes inside a volume)
//! and light, and quality settings scaled to the scene so each render stays cheap.
#![allow(dead_code)]

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};
use lumivol_core::camera::Camera;
use lumivol_core::clip::{ClipPlane, CropBox};
use lumivol_core::transfer::{ControlPoint, TransferFunction};
use lumivol_core::volume::{VolumeData, Voxels};
use lumivol_core::{Scene, SceneVolume};
use proptest::prelude::*;

/// Everything a random volume is made from.
#[derive(Clone, Debug)]
pub struct VolumeSpec {
    pub dims: [u32; 3],
    pub log_spacing: [f32; 3],
    pub flips: [bool; 3],
    pub shear: [f32; 3],
    pub rotation: [f32; 4],
    pub offset: [f32; 3],
    pub seed: u32,
    pub tf: Vec<(f32, [f32; 3], f32, f32)>,
    pub density: f32,
}

/// Everything a random scene is made from.
#[derive(Clone, Debug)]
pub struct SceneSpec {
    pub volumes: Vec<VolumeSpec>,
    pub view_dir: [f32; 3],
    pub distance: f32,
    pub light: [f32; 3],
    pub g: f32,
    pub steps_per_extent: f32,
    /// A clip plane: its normal and its offset from the scene's centre (fraction of the
    /// diagonal), in about a third of the scenes; it cuts the volumes whose seed is even.
    pub clip: Option<([f32; 3], f32)>,
}

fn unit() -> impl Strategy<Value = f32> {
    0.0f32..=1.0
}

fn volume_spec() -> impl Strategy<Value = VolumeSpec> {
    (
        (
            prop::array::uniform3(1u32..10),
            prop::array::uniform3(-1.3f32..1.3),
            prop::array::uniform3(any::<bool>()),
        ),
        (
            prop::array::uniform3(-0.4f32..0.4),
            prop::array::uniform4(-1.0f32..1.0),
            prop::array::uniform3(-0.5f32..0.5),
        ),
        any::<u32>(),
        prop::collection::vec(
            (unit(), prop::array::uniform3(unit()), unit(), unit()),
            1..5,
        ),
        -3.0f32..3.0,
    )
        .prop_map(
            |((dims, log_spacing, flips), (shear, rotation, offset), seed, mut tf, log_density)| {
                tf.sort_by(|a, b| a.0.total_cmp(&b.0));
                VolumeSpec {
                    dims,
                    log_spacing,
                    flips,
                    shear,
                    rotation,
                    offset,
                    seed,
                    tf,
                    density: 10f32.powf(log_density),
                }
            },
        )
}

/// Scenes of 1 to `max_volumes` volumes.
pub fn scene_spec_up_to(max_volumes: usize) -> impl Strategy<Value = SceneSpec> {
    (
        prop::collection::vec(volume_spec(), 1..=max_volumes),
        prop::array::uniform3(-1.0f32..1.0),
        0.2f32..3.0,
        prop::array::uniform3(-1.0f32..1.0),
        -1.0f32..=1.0,
        8.0f32..60.0,
        prop::option::weighted(0.3, (prop::array::uniform3(-1.0f32..1.0), -0.3f32..0.3)),
    )
        .prop_map(
            |(volumes, view_dir, distance, light, g, steps_per_extent, clip)| SceneSpec {
                volumes,
                view_dir,
                distance,
                light,
                g,
                steps_per_extent,
                clip,
            },
        )
}

/// Scenes of 1 to 8 volumes.
pub fn scene_spec() -> impl Strategy<Value = SceneSpec> {
    scene_spec_up_to(8)
}

fn hash(mut v: u32) -> f32 {
    v = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    v = ((v >> ((v >> 28) + 4)) ^ v).wrapping_mul(277_803_737);
    ((v >> 22) ^ v) as f32 / u32::MAX as f32
}

fn build_volume(i: usize, v: &VolumeSpec, scale: f32) -> VolumeData {
    let [nx, ny, nz] = v.dims;
    let c = Vec3::new(nx as f32 - 1.0, ny as f32 - 1.0, nz as f32 - 1.0) / 2.0;
    let mut vox = Vec::with_capacity((nx * ny * nz) as usize);
    for k in 0..nz {
        for j in 0..ny {
            for ii in 0..nx {
                let q = (Vec3::new(ii as f32, j as f32, k as f32) - c) / c.max(Vec3::ONE);
                let blob = (1.0 - q.length()).clamp(0.0, 1.0);
                let noise = hash(v.seed ^ (ii + 131 * j + 17_161 * k));
                vox.push(0.7 * blob + 0.3 * noise);
            }
        }
    }
    let s = |a: usize| 10f32.powf(v.log_spacing[a]) * if v.flips[a] { -1.0 } else { 1.0 };
    let q = Quat::from_xyzw(
        v.rotation[0],
        v.rotation[1],
        v.rotation[2],
        v.rotation[3] + 1e-3,
    )
    .normalize();
    let shear = Mat4::from_cols_array_2d(&[
        [1.0, 0.0, 0.0, 0.0],
        [v.shear[0], 1.0, 0.0, 0.0],
        [v.shear[1], v.shear[2], 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let lin = Mat4::from_quat(q) * shear * Mat4::from_scale(Vec3::new(s(0), s(1), s(2)));
    let centre = lin.transform_point3(c);
    let affine = Mat4::from_translation(Vec3::from(v.offset) * scale - centre) * lin;
    VolumeData::new(format!("random{i}"), v.dims, Voxels::F32(vox), affine)
        .expect("random volume is valid")
}

/// A crop box keeping from up to 44 % in to up to 44 % short of each end of every
/// axis, drawn from the bits of `seed` (a third of the volumes get one).
fn crop_from_seed(dims: [u32; 3], seed: u32) -> CropBox {
    let frac = |shift: u32| ((seed >> shift) & 7) as f32 / 16.0;
    let mut b = CropBox::whole(dims);
    for a in 0..3 {
        let top = b.max[a];
        b.min[a] = frac(4 + 6 * a as u32) * top;
        b.max[a] = (1.0 - frac(7 + 6 * a as u32)) * top;
    }
    b
}

/// Builds the scene: volumes, camera, light and settings scaled to the scene's size.
pub fn build(spec: &SceneSpec) -> Scene {
    // One length scale for offsets: the largest spacing times the largest dimension.
    let scale = spec
        .volumes
        .iter()
        .map(|v| {
            v.log_spacing
                .iter()
                .map(|l| 10f32.powf(*l))
                .fold(0.0, f32::max)
                * v.dims.iter().copied().max().unwrap() as f32
        })
        .fold(0.0, f32::max);
    let vols: Vec<SceneVolume> = spec
        .volumes
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let pts =
                v.tf.iter()
                    .map(|&(s, color, opacity, scatter)| ControlPoint {
                        s,
                        color,
                        opacity,
                        scatter,
                    })
                    .collect();
            let tf = TransferFunction::new(pts, 1.0).expect("sorted random TF");
            let mut sv = SceneVolume::new(Arc::new(build_volume(i, v, scale)), tf);
            sv.window = [0.0, 1.0];
            sv.density_scale = v.density;
            sv.clipped = v.seed % 2 == 0;
            sv.crop = (v.seed % 3 == 0).then(|| crop_from_seed(v.dims, v.seed));
            sv
        })
        .collect();
    let mut scene = Scene::with_auto_camera(vols);
    let (lo, hi) = scene.world_bounds().unwrap();
    let centre = 0.5 * (lo + hi);
    let extent = (hi - lo).length().max(1e-3);
    let dir = Vec3::from(spec.view_dir).try_normalize().unwrap_or(Vec3::Y);
    scene.camera = Camera::looking_at(centre, dir, spec.distance * extent, 40.0);
    scene.camera.up = if dir.z.abs() > 0.99 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    scene.light.direction = Vec3::from(spec.light)
        .try_normalize()
        .unwrap_or(Vec3::Z)
        .to_array();
    scene.settings.hg_g = spec.g;
    scene.settings.step_mm = extent / spec.steps_per_extent;
    scene.settings.shadow_step_mm = 2.0 * scene.settings.step_mm;
    scene.settings.scatter_radius_mm = extent / 20.0;
    scene.settings.surface_gradient = 10.0 / extent;
    if let Some((n, offset)) = spec.clip {
        let n = Vec3::from(n).try_normalize().unwrap_or(Vec3::X);
        scene.clip_planes = vec![ClipPlane::new(centre + offset * extent * n, n)];
    }
    scene
}

/// The largest radiance any of Phong, L1 or L2 can return for `scene`: albedo ≤ 1, so a
/// sample's source is at most `E (R_max + β P_max) + L_amb` with `R_max` the larger of the
/// BRDF's and HG's peaks and `P_max` HG's peak (L2's normalised weights add at most one
/// phase value); compositing is a convex combination of sources.
pub fn radiance_bound(scene: &Scene) -> f32 {
    let s = &scene.settings;
    let g = s.hg_g.abs().min(lumivol_core::phase::G_LIMIT);
    let hg_max = (1.0 + g) / (4.0 * PI * (1.0 - g) * (1.0 - g));
    let brdf_max = (1.0 - s.specular) / PI + s.specular * (s.shininess + 8.0) / (8.0 * PI);
    let e = scene.light.irradiance.iter().copied().fold(0.0, f32::max);
    let amb = scene.light.ambient.iter().copied().fold(0.0, f32::max);
    // L2's multiple-scattering gain at its largest over the albedo and the series ratio
    // (docs/method.md): `E·G/(4π)` from the light and `L_amb·G/2` from the environment
    // on top of single scattering, and the interreflection series on the surface
    // reflection, at most `E·f_max·K·q/(1 − q)` with `q` capped; l2-paper's scatter
    // estimate adds at most one more phase peak.
    let grid = (0..=50).flat_map(|i| (0..=50).map(move |j| (i as f32 / 50.0, j as f32 / 50.0)));
    let g_ms = grid
        .map(|(a, q)| lumivol_core::l2::ms_closure(a, q, s.hg_g).0)
        .fold(0.0, f32::max);
    let inter = lumivol_core::l2::interreflection(1.0);
    (e * (hg_max.max(brdf_max) + hg_max + g_ms / (4.0 * PI) + brdf_max * inter)
        + amb * (1.0 + g_ms / 2.0))
        * 1.0001
        + 1e-6
}

/// How much the optical depth changes per f32 ulp of position at the densest matter:
/// the largest extinction (per mm, majorant grids) times the ulp at the largest world
/// coordinate of the camera and the volumes' boxes. Near 1, rounding alone decides
/// whether a shadow ray starts inside or outside a lit layer.
pub fn optical_depth_per_ulp(scene: &Scene) -> f32 {
    let prepared = lumivol_core::prepared::PreparedScene::new(scene);
    let sigma = prepared
        .volumes
        .iter()
        .flat_map(|v| v.majorant.max_sigma.iter().copied())
        .fold(0.0, f32::max);
    let (lo, hi) = scene.world_bounds().unwrap();
    let r = Vec3::from(scene.camera.position)
        .abs()
        .max(lo.abs())
        .max(hi.abs())
        .max_element();
    sigma * r * f32::EPSILON
}
