//! The WGSL sources and their assembly: each kernel file in `shaders/` names the shared
//! modules it needs with `#import NAME` lines (`shaders/common/NAME.wgsl`, or
//! `#import common` for all of [`COMMON_MODULES`]); the composer pastes each module
//! once, in order, and fills in the output format.
//!
//! A file's functions after its `#per_volume` line are a per-slot template: they are
//! pasted once per visible volume with `SLOT` replaced by the slot number. Three
//! imports are generated: `constants` (from lumivol-core's values), `output` (the
//! target format's encoding) and `loops`, the loops over volumes (`union_interval`,
//! `last_exit`, `extinction_at`, `sample_point`, `empty_skip`) unrolled into calls of
//! the per-slot functions. So a pipeline is built per method,
//! output format and volume count (on first use; a few ms each), and no kernel ever
//! picks a texture with a runtime index.

use lumivol_core::Method;

/// An output texture format a kernel can write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputFormat {
    /// Linear radiance and alpha, f32.
    Rgba32Float,
    /// Linear radiance and alpha, f16.
    Rgba16Float,
    /// sRGB-encoded colour and linear alpha, 8 bit (for display without a copy).
    Rgba8Unorm,
}

impl OutputFormat {
    /// The wgpu format of the target texture.
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            OutputFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
            OutputFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
            OutputFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        }
    }

    /// The format for a wgpu texture format, if kernels can write it.
    pub fn from_texture_format(f: wgpu::TextureFormat) -> Option<Self> {
        [
            OutputFormat::Rgba32Float,
            OutputFormat::Rgba16Float,
            OutputFormat::Rgba8Unorm,
        ]
        .into_iter()
        .find(|o| o.texture_format() == f)
    }

    fn wgsl(self) -> &'static str {
        match self {
            OutputFormat::Rgba32Float => "rgba32float",
            OutputFormat::Rgba16Float => "rgba16float",
            OutputFormat::Rgba8Unorm => "rgba8unorm",
        }
    }
}

/// A compute kernel: an interactive method's march, or the path tracer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// `shaders/KERNEL.wgsl` of a method (see [`Method::kernel`]): one frame per call.
    March(Method),
    /// `shaders/path.wgsl`: one more path per pixel and dispatch, accumulated.
    Path,
}

impl Kernel {
    /// Every kernel: the methods' marches in [`Method::ALL`]'s order, then the path tracer.
    pub fn all() -> Vec<Kernel> {
        let marches = Method::ALL.iter().map(|&m| Kernel::March(m));
        marches.chain([Kernel::Path]).collect()
    }

    /// The kernel's file stem in `shaders/` (and its twin module in lumivol-core).
    pub fn file(self) -> &'static str {
        match self {
            Kernel::March(m) => m.kernel(),
            Kernel::Path => "path",
        }
    }

    /// A label for pipelines and passes.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::March(m) => m.name(),
            Kernel::Path => "path",
        }
    }

    /// Whether the kernel casts shadow rays (`METHOD_SHADOWS` in its constants).
    fn shadows(self) -> bool {
        match self {
            Kernel::March(m) => m.shadows(),
            Kernel::Path => true,
        }
    }
}

impl From<Method> for Kernel {
    fn from(m: Method) -> Self {
        Kernel::March(m)
    }
}

/// The kernel file of each kernel (`shaders/KERNEL.wgsl`, see [`Kernel::file`]).
pub fn kernel_source(kernel: impl Into<Kernel>) -> &'static str {
    match kernel.into() {
        Kernel::March(Method::Phong) => include_str!("../../../shaders/phong.wgsl"),
        Kernel::March(Method::L1) => include_str!("../../../shaders/l1.wgsl"),
        Kernel::March(Method::L2Paper) => include_str!("../../../shaders/l2_paper.wgsl"),
        Kernel::March(Method::L2) => include_str!("../../../shaders/l2.wgsl"),
        Kernel::Path => include_str!("../../../shaders/path.wgsl"),
    }
}

