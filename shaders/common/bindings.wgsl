// The scene as the kernels see it: one uniform block of scene-wide values, a fixed
// array of MAX_VOLUMES volume records, the baked transfer functions, majorant grids and
// page tables in storage buffers, and one 3-D atlas texture that holds every volume's
// bricks (lumivol_core::pool).
// Also the small types every kernel shares.
// Layouts match `lumivol_render::gpu_types` byte for byte.

// MAX_VOLUMES, LUT_SIZE, MAX_SCATTER_SAMPLES, BRICK, GRADIENT_EPS and the other shared
// constants are generated from lumivol-core's values (module `constants`).
const BIG: f32 = 3.0e38;

struct Scene {
    cam_origin: vec3f,
    tan_half_fov: f32,
    cam_forward: vec3f,
    width: u32,
    cam_right: vec3f,
    height: u32,
    cam_up: vec3f,
    volume_count: u32,
    light_dir: vec3f,
    step_mm: f32,
    irradiance: vec3f,
    shadow_step_mm: f32,
    ambient: vec3f,
    hg_g: f32,
    seed: u32,
    early_termination: f32,
    max_scatter_samples: u32,
    scatter_radius_mm: f32,
    surface_gradient: f32,
    specular: f32,
    shininess: f32,
    // 1: jump over samples where no volume can hold matter (the image is the same).
    empty_space_skipping: u32,
    // Primary samples one dispatch takes per ray before it stores the ray's state for
    // the next (0xffffffff: no limit). See lumivol_render::passes.
    samples_per_pass: u32,
    // The largest albedo any visible volume's TF gives (where L2's shadow ray stops).
    max_albedo: f32,
    _pad_clip: u32,
    // The path tracer's scattering events per path (0: unlimited).
    max_depth: u32,
    // xyz: offset in units of the scatter radius; w: distance falloff.
    pattern: array<vec4f, 15>,
    // Plane equations (unit normal, -normal·point): kept where dot(plane, (x, 1)) >= 0.
    // Unused planes are (0, 0, 0, 1).
    clip_planes: array<vec4f, MAX_CLIP_PLANES>,
    // 8-bit targets: radiance × exposure_scale through tone map 0 filmic, 1 clamp.
    exposure_scale: f32,
    tone_map: u32,
    // 1: a march frame joins the running average of jittered frames in path_sums
    // (lumivol_render::Renderer::refine) instead of standing alone.
    refining: u32,
    // The majorant segment's length, mm (lumivol_core::traversal::segment_length).
    segment_mm: f32,
    // The world grid (lumivol_core::world_grid): its low corner (world mm), cells per mm
    // along each axis and cells per axis; its cells in `world_cells`.
    grid_origin: vec3f,
    _pad_grid0: u32,
    grid_per_mm: vec3f,
    _pad_grid1: u32,
    grid_dims: vec3u,
    _pad_grid2: u32,
}

struct Volume {
    index_from_world: mat4x4f,
    gradient_to_world: mat3x3f,
    dims: vec3f,
    density: f32,
    // s = clamp(texel * tex_scale + tex_offset, 0, 1): the texture's normalisation,
    // the physical scaling and the window folded into one affine map.
    tex_scale: f32,
    tex_offset: f32,
    majorant_offset: u32,
    lut_offset: u32,
    bricks: vec3u,
    // How far (mm) a majorant brick's bound reaches (lumivol_core::majorant::MajorantGrid).
    reach_mm: f32,
    // The index box holding its matter: the grid's cells, or the part its crop keeps.
    box_lo: vec3f,
    // Where its page table starts in `pages`.
    page_offset: u32,
    box_hi: vec3f,
    // 1: the scene's clip planes cut this volume.
    clipped: u32,
    // Its brick grid in the pool (lumivol_core::pool::pool_bricks).
    pool_bricks: vec3u,
    _pad_pool: u32,
    // 1 / the atlas's size in texels.
    pool_inv_size: vec3f,
    _pad_inv: f32,
}

