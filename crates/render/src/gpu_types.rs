//! The uniform blocks the kernels read, laid out byte for byte like the structs in
//! `shaders/common/bindings.wgsl`, and built from the core crate's prepared scene.

use bytemuck::{Pod, Zeroable};
use lumivol_core::Scene;
use lumivol_core::clip::{ClipPlane, MAX_CLIP_PLANES};
use lumivol_core::display::ToneMap;
use lumivol_core::l2_paper::scatter_pattern;
use lumivol_core::pool::{POOL_BRICK, Page};
use lumivol_core::prepared::PreparedVolume;
use lumivol_core::transfer::LUT_SIZE;
use lumivol_core::world_grid::WorldGrid;

/// Volume slots per frame: the length of the uniform array of volume records (224
/// bytes each). Every slot reads the one brick-pool atlas, and one pipeline per method
/// serves any count up to this.
pub const MAX_VOLUMES: usize = 64;

/// The page-table entry (`pages` in bindings.wgsl) of brick `brick` at `page`: xyz
/// the atlas texel coordinate of index point (0, 0, 0) as the brick's slot places it,
/// plus half a texel, so that a point `q` of the brick samples at
/// `(q + entry) / atlas size`. Integers and halves: exact in f32.
pub fn page_entry(page: Page, brick: [u32; 3]) -> [f32; 4] {
    let o = page.slot();
    let f = |a: usize| (o[a] as f64 - (brick[a] * POOL_BRICK) as f64 + 0.5) as f32;
    [f(0), f(1), f(2), 0.0]
}

/// Scene-wide values: camera, light, quality settings and the scatter pattern.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SceneUniform {
    pub cam_origin: [f32; 3],
    pub tan_half_fov: f32,
    pub cam_forward: [f32; 3],
    pub width: u32,
    pub cam_right: [f32; 3],
    pub height: u32,
    pub cam_up: [f32; 3],
    pub volume_count: u32,
    pub light_dir: [f32; 3],
    pub step_mm: f32,
    pub irradiance: [f32; 3],
    pub shadow_step_mm: f32,
    pub ambient: [f32; 3],
    pub hg_g: f32,
    pub seed: u32,
    pub early_termination: f32,
    pub max_scatter_samples: u32,
    pub scatter_radius_mm: f32,
    pub surface_gradient: f32,
    pub specular: f32,
    pub shininess: f32,
    /// 1 to jump over samples where no volume can hold matter.
    pub empty_space_skipping: u32,
    /// Primary samples per ray and dispatch (`u32::MAX`: no limit); see [`crate::passes`].
    pub samples_per_pass: u32,
    /// [`Scene::max_albedo`]: where L2's shadow ray stops (`l2::ms_tau_stop`).
    pub max_albedo: f32,
    pub _pad_clip: u32,
    /// The path tracer's scattering events per path (0: unlimited); set per frame by
    /// [`crate::Renderer::accumulate_path`].
    pub max_depth: u32,
    /// Offset (units of the scatter radius) and falloff of each pattern point.
    pub pattern: [[f32; 4]; 15],
    /// The clip planes' equations ([`ClipPlane::equation`]); unused ones `(0, 0, 0, 1)`.
    pub clip_planes: [[f32; 4]; MAX_CLIP_PLANES],
    /// 8-bit targets: radiance × `2^exposure` ([`lumivol_core::display::Display::scale`]) before the tone map.
    pub exposure_scale: f32,
    /// 8-bit targets: 0 filmic, 1 clamp ([`ToneMap`]).
    pub tone_map: u32,
    /// 1: a march frame joins the running average of jittered frames; set per frame by
    /// [`crate::Renderer::refine`].
    pub refining: u32,
    /// The majorant segment's length, mm ([`lumivol_core::traversal::segment_length`]);
    /// set with the volumes.
    pub segment_mm: f32,
    /// The world grid's low corner, world mm ([`lumivol_core::world_grid::WorldGrid`]).
    pub grid_origin: [f32; 3],
    pub _pad_grid0: u32,
    /// The world grid's cells per mm along each axis.
    pub grid_per_mm: [f32; 3],
    pub _pad_grid1: u32,
    /// The world grid's cells per axis.
    pub grid_dims: [u32; 3],
    pub _pad_grid2: u32,
}

// `shaders/common/clip.wgsl` tests the planes unrolled, four of them.
const _: () = assert!(MAX_CLIP_PLANES == 4);

