//! Frames back on the CPU: what an embedder that renders into its own texture needs to
//! save, test or compare a frame.

use crate::error::RenderError;

/// The texels of `texture` (2-D, one mip level, made with `COPY_SRC`), rows top to
/// bottom without padding: `width × bytes per texel` bytes each, in the texture's own
/// format (sRGB-encoded bytes for `Rgba8Unorm`, linear radiance and alpha as `f32` or
/// `f16` for the float formats). Submits its copy on `queue` and waits for it, so call
/// it after the frame's commands were submitted.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<u8>, RenderError> {
    let format = texture.format();
    let texel = format
        .block_copy_size(None)
        .ok_or_else(|| RenderError::Gpu(format!("{format:?} textures cannot be read back")))?;
    let size = wgpu::Extent3d {
        depth_or_array_layers: 1,
        ..texture.size()
    };
    let tight = (size.width * texel) as usize;
    let row = (size.width * texel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(row) * u64::from(size.height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        size,
    );
    queue.submit([encoder.finish()]);
    let padded = map_read(device, &buffer)?;
    Ok(padded
        .chunks(row as usize)
        .flat_map(|r| &r[..tight])
        .copied()
        .collect())
}

/// Maps `buffer` for reading, waits for the GPU, and copies its bytes out.
pub(crate) fn map_read(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
) -> Result<Vec<u8>, RenderError> {
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Gpu(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Gpu(e.to_string()))?
        .map_err(|e| RenderError::Gpu(e.to_string()))?;
    let bytes = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Gpu(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(bytes)
}