/// The shared modules every kernel pastes with `#import common`, in this order: each
/// `shaders/common/NAME.wgsl` is the twin of lumivol-core's `NAME.rs`, except
/// `bindings` (the GPU layout) and the generated `constants`, `loops` and `output`.
pub const COMMON_MODULES: &[&str] = &[
    "constants",
    "bindings",
    "rng",
    "math",
    "image",
    "display",
    "phase",
    "shading",
    "source",
    "camera",
    "march",
    "shadow",
    "pool",
    "volume",
    "prepared",
    "clip",
    "transfer",
    "majorant",
    "gradient",
    "traversal",
    "sample",
    "loops",
    "output",
];

/// The shared module `name` (`shaders/common/NAME.wgsl`).
pub fn module_source(name: &str) -> Option<&'static str> {
    Some(match name {
        "bindings" => include_str!("../../../shaders/common/bindings.wgsl"),
        "rng" => include_str!("../../../shaders/common/rng.wgsl"),
        "math" => include_str!("../../../shaders/common/math.wgsl"),
        "image" => include_str!("../../../shaders/common/image.wgsl"),
        "display" => include_str!("../../../shaders/common/display.wgsl"),
        "phase" => include_str!("../../../shaders/common/phase.wgsl"),
        "shading" => include_str!("../../../shaders/common/shading.wgsl"),
        "source" => include_str!("../../../shaders/common/source.wgsl"),
        "camera" => include_str!("../../../shaders/common/camera.wgsl"),
        "march" => include_str!("../../../shaders/common/march.wgsl"),
        "shadow" => include_str!("../../../shaders/common/shadow.wgsl"),
        "pool" => include_str!("../../../shaders/common/pool.wgsl"),
        "volume" => include_str!("../../../shaders/common/volume.wgsl"),
        "prepared" => include_str!("../../../shaders/common/prepared.wgsl"),
        "clip" => include_str!("../../../shaders/common/clip.wgsl"),
        "transfer" => include_str!("../../../shaders/common/transfer.wgsl"),
        "majorant" => include_str!("../../../shaders/common/majorant.wgsl"),
        "gradient" => include_str!("../../../shaders/common/gradient.wgsl"),
        "traversal" => include_str!("../../../shaders/common/traversal.wgsl"),
        "sample" => include_str!("../../../shaders/common/sample.wgsl"),
        _ => return None,
    })
}

