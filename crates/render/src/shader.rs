//! The WGSL sources and their assembly: each kernel file in `shaders/` names the shared
//! modules it needs with `#import NAME` lines (`shaders/common/NAME.wgsl`, or
//! `#import common` for all of [`COMMON_MODULES`]); the composer pastes each module
//! once, in order, and fills in the output format. Two imports are generated:
//! `constants` (from lumivol-core's values) and `output` (the target format's
//! encoding). Every function that reads one volume takes its slot at run time and the
//! loops over volumes are loops, so a pipeline is built per kernel and output format
//! (on first use) and serves any number of volumes up to
//! [`crate::gpu_types::MAX_VOLUMES`].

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
/// `bindings` (the GPU layout) and the generated `constants` and `output`.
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
    "world_grid",
    "traversal",
    "sample",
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
        "world_grid" => include_str!("../../../shaders/common/world_grid.wgsl"),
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
    let open = vec!["1.0".to_string(); dirs.len()];
    s += &u("AO_DIRECTION_COUNT", dirs.len() as u32);
    s += &u("AO_SERIES_COUNT", shadow::AO_SERIES_COUNT as u32);
    s += &u("AO_MAX_SEGMENTS", shadow::AO_MAX_SEGMENTS);
    s += &f("AO_REACH_MM", shadow::AO_REACH_MM);
    s += &f("AO_FIRST_SEGMENT_MM", shadow::AO_FIRST_SEGMENT_MM);
    s += &f("AO_MIN_FIRST_SEGMENT_MM", shadow::AO_MIN_FIRST_SEGMENT_MM);
    s += &array("AO_DIRECTIONS", "vec3f", &dirs);
    s += &array("AO_OPEN", "f32", &open);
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

/// The complete WGSL of `kernel`'s kernel writing `format`.
pub fn compose(kernel: impl Into<Kernel>, format: OutputFormat) -> String {
    let kernel = kernel.into();
    let mut out = String::new();
    let mut seen = Vec::new();
    for line in kernel_source(kernel).lines() {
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
                out.push_str(&module(kernel, format, name));
                out.push('\n');
            }
        }
    }
    out.replace("OUTPUT_FORMAT", format.wgsl())
}

/// The WGSL of module `name` for this kernel: generated (`constants`, `output`) or a
/// shared file.
fn module(kernel: Kernel, format: OutputFormat, name: &str) -> String {
    match name {
        "constants" => constants(kernel),
        "output" => match format {
            OutputFormat::Rgba8Unorm => include_str!("../../../shaders/common/output_srgb.wgsl"),
            _ => include_str!("../../../shaders/common/output_linear.wgsl"),
        }
        .to_string(),
        _ => module_source(name)
            .unwrap_or_else(|| panic!("shaders: unknown module {name:?}"))
            .to_string(),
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
            for format in formats {
                let src = compose(method, format);
                let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| {
                    panic!("{method:?}/{format:?}: {}", e.emit_to_string(&src))
                });
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::all(),
                )
                .validate(&module)
                .unwrap_or_else(|e| panic!("{method:?}/{format:?}: {e:?}"));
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
            "march::march_ray's sample: march::gather and march::shade_step",
        ),
        (
            "with_gradient",
            "march::gather's samples, which keep every volume's gradient (sample::regradient)",
        ),
        (
            "with_slot",
            "march::gather's samples, kept as a set of slots",
        ),
        (
            "pop_slot",
            "march::shade_step's loop over the volumes with matter",
        ),
        ("l2_source", "l2::source"),
        ("encode_output", "image::Image::to_srgb8 for 8-bit targets"),
    ];

    /// Every WGSL function has a same-named Rust twin in lumivol-core, or is listed
    /// above with the twin it mirrors.
    #[test]
    fn every_kernel_function_has_a_cpu_twin() {
        let core = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/src");
        let mut rust = String::new();
        for e in std::fs::read_dir(core).unwrap() {
            rust += &std::fs::read_to_string(e.unwrap().path()).unwrap();
        }
        let mut names = Vec::new();
        for method in Kernel::all() {
            let src = compose(method, OutputFormat::Rgba8Unorm);
            let module = naga::front::wgsl::parse_str(&src).unwrap();
            names.extend(module.functions.iter().filter_map(|(_, f)| f.name.clone()));
            names.extend(module.entry_points.iter().map(|e| e.name.clone()));
        }
        let mut missing = Vec::new();
        for name in names {
            let base = &name;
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

    /// The functions a WGSL file declares.
    fn declared(wgsl: &str) -> Vec<String> {
        wgsl.lines()
            .filter_map(|l| l.strip_prefix("fn "))
            .map(|rest| {
                rest.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect()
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
        let src = compose(Method::L2Paper, OutputFormat::Rgba32Float);
        assert_eq!(src.matches("fn pcg_hash").count(), 1);
        assert_eq!(src.matches("fn sample_volume(").count(), 1);
        assert_eq!(src.matches("fn fetch(").count(), 1);
        assert_eq!(src.matches("fn inside_box(").count(), 1);
        assert_eq!(src.matches("fn scatter_l2(").count(), 1);
        assert_eq!(src.matches("textureSampleLevel(pool").count(), 2);
        let mut code = src.lines().filter(|l| !l.trim_start().starts_with("//"));
        assert!(!code.any(|l| l.contains("#import") || l.contains("SLOT")));
        assert!(!src.contains("OUTPUT_FORMAT"));
    }
}
