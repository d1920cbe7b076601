//! Embedding lumivol-render in a wgpu program: make a device, hand it to the renderer,
//! render the built-in demo scene with L2 into our own texture, and write a PNG.
//! `lumivol-render` is the only lumivol crate it needs.
//!
//!     cargo run --release -p lumivol-render --example headless -- out.png

use lumivol_render::lumivol_core::demo::demo_scene;
use lumivol_render::{
    Method, RenderTarget, Renderer, device_features, device_limits, read_texture,
};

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
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("frame"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let frame = RenderTarget {
        view: &view,
        format,
        width,
        height,
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    renderer.render(&mut encoder, &frame, Method::L2)?;
    queue.submit([encoder.finish()]);

    // On llvmpipe a driver limit can cut very long rays short; the renderer counts them.
    let cut = renderer.last_frame_cut_rays()?;
    if cut > 0 {
        return Err(format!("{cut} rays were cut short by the driver").into());
    }
    let pixels = read_texture(&device, &queue, &target)?;
    image::save_buffer(&out, &pixels, width, height, image::ColorType::Rgba8)?;
    println!("wrote {out}");
    Ok(())
}