/// The constants the kernels share with lumivol-core, written from the Rust values so
/// that the two sides cannot drift apart.
pub fn constants(kernel: Kernel) -> String {
    use lumivol_core::{l2, majorant, march, path, sample, shadow};
    let f = |name: &str, v: f32| format!("const {name}: f32 = {v:?};\n");
    let u = |name: &str, v: u32| format!("const {name}: u32 = {v}u;\n");
    let mut s = String::from("// Generated from lumivol-core's constants.\n");
    s += &u("MAX_VOLUMES", crate::gpu_types::MAX_VOLUMES as u32);
    s += &u(
        "MAX_CLIP_PLANES",
        lumivol_core::clip::MAX_CLIP_PLANES as u32,
    );
    s += &u("LUT_SIZE", lumivol_core::transfer::LUT_SIZE as u32);
    s += &u(
        "MAX_SCATTER_SAMPLES",
        lumivol_core::settings::MAX_SCATTER_SAMPLES,
    );
    s += &f("BRICK", lumivol_core::majorant::BRICK as f32);
    s += &f("POOL_BRICK", lumivol_core::pool::POOL_BRICK as f32);
    s += &f("GRADIENT_EPS", sample::GRADIENT_EPS);
    s += &f("THICK_STEP_TAU", march::THICK_STEP_TAU);
    s += &u("THICK_STEP_CELLS", march::THICK_STEP_CELLS as u32);
    s += &f("MAX_LEAD", march::MAX_LEAD);
    s += &f("FACE_CELL_TAU", march::FACE_CELL_TAU);
    s += &f("CUT_PROBE_MM", march::CUT_PROBE_MM);
    s += &f("ENTRY_TAU_TOLERANCE", march::ENTRY_TAU_TOLERANCE);
    s += &u("ENTRY_MAX_BISECTIONS", march::ENTRY_MAX_BISECTIONS);
    s += &u("THICK_STEP_CUM", march::THICK_STEP_CELLS as u32 + 1);
    s += &f("GRAZING_COSINE", march::GRAZING_COSINE);
    s += &f("MAX_RATE_RATIO", march::MAX_RATE_RATIO);
    s += &f("SHADOW_START_TAU", shadow::SHADOW_START_TAU);
    s += &f("MEAN_SIGMA_FLAT", lumivol_core::transfer::MEAN_SIGMA_FLAT);
    s += &f("TAU_OPAQUE", shadow::TAU_OPAQUE);
    s += &f("DIFFUSE_STEP_FACTOR", shadow::DIFFUSE_STEP_FACTOR);
    s += &f("SHADOW_STEP_GROWTH", shadow::SHADOW_STEP_GROWTH);
    s += &f("SHADOW_STEP_TAU", shadow::SHADOW_STEP_TAU);
    s += &f("MS_GAIN", l2::MS_GAIN);
    s += &f("MS_GAIN_G", l2::MS_GAIN_G);
    s += &f("MS_INTERREFLECTION", l2::MS_INTERREFLECTION);
    s += &f("MS_SERIES_CAP", l2::MS_SERIES_CAP);
    s += &f("MS_KAPPA", l2::MS_KAPPA);
    s += &f("MS_KAPPA_MIN", l2::MS_KAPPA_MIN);
    s += &f("REACH_VOXELS", majorant::REACH_VOXELS);
    s += &u("ROULETTE_DEPTH", path::ROULETTE_DEPTH);
    s += &format!("const METHOD_SHADOWS: bool = {};\n", kernel.shadows());
    let dirs: Vec<String> = shadow::AO_DIRECTIONS
        .iter()
        .map(|d| format!("vec3f({:?}, {:?}, {:?})", d[0], d[1], d[2]))
        .collect();
    let segs: Vec<String> = shadow::AO_SEGMENTS
        .iter()
        .map(|v| format!("{v:?}"))
        .collect();
    s += &u("AO_DIRECTION_COUNT", dirs.len() as u32);
    s += &u("AO_SEGMENT_COUNT", segs.len() as u32);
    s += &array("AO_DIRECTIONS", "vec3f", &dirs);
    s += &array("AO_SEGMENTS", "f32", &segs);
    s
}

/// A WGSL constant array `name` of `ty` holding `items` (WGSL literals).
fn array(name: &str, ty: &str, items: &[String]) -> String {
    format!(
        "const {name} = array<{ty}, {}>({});\n",
        items.len(),
        items.join(", ")
    )
}

/// `f(slot)` for every slot `0..volumes`, joined.
fn each_slot(volumes: usize, f: &dyn Fn(usize) -> String) -> String {
    (0..volumes).map(f).collect()
}

/// The loops over volumes every kernel needs, unrolled: the ray's interval through all
/// boxes, its last exit, the summed extinction, the summed majorant and the majorant
/// segment's length (twins in lumivol_core::traversal).
fn traversal_loops(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| each_slot(volumes, f);
    format!(
        "// Generated for {volumes} volume(s): the loops over volumes, unrolled.\n\
         fn union_interval(origin: vec3f, dir: vec3f) -> vec2f {{\n    var r = vec2f(BIG, -BIG);\n    var i: vec2f;\n{}    return r;\n}}\n\n\
         fn last_exit(origin: vec3f, dir: vec3f) -> f32 {{\n    var t = 0.0;\n    var i: vec2f;\n{}    return t;\n}}\n\n\
         fn extinction_at(x: vec3f) -> f32 {{\n    var sigma = 0.0;\n{}    return sigma;\n}}\n\n\
         fn majorant_at(x: vec3f) -> f32 {{\n    var mu = 0.0;\n    var p: vec3f;\n{}    return mu;\n}}\n\n\
         fn segment_length() -> f32 {{\n    var reach = BIG;\n{}    return 2.0 * reach;\n}}\n\n",
        each(&|k| format!(
            "    i = ray_box_{k}(origin, dir);\n    if i.x < i.y {{ r = vec2f(min(r.x, i.x), max(r.y, i.y)); }}\n"
        )),
        each(&|k| format!(
            "    i = ray_box_{k}(origin, dir);\n    if i.x < i.y {{ t = max(t, i.y); }}\n"
        )),
        each(&|k| format!("    sigma += volume_extinction_{k}(x);\n")),
        each(&|k| format!(
            "    p = to_index_{k}(x);\n    if !out_of_reach(volumes[{k}].dims, p) {{ mu += majorant_lookup_{k}(p); }}\n"
        )),
        each(&|k| format!("    reach = min(reach, volumes[{k}].reach_mm);\n")),
    )
}

