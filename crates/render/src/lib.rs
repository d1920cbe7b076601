//! The lumivol GPU renderer: WGSL compute kernels for multi-volume Phong, L1 and L2 on
//! wgpu, the twins of the CPU reference in `lumivol-core`.
//!
//! It works on the caller's `wgpu::Device` and `Queue`: create a [`Renderer`], give it a
//! [`lumivol_core::Scene`] with [`Renderer::set_scene`], and record frames into your own
//! storage texture with [`Renderer::render`], or read one back with
//! [`Renderer::render_image`]. [`GpuContext`] makes a headless device for programs that
//! have none.

mod context;
mod error;
mod filter_probe;
pub mod gpu_types;
pub mod passes;
mod readback;
mod renderer;
pub mod shader;
mod volumes;

pub use context::{GpuContext, device_features, device_limits};
pub use error::RenderError;
pub use readback::read_texture;
pub use renderer::{DEFAULT_MEMORY_BUDGET, FrameTimer, RenderTarget, Renderer, TimeSource};
pub use shader::OutputFormat;

/// The scene model and CPU reference this renderer mirrors, re-exported so that an
/// embedder depends on `lumivol-render` alone (built without its file formats unless
/// the embedder asks for `lumivol-core`'s `io` feature).
pub use lumivol_core;
pub use lumivol_core::{
    Camera, Image, Light, Method, RenderSettings, Scene, SceneVolume, TransferFunction, Truth,
    VolumeData, Voxels,
};
