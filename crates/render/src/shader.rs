//! The WGSL sources and their assembly: each kernel file in `shaders/` names the shared
//! modules it needs with `#import NAME` lines (`shaders/common/NAME.wgsl`); the
//! composer pastes each module once, in order, and fills in the output format.
//!
//! Two imports are special. `volume` is a per-slot template: it is pasted once per
//! visible volume with `SLOT` replaced by the slot number. `loops` is generated: the
//! loops over volumes (`union_interval`, `last_exit`, `extinction_at`, `sample_point`,
//! `empty_skip`)
//! unrolled into calls of the per-slot functions. So a pipeline is built per method,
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

/// The kernel file of each method.
pub fn kernel_source(method: Method) -> &'static str {
    match method {
        Method::Phong => include_str!("../../../shaders/phong.wgsl"),
        Method::L1 => include_str!("../../../shaders/l1.wgsl"),
        Method::L2 => include_str!("../../../shaders/l2.wgsl"),
    }
}

/// The shared module `name` (`shaders/common/NAME.wgsl`).
pub fn module_source(name: &str) -> Option<&'static str> {
    Some(match name {
        "bindings" => include_str!("../../../shaders/common/bindings.wgsl"),
        "math" => include_str!("../../../shaders/common/math.wgsl"),
        "phase" => include_str!("../../../shaders/common/phase.wgsl"),
        "shading" => include_str!("../../../shaders/common/shading.wgsl"),
        "march" => include_str!("../../../shaders/common/march.wgsl"),
        "volume" => include_str!("../../../shaders/common/volume.wgsl"),
        _ => return None,
    })
}

/// The loops over `volumes` slots, unrolled.
fn loops(volumes: usize) -> String {
    let each = |f: &dyn Fn(usize) -> String| (0..volumes).map(f).collect::<String>();
    format!(
        "// Generated for {volumes} volume(s): the loops over volumes, unrolled.\n\
         fn union_interval(origin: vec3f, dir: vec3f) -> vec2f {{\n    var r = vec2f(BIG, -BIG);\n    var i: vec2f;\n{}    return r;\n}}\n\n\
         fn last_exit(origin: vec3f, dir: vec3f) -> f32 {{\n    var t = 0.0;\n    var i: vec2f;\n{}    return t;\n}}\n\n\
         fn extinction_at(x: vec3f) -> f32 {{\n    var sigma = 0.0;\n{}    return sigma;\n}}\n\n\
         fn sample_point(x: vec3f, to_eye: vec3f) -> PointSample {{\n    var ps = PointSample(0.0, vec3f(0.0), -1.0);\n{}    return ps;\n}}\n\n\
         fn empty_skip(x: vec3f, dir: vec3f) -> f32 {{\n    var skip = BIG;\n{}    return skip;\n}}\n",
        each(&|k| format!(
            "    i = ray_box_{k}(origin, dir);\n    if i.x < i.y {{ r = vec2f(min(r.x, i.x), max(r.y, i.y)); }}\n"
        )),
        each(&|k| format!(
            "    i = ray_box_{k}(origin, dir);\n    if i.x < i.y {{ t = max(t, i.y); }}\n"
        )),
        each(&|k| format!("    sigma += volume_extinction_{k}(x);\n")),
        each(&|k| format!("    accumulate_{k}(x, to_eye, &ps);\n")),
        each(&|k| format!(
            "    skip = min(skip, empty_distance_{k}(x, dir));\n    if skip == 0.0 {{ return 0.0; }}\n"
        )),
    )
}

/// The complete WGSL of `method`'s kernel writing `format` for `volumes` visible
/// volumes (at most [`crate::gpu_types::MAX_VOLUMES`]).
pub fn compose(method: Method, format: OutputFormat, volumes: usize) -> String {
    let mut out = String::new();
    let mut seen = Vec::new();
    for line in kernel_source(method).lines() {
        let Some(name) = line.trim().strip_prefix("#import ") else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let name = name.trim();
        if seen.contains(&name) {
            continue;
        }
        seen.push(name);
        out.push_str(&format!("// ---- {name} ----\n"));
        match name {
            "output" => out.push_str(match format {
                OutputFormat::Rgba8Unorm => {
                    include_str!("../../../shaders/common/output_srgb.wgsl")
                }
                _ => include_str!("../../../shaders/common/output_linear.wgsl"),
            }),
            "volume" => {
                let template = module_source(name).expect("volume template");
                for k in 0..volumes {
                    out.push_str(&template.replace("SLOT", &k.to_string()));
                }
            }
            "loops" => out.push_str(&loops(volumes)),
            _ => out.push_str(
                module_source(name).unwrap_or_else(|| panic!("shaders: unknown module {name:?}")),
            ),
        }
        out.push('\n');
    }
    out.replace("OUTPUT_FORMAT", format.wgsl())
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
        for method in Method::ALL {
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
        ("main", "march::render's per-pixel loop"),
        ("march_pixel", "march::render's per-pixel body"),
        ("camera_ray_dir", "camera::CameraFrame::ray"),
        (
            "fetch",
            "volume::sample_trilinear (the texture unit filters)",
        ),
        ("ray_box_index", "traversal::ray_box (its index-space half)"),
        ("accumulate", "the per-volume body of march::sample_point"),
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
        let src = compose(Method::L2, OutputFormat::Rgba8Unorm, 2);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let mut missing = Vec::new();
        let names = module.functions.iter().filter_map(|(_, f)| f.name.clone());
        for name in names.chain(module.entry_points.iter().map(|e| e.name.clone())) {
            let base = name
                .trim_end_matches(|c: char| c.is_ascii_digit())
                .trim_end_matches('_');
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

    #[test]
    fn modules_are_pasted_once() {
        let src = compose(Method::L2, OutputFormat::Rgba32Float, 3);
        assert_eq!(src.matches("fn pcg_hash").count(), 1);
        assert_eq!(src.matches("fn sample_volume_").count(), 3);
        assert!(src.contains("fn scatter_l2_2(") && !src.contains("SLOT"));
        assert!(!src.contains("textureSampleLevel(vol3"));
        assert!(!src.contains("#import"));
        assert!(!src.contains("OUTPUT_FORMAT"));
    }
}
