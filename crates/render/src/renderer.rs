//! The renderer: uploads a scene to the caller's device and records compute passes
//! that write a frame into a storage texture.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use lumivol_core::Method;
use lumivol_core::majorant::BrickRanges;
use lumivol_core::path::{PathImage, mean_and_error};
use lumivol_core::prepared::{PreparedScene, VolumeTables};
use lumivol_core::transfer::LUT_SIZE;
use lumivol_core::{Image, Scene};
use wgpu::util::DeviceExt;

use crate::error::RenderError;
use crate::gpu_types::{MAX_VOLUMES, SceneUniform, VolumeUniform, world_cells};
use crate::passes::{MAX_PASSES, MarchBounds, longest_chord, loop_budget};
use crate::readback::{map_read, read_texture};
use crate::shader::{Kernel, OutputFormat, compose};
use crate::volumes::Pool;
use lumivol_core::world_grid::WorldGrid;

/// Pixels per workgroup side (the kernels' `@workgroup_size(8, 8)`).
const WORKGROUP: u32 = 8;

/// The brick pool's default memory budget: 4 GiB, which the GPUs lumivol is tested on
/// (lavapipe, datacentre cards) hold; wgpu reports no device memory to size it by.
pub const DEFAULT_MEMORY_BUDGET: u64 = 4 << 30;

/// The GPU buffers of one scene: everything but the voxels is small (LUTs of
/// 256 entries and majorant grids of one value per 8³ voxels).
struct SceneBuffers {
    uniform: SceneUniform,
    scene: wgpu::Buffer,
    volumes: wgpu::Buffer,
    /// What `volumes` holds, so a crop can rewrite just the boxes.
    records: [VolumeUniform; MAX_VOLUMES],
    lut: wgpu::Buffer,
    lut_sigma: wgpu::Buffer,
    majorants: wgpu::Buffer,
    /// Which volumes each world cell lists, and their buffer (`world_cells`).
    grid: WorldGrid,
    cells: wgpu::Buffer,
    bounds: MarchBounds,
}

/// How a frame time was measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeSource {
    /// GPU timestamps around the compute pass.
    Timestamp,
    /// Wall time from submit to completion.
    Wall,
}

/// GPU timestamps around one frame's compute pass.
pub struct FrameTimer {
    query: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    period_ns: f64,
}

impl FrameTimer {
    /// A timer, or `None` when the device lacks TIMESTAMP_QUERY.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(FrameTimer {
            query: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("frame time"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(
                "timestamps",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "timestamps read",
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            ),
            period_ns: queue.get_timestamp_period() as f64,
        })
    }

    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.query, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, 16);
    }

    /// The last submitted frame's GPU time in ms; waits for the GPU to finish it.
    pub fn read_ms(&self, device: &wgpu::Device) -> Result<f64, RenderError> {
        let bytes = map_read(device, &self.read)?;
        let t = |i: usize| bytemuck::pod_read_unaligned::<u64>(&bytes[8 * i..8 * i + 8]);
        Ok(t(1).saturating_sub(t(0)) as f64 * self.period_ns / 1e6)
    }
}

/// Where a frame goes: a `width × height` view of an Rgba32Float or Rgba16Float
/// (linear radiance and alpha) or Rgba8Unorm (sRGB-encoded) texture with
/// STORAGE_BINDING usage.
#[derive(Clone, Copy, Debug)]
pub struct RenderTarget<'a> {
    /// The texture view the kernel writes.
    pub view: &'a wgpu::TextureView,
    /// The texture's format (one of the three above).
    pub format: wgpu::TextureFormat,
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
}

/// Renders scenes with every method's kernel on a device the caller owns.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    layouts: HashMap<OutputFormat, (wgpu::BindGroupLayout, wgpu::PipelineLayout)>,
    pipelines: HashMap<(Kernel, OutputFormat), wgpu::ComputePipeline>,
    sampler: wgpu::Sampler,
    /// The last frame's count of rays a driver cut short (`cut_rays` in bindings.wgsl).
    cut_rays: wgpu::Buffer,
    /// Each pixel's march between dispatches (`march_states`), grown as frames of
    /// several dispatches grow; one element while every frame takes one.
    march_states: wgpu::Buffer,
    /// Each pixel's sums of paths or refining frames (`path_sums`), grown to the
    /// largest accumulation.
    path_sums: wgpu::Buffer,
    /// What `path_sums` accumulates; `None` until the next [`Renderer::accumulate_path`]
    /// or [`Renderer::refine`] starts afresh (a new scene, a reset).
    path: Option<Accumulation>,
    /// The driver's loop budget per invocation, if it has one (see [`crate::passes`]).
    loop_budget: Option<u64>,
    /// The visible volumes' bricks (`None` before the first scene).
    pool: Option<Pool>,
    /// The most bytes the brick pool may take ([`Renderer::set_memory_budget`]).
    memory_budget: u64,
    /// Whether u8 volumes go up as r16unorm, because this device's r8unorm filter
    /// rounds its blends (see [`crate::filter_probe`]).
    widen_u8: bool,
    buffers: Option<SceneBuffers>,
    /// Per visible volume, what its uploaded tables were built from and the tables: a
    /// scene that shows the same is a view change and updates the uniform only, and a
    /// content change rebuilds only the changed volumes' tables.
    kept: Vec<KeptVolume>,
    /// How many volumes' tables the last `set_scene` built.
    tables_built: usize,
}

