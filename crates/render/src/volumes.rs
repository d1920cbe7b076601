//! Volume textures: one 3-D texture per volume, in a format that keeps its precision.
//!
//! | voxels | texture   | texel → value            |
//! |--------|-----------|--------------------------|
//! | u8     | r8unorm, or r16unorm where the device's 8-bit filter rounds | texel · 255 |
//! | u16    | r16unorm  | texel · 65535            |
//! | i16    | r16unorm  | texel · 65535 − 32768 (stored offset by 32768: exact, filterable) |
//! | f32    | r32float  | texel (needs FLOAT32_FILTERABLE) |
//!
//! A u8 volume goes up as r16unorm (each voxel · 257, so the texel is the same
//! fraction) where [`crate::filter_probe`] finds that the device's r8unorm filter
//! rounds its blends to 1/255 (llvmpipe): twice the memory there, CPU-exact faces.
//!
//! Without TEXTURE_FORMAT_16BIT_NORM, u16 and i16 fall back to r32float (exact too, at
//! twice the memory). Nothing else lives on the GPU per voxel: no light volumes, no
//! gradient or parameter volumes.

use std::sync::Arc;

use lumivol_core::volume::{VolumeData, Voxels};
use wgpu::util::DeviceExt;

use crate::error::RenderError;
use crate::gpu_types::TexelMap;

/// A volume's texture on the GPU (the view keeps the texture alive), kept while the scene shows the same voxels.
#[derive(Clone)]
pub struct VolumeTexture {
    /// The voxels it was made from (compared by pointer to skip re-uploads).
    pub source: Arc<VolumeData>,
    pub view: wgpu::TextureView,
    pub texel: TexelMap,
    /// Bytes on the GPU.
    pub bytes: u64,
}

/// Uploads `data` as a 3-D texture, checking the device's size limit and features;
/// `widen_u8` stores u8 voxels as r16unorm (see the module's table).
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &Arc<VolumeData>,
    widen_u8: bool,
) -> Result<VolumeTexture, RenderError> {
    let limit = device.limits().max_texture_dimension_3d;
    if data.dims.iter().any(|&d| d > limit) {
        return Err(RenderError::VolumeTooLarge {
            name: data.name.clone(),
            dims: data.dims,
            limit,
        });
    }
    let f = device.features();
    let norm16 = f.contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM);
    let float_filter = f.contains(wgpu::Features::FLOAT32_FILTERABLE);
    let need_float = |why: &str| {
        if float_filter {
            Ok(())
        } else {
            Err(RenderError::MissingFeature {
                feature: "FLOAT32_FILTERABLE",
                why: format!("to filter volume {:?} ({why})", data.name),
            })
        }
    };
    let (format, bytes, texel): (wgpu::TextureFormat, Vec<u8>, TexelMap) = match &data.voxels {
        Voxels::U8(v) if widen_u8 && norm16 => (
            wgpu::TextureFormat::R16Unorm,
            // x · 257 = x in both bytes: the same fraction of full scale, endian-free.
            v.iter().flat_map(|&x| [x, x]).collect(),
            TexelMap { a: 255.0, b: 0.0 },
        ),
        Voxels::U8(v) => (
            wgpu::TextureFormat::R8Unorm,
            v.clone(),
            TexelMap { a: 255.0, b: 0.0 },
        ),
        Voxels::U16(v) if norm16 => (
            wgpu::TextureFormat::R16Unorm,
            bytemuck::cast_slice(v).to_vec(),
            TexelMap { a: 65535.0, b: 0.0 },
        ),
        Voxels::I16(v) if norm16 => {
            let u: Vec<u16> = v.iter().map(|&x| (x as i32 + 32768) as u16).collect();
            (
                wgpu::TextureFormat::R16Unorm,
                bytemuck::cast_slice(&u).to_vec(),
                TexelMap {
                    a: 65535.0,
                    b: -32768.0,
                },
            )
        }
        Voxels::U16(_) | Voxels::I16(_) => {
            need_float("16-bit voxels without TEXTURE_FORMAT_16BIT_NORM")?;
            let f: Vec<f32> = (0..data.voxels.len()).map(|i| data.voxels.get(i)).collect();
            (
                wgpu::TextureFormat::R32Float,
                bytemuck::cast_slice(&f).to_vec(),
                TexelMap { a: 1.0, b: 0.0 },
            )
        }
        Voxels::F32(v) => {
            need_float("f32 voxels")?;
            (
                wgpu::TextureFormat::R32Float,
                bytemuck::cast_slice(v).to_vec(),
                TexelMap { a: 1.0, b: 0.0 },
            )
        }
    };
    let [w, h, d] = data.dims;
    let view = device
        .create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some(&data.name),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: d,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &bytes,
        )
        .create_view(&wgpu::TextureViewDescriptor::default());
    Ok(VolumeTexture {
        source: data.clone(),
        view,
        texel,
        bytes: bytes.len() as u64,
    })
}

/// A one-voxel texture bound to unused slots.
pub fn dummy(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::TextureView {
    device
        .create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some("empty volume slot"),
                size: wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: wgpu::TextureFormat::R8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &[0],
        )
        .create_view(&wgpu::TextureViewDescriptor::default())
}