/// The march kernels' loops over `volumes` slots, unrolled.
fn loops(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| each_slot(volumes, f);
    format!(
        "{}fn scattering_at(x: vec3f) -> vec4f {{\n    var m = vec4f(0.0);\n{}    return m;\n}}\n\n\
         fn empty_skip(x: vec3f, dir: vec3f) -> f32 {{\n    var skip = BIG;\n{}    return skip;\n}}\n\n\
         fn entry_faces(origin: vec3f, dir: vec3f) {{\n{}}}\n\n{}{}",
        traversal_loops(volumes),
        each(&|k| format!("    m += volume_scattering_{k}(x);\n")),
        each(&|k| format!(
            "    skip = min(skip, empty_distance_{k}(x, dir));\n    if skip == 0.0 {{ return 0.0; }}\n"
        )),
        each(&|k| format!("    faces[{k}] = entry_face_{k}(origin, dir);\n")),
        sample_point(volumes),
        shadow_depth(volumes),
    )
}

/// The generated `shadow_depth` (twin: lumivol_core::shadow::shadow_depth): each
/// volume's kept span and last value in locals of its own, not an array, so that no
/// driver has to keep them in memory.
fn shadow_depth(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| each_slot(volumes, f);
    let start = each(&|k| {
        format!(
            "    i = ray_box_{k}(x, dir);\n    if i.x < i.y {{ t_exit = max(t_exit, i.y); }} else {{ i = vec2f(0.0); }}\n    let span{k} = i;\n    var end{k} = volume_value_{k}(x);\n"
        )
    });
    let step = each(&|k| {
        format!(
            "        b = volume_value_{k}(xe);\n        tau += step_depth_{k}(x, dir, span{k}, seg, end{k}, b);\n        matter = max(matter, b.y);\n        end{k} = b;\n"
        )
    });
    format!(
        "
// Optical depth from x along unit dir to the last box exit, or until it passes tau_stop;
// each step pre-integrated between its ends' values (step_depth_SLOT). Each iteration
// counts against llvmpipe's loop budget (lumivol_render::passes).
fn shadow_depth(x: vec3f, dir: vec3f, sigma_start: f32, tau_stop: f32) -> f32 {{
    var t_exit = 0.0;
    var i: vec2f;
    var b: vec2f;
{start}    let ds = scene.shadow_step_mm;
    var h = ds;
    if sigma_start > 0.0 {{
        h = min(SHADOW_START_TAU / sigma_start, ds);
    }}
    // The longest a grown step may be: fixed for the scene, so found once per ray.
    let grow_cap = min(DIFFUSE_STEP_FACTOR * ds, segment_length());
    var s = 0.0;
    var tau = 0.0;
    while s < t_exit {{
        let len = min(h, t_exit - s);
        let seg = vec2f(s, s + len);
        let xe = x + seg.y * dir;
        var matter = 0.0;
{step}        if tau >= tau_stop {{
            return tau;
        }}
        var next = s + len;
        // Every volume outside, clipped or in an empty brick at the step's end.
        if matter == 0.0 && scene.empty_space_skipping != 0u {{
            next += empty_skip(x + next * dir, dir);
        }}
        if next <= s {{
            break;
        }}
        s = next;
        h = longer_step(x, dir, s, min(2.0 * h, select(ds, DIFFUSE_STEP_FACTOR * ds, tau >= TAU_OPAQUE)), grow_cap);
    }}
    return tau;
}}
"
    )
}