/// A running accumulation: paths of the path tracer, or march frames with new jitter;
/// its kernel, image size, depth limit (paths) and samples per pixel so far.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Accumulation {
    kernel: Kernel,
    width: u32,
    height: u32,
    max_depth: u32,
    samples: u32,
}

/// A visible volume's content, its tables and its bricks' value ranges (which depend on
/// its voxels alone, so a window, transfer-function or density change keeps them).
struct KeptVolume {
    content: VolumeContent,
    tables: VolumeTables,
    ranges: Arc<BrickRanges>,
}

/// Each visible volume of `scene` as [`KeptVolume`]: a volume of `kept` showing the same
/// content lends its tables, wherever it now sits; the others' tables are built, from
/// the value ranges of a kept volume with the same voxels where there is one. Also how
/// many volumes' tables were built.
fn keep_or_build(kept: &[KeptVolume], scene: &Scene) -> (Vec<KeptVolume>, usize) {
    let mut built = 0;
    let next = (scene.volumes.iter().filter(|v| v.visible))
        .map(|v| {
            let content = VolumeContent::of_volume(v);
            if let Some(k) = kept.iter().find(|k| k.content.same(&content)) {
                let (tables, ranges) = (k.tables.clone(), k.ranges.clone());
                return KeptVolume {
                    content,
                    tables,
                    ranges,
                };
            }
            built += 1;
            let same_voxels = kept.iter().find(|k| Arc::ptr_eq(&k.content.data, &v.data));
            let ranges = same_voxels
                .map_or_else(|| Arc::new(BrickRanges::of(&v.data)), |k| k.ranges.clone());
            let tables = VolumeTables::with_ranges(v, &ranges);
            KeptVolume {
                content,
                tables,
                ranges,
            }
        })
        .collect();
    (next, built)
}

/// What a visible volume's GPU tables (LUT, majorant grid, volume record) depend on.
#[derive(Clone, Debug)]
struct VolumeContent {
    data: Arc<lumivol_core::volume::VolumeData>,
    window: [f32; 2],
    transfer_function: lumivol_core::transfer::TransferFunction,
    density_scale: f32,
}

impl VolumeContent {
    fn of(scene: &Scene) -> Vec<Self> {
        let visible = scene.volumes.iter().filter(|v| v.visible);
        visible.map(Self::of_volume).collect()
    }

    fn of_volume(v: &lumivol_core::SceneVolume) -> Self {
        VolumeContent {
            data: v.data.clone(),
            window: v.window,
            transfer_function: v.transfer_function.clone(),
            density_scale: v.density_scale,
        }
    }

    fn same(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.data, &other.data)
            && self.window == other.window
            && self.transfer_function == other.transfer_function
            && self.density_scale == other.density_scale
    }
}

impl Renderer {
    /// A renderer on `device`. Features it can use if the device has them: see
    /// [`crate::device_features`]; what a scene needs and lacks is reported by
    /// [`Renderer::set_scene`].
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("volume trilinear"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let cut_rays = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cut rays"),
            size: 4,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Renderer {
            widen_u8: crate::filter_probe::widen_u8(device, queue, &sampler),
            cut_rays,
            march_states: march_states(device, 1),
            path_sums: path_sums(device, 1),
            path: None,
            loop_budget: loop_budget(&device.adapter_info().name),
            device: device.clone(),
            queue: queue.clone(),
            layouts: HashMap::new(),
            pipelines: HashMap::new(),
            sampler,
            pool: None,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            buffers: None,
            kept: Vec::new(),
            tables_built: 0,
        }
    }

    /// Whether this renderer stores u8 volumes as r16unorm (twice their voxel bytes),
    /// because the device's r8unorm filter rounds its blends to 1/255 and would move a
    /// steep transfer function's faces by tenths of a voxel (see `filter_probe`).
    pub fn widens_u8(&self) -> bool {
        self.widen_u8
    }

