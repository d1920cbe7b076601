//! The brick pool on the GPU: one 3-D atlas texture that holds every visible volume's
//! bricks (constant ones in a slot shared per value), and the page tables that find them ([`lumivol_core::pool`]).
//! The atlas has one format for the scene, the narrowest that keeps every volume's
//! voxels exact:
//!
//! | visible voxels | atlas | texel → value |
//! |--------|-----------|--------------------------|
//! | u8 only | r8unorm, or r16unorm where the device's 8-bit filter rounds | texel · 255 |
//! | u8, u16, i16 | r16unorm | u8 stored · 257: texel · 255; u16: texel · 65535; i16 stored offset by 32768: texel · 65535 − 32768 |
//! | any f32 (or 16-bit without TEXTURE_FORMAT_16BIT_NORM) | r32float (needs FLOAT32_FILTERABLE) | texel |
//!
//! A u8-only scene goes up as r16unorm where [`crate::filter_probe`] finds that the
//! device's r8unorm filter rounds its blends to 1/255 (llvmpipe): twice the memory
//! there, CPU-exact faces. A scene mixing u8 with f32 stores its u8 volumes as f32 (4×
//! their bytes): one atlas means one format. Nothing else lives on the GPU per voxel:
//! no light volumes, no gradient or parameter volumes.

use std::sync::Arc;

use lumivol_core::pool::{Page, PoolLayout, brick_of, brick_voxels};
use lumivol_core::volume::{VolumeData, Voxels};
use wgpu::util::DeviceExt;

use crate::error::RenderError;
use crate::gpu_types::{PoolPlace, TexelMap, page_entry};

/// The atlas's texel format for a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum AtlasFormat {
    R8,
    R16,
    R32,
}

impl AtlasFormat {
    fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            AtlasFormat::R8 => wgpu::TextureFormat::R8Unorm,
            AtlasFormat::R16 => wgpu::TextureFormat::R16Unorm,
            AtlasFormat::R32 => wgpu::TextureFormat::R32Float,
        }
    }

    fn bytes(self) -> u64 {
        match self {
            AtlasFormat::R8 => 1,
            AtlasFormat::R16 => 2,
            AtlasFormat::R32 => 4,
        }
    }

    /// How a texel of a volume of `voxels` maps back to its stored value.
    fn texel_map(self, voxels: &Voxels) -> TexelMap {
        match (self, voxels) {
            (AtlasFormat::R32, _) => TexelMap { a: 1.0, b: 0.0 },
            (_, Voxels::U8(_)) => TexelMap { a: 255.0, b: 0.0 },
            (_, Voxels::I16(_)) => TexelMap {
                a: 65535.0,
                b: -32768.0,
            },
            _ => TexelMap { a: 65535.0, b: 0.0 },
        }
    }

    /// The integer a 16-bit texel stores for stored value `v` of `voxels`.
    fn unorm16(voxels: &Voxels, v: f32) -> u16 {
        match voxels {
            // x · 257 = x in both bytes: the same fraction of full scale.
            Voxels::U8(_) => v as u16 * 257,
            Voxels::I16(_) => (v as i32 + 32768) as u16,
            _ => v as u16,
        }
    }
}

/// The visible volumes' bricks on the GPU, kept while the scene shows the same voxels.
pub struct Pool {
    /// The voxels it was made from, in slot order (compared by pointer to skip re-uploads).
    pub sources: Vec<Arc<VolumeData>>,
    pub view: wgpu::TextureView,
    pub pages: wgpu::Buffer,
    /// Per volume: where its page table starts, its brick grid and the atlas's size.
    pub places: Vec<PoolPlace>,
    /// Per volume: its texels' map back to stored values.
    pub texels: Vec<TexelMap>,
    /// Bytes of the atlas texture.
    pub atlas_bytes: u64,
    /// Bricks with a slot of their own, and bricks in all (constant ones share a slot
    /// per value).
    pub stored_bricks: u32,
    pub total_bricks: u32,
    /// The bytes, as loaded (u8, u16, i16 or f32), of the voxels in bricks with a slot:
    /// the yardstick for the atlas's size (edge bricks count only their own voxels).
    pub stored_voxel_bytes: u64,
}

impl Pool {
    /// Whether this pool holds exactly `volumes`, in this order.
    pub fn holds(&self, volumes: &[&Arc<VolumeData>]) -> bool {
        self.sources.len() == volumes.len()
            && self
                .sources
                .iter()
                .zip(volumes)
                .all(|(a, b)| Arc::ptr_eq(a, b))
    }
}