/// The path tracer's loops over `volumes` slots, unrolled (twins in lumivol_core::path):
/// the volume picked by its share of the extinction and the sample of the picked one.
fn path_loops(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| each_slot(volumes, f);
    format!(
        "{}fn pick_volume(x: vec3f, rng: ptr<function, Rng>) -> i32 {{\n    var sigmas: array<f32, MAX_VOLUMES>;\n    var total = 0.0;\n{}    if total <= 0.0 {{\n        return -1;\n    }}\n    var u = next_f32(rng) * total;\n    var last = -1;\n    for (var i = 0; i < {volumes}; i++) {{\n        if sigmas[i] > 0.0 {{\n            last = i;\n        }}\n        if u < sigmas[i] {{\n            return i;\n        }}\n        u -= sigmas[i];\n    }}\n    // Rounding left u past the sum: the last volume with matter.\n    return last;\n}}\n\n\
         fn sample_picked(slot: i32, x: vec3f) -> VolumeSample {{\n    var vs: VolumeSample;\n    vs.valid = false;\n    switch slot {{\n{}        default {{}}\n    }}\n    return vs;\n}}\n",
        traversal_loops(volumes),
        each(&|k| format!(
            "    sigmas[{k}] = volume_extinction_{k}(x);\n    total += sigmas[{k}];\n"
        )),
        each(&|k| format!("        case {k} {{ vs = sample_volume_{k}(x); }}\n")),
    )
}

