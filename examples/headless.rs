//! Embedding lumivol-render in a wgpu program: make a device, hand it to the renderer,
//! render the built-in demo scene with L2 into our own texture, and write a PNG.
//!
//!     cargo run --release --example headless -- out.png

use lumivol_core::Method;
use lumivol_core::demo::demo_scene;
use lumivol_render::{RenderTarget, Renderer, device_features, device_limits};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "headless.png".into());
    let (width, height) = (320u32, 240u32);

    // Our own device, asking for what the renderer can use.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: device_features(&adapter),
        required_limits: device_limits(&adapter),
        ..Default::default()
    }))?;

    // The renderer borrows our device and queue.
    let mut renderer = Renderer::new(&device, &queue);
    renderer.set_scene(&demo_scene("pair")?)?;

    // Our own storage texture: 8-bit, so the kernel writes sRGB.
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("frame"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    let frame = RenderTarget {
        view: &view,
        format,
        width,
        height,
    };
    renderer.render(&mut encoder, &frame, Method::L2)?;

    // Read it back: rows padded to 256 bytes.
    let row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (row * height) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        target.as_image_copy(),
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
    // On llvmpipe a driver limit can cut very long rays short; the renderer counts them.
    let cut = renderer.last_frame_cut_rays()?;
    if cut > 0 {
        return Err(format!("{cut} rays were cut short by the driver").into());
    }
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.expect("map"));
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let padded = buffer.slice(..).get_mapped_range()?;
    let pixels: Vec<u8> = padded
        .chunks(row as usize)
        .flat_map(|r| &r[..width as usize * 4])
        .copied()
        .collect();
    image::save_buffer(&out, &pixels, width, height, image::ColorType::Rgba8)?;
    println!("wrote {out}");
    Ok(())
}