    /// Uploads `scene`: the brick pool (kept while the same volumes are shown in the
    /// same order, so changing a transfer function uploads only small tables), baked
    /// transfer functions, majorant grids and uniforms. When the visible volumes,
    /// windows, transfer functions and densities are those already uploaded — a camera,
    /// light or settings change — only the uniform is rebuilt: no work in proportion to
    /// the voxels. Otherwise only the tables of volumes whose content changed are built
    /// ([`Renderer::tables_built`]), per brick where their voxels are unchanged.
    pub fn set_scene(&mut self, scene: &Scene) -> Result<(), RenderError> {
        scene
            .validate()
            .map_err(|e| RenderError::InvalidScene(e.to_string()))?;
        // Any change restarts a path-traced accumulation.
        self.path = None;
        self.tables_built = 0;
        let content = VolumeContent::of(scene);
        let same = content.len() == self.kept.len()
            && content
                .iter()
                .zip(&self.kept)
                .all(|(a, b)| a.same(&b.content));
        if let (true, Some(b)) = (same, self.buffers.as_mut()) {
            let segment_mm = b.uniform.segment_mm;
            b.uniform = SceneUniform::new(scene, b.uniform.volume_count);
            b.uniform.segment_mm = segment_mm;
            set_grid(&mut b.uniform, &b.grid);
            // The cells' sets towards the light follow the light: cells × volumes box
            // tests, none per voxel.
            if b.grid.light_dir != scene.light.dir() {
                b.grid.set_light(scene.light.dir());
                self.queue
                    .write_buffer(&b.cells, 0, bytemuck::cast_slice(&world_cells(&b.grid)));
                b.bounds.volumes_toward_light = b.grid.most_toward_light();
            }
            // A crop or a plane only changes the volume records' boxes and clip flags:
            // no table depends on them.
            let visible = scene.volumes.iter().filter(|v| v.visible);
            let mut moved = false;
            for (record, v) in b.records.iter_mut().zip(visible) {
                let (lo, hi) = v.index_box();
                let clipped = (v.clipped && !scene.clip_planes.is_empty()) as u32;
                moved |= record.box_lo != lo.to_array()
                    || record.box_hi != hi.to_array()
                    || record.clipped != clipped;
                record.box_lo = lo.to_array();
                record.box_hi = hi.to_array();
                record.clipped = clipped;
            }
            if moved {
                self.queue
                    .write_buffer(&b.volumes, 0, bytemuck::cast_slice(&b.records));
            }
            b.bounds.ambient = scene.light.ambient != [0.0; 3];
            b.bounds.step_mm = scene.settings.step_mm;
            b.bounds.shadow_step_mm = scene.settings.shadow_step_mm;
            let (lo, hi) = scene.world_bounds().expect("validated: has volumes");
            b.bounds.shadow_reach_mm = longest_chord(lo, hi, scene.light.dir());
            return Ok(());
        }
        let visible: Vec<&Arc<_>> = scene
            .volumes
            .iter()
            .filter(|v| v.visible)
            .map(|v| &v.data)
            .collect();
        if visible.len() > MAX_VOLUMES {
            return Err(RenderError::TooManyVolumes {
                count: visible.len(),
                max: MAX_VOLUMES,
            });
        }
        // Build the new pool aside, so that a refused one leaves the current scene whole.
        if !self.pool.as_ref().is_some_and(|p| p.holds(&visible)) {
            let pool = crate::volumes::build(
                &self.device,
                &self.queue,
                &visible,
                self.widen_u8,
                self.memory_budget,
            )?;
            self.pool = Some(pool);
        }
        let pool = self.pool.as_ref().expect("built above");
        let (kept, built) = keep_or_build(&self.kept, scene);
        let prepared =
            PreparedScene::with_tables(scene, kept.iter().map(|k| k.tables.clone()).collect());
        let mut vols = [<VolumeUniform as bytemuck::Zeroable>::zeroed(); MAX_VOLUMES];
        let mut lut = Vec::with_capacity(MAX_VOLUMES * LUT_SIZE);
        let mut lut_sigma = Vec::with_capacity(MAX_VOLUMES * LUT_SIZE);
        let mut majorants: Vec<f32> = Vec::new();
        for (slot, vol) in prepared.volumes.iter().enumerate() {
            let (texel, place) = (pool.texels[slot], pool.places[slot]);
            vols[slot] = VolumeUniform::new(vol, slot, texel, majorants.len() as u32, place);
            lut.extend_from_slice(&vol.lut.albedo_sigma);
            // (C_i, σ_i, σ_i+1, β_i) per entry: bindings.wgsl `lut_sigma`.
            let e = &vol.lut.albedo_sigma;
            lut_sigma.extend((0..LUT_SIZE).map(|i| {
                let next = e[(i + 1).min(LUT_SIZE - 1)][3];
                [vol.lut.sigma_integral[i], e[i][3], next, vol.lut.scatter[i]]
            }));
            majorants.extend_from_slice(&vol.majorant.max_sigma);
        }
        // Storage buffers may not be empty.
        lut.push([0.0; 4]);
        lut_sigma.push([0.0; 4]);
        majorants.push(0.0);
        let buf = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage,
                })
        };
        let mut uniform = SceneUniform::new(scene, prepared.volumes.len() as u32);
        uniform.segment_mm = lumivol_core::traversal::segment_length(&prepared);
        let placements: Vec<_> = prepared
            .volumes
            .iter()
            .map(|v| (v.index_from_world, glam::UVec3::from(v.data.dims)))
            .collect();
        let grid = WorldGrid::new(&placements, scene.light.dir());
        set_grid(&mut uniform, &grid);
        let (lo, hi) = scene.world_bounds().expect("validated: has volumes");
        let bounds = MarchBounds {
            diagonal_mm: (hi - lo).length(),
            shadow_reach_mm: longest_chord(lo, hi, scene.light.dir()),
            step_mm: scene.settings.step_mm,
            shadow_step_mm: scene.settings.shadow_step_mm,
            sigma_max: prepared
                .volumes
                .iter()
                .map(|v| v.majorant.max_sigma.iter().copied().fold(0.0, f32::max))
                .sum(),
            volumes: prepared.volumes.len(),
            volumes_here: grid.most_here(),
            volumes_toward_light: grid.most_toward_light(),
            ambient: scene.light.ambient != [0.0; 3],
        };
        let u = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let s = wgpu::BufferUsages::STORAGE;
        self.buffers = Some(SceneBuffers {
            uniform,
            scene: buf("scene", bytemuck::bytes_of(&uniform), u),
            volumes: buf("volumes", bytemuck::cast_slice(&vols), u),
            records: vols,
            lut: buf("lut", bytemuck::cast_slice(&lut), s),
            lut_sigma: buf("lut sigma", bytemuck::cast_slice(&lut_sigma), s),
            majorants: buf("majorants", bytemuck::cast_slice(&majorants), s),
            cells: buf(
                "world cells",
                bytemuck::cast_slice(&world_cells(&grid)),
                s | wgpu::BufferUsages::COPY_DST,
            ),
            grid,
            bounds,
        });
        self.kept = kept;
        self.tables_built = built;
        Ok(())
    }

    /// How many volumes' tables (baked transfer function and majorant grid) the last
    /// [`Renderer::set_scene`] built: 0 after a camera, light, settings, crop or clip
    /// change or after hiding a volume; 1 for each volume whose window, transfer
    /// function, density or voxels changed, or that is shown again or for the first
    /// time. Only those with new voxels, or shown again (a hidden volume's bricks' value
    /// ranges are not kept), pass over their voxels; the others start from their kept
    /// ranges.
    pub fn tables_built(&self) -> usize {
        self.tables_built
    }

    /// GPU memory held for the current scene's voxels, in bytes: the brick pool's
    /// atlas (its page tables are counted in [`Renderer::gpu_bytes`]).
    pub fn volume_bytes(&self) -> u64 {
        self.pool.as_ref().map_or(0, |p| p.atlas_bytes)
    }

    /// The current scene's bricks that take an atlas slot of their own, and its bricks
    /// in all (bricks whose voxels all hold one value share a slot per value).
    pub fn pool_bricks(&self) -> (u32, u32) {
        self.pool
            .as_ref()
            .map_or((0, 0), |p| (p.stored_bricks, p.total_bricks))
    }

    /// The bytes, as loaded, of the current scene's voxels in bricks that take an atlas
    /// slot: what the atlas holds, before its aprons, its format and its free slots.
    pub fn stored_voxel_bytes(&self) -> u64 {
        self.pool.as_ref().map_or(0, |p| p.stored_voxel_bytes)
    }

    /// The current scene's world grid: which volumes each cell lists
    /// ([`lumivol_core::world_grid`]).
    pub fn world_grid(&self) -> Option<&WorldGrid> {
        self.buffers.as_ref().map(|b| &b.grid)
    }

    /// Bytes of the current scene's page tables.
    pub fn page_bytes(&self) -> u64 {
        self.pool.as_ref().map_or(0, |p| p.pages.size())
    }

    /// Sets the most GPU memory (bytes) the brick pool of a scene may take, atlas and
    /// page tables; [`Renderer::set_scene`] refuses a scene over it with
    /// [`RenderError::OverBudget`]. The default is [`DEFAULT_MEMORY_BUDGET`].
    pub fn set_memory_budget(&mut self, bytes: u64) {
        self.memory_budget = bytes;
    }

    /// All GPU memory the renderer holds for the current scene and the largest frame
    /// so far, in bytes: the brick pool's atlas and page tables, LUTs, majorant grids, uniforms, the per-pixel
    /// march states, the path tracer's per-pixel sums and the cut-ray counter (not the caller's target, nor the small
    /// dummy texture and the pipelines).
    pub fn gpu_bytes(&self) -> u64 {
        let buffers = self.buffers.as_ref().map_or(0, |b| {
            [
                &b.scene,
                &b.volumes,
                &b.lut,
                &b.lut_sigma,
                &b.majorants,
                &b.cells,
            ]
            .iter()
            .map(|x| x.size())
            .sum()
        });
        let pages = self.page_bytes();
        self.volume_bytes()
            + pages
            + buffers
            + self.march_states.size()
            + self.path_sums.size()
            + self.cut_rays.size()
    }

    /// Records a frame of `method` into `target`.
    pub fn render(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        method: Method,
    ) -> Result<(), RenderError> {
        self.encode(encoder, target, Kernel::March(method), None, 1, false)
    }

    /// [`Renderer::render`] with GPU timestamps around the pass, written into `timer`
    /// (read them after submitting with [`FrameTimer::read_ms`]).
    pub fn render_timed(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        method: Method,
        timer: &FrameTimer,
    ) -> Result<(), RenderError> {
        self.encode(
            encoder,
            target,
            Kernel::March(method),
            Some(&timer.query),
            1,
            false,
        )?;
        timer.resolve(encoder);
        Ok(())
    }

    /// Records `spp` more paths per pixel of the path tracer with at most `max_depth`
    /// scattering events (0: unlimited) into the running accumulation, and the running
    /// mean into `target`. The accumulation starts afresh when it was reset, the scene
    /// was set again (any scene, camera, light or setting change), or the size or depth
    /// changed; so N calls of k spp equal one of N·k (the same streams, one path per
    /// pixel and dispatch). Returns the paths per pixel accumulated once it runs.
    pub fn accumulate_path(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        spp: u32,
        max_depth: u32,
    ) -> Result<u32, RenderError> {
        if spp == 0 || spp > MAX_PASSES {
            return Err(RenderError::InvalidScene(format!(
                "path: spp per call {spp} must be 1..={MAX_PASSES}"
            )));
        }
        self.accumulate(encoder, target, Kernel::Path, max_depth, spp)
    }

    /// Records one more frame of `method` with new jitter (seed
    /// [`lumivol_core::rng::frame_seed`] of the pixel's frame count) into the running
    /// average of such frames, and the average into `target`: while the view is still,
    /// the wood-grain noise of the primary samples averages away. The average restarts as
    /// [`Renderer::accumulate_path`]'s does, and when the method changes. Returns the
    /// frames recorded. A pixel's ray joins its average when it ends, so a ray the
    /// driver cuts short in a frame's last dispatch is left out of that pixel's average
    /// (its count is then below the frames recorded); the frame reports such rays
    /// through [`Renderer::last_frame_cut_rays`], and a caller that wants an unbiased
    /// average stops refining there, as the viewer does.
    pub fn refine(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        method: Method,
    ) -> Result<u32, RenderError> {
        self.accumulate(encoder, target, Kernel::March(method), 0, 1)
    }

    /// Adds `samples` samples per pixel of `kernel` to the running accumulation,
    /// restarting it when it was reset or differs in kernel, size or depth.
    fn accumulate(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        kernel: Kernel,
        max_depth: u32,
        samples: u32,
    ) -> Result<u32, RenderError> {
        if self.buffers.is_none() {
            return Err(RenderError::NoScene);
        }
        let run = Accumulation {
            kernel,
            width: target.width,
            height: target.height,
            max_depth,
            samples: 0,
        };
        let fresh = match self.path {
            Some(p) => Accumulation { samples: 0, ..p } != run,
            None => true,
        };
        if fresh {
            let bytes = target.width as u64 * target.height as u64 * PATH_SUM_BYTES;
            if self.path_sums.size() < bytes {
                self.path_sums = path_sums(&self.device, bytes / PATH_SUM_BYTES);
            }
            encoder.clear_buffer(&self.path_sums, 0, None);
            self.path = Some(run);
        }
        self.encode(encoder, target, kernel, None, samples, true)?;
        let run = self.path.as_mut().expect("set above");
        run.samples += samples;
        Ok(run.samples)
    }

    /// Paths per pixel in the running path-traced accumulation (0 when none runs).
    pub fn path_spp(&self) -> u32 {
        self.path
            .filter(|p| p.kernel == Kernel::Path)
            .map_or(0, |p| p.samples)
    }

    /// Frames in the running refinement of a march method (0 when none runs).
    pub fn refine_frames(&self) -> u32 {
        self.path
            .filter(|p| p.kernel != Kernel::Path)
            .map_or(0, |p| p.samples)
    }

    /// Restarts the running accumulation (paths or refining frames) at the next
    /// [`Renderer::accumulate_path`] or [`Renderer::refine`].
    pub fn reset_path(&mut self) {
        self.path = None;
    }

    /// The running accumulation (paths, or refining frames) read back: mean and
    /// per-pixel standard error (waits for the GPU). `None` when none runs.
    pub fn read_path(&self) -> Result<Option<PathImage>, RenderError> {
        let Some(run) = self.path else {
            return Ok(None);
        };
        let pixels = run.width as u64 * run.height as u64;
        let read = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("path sums readback"),
            size: pixels * PATH_SUM_BYTES,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.path_sums, 0, &read, 0, pixels * PATH_SUM_BYTES);
        self.queue.submit([enc.finish()]);
        let bytes = self.map_read(&read)?;
        let mut mean = Image::new(run.width, run.height);
        let mut std_err = Image::new(run.width, run.height);
        let records = bytes.chunks_exact(PATH_SUM_BYTES as usize);
        for ((m, e), rec) in mean.pixels.iter_mut().zip(&mut std_err.pixels).zip(records) {
            let f = |i: usize| bytemuck::pod_read_unaligned::<f32>(&rec[4 * i..4 * i + 4]) as f64;
            let n = bytemuck::pod_read_unaligned::<u32>(&rec[32..36]);
            let sums = |at: usize| [f(at), f(at + 1), f(at + 2), f(at + 3)];
            (*m, *e) = mean_and_error(sums(0), sums(4), n);
        }
        Ok(Some(PathImage { mean, std_err }))
    }

    /// Path-traces `spp` paths per pixel afresh at `width × height` and reads back the
    /// mean and standard error; submits in batches so no command buffer grows large.
    pub fn render_path_image(
        &mut self,
        spp: u32,
        max_depth: u32,
        width: u32,
        height: u32,
    ) -> Result<PathImage, RenderError> {
        self.render_path_image_with(spp, max_depth, (width, height), &|_| {})
    }

    /// [`Renderer::render_path_image`] that calls `progress` with the paths per pixel
    /// done after each batch.
    pub fn render_path_image_with(
        &mut self,
        spp: u32,
        max_depth: u32,
        (width, height): (u32, u32),
        progress: &dyn Fn(u32),
    ) -> Result<PathImage, RenderError> {
        if spp == 0 {
            return Err(RenderError::InvalidScene(
                "path: spp must be at least 1".into(),
            ));
        }
        let batch = |call: u32| (spp - call * PATH_BATCH).min(PATH_BATCH);
        self.accumulate_offscreen(
            (width, height),
            spp.div_ceil(PATH_BATCH),
            |r, enc, frame, call| {
                let done = r.accumulate_path(enc, frame, batch(call), max_depth)?;
                progress(done);
                Ok(())
            },
        )
    }

    /// The average of `frames` frames of `method` with new jitter, afresh at `width ×
    /// height`, read back with its per-pixel standard error over the frames
    /// ([`Renderer::refine`]; the CPU's twin is [`lumivol_core::march::refine`]).
    pub fn render_refined_image(
        &mut self,
        method: Method,
        frames: u32,
        width: u32,
        height: u32,
    ) -> Result<PathImage, RenderError> {
        if frames == 0 {
            return Err(RenderError::InvalidScene(
                "refine: frames must be at least 1".into(),
            ));
        }
        self.accumulate_offscreen((width, height), frames, |r, enc, frame, _| {
            r.refine(enc, frame, method).map(|_| ())
        })
    }

    /// Restarts the accumulation, then records `calls` submissions of `record` (given
    /// the call's index) into an offscreen `width × height` target, each checked for
    /// rays the driver cut, and reads the accumulation back.
    fn accumulate_offscreen(
        &mut self,
        (width, height): (u32, u32),
        calls: u32,
        mut record: impl FnMut(
            &mut Self,
            &mut wgpu::CommandEncoder,
            &RenderTarget<'_>,
            u32,
        ) -> Result<(), RenderError>,
    ) -> Result<PathImage, RenderError> {
        let (_target, view) = self.offscreen(width, height);
        let frame = offscreen_frame(&view, width, height);
        self.reset_path();
        for call in 0..calls {
            let mut enc = self.device.create_command_encoder(&Default::default());
            record(self, &mut enc, &frame, call)?;
            self.queue.submit([enc.finish()]);
            self.check_last_frame()?;
        }
        Ok(self.read_path()?.expect("accumulated above"))
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget<'_>,
        kernel: Kernel,
        timestamps: Option<&wgpu::QuerySet>,
        paths: u32,
        accumulating: bool,
    ) -> Result<(), RenderError> {
        let RenderTarget {
            view,
            format,
            width,
            height,
        } = *target;
        let out = OutputFormat::from_texture_format(format)
            .ok_or(RenderError::UnsupportedFormat(format))?;
        let b = self.buffers.as_ref().ok_or(RenderError::NoScene)?;
        // The path tracer takes one path per pixel and dispatch (its loops then stay
        // within llvmpipe's budget on any scene these tests and studies render).
        let (samples_per_pass, passes) = match kernel {
            Kernel::March(method) => b.bounds.passes(method, self.loop_budget),
            Kernel::Path => (u32::MAX, paths),
        };
        if passes > MAX_PASSES {
            return Err(RenderError::TooManyPasses {
                passes,
                max: MAX_PASSES,
                adapter: self.device.adapter_info().name,
            });
        }
        let mut uniform = b.uniform;
        uniform.width = width;
        uniform.height = height;
        // One dispatch covers every sample: no limit, and no state to keep (march.wgsl).
        uniform.samples_per_pass = if passes > 1 {
            samples_per_pass
        } else {
            u32::MAX
        };
        uniform.max_depth = self.path.map_or(0, |p| p.max_depth);
        let marching = matches!(kernel, Kernel::March(_));
        uniform.refining = u32::from(accumulating && marching);
        // Only a march of several dispatches keeps per-pixel march states.
        let pixels = if passes > 1 && marching {
            width as u64 * height as u64
        } else {
            1
        };
        if self.march_states.size() < pixels * MARCH_STATE_BYTES {
            self.march_states = march_states(&self.device, pixels);
        }
        self.queue
            .write_buffer(&b.scene, 0, bytemuck::bytes_of(&uniform));
        let pipeline = self.pipeline(kernel, out).clone();
        let (layout, _) = &self.layouts[&out];
        let b = self.buffers.as_ref().expect("checked above");
        let mut entries = vec![
            entry(0, b.scene.as_entire_binding()),
            entry(1, b.volumes.as_entire_binding()),
            entry(2, b.lut.as_entire_binding()),
            entry(3, b.lut_sigma.as_entire_binding()),
            entry(4, b.majorants.as_entire_binding()),
            entry(5, wgpu::BindingResource::Sampler(&self.sampler)),
        ];
        let pool = self.pool.as_ref().expect("set with the buffers");
        entries.push(entry(6, wgpu::BindingResource::TextureView(&pool.view)));
        entries.push(entry(7, pool.pages.as_entire_binding()));
        entries.push(entry(8, b.cells.as_entire_binding()));
        entries.push(entry(14, wgpu::BindingResource::TextureView(view)));
        entries.push(entry(15, self.cut_rays.as_entire_binding()));
        entries.push(entry(16, self.march_states.as_entire_binding()));
        entries.push(entry(17, self.path_sums.as_entire_binding()));
        encoder.clear_buffer(&self.cut_rays, 0, None);
        if passes > 1 && marching {
            encoder.clear_buffer(&self.march_states, 0, None);
        }
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout,
            entries: &entries,
        });
        let timestamp_writes = timestamps.map(|q| wgpu::ComputePassTimestampWrites {
            query_set: q,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(kernel.name()),
            timestamp_writes,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        // Each dispatch continues every unfinished ray from its stored state.
        for _ in 0..passes {
            pass.dispatch_workgroups(width.div_ceil(WORKGROUP), height.div_ceil(WORKGROUP), 1);
        }
        Ok(())
    }

    /// Renders a frame offscreen and reads back linear radiance and alpha.
    pub fn render_image(
        &mut self,
        method: Method,
        width: u32,
        height: u32,
    ) -> Result<Image, RenderError> {
        let (target, view) = self.offscreen(width, height);
        let mut enc = self.device.create_command_encoder(&Default::default());
        let frame = offscreen_frame(&view, width, height);
        self.render(&mut enc, &frame, method)?;
        self.queue.submit([enc.finish()]);
        let bytes = read_texture(&self.device, &self.queue, &target)?;
        self.check_last_frame()?;
        let mut img = Image::new(width, height);
        // A byte vector promises no f32 alignment: read each texel unaligned.
        for (px, texel) in img.pixels.iter_mut().zip(bytes.chunks_exact(16)) {
            *px = bytemuck::pod_read_unaligned(texel);
        }
        Ok(img)
    }

    /// Renders `warmup + frames` frames offscreen and returns the times (ms) of the last
    /// `frames`: GPU timestamps when the device has TIMESTAMP_QUERY, else wall time from
    /// submit to completion.
    pub fn time_frames(
        &mut self,
        method: Method,
        width: u32,
        height: u32,
        warmup: u32,
        frames: u32,
    ) -> Result<(Vec<f64>, TimeSource), RenderError> {
        let (_target, view) = self.offscreen(width, height);
        let timer = FrameTimer::new(&self.device, &self.queue);
        let frame = offscreen_frame(&view, width, height);
        let mut times = Vec::new();
        for i in 0..warmup + frames {
            let mut enc = self.device.create_command_encoder(&Default::default());
            match &timer {
                Some(t) => self.render_timed(&mut enc, &frame, method, t)?,
                None => self.render(&mut enc, &frame, method)?,
            }
            let start = Instant::now();
            self.queue.submit([enc.finish()]);
            let ms = match &timer {
                Some(t) => t.read_ms(&self.device)?,
                None => {
                    self.wait()?;
                    start.elapsed().as_secs_f64() * 1e3
                }
            };
            if i >= warmup {
                times.push(ms);
            }
        }
        self.check_last_frame()?;
        let source = if timer.is_some() {
            TimeSource::Timestamp
        } else {
            TimeSource::Wall
        };
        Ok((times, source))
    }

    /// Wall times (ms, submit to completion) of `frames` path-tracing frames of one path
    /// per pixel (all orders) after `warmup` untimed ones, accumulating from a reset.
    pub fn time_path_frames(
        &mut self,
        width: u32,
        height: u32,
        warmup: u32,
        frames: u32,
    ) -> Result<Vec<f64>, RenderError> {
        let (_target, view) = self.offscreen(width, height);
        let frame = offscreen_frame(&view, width, height);
        self.reset_path();
        let mut times = Vec::new();
        for i in 0..warmup + frames {
            let mut enc = self.device.create_command_encoder(&Default::default());
            self.accumulate_path(&mut enc, &frame, 1, 0)?;
            let start = Instant::now();
            self.queue.submit([enc.finish()]);
            self.wait()?;
            if i >= warmup {
                times.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        self.check_last_frame()?;
        Ok(times)
    }

    /// How many rays of the last submitted frame the driver cut short (waits for it).
    /// Only llvmpipe (lavapipe) is known to do so: it ends every loop of an invocation
    /// once their iterations together pass 65535, and such a ray's pixel is wrong.
    pub fn last_frame_cut_rays(&self) -> Result<u32, RenderError> {
        let read = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cut rays readback"),
            size: 4,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.cut_rays, 0, &read, 0, 4);
        self.queue.submit([enc.finish()]);
        let bytes = self.map_read(&read)?;
        Ok(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    }

    /// An error when the driver cut rays of the last frame short.
    fn check_last_frame(&self) -> Result<(), RenderError> {
        match self.last_frame_cut_rays()? {
            0 => Ok(()),
            rays => Err(RenderError::RaysCut {
                rays,
                adapter: self.device.adapter_info().name,
            }),
        }
    }

    /// An Rgba32Float texture the kernels can write and a view of it.
    fn offscreen(&self, width: u32, height: u32) -> (wgpu::Texture, wgpu::TextureView) {
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen frame"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        (texture, view)
    }

    fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu(e.to_string()))
    }

    fn map_read(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
        map_read(&self.device, buffer)
    }

    /// Builds `method`'s pipeline writing `out`, if it is not built yet, and returns the
    /// wall milliseconds that took (0 when it was): the first frame's compile, which
    /// every later frame skips, whatever its scene (one pipeline serves every volume
    /// count).
    pub fn prepare(&mut self, method: Method, out: OutputFormat) -> Result<f64, RenderError> {
        let start = Instant::now();
        let built = self.pipelines.contains_key(&(Kernel::March(method), out));
        self.pipeline(Kernel::March(method), out);
        self.wait()?;
        Ok(if built {
            0.0
        } else {
            start.elapsed().as_secs_f64() * 1e3
        })
    }

    fn pipeline(&mut self, kernel: Kernel, out: OutputFormat) -> &wgpu::ComputePipeline {
        if !self.layouts.contains_key(&out) {
            let l = layouts(&self.device, out);
            self.layouts.insert(out, l);
        }
        let (_, pipeline_layout) = &self.layouts[&out];
        let device = &self.device;
        self.pipelines.entry((kernel, out)).or_insert_with(|| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(kernel.name()),
                source: wgpu::ShaderSource::Wgsl(compose(kernel, out).into()),
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(kernel.name()),
                layout: Some(pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            })
        })
    }
}