/// The generated `sample_point`: `march::gather` and `march::shade_step`, unrolled.
fn sample_point(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| (0..volumes).map(f).collect::<String>();
    let gather = |at: &str| {
        each(&|k| {
            format!(
                "        vs{k} = sample_volume_{k}({at});\n        if vs{k}.valid {{ sigma += vs{k}.material.sigma; }}\n"
            )
        })
    };
    let declare = each(&|k| format!("    var vs{k}: VolumeSample;\n"));
    let dominant = each(&|k| format!("    dom = dominant(dom, vs{k});\n"));
    // Twin: march::cut_face (the first face entered here whose volume has matter at t
    // and behind it; the normal of the one with the most extinction at t).
    let cut = each(&|k| {
        format!(
            "    if vs{k}.valid && faces[{k}].x >= front && faces[{k}].x < t && volume_extinction_{k}(origin + (faces[{k}].x + CUT_PROBE_MM) * dir) > 0.0 {{\n        cut_t = min(cut_t, faces[{k}].x);\n        if !cut_found || vs{k}.material.sigma > cut_sigma {{\n            cut_sigma = vs{k}.material.sigma;\n            cut_normal = faces[{k}].yzw;\n        }}\n        cut_found = true;\n    }}\n"
        )
    });
    let emit = each(&|k| {
        format!(
            "    if vs{k}.valid {{ emitted += emit(vs{k}, source_{k}(x, vs{k}, -dir, light), shares); }}\n"
        )
    });
    format!(
        "fn sample_point(origin: vec3f, dir: vec3f, front_in: f32, t: f32, sigma_prev_in: f32, carry: f32) -> PointSample {{
    var front = front_in;
    var sigma_prev = sigma_prev_in;
    var x = origin + t * dir;
    var sigma = 0.0;
{declare}    {{
{gather_t}    }}
    let sigma_t = sigma;
    let empty = PointSample(sigma_t, vec3f(0.0), 0.0, carry);
    if sigma_t <= 0.0 && sigma_prev <= 0.0 {{
        return empty;
    }}
    var length = t - front;
    var dom: VolumeSample;
    dom.valid = false;
{dominant}    // A step that enters matter at a cut starts there, with the matter behind it, and
    // attenuates the light as the cut's half-space does (march::shade_step).
    var cut_found = false;
    var cut_sigma = 0.0;
    var cut_t = BIG;
    var cut_normal = vec3f(0.0);
{cut}    if cut_found {{
        // Matter in front of the face, seen at the front and just in front of it.
        let gap = cut_t - front;
        let before = extinction_at(origin + (cut_t - CUT_PROBE_MM) * dir);
        if gap > 0.0 && (sigma_prev * gap > THICK_STEP_TAU || before * gap > THICK_STEP_TAU) {{
            cut_found = false;
        }}
    }}
    var cut = 0.0;
    if cut_found {{
        front = cut_t;
        sigma_prev = extinction_at(origin + (cut_t + CUT_PROBE_MM) * dir);
        length = t - front;
        cut = half_space_ratio(cut_normal, dir, scene.light_dir);
    }}
    let cut_lit = METHOD_SHADOWS && cut_found;
    let carry_in = select(carry, cut, cut_lit);
    let hint = select(light_ratio(dom, dir, scene.light_dir, carry_in), cut, cut_lit);
    let depth = step_depth(origin, dir, front, t, sigma_prev, sigma_t, hint);
    var xl: vec3f;
    var tau: f32;
    var lead_tau: f32;
    if !depth.valid {{
        let r = linear_step(sigma_prev, sigma_t, length, hint);
        xl = origin + (front + r.centre) * dir;
        tau = r.tau;
        lead_tau = r.tau_centre;
        // An optically thick step emits near its front, and a step that leaves matter
        // holds it only there: shade it there.
        if tau > THICK_STEP_TAU || sigma_t <= 0.0 {{
            sigma = 0.0;
{gather_l}            if sigma > 0.0 {{
                x = xl;
            }} else {{
                sigma = 0.0;
                lead_tau = 0.0;
{gather_t2}            }}
        }}
    }} else {{
        x = origin + depth.centre * dir;
        sigma = 0.0;
{gather_x}        xl = x;
        tau = depth.tau;
        lead_tau = depth.tau_centre;
        // The centre fell in front of the matter in its cell: its light is the light
        // at the matter's face, and the matter is shaded in the cell.
        if sigma <= 0.0 {{
            x = origin + depth.cell_mid * dir;
            sigma = 0.0;
{gather_x}            lead_tau = 0.0;
        }}
    }}
    if sigma <= 0.0 || tau <= 0.0 {{
        return empty;
    }}
    let sigma_step = tau / length;
    dom.valid = false;
{dominant}    let light = light_sample(xl, sigma);
    var rate = 0.0;
    var next_carry = carry_in;
    if METHOD_SHADOWS && dom.valid {{
        let ratio = surface_ratio(dom, dir, scene.light_dir);
        rate = select(in_step_rate(dom.surfaceness, ratio, sigma_step, carry_in), sigma_step * cut, cut_lit);
        let entering = depth.valid && sigma_prev * length <= THICK_STEP_TAU;
        if entering && ratio >= 0.0 && !cut_lit {{
            next_carry = ratio;
        }}
    }}
    let shares = step_shares(sigma_step, rate, length, min(rate / sigma_step * lead_tau, MAX_LEAD));
    var emitted = vec3f(0.0);
{emit}    return PointSample(sigma_t, emitted * (sigma_step / sigma), tau, next_carry);
}}
",
        gather_t = gather("x"),
        gather_x = gather("x").replace("        ", "            "),
        gather_l = gather("xl").replace("        ", "            "),
        gather_t2 = gather("x").replace("        ", "                "),
    )
}

/// The complete WGSL of `method`'s kernel writing `format` for `volumes` visible
/// volumes (at most [`crate::gpu_types::MAX_VOLUMES`]).
pub fn compose(kernel: impl Into<Kernel>, format: OutputFormat, volumes: usize) -> String {
    let kernel = kernel.into();
    let mut out = String::new();
    let mut seen = Vec::new();
    let (body, per_volume) = split_per_volume(kernel_source(kernel));
    for line in body.lines() {
        let Some(name) = line.trim().strip_prefix("#import ") else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let names = match name.trim() {
            "common" => COMMON_MODULES.to_vec(),
            one => vec![one],
        };
        for name in names {
            if !seen.contains(&name) {
                seen.push(name);
                out.push_str(&format!("// ---- {name} ----\n"));
                out.push_str(&module(kernel, format, volumes, name));
                out.push('\n');
            }
        }
    }
    out.push_str(&format!("// ---- {} (per volume) ----\n", kernel.file()));
    out.push_str(&per_slot(per_volume, volumes));
    out.replace("OUTPUT_FORMAT", format.wgsl())
}

