//! The WGSL sources and their assembly: each kernel file in `shaders/` names the shared
//! modules it needs with `#import NAME` lines (`shaders/common/NAME.wgsl`); the
//! composer pastes each module once, in order, and fills in the output format.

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
        "sampling" => include_str!("../../../shaders/common/sampling.wgsl"),
        "transfer" => include_str!("../../../shaders/common/transfer.wgsl"),
        "gradient" => include_str!("../../../shaders/common/gradient.wgsl"),
        "phase" => include_str!("../../../shaders/common/phase.wgsl"),
        "shading" => include_str!("../../../shaders/common/shading.wgsl"),
        "traversal" => include_str!("../../../shaders/common/traversal.wgsl"),
        "march" => include_str!("../../../shaders/common/march.wgsl"),
        "output" => return None,
        _ => return None,
    })
}

/// The complete WGSL of `method`'s kernel writing `format`.
pub fn compose(method: Method, format: OutputFormat) -> String {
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
        let text = if name == "output" {
            match format {
                OutputFormat::Rgba8Unorm => {
                    include_str!("../../../shaders/common/output_srgb.wgsl")
                }
                _ => include_str!("../../../shaders/common/output_linear.wgsl"),
            }
        } else {
            module_source(name).unwrap_or_else(|| panic!("shaders: unknown module {name:?}"))
        };
        out.push_str(&format!("// ---- {name} ----\n"));
        out.push_str(text);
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
        for method in Method::ALL {
            for format in [
                OutputFormat::Rgba32Float,
                OutputFormat::Rgba16Float,
                OutputFormat::Rgba8Unorm,
            ] {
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

    #[test]
    fn modules_are_pasted_once() {
        let src = compose(Method::L2, OutputFormat::Rgba32Float);
        assert_eq!(src.matches("fn pcg_hash").count(), 1);
        assert!(!src.contains("#import"));
        assert!(!src.contains("OUTPUT_FORMAT"));
    }
}