/// Bytes of one pixel's `MarchState` (bindings.wgsl).
pub(crate) const MARCH_STATE_BYTES: u64 = 32;

/// The whole of an offscreen Rgba32Float `view` as a target.
fn offscreen_frame(view: &wgpu::TextureView, width: u32, height: u32) -> RenderTarget<'_> {
    RenderTarget {
        view,
        format: wgpu::TextureFormat::Rgba32Float,
        width,
        height,
    }
}

/// Bytes of one pixel's `PathSum` (bindings.wgsl).
pub(crate) const PATH_SUM_BYTES: u64 = 48;

/// Paths per pixel one submission of [`Renderer::render_path_image`] records.
const PATH_BATCH: u32 = 16;

/// The path tracer's per-pixel sums for `pixels` pixels.
fn path_sums(device: &wgpu::Device, pixels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("path sums"),
        size: pixels.max(1) * PATH_SUM_BYTES,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// The per-pixel march states of a frame of `pixels` pixels.
fn march_states(device: &wgpu::Device, pixels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("march states"),
        size: pixels.max(1) * MARCH_STATE_BYTES,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// The grid's placement in the scene uniform.
fn set_grid(uniform: &mut SceneUniform, grid: &WorldGrid) {
    uniform.grid_origin = grid.origin.to_array();
    uniform.grid_per_mm = grid.per_mm.to_array();
    uniform.grid_dims = grid.dims.to_array();
}

fn entry(binding: u32, resource: wgpu::BindingResource<'_>) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource }
}

/// The bind-group layout entries of `shaders/common/bindings.wgsl` for output format
/// `out` (a unit test holds them to the WGSL's bindings).
pub(crate) fn layout_entries(out: OutputFormat) -> Vec<wgpu::BindGroupLayoutEntry> {
    let vis = wgpu::ShaderStages::COMPUTE;
    let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: vis,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let uniform = wgpu::BufferBindingType::Uniform;
    let read = wgpu::BufferBindingType::Storage { read_only: true };
    let read_write = wgpu::BufferBindingType::Storage { read_only: false };
    let mut entries = vec![
        buffer(0, uniform),
        buffer(1, uniform),
        buffer(2, read),
        buffer(3, read),
        buffer(4, read),
    ];
    entries.push(wgpu::BindGroupLayoutEntry {
        binding: 5,
        visibility: vis,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    });
    entries.push(wgpu::BindGroupLayoutEntry {
        binding: 6,
        visibility: vis,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D3,
            multisampled: false,
        },
        count: None,
    });
    entries.push(buffer(7, read));
    entries.push(buffer(8, read));
    entries.push(wgpu::BindGroupLayoutEntry {
        binding: 14,
        visibility: vis,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format: out.texture_format(),
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    });
    entries.push(buffer(15, read_write));
    entries.push(buffer(16, read_write));
    entries.push(buffer(17, read_write));
    entries
}

/// The bind-group and pipeline layouts for output format `out`.
fn layouts(
    device: &wgpu::Device,
    out: OutputFormat,
) -> (wgpu::BindGroupLayout, wgpu::PipelineLayout) {
    let entries = layout_entries(out);
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lumivol"),
        entries: &entries,
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("lumivol"),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    (bgl, pl)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a binding holds, as both sides can say it.
    fn kind_of_entry(e: &wgpu::BindGroupLayoutEntry) -> &'static str {
        match e.ty {
            wgpu::BindingType::Buffer { ty, .. } => match ty {
                wgpu::BufferBindingType::Uniform => "uniform",
                wgpu::BufferBindingType::Storage { read_only: true } => "storage read",
                wgpu::BufferBindingType::Storage { read_only: false } => "storage read_write",
            },
            wgpu::BindingType::Sampler(_) => "sampler",
            wgpu::BindingType::Texture { .. } => "texture",
            wgpu::BindingType::StorageTexture { .. } => "storage texture",
            _ => "other",
        }
    }

    fn kind_of_global(module: &naga::Module, g: &naga::GlobalVariable) -> &'static str {
        match g.space {
            naga::AddressSpace::Uniform => "uniform",
            naga::AddressSpace::Storage { access } => {
                match access.contains(naga::StorageAccess::STORE) {
                    true => "storage read_write",
                    false => "storage read",
                }
            }
            naga::AddressSpace::Handle => match module.types[g.ty].inner {
                naga::TypeInner::Sampler { .. } => "sampler",
                naga::TypeInner::Image {
                    class: naga::ImageClass::Storage { .. },
                    ..
                } => "storage texture",
                naga::TypeInner::Image { .. } => "texture",
                _ => "other",
            },
            _ => "other",
        }
    }

    /// The Rust bind-group layout has exactly the WGSL's bindings, each of the same
    /// kind: the bindings are read from `bindings.wgsl` by naga.
    #[test]
    fn layout_matches_the_wgsl_bindings() {
        for out in [OutputFormat::Rgba32Float, OutputFormat::Rgba8Unorm] {
            let src = compose(Method::L1, out);
            let module = naga::front::wgsl::parse_str(&src).unwrap();
            let mut wgsl: Vec<(u32, &str)> = module
                .global_variables
                .iter()
                .filter_map(|(_, g)| {
                    let b = g.binding.as_ref()?;
                    assert_eq!(b.group, 0, "{:?}", g.name);
                    Some((b.binding, kind_of_global(&module, g)))
                })
                .collect();
            wgsl.sort();
            let rust: Vec<(u32, &str)> = layout_entries(out)
                .iter()
                .map(|e| (e.binding, kind_of_entry(e)))
                .collect();
            assert_eq!(wgsl, rust);
        }
    }
}