/// A file's text before its `#per_volume` line, and the template after it: functions
/// that read one volume slot, pasted once per visible volume.
fn split_per_volume(source: &str) -> (&str, &str) {
    const MARKER: &str = "\n#per_volume\n";
    match source.find(MARKER) {
        Some(i) => (&source[..i + 1], &source[i + MARKER.len()..]),
        None => (source, ""),
    }
}

/// `template` once per slot `0..volumes`, with `SLOT` replaced by the slot number.
fn per_slot(template: &str, volumes: usize) -> String {
    (0..volumes)
        .map(|k| template.replace("SLOT", &k.to_string()))
        .collect()
}

/// The WGSL of module `name` for this kernel: generated (`constants`, `loops`,
/// `output`) or a shared file with its per-volume part instantiated.
fn module(kernel: Kernel, format: OutputFormat, volumes: usize, name: &str) -> String {
    match name {
        "constants" => constants(kernel),
        "output" => match format {
            OutputFormat::Rgba8Unorm => include_str!("../../../shaders/common/output_srgb.wgsl"),
            _ => include_str!("../../../shaders/common/output_linear.wgsl"),
        }
        .to_string(),
        "loops" => loops(volumes),
        "path_loops" => path_loops(volumes),
        _ => {
            let src =
                module_source(name).unwrap_or_else(|| panic!("shaders: unknown module {name:?}"));
            let (once, template) = split_per_volume(src);
            format!("{once}{}", per_slot(template, volumes))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kernel for every output format parses and validates with naga (no GPU).
    #[test]
    fn every_kernel_validates() {
        let formats = [
            OutputFormat::Rgba32Float,
            OutputFormat::Rgba16Float,
            OutputFormat::Rgba8Unorm,
        ];
        for method in Kernel::all() {
            for (format, volumes) in formats
                .into_iter()
                .flat_map(|f| [(f, 0), (f, 1), (f, 2), (f, 8)])
            {
                let src = compose(method, format, volumes);
                let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| {
                    panic!(
                        "{method:?}/{format:?}/{volumes}: {}",
                        e.emit_to_string(&src)
                    )
                });
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::all(),
                )
                .validate(&module)
                .unwrap_or_else(|e| panic!("{method:?}/{format:?}/{volumes}: {e:?}"));
                assert!(module.entry_points.iter().any(|e| e.name == "main"));
            }
        }
    }

    /// Kernel functions with no same-named function in lumivol-core, and their twin.
    const GPU_ONLY: &[(&str, &str)] = &[
        (
            "main",
            "march::render's and path::render_path's per-pixel loop",
        ),
        (
            "march_pixel",
            "march::render's per-pixel body and march::refine's sums",
        ),
        (
            "path_pixel",
            "path::pixel_estimate's body, one sample per dispatch",
        ),
        ("mul64", "Rng::next_u32's u64 product (WGSL has no u64)"),
        ("add64", "Rng::next_u32's u64 sum (WGSL has no u64)"),
        (
            "sample_picked",
            "path::trace_path's sample_volume of the picked volume",
        ),
        ("camera_ray_dir", "camera::CameraFrame::ray"),
        (
            "fetch",
            "volume::sample_trilinear, through pool::sample_pool",
        ),
        ("ray_box_index", "traversal::ray_box (its index-space half)"),
        (
            "sample_pool_near",
            "pool::sample_pool (a gradient's taps read their centre's page)",
        ),
        (
            "sample_s_near",
            "PreparedVolume::sample_s (through sample_pool_near)",
        ),
        (
            "sample_point",
            "march::gather and march::shade_step, unrolled per volume",
        ),
        ("l2_source", "l2::source"),
        ("encode_output", "image::Image::to_srgb8 for 8-bit targets"),
    ];

    /// Every WGSL function (slot suffix removed) has a same-named Rust twin in
    /// lumivol-core, or is listed above with the twin it mirrors.
    #[test]
    fn every_kernel_function_has_a_cpu_twin() {
        let core = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/src");
        let mut rust = String::new();
        for e in std::fs::read_dir(core).unwrap() {
            rust += &std::fs::read_to_string(e.unwrap().path()).unwrap();
        }
        let mut names = Vec::new();
        for method in Kernel::all() {
            let src = compose(method, OutputFormat::Rgba8Unorm, 2);
            let module = naga::front::wgsl::parse_str(&src).unwrap();
            names.extend(module.functions.iter().filter_map(|(_, f)| f.name.clone()));
            names.extend(module.entry_points.iter().map(|e| e.name.clone()));
        }
        let mut missing = Vec::new();
        for name in names {
            // A per-slot function's `_N` suffix goes; digits that end a name stay.
            let base = match name.rsplit_once('_') {
                Some((b, n)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => b,
                _ => &name,
            };
            let twin =
                rust.contains(&format!("fn {base}(")) || rust.contains(&format!("fn {base}<"));
            if !twin && !GPU_ONLY.iter().any(|(n, _)| *n == base) {
                missing.push(base.to_string());
            }
        }
        assert!(
            missing.is_empty(),
            "WGSL functions without a Rust twin: {missing:?}"
        );
    }

    /// The functions a WGSL file declares (slot suffixes removed).
    fn declared(wgsl: &str) -> Vec<String> {
        wgsl.lines()
            .filter_map(|l| l.strip_prefix("fn "))
            .map(|rest| {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                name.trim_end_matches("_SLOT").to_string()
            })
            .collect()
    }

    /// Twins file for file: every function of `shaders/common/NAME.wgsl` is declared (or
    /// re-exported) in lumivol-core's `NAME.rs`, and every function of a kernel
    /// `shaders/KERNEL.wgsl` in the method's module `KERNEL.rs`, except the GPU-only
    /// ones listed with their twins above; each file's first lines name that twin.
    #[test]
    fn every_wgsl_file_has_a_same_named_rust_twin() {
        let core = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/src");
        let mut files: Vec<(&str, &str)> = COMMON_MODULES
            .iter()
            .filter_map(|&n| module_source(n).map(|src| (n, src)))
            .filter(|(n, _)| *n != "bindings")
            .collect();
        files.extend(
            Kernel::all()
                .into_iter()
                .map(|k| (k.file(), kernel_source(k))),
        );
        let mut missing = Vec::new();
        for (name, wgsl) in files {
            let rust = std::fs::read_to_string(core.join(format!("{name}.rs")))
                .unwrap_or_else(|e| panic!("{name}.wgsl has no twin {name}.rs: {e}"));
            let header: String = wgsl.lines().take(3).collect();
            assert!(
                header.contains(&format!("lumivol_core::{name}")),
                "{name}.wgsl's header does not name its twin lumivol_core::{name}"
            );
            for f in declared(wgsl) {
                let twin = rust.contains(&format!("fn {f}("))
                    || rust.contains(&format!("fn {f}<"))
                    || rust.contains(&format!("::{f};"));
                if !twin && !GPU_ONLY.iter().any(|(n, _)| *n == f) {
                    missing.push(format!("{name}.wgsl: {f}"));
                }
            }
        }
        assert!(
            missing.is_empty(),
            "no twin in the same-named Rust file: {missing:?}"
        );
    }

    #[test]
    fn modules_are_pasted_once() {
        let src = compose(Method::L2Paper, OutputFormat::Rgba32Float, 3);
        assert_eq!(src.matches("fn pcg_hash").count(), 1);
        assert_eq!(src.matches("fn sample_volume_").count(), 3);
        assert_eq!(src.matches("fn fetch_").count(), 3);
        assert_eq!(src.matches("fn inside_box(").count(), 1);
        let code = src.lines().filter(|l| !l.trim_start().starts_with("//"));
        assert!(src.contains("fn scatter_l2_2(") && !code.clone().any(|l| l.contains("SLOT")));
        assert_eq!(src.matches("textureSampleLevel(pool").count(), 2);
        assert!(
            !code
                .clone()
                .any(|l| l.contains("#import") || l.contains("#per_volume"))
        );
        assert!(!src.contains("OUTPUT_FORMAT"));
    }
}
