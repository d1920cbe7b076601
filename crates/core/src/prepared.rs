//! A scene made ready to render: matrices inverted, transfer functions baked, majorant
//! grids built. This is exactly what the GPU renderer uploads as uniforms and tables.

use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::camera::CameraFrame;
use crate::clip::keeps;
use crate::majorant::{BrickRanges, MajorantGrid};
use crate::scene::{Scene, SceneVolume};
use crate::settings::RenderSettings;
use crate::transfer::{Lut, window};
use crate::volume::{VolumeData, inside_box, sample_trilinear};

/// One visible volume, ready to sample.
pub struct PreparedVolume<'a> {
    /// The voxels and their placement.
    pub data: &'a VolumeData,
    /// Index coordinates from world millimetres.
    pub index_from_world: Mat4,
    /// Turns an index-space gradient into a world-space one (per mm): the transpose of
    /// the inverse of the affine's linear part.
    pub gradient_to_world: Mat3,
    /// Lower end of the value window (physical units).
    pub window_lo: f32,
    /// 1 / (window width).
    pub window_inv_width: f32,
    /// The baked transfer function.
    pub lut: Lut,
    /// Multiplies the LUT's extinction.
    pub density: f32,
    /// A conservative per-brick bound of extinction, for empty-space skipping and delta
    /// tracking.
    pub majorant: MajorantGrid,
    /// The clip planes' equations ([`crate::clip::ClipPlane::equation`]) that cut this
    /// volume: the scene's when it is `clipped`, none otherwise.
    pub clip: Vec<Vec4>,
    /// The index-space box `[box_lo, box_hi]` holding its matter: the grid's
    /// `[−½, n − ½]³`, or the part its crop box keeps.
    pub box_lo: Vec3,
    /// See `box_lo`.
    pub box_hi: Vec3,
}

/// A scene ready to render.
pub struct PreparedScene<'a> {
    /// The visible volumes, in scene order.
    pub volumes: Vec<PreparedVolume<'a>>,
    /// The camera's frame.
    pub camera: CameraFrame,
    /// Unit direction towards the light.
    pub light_dir: Vec3,
    /// Light irradiance, rgb.
    pub irradiance: Vec3,
    /// Ambient radiance, rgb.
    pub ambient: Vec3,
    /// Quality settings.
    pub settings: RenderSettings,
    /// [`Scene::max_albedo`]: how far multiply scattered light can reach (L2).
    pub max_albedo: f32,
}

/// A volume's tables that depend only on its voxels, window, transfer function and
/// density (not on the camera, light, clip planes or crop): what a renderer may keep
/// while only other volumes' tables change.
#[derive(Clone, Debug)]
pub struct VolumeTables {
    /// The baked transfer function.
    pub lut: Lut,
    /// The per-brick extinction bound (per mm): one pass over the voxels, or a cost per
    /// brick from their [`BrickRanges`] found before ([`VolumeTables::with_ranges`]).
    pub majorant: MajorantGrid,
}

impl VolumeTables {
    /// Bakes `v`'s transfer function and builds its majorant grid.
    pub fn build(v: &SceneVolume) -> Self {
        Self::with_ranges(v, &BrickRanges::of(&v.data))
    }

    /// [`VolumeTables::build`] from the [`BrickRanges`] of `v`'s voxels, found before:
    /// a cost per brick, not per voxel.
    pub fn with_ranges(v: &SceneVolume, ranges: &BrickRanges) -> Self {
        let lut = v.transfer_function.bake();
        let inv_width = 1.0 / (v.window[1] - v.window[0]);
        let majorant = MajorantGrid::from_ranges(
            &v.data,
            ranges,
            v.window[0],
            inv_width,
            &lut,
            v.density_scale,
        );
        VolumeTables { lut, majorant }
    }
}

impl<'a> PreparedScene<'a> {
    /// Prepares every visible volume of `scene`.
    pub fn new(scene: &'a Scene) -> Self {
        let tables = scene.volumes.iter().filter(|v| v.visible);
        Self::with_tables(scene, tables.map(VolumeTables::build).collect())
    }

    /// Prepares every visible volume of `scene` with `tables`: one per visible volume,
    /// in scene order, each [`VolumeTables::build`]'s for that volume or a copy of them.
    pub fn with_tables(scene: &'a Scene, tables: Vec<VolumeTables>) -> Self {
        let visible = scene.volumes.iter().filter(|v| v.visible);
        assert_eq!(
            visible.count(),
            tables.len(),
            "one table set per visible volume"
        );
        let planes: Vec<Vec4> = scene.clip_planes.iter().map(|p| p.equation()).collect();
        let volumes = scene
            .volumes
            .iter()
            .filter(|v| v.visible)
            .zip(tables)
            .map(|(v, VolumeTables { lut, majorant })| {
                let index_from_world = v.data.world_from_index.inverse();
                let (box_lo, box_hi) = v.index_box();
                let gradient_to_world = Mat3::from_mat4(index_from_world).transpose();
                PreparedVolume {
                    data: &v.data,
                    index_from_world,
                    gradient_to_world,
                    window_lo: v.window[0],
                    window_inv_width: 1.0 / (v.window[1] - v.window[0]),
                    lut,
                    density: v.density_scale,
                    majorant,
                    box_lo,
                    box_hi,
                    clip: if v.clipped {
                        planes.clone()
                    } else {
                        Vec::new()
                    },
                }
            })
            .collect();
        PreparedScene {
            volumes,
            camera: scene.camera.frame(),
            light_dir: scene.light.dir(),
            irradiance: Vec3::from(scene.light.irradiance),
            ambient: Vec3::from(scene.light.ambient),
            settings: scene.settings,
            max_albedo: scene.max_albedo(),
        }
    }
}

impl PreparedVolume<'_> {
    /// Index coordinates of world point `x`.
    #[inline]
    pub fn to_index(&self, x: Vec3) -> Vec3 {
        self.index_from_world.transform_point3(x)
    }

    /// Whether index point `p` lies in the kept box (see `box_lo`).
    #[inline]
    pub fn inside(&self, p: Vec3) -> bool {
        inside_box(self.box_lo, self.box_hi, p)
    }

    /// Whether this volume's matter at world point `x` survives its clip planes.
    #[inline]
    pub fn keeps(&self, x: Vec3) -> bool {
        keeps(&self.clip, x)
    }

    /// The windowed value `s ∈ [0,1]` at index coordinates `p` (post-interpolative:
    /// the physical value is interpolated first, then windowed).
    #[inline]
    pub fn sample_s(&self, p: Vec3) -> f32 {
        window(
            sample_trilinear(self.data, p),
            self.window_lo,
            self.window_inv_width,
        )
    }

    /// The windowed value at index coordinates `p` before the window's clamp to
    /// `[0,1]`, so that a step's values can be taken as linear between its ends.
    #[inline]
    pub fn sample_s_unclamped(&self, p: Vec3) -> f32 {
        (sample_trilinear(self.data, p) - self.window_lo) * self.window_inv_width
    }
}