/// The atlas format for `volumes` on a device with features `f`; `widen_u8` stores
/// u8-only scenes as r16unorm (see the module's table).
fn atlas_format(
    volumes: &[&Arc<VolumeData>],
    f: wgpu::Features,
    widen_u8: bool,
) -> Result<AtlasFormat, RenderError> {
    let norm16 = f.contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM);
    let float_filter = f.contains(wgpu::Features::FLOAT32_FILTERABLE);
    let mut format = AtlasFormat::R8;
    for data in volumes {
        let want = match &data.voxels {
            Voxels::U8(_) if widen_u8 && norm16 => AtlasFormat::R16,
            Voxels::U8(_) => AtlasFormat::R8,
            Voxels::U16(_) | Voxels::I16(_) if norm16 => AtlasFormat::R16,
            Voxels::U16(_) | Voxels::I16(_) | Voxels::F32(_) => {
                if !float_filter {
                    let why = match &data.voxels {
                        Voxels::F32(_) => "f32 voxels",
                        _ => "16-bit voxels without TEXTURE_FORMAT_16BIT_NORM",
                    };
                    return Err(RenderError::MissingFeature {
                        feature: "FLOAT32_FILTERABLE",
                        why: format!("to filter volume {:?} ({why})", data.name),
                    });
                }
                AtlasFormat::R32
            }
        };
        format = format.max(want);
    }
    Ok(format)
}

/// Lays out and uploads `volumes`' bricks, refusing a pool the device's 3-D texture
/// limit cannot hold or one over `budget` bytes before anything is allocated.
pub fn build(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    volumes: &[&Arc<VolumeData>],
    widen_u8: bool,
    budget: u64,
) -> Result<Pool, RenderError> {
    let format = atlas_format(volumes, device.features(), widen_u8)?;
    let data: Vec<&VolumeData> = volumes.iter().map(|v| v.as_ref()).collect();
    let limit = device.limits().max_texture_dimension_3d;
    let names = || {
        let n: Vec<&str> = data.iter().map(|d| d.name.as_str()).collect();
        n.join(", ")
    };
    let layout = PoolLayout::new(&data, limit).map_err(|e| RenderError::PoolTooLarge {
        volumes: names(),
        bricks: e.bricks,
        capacity: e.capacity,
        limit,
    })?;
    let atlas_bytes = layout.texels() * format.bytes();
    let total_bricks: usize = layout.volumes.iter().map(|t| t.pages.len()).sum();
    let page_bytes = (total_bricks as u64 + 1) * std::mem::size_of::<[f32; 4]>() as u64;
    if atlas_bytes + page_bytes > budget {
        return Err(RenderError::OverBudget {
            volumes: names(),
            bytes: atlas_bytes + page_bytes,
            budget,
        });
    }
    // Kept in their own type and viewed as bytes, so the atlas is not copied again.
    let (r8, r16, r32);
    let bytes: &[u8] = match format {
        AtlasFormat::R8 => {
            r8 = layout.atlas(&data, 0u8, |v, i| match &data[v].voxels {
                Voxels::U8(x) => x[i],
                _ => unreachable!("an r8 atlas holds u8 volumes only"),
            });
            &r8
        }
        AtlasFormat::R16 => {
            r16 = layout.atlas(&data, 0u16, |v, i| {
                let vox = &data[v].voxels;
                AtlasFormat::unorm16(vox, vox.get(i))
            });
            bytemuck::cast_slice(&r16)
        }
        AtlasFormat::R32 => {
            r32 = layout.atlas(&data, 0f32, |v, i| data[v].voxels.get(i));
            bytemuck::cast_slice(&r32)
        }
    };
    let [w, h, d] = layout.size();
    let view = device
        .create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some("brick pool"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: d,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: format.texture_format(),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytes,
        )
        .create_view(&wgpu::TextureViewDescriptor::default());
    let mut stored_voxel_bytes = 0;
    let mut entries: Vec<[f32; 4]> = Vec::with_capacity(total_bricks + 1);
    let mut places = Vec::with_capacity(data.len());
    for (vol, table) in data.iter().zip(&layout.volumes) {
        places.push(PoolPlace {
            page_offset: entries.len() as u32,
            bricks: table.bricks,
            atlas: layout.size(),
        });
        let per_voxel = vol.voxels.bytes_per_voxel() as u64;
        for (i, &p) in table.pages.iter().enumerate() {
            let b = brick_of(table.bricks, i);
            if let Page::Stored { .. } = p {
                stored_voxel_bytes += brick_voxels(vol.dims, b) * per_voxel;
            }
            entries.push(page_entry(p, b));
        }
    }
    // Storage buffers may not be empty.
    entries.push([0.0; 4]);
    let pages = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("pages"),
        contents: bytemuck::cast_slice(&entries),
        usage: wgpu::BufferUsages::STORAGE,
    });
    Ok(Pool {
        sources: volumes.iter().map(|v| (*v).clone()).collect(),
        view,
        pages,
        places,
        texels: data.iter().map(|d| format.texel_map(&d.voxels)).collect(),
        atlas_bytes,
        stored_bricks: layout.stored,
        total_bricks: total_bricks as u32,
        stored_voxel_bytes,
    })
}