/// One volume slot.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct VolumeUniform {
    /// Column-major index-from-world matrix.
    pub index_from_world: [[f32; 4]; 4],
    /// Column-major gradient-to-world matrix, columns padded to 16 bytes.
    pub gradient_to_world: [[f32; 4]; 3],
    pub dims: [f32; 3],
    pub density: f32,
    /// `s = clamp(texel · tex_scale + tex_offset, 0, 1)`.
    pub tex_scale: f32,
    pub tex_offset: f32,
    pub majorant_offset: u32,
    pub lut_offset: u32,
    pub bricks: [u32; 3],
    /// How far (mm) a majorant brick's bound reaches (`MajorantGrid::reach_mm`).
    pub reach_mm: f32,
    /// The index box holding its matter ([`PreparedVolume::box_lo`]).
    pub box_lo: [f32; 3],
    /// Where its page table starts in the pages buffer.
    pub page_offset: u32,
    /// See `box_lo`.
    pub box_hi: [f32; 3],
    /// 1 where the scene's clip planes cut the volume ([`PreparedVolume::clip`]).
    pub clipped: u32,
    /// Its brick grid in the pool ([`lumivol_core::pool::pool_bricks`]).
    pub pool_bricks: [u32; 3],
    pub _pad_pool: u32,
    /// 1 / the atlas's size in texels.
    pub pool_inv_size: [f32; 3],
    pub _pad_inv: f32,
}

/// Where a volume's voxels sit in the brick pool: its page table's start and the atlas's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoolPlace {
    /// The first entry of its page table in the pages buffer.
    pub page_offset: u32,
    /// Its brick grid.
    pub bricks: [u32; 3],
    /// The atlas's size in texels.
    pub atlas: [u32; 3],
}

/// How a texture's texel value maps back to the physical value: `texel · a + b`
/// before the volume's own `value_scale`/`value_offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexelMap {
    pub a: f32,
    pub b: f32,
}

impl SceneUniform {
    /// The uniform for `scene` with `volume_count` visible volumes: camera, light and
    /// settings only, so a camera, light or settings change needs nothing else. The
    /// frame's size is set per frame.
    pub fn new(scene: &Scene, volume_count: u32) -> Self {
        let c = scene.camera.frame();
        let s = &scene.settings;
        let mut pattern = [[0.0; 4]; 15];
        for (p, sp) in pattern.iter_mut().zip(scatter_pattern()) {
            *p = [sp.offset.x, sp.offset.y, sp.offset.z, sp.falloff];
        }
        SceneUniform {
            cam_origin: c.origin.to_array(),
            tan_half_fov: c.tan_half_fov,
            cam_forward: c.forward.to_array(),
            width: 0,
            cam_right: c.right.to_array(),
            height: 0,
            cam_up: c.up.to_array(),
            volume_count,
            light_dir: scene.light.dir().to_array(),
            step_mm: s.step_mm,
            irradiance: scene.light.irradiance,
            shadow_step_mm: s.shadow_step_mm,
            ambient: scene.light.ambient,
            hg_g: s.hg_g,
            seed: s.seed,
            early_termination: s.early_termination,
            max_scatter_samples: s.max_scatter_samples,
            scatter_radius_mm: s.scatter_radius_mm,
            surface_gradient: s.surface_gradient,
            specular: s.specular,
            shininess: s.shininess,
            empty_space_skipping: s.empty_space_skipping as u32,
            samples_per_pass: u32::MAX,
            max_albedo: scene.max_albedo(),
            _pad_clip: 0,
            max_depth: 0,
            pattern,
            clip_planes: clip_planes(&scene.clip_planes),
            exposure_scale: scene.display.scale(),
            tone_map: match scene.display.tone_map {
                ToneMap::Filmic => 0,
                ToneMap::Clamp => 1,
            },
            refining: 0,
            segment_mm: f32::INFINITY,
            grid_origin: [0.0; 3],
            _pad_grid0: 0,
            grid_per_mm: [0.0; 3],
            _pad_grid1: 0,
            grid_dims: [1; 3],
            _pad_grid2: 0,
        }
    }
}

/// The planes' equations, padded with planes that keep everything.
fn clip_planes(planes: &[ClipPlane]) -> [[f32; 4]; MAX_CLIP_PLANES] {
    let mut out = [[0.0, 0.0, 0.0, 1.0]; MAX_CLIP_PLANES];
    for (o, p) in out.iter_mut().zip(planes) {
        *o = p.equation().to_array();
    }
    out
}

