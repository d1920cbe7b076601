//! A headless device for programs that do not bring their own (the CLI, tests,
//! benchmarks). Embedders create their device however they like, asking for
//! [`device_features`] and [`device_limits`].

use crate::error::RenderError;

/// The optional features the renderer uses when the adapter has them:
/// FLOAT32_FILTERABLE (f32 volumes), TEXTURE_FORMAT_16BIT_NORM (u16/i16 volumes kept at
/// 16 bits) and TIMESTAMP_QUERY (GPU frame times).
pub fn device_features(adapter: &wgpu::Adapter) -> wgpu::Features {
    let wanted = wgpu::Features::FLOAT32_FILTERABLE
        | wgpu::Features::TEXTURE_FORMAT_16BIT_NORM
        | wgpu::Features::TIMESTAMP_QUERY;
    adapter.features() & wanted
}

/// The limits to ask for: the defaults, raised to the adapter's 3-D texture size and
/// storage-buffer size so that large volumes and grids fit.
pub fn device_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let a = adapter.limits();
    wgpu::Limits {
        max_texture_dimension_3d: a.max_texture_dimension_3d,
        max_storage_buffer_binding_size: a.max_storage_buffer_binding_size,
        max_buffer_size: a.max_buffer_size,
        ..wgpu::Limits::default()
    }
}

/// An adapter, device and queue created for offscreen rendering.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Picks an adapter (honouring `WGPU_BACKEND`, e.g. `vulkan`) and creates a device with
    /// the renderer's features and limits.
    pub fn new() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let desc = wgpu::DeviceDescriptor {
            label: Some("lumivol"),
            required_features: device_features(&adapter),
            required_limits: device_limits(&adapter),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|e| RenderError::Device {
                adapter: adapter.get_info().name,
                message: e.to_string(),
            })?;
        Ok(GpuContext {
            adapter,
            device,
            queue,
        })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?})", i.name, i.backend)
    }
}