@group(0) @binding(0) var<uniform> scene: Scene;
@group(0) @binding(1) var<uniform> volumes: array<Volume, MAX_VOLUMES>;
// Per volume LUT_SIZE entries of (albedo rgb, extinction per mm before density).
@group(0) @binding(2) var<storage, read> lut_albedo_sigma: array<vec4f>;
// Per volume LUT_SIZE entries of (running integral C of the extinction before density,
// its extinction, the next entry's extinction, scatter fraction β): one load gives a
// shadow step's integral at one end (lumivol_core::transfer::Lut::sigma_integral).
@group(0) @binding(3) var<storage, read> lut_sigma: array<vec4f>;
@group(0) @binding(4) var<storage, read> majorants: array<f32>;
@group(0) @binding(5) var volume_sampler: sampler;
// Every visible volume's bricks (lumivol_core::pool) in one atlas; constant bricks
// share a slot per value.
@group(0) @binding(6) var pool: texture_3d<f32>;
// Per volume, per brick (x fastest, from volumes[].page_offset): xyz the atlas texel
// coordinate of index point (0, 0, 0) as the brick's slot places it, plus half a texel,
// so that a point q in the brick samples at (q + xyz) · pool_inv_size
// (lumivol_render::gpu_types::page_entry).
@group(0) @binding(7) var<storage, read> pages: array<vec4f>;
// The world grid's cells, x fastest, each its three slot sets (world_grid.wgsl) as
// vec2u: here, reach, toward_light.
@group(0) @binding(8) var<storage, read> world_cells: array<vec2u>;
@group(0) @binding(14) var output: texture_storage_2d<OUTPUT_FORMAT, write>;
// How many of the frame's rays a driver cut short: llvmpipe (lavapipe) ends every loop
// of an invocation once their iterations together pass 65535, silently, so the renderer
// counts the rays whose march did not end by its own test and reports them.
@group(0) @binding(15) var<storage, read_write> cut_rays: atomic<u32>;
var<private> ray_cut: bool;
// Per volume slot, where the primary ray enters its kept part and the face's outward
// normal, (t, n), t = -1 for none: set by entry_faces at the start of
// each dispatch's march (lumivol_core::march::MarchRay::faces).
var<private> faces: array<vec4f, MAX_VOLUMES>;
// The least and greatest t of those faces (t >= 0), so that a step with none in it
// skips the cut's loop over the volumes.
var<private> face_range: vec2f;

// A primary ray's march between dispatches. status: 0 not started, 1 marching, 2 done.
struct MarchState {
    radiance: vec3f,
    transmittance: f32,
    sigma_prev: f32,
    carry: f32,
    k: u32,
    status: u32,
}

// One per pixel, x fastest, cleared to zeros at the start of a frame of several
// dispatches; a frame of one dispatch neither reads nor writes it.
@group(0) @binding(16) var<storage, read_write> march_states: array<MarchState>;

// A pixel's sums over its `count` samples so far (rgb radiance and the collision
// indicator, or alpha): the mean and the standard error follow from them. A sample is
// a path (path.wgsl) or a refining march frame with its own jitter (march.wgsl).
// Cleared when the accumulation restarts (lumivol_render::Renderer::accumulate_path,
// lumivol_render::Renderer::refine).
struct PathSum {
    sum: vec4f,
    sum2: vec4f,
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(17) var<storage, read_write> path_sums: array<PathSum>;

// A point's page: its brick's atlas offset, the point clamped to the voxel centres, and
// its place in the brick (index units). Twin: what lumivol_core::pool::page_of returns.
struct PageHit {
    offset: vec3f,
    q: vec3f,
    cell: vec3f,
}

// A transfer-function lookup. Twin: lumivol_core::transfer::Material.
struct Material {
    albedo: vec3f,
    sigma: f32,
    scatter: f32,
}

// One volume's sample. Twin: lumivol_core::sample::VolumeSample (`valid` = Some).
struct VolumeSample {
    material: Material,
    gradient: vec3f,
    surfaceness: f32,
    valid: bool,
}

// What sample_point gives for one step: its total extinction, the radiance it emits
// towards the eye (before the view transmittance in front of it), its optical depth and
// the carried ratio.
struct PointSample {
    // The summed extinction at the sample (the next step's sigma_prev).
    sigma: f32,
    emitted: vec3f,
    // The step's optical depth along the view.
    tau: f32,
    // The half-space ratio later steps fall back on (march::shade_step's carry).
    carry: f32,
}

// A method's light at a step's light point. Twin: lumivol_core::source::LightSample.
struct LightSample {
    transmittance: f32,
    optical_depth: f32,
    occlusion: f32,
    open_dir: vec3f,
    surround_albedo: vec3f,
    // The environment's transmittance along each of AO_DIRECTIONS, faded over the step
    // by march.wgsl's fade_ambient.
    ambient: array<f32, AO_DIRECTION_COUNT>,
}

// One volume's source per unit extinction. Twin: lumivol_core::source::Source.
struct Source {
    light: vec3f,
    ms: vec3f,
    ms_rate: vec3f,
    ambient: vec3f,
}