impl VolumeUniform {
    /// The record of volume `vol` in slot `slot`, whose pool texels map by `texel`,
    /// whose majorant grid starts at `majorant_offset` in the shared buffer and whose
    /// bricks are at `pool`.
    pub fn new(
        vol: &PreparedVolume,
        slot: usize,
        texel: TexelMap,
        majorant_offset: u32,
        pool: PoolPlace,
    ) -> Self {
        let g = vol.gradient_to_world;
        let d = vol.data.dims;
        // physical = (texel·a + b)·value_scale + value_offset; s = (physical − lo)·inv_w.
        let k = vol.data.value_scale * vol.window_inv_width;
        let tex_scale = texel.a * k;
        let tex_offset = (texel.b * vol.data.value_scale + vol.data.value_offset - vol.window_lo)
            * vol.window_inv_width;
        VolumeUniform {
            index_from_world: vol.index_from_world.to_cols_array_2d(),
            gradient_to_world: [
                g.x_axis.extend(0.0).to_array(),
                g.y_axis.extend(0.0).to_array(),
                g.z_axis.extend(0.0).to_array(),
            ],
            dims: [d[0] as f32, d[1] as f32, d[2] as f32],
            density: vol.density,
            tex_scale,
            tex_offset,
            majorant_offset,
            lut_offset: (slot * LUT_SIZE) as u32,
            bricks: vol.majorant.bricks,
            reach_mm: vol.majorant.reach_mm,
            box_lo: vol.box_lo.to_array(),
            page_offset: pool.page_offset,
            box_hi: vol.box_hi.to_array(),
            clipped: !vol.clip.is_empty() as u32,
            pool_bricks: pool.bricks,
            _pad_pool: 0,
            pool_inv_size: pool.atlas.map(|s| 1.0 / s as f32),
            _pad_inv: 0.0,
        }
    }
}

/// The grid's cells as the kernels' `world_cells` binding holds them (`world_grid.wgsl`):
/// per cell its three slot sets (`here`, `reach`, `toward_light`), each as two u32
/// words, the low one first.
pub fn world_cells(grid: &WorldGrid) -> Vec<[u32; 6]> {
    let words = |s: u64| [s as u32, (s >> 32) as u32];
    (0..grid.cell_count())
        .map(|c| {
            let [a, b] = words(grid.here[c]);
            let [r, t] = words(grid.reach[c]);
            let [l, m] = words(grid.toward_light[c]);
            [a, b, r, t, l, m]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::shader::{OutputFormat, compose};
    use lumivol_core::Method;
    use std::mem::{offset_of, size_of};

    /// The span and `(member, offset)` list of WGSL struct `name`, as naga lays it out.
    fn wgsl_struct(name: &str) -> (u32, Vec<(String, u32)>) {
        let src = compose(Method::L2, OutputFormat::Rgba32Float);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let ty = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no WGSL struct {name}"))
            .1;
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap(), m.offset))
            .collect();
        (*span, members)
    }

    /// Every WGSL member (padding aside) sits at the offset of the Rust field of the same
    /// name, and the two structs have one size: the layout is read from the WGSL by
    /// naga, not written down twice.
    fn assert_layout(name: &str, size: usize, rust: &[(&str, usize)]) {
        let (span, members) = wgsl_struct(name);
        assert_eq!(span as usize, size, "{name}: WGSL span against Rust size");
        for (m, offset) in members.iter().filter(|(m, _)| !m.starts_with('_')) {
            let r = rust.iter().find(|(f, _)| f == m);
            let r = r.unwrap_or_else(|| panic!("{name}.{m} has no Rust field"));
            assert_eq!(*offset as usize, r.1, "{name}.{m}");
        }
        let named = members.iter().filter(|(m, _)| !m.starts_with('_')).count();
        assert_eq!(named, rust.len(), "{name}: fields on the two sides");
    }

    macro_rules! offsets {
        ($t:ty: $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
    }

    #[test]
    fn rust_structs_match_the_wgsl_layout() {
        assert_layout(
            "Scene",
            size_of::<SceneUniform>(),
            offsets!(SceneUniform: cam_origin, tan_half_fov, cam_forward, width, cam_right,
                height, cam_up, volume_count, light_dir, step_mm, irradiance, shadow_step_mm,
                ambient, hg_g, seed, early_termination, max_scatter_samples,
                scatter_radius_mm, surface_gradient, specular, shininess,
                empty_space_skipping, samples_per_pass, max_albedo, max_depth, pattern, clip_planes, exposure_scale, tone_map, refining, segment_mm,
                grid_origin, grid_per_mm, grid_dims),
        );
        assert_layout(
            "Volume",
            size_of::<VolumeUniform>(),
            offsets!(VolumeUniform: index_from_world, gradient_to_world, dims, density,
                tex_scale, tex_offset, majorant_offset, lut_offset, bricks, reach_mm, box_lo,
                page_offset, box_hi, clipped, pool_bricks, pool_inv_size),
        );
        let (span, _) = wgsl_struct("MarchState");
        assert_eq!(span as u64, crate::renderer::MARCH_STATE_BYTES);
        let (span, _) = wgsl_struct("PathSum");
        assert_eq!(span as u64, crate::renderer::PATH_SUM_BYTES);
    }
}
