//! What can go wrong on the GPU side, each with a message that says what to do.

/// A GPU renderer error.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter at all (no driver).
    #[error(
        "no GPU adapter found ({0}). On Debian/Ubuntu install Mesa's software Vulkan driver \
         with `apt-get install -y mesa-vulkan-drivers` and run with WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),
    /// The adapter refused the device we asked for.
    #[error("could not create a GPU device on {adapter}: {message}")]
    Device { adapter: String, message: String },
    /// A feature the scene needs is missing on this device.
    #[error("the GPU device lacks {feature}, needed {why}")]
    MissingFeature { feature: &'static str, why: String },
    /// The visible volumes need more slots (their non-constant bricks, and one per
    /// constant value) than an atlas within the device's 3-D texture size holds.
    #[error(
        "volumes {volumes} need {bricks} atlas slots for their bricks of 32³ voxels, more than the \
         {capacity} an atlas within this device's max_texture_dimension_3d of {limit} holds; \
         downsample or crop them"
    )]
    PoolTooLarge {
        volumes: String,
        bricks: u64,
        capacity: u64,
        limit: u32,
    },
    /// The brick pool would take more GPU memory than the renderer's budget.
    #[error(
        "volumes {volumes} need {bytes} bytes of GPU memory for their bricks and page \
         tables, over the budget of {budget} bytes (Renderer::set_memory_budget); raise \
         the budget if the device has the memory, or downsample them"
    )]
    OverBudget {
        volumes: String,
        bytes: u64,
        budget: u64,
    },
    /// More visible volumes than the kernels have slots.
    #[error("{count} visible volumes; the GPU renderer takes at most {max} at once")]
    TooManyVolumes { count: usize, max: usize },
    /// The target texture has a format no kernel writes.
    #[error(
        "cannot render into {0:?}: use Rgba32Float, Rgba16Float or Rgba8Unorm with STORAGE_BINDING"
    )]
    UnsupportedFormat(wgpu::TextureFormat),
    /// `render` was called before `set_scene`.
    #[error("no scene has been set")]
    NoScene,
    /// A GPU operation failed (readback, validation).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The driver ended some rays' loops early, so their pixels are wrong.
    #[error(
        "{rays} ray(s) of the frame were cut short by {adapter}'s loop limit (llvmpipe ends \
         every loop of a shader invocation once their iterations together pass 65535), so \
         the image is incomplete; use a longer step or shadow step, or a hardware GPU"
    )]
    RaysCut { rays: u32, adapter: String },
    /// A frame would take more dispatches than allowed on a driver with a loop limit.
    #[error(
        "this frame needs {passes} dispatches on {adapter} (its loop limit bounds the \
         samples per dispatch), over the limit of {max}; use a longer step or shadow step"
    )]
    TooManyPasses {
        passes: u32,
        max: u32,
        adapter: String,
    },
    /// The scene fails validation (a window with lo ≥ hi, a NaN setting, …).
    #[error("invalid scene: {0}")]
    InvalidScene(String),
}
