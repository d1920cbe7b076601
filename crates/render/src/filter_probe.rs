//! How finely the device's texture unit filters 8-bit volumes, measured once per
//! renderer.
//!
//! Some drivers filter `r8unorm` textures in 8-bit fixed point and return the blend
//! rounded to 1/255 (Mesa's llvmpipe does). Under a steep transfer function that
//! rounding moves faces by tenths of a voxel: on the `mni` demo at 128×96, GPU L1
//! differed from the CPU reference by 1.8 % relRMSE with `r8unorm` and by 0.013 % with
//! the same voxels in `r16unorm` (2026-12-17). On a device whose `r8unorm` blends
//! are as fine as its `r16unorm` ones, widening would only double the memory. So the
//! renderer samples a two-texel ramp stored both ways and widens u8 volumes to
//! `r16unorm` only where the two disagree.
//!
//! The probe measures the device rather than the scene, so unlike the kernels in
//! `shaders/` it has no CPU twin; its WGSL is small enough to live here.

use crate::readback::map_read;

/// Sample positions along the ramp.
const SAMPLES: usize = 16;

/// Blends that differ by more than this between the 8- and 16-bit textures mean the
/// 8-bit filter rounds: a full-precision filter of the same texels agrees to about
/// 1e-6, one that rounds to 1/255 differs by up to 2e-3.
const TOLERANCE: f32 = 1e-4;

const PROBE_WGSL: &str = r#"
@group(0) @binding(0) var narrow: texture_3d<f32>;
@group(0) @binding(1) var wide: texture_3d<f32>;
@group(0) @binding(2) var linear: sampler;
@group(0) @binding(3) var<storage, read_write> blends: array<vec2f, 16>;

// Texel centres of the two-texel row lie at u = 0.25 and 0.75; sample between them.
@compute @workgroup_size(16)
fn main(@builtin(local_invocation_index) i: u32) {
    let f = (f32(i) + 0.37) / 16.0;
    let uvw = vec3f(0.25 + 0.5 * f, 0.5, 0.5);
    blends[i] = vec2f(
        textureSampleLevel(narrow, linear, uvw, 0.0).r,
        textureSampleLevel(wide, linear, uvw, 0.0).r,
    );
}
"#;

/// Whether u8 volumes should be stored as `r16unorm` on `device`: true when it has
/// TEXTURE_FORMAT_16BIT_NORM and its `r8unorm` blends differ from its `r16unorm`
/// blends of the same texels by more than [`TOLERANCE`]. A probe that cannot run (a
/// validation error, a lost device) answers false: the renderer then keeps `r8unorm`,
/// its former choice.
pub fn widen_u8(device: &wgpu::Device, queue: &wgpu::Queue, sampler: &wgpu::Sampler) -> bool {
    if !device
        .features()
        .contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM)
    {
        return false;
    }
    // Errors in making the probe's objects go to this scope, not to the device's
    // uncaptured-error handler (which panics by default).
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let pairs = blends(device, queue, sampler);
    if pollster::block_on(scope.pop()).is_some() {
        return false;
    }
    pairs.is_some_and(|p| p.iter().any(|[a, b]| (a - b).abs() > TOLERANCE))
}

/// The (8-bit, 16-bit) blends of a ramp from 0 to 1 at [`SAMPLES`] positions.
fn blends(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sampler: &wgpu::Sampler,
) -> Option<Vec<[f32; 2]>> {
    use wgpu::util::DeviceExt;
    let ramp = |format, bytes: &[u8]| {
        device
            .create_texture_with_data(
                queue,
                &wgpu::TextureDescriptor {
                    label: Some("filter probe"),
                    size: wgpu::Extent3d {
                        width: 2,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D3,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                bytes,
            )
            .create_view(&Default::default())
    };
    let narrow = ramp(wgpu::TextureFormat::R8Unorm, &[0, 255]);
    let wide = ramp(
        wgpu::TextureFormat::R16Unorm,
        bytemuck::cast_slice(&[0u16, 65535]),
    );
    let size = (SAMPLES * 8) as u64;
    let storage = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("filter probe blends"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("filter probe read"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("filter probe"),
        source: wgpu::ShaderSource::Wgsl(PROBE_WGSL.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("filter probe"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("filter probe"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&narrow),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&wide),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: storage.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&storage, 0, &read, 0, size);
    queue.submit([encoder.finish()]);
    let bytes = map_read(device, &read).ok()?;
    let values: &[f32] = bytemuck::cast_slice(&bytes);
    Some(values.chunks(2).map(|p| [p[0], p[1]]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On whatever device the tests get, the probe's two blends follow the ramp (so it
    /// really sampled both textures) and its answer is what they show.
    #[test]
    fn the_probe_reads_both_ramps_and_decides_by_them() {
        let Ok(ctx) = crate::GpuContext::new() else {
            eprintln!("no GPU adapter: skipped");
            return;
        };
        let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        if !ctx
            .device
            .features()
            .contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM)
        {
            assert!(!widen_u8(&ctx.device, &ctx.queue, &sampler));
            return;
        }
        let pairs = blends(&ctx.device, &ctx.queue, &sampler).expect("probe ran");
        assert_eq!(pairs.len(), SAMPLES);
        for (i, [a, b]) in pairs.iter().enumerate() {
            let f = (i as f32 + 0.37) / SAMPLES as f32;
            // Within 8-bit filter weights (1/256) plus 8-bit rounding of the blend.
            assert!((a - f).abs() < 6e-3, "8-bit blend {a} at {f}");
            assert!((b - f).abs() < 6e-3, "16-bit blend {b} at {f}");
        }
        let differ = pairs.iter().any(|[a, b]| (a - b).abs() > TOLERANCE);
        assert_eq!(widen_u8(&ctx.device, &ctx.queue, &sampler), differ);
    }
}
