//! view.shaded on the GPU (`shaders/shaded.wgsl`): radiance to the sRGB8 picture without
//! leaving the device, for the viewer's frames on a real GPU. The CPU twin is
//! [`super::render`] followed by [`crate::view::downsample`].

use super::{Background, Tonemap};
use crate::gbuffer::GpuGBuffer;
use crate::gpu::compute::{self, bind, storage, texture, uniform};
use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    width: u32,
    height: u32,
    k: u32,
    tonemap: u32,
    background: [f32; 4],
    premultiplied: u32,
    pad: [u32; 3],
}

crate::mirrors_wgsl!(
    MIRROR,
    Uniforms,
    48,
    "Shaded",
    "shaded.wgsl",
    include_str!("../../../shaders/shaded.wgsl")
);

/// The compiled pass.
pub struct ShadedPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// The picture's texture format: sRGB8 levels as they are (storage textures cannot be
/// sRGB; egui samples its own pictures the same way and blends in sRGB).
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

impl ShadedPass {
    /// Compiles the pipeline.
    pub fn new(gpu: &Gpu) -> ShadedPass {
        let picture = wgpu::BindGroupLayoutEntry {
            binding: 3,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: FORMAT,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        };
        let entries =
            [uniform(0, false), texture(1, wgpu::TextureSampleType::Uint), storage(2, true), picture];
        let layout = compute::layout(gpu, "lightwarp.view.shaded", &entries);
        let pipeline = compute::pipeline(
            gpu,
            "lightwarp.view.shaded",
            include_str!("../../../shaders/shaded.wgsl"),
            &[&layout],
        );
        ShadedPass { pipeline, layout }
    }

    /// The picture of `radiance` (one `vec4<f32>` a G-buffer texel) over `gb`, averaged
    /// down by `k` on each side: an `Rgba8Unorm` texture of sRGB8 levels, straight alpha or,
    /// with `premultiplied`, levels times alpha (egui's convention).
    pub fn run(
        &self,
        gpu: &Gpu,
        gb: &GpuGBuffer,
        radiance: &wgpu::Buffer,
        (tonemap, background): (Tonemap, Background),
        (k, premultiplied): (u32, bool),
    ) -> wgpu::Texture {
        let (width, height) = (gb.texture.width() / k, gb.texture.height() / k);
        let u = Uniforms {
            width,
            height,
            k,
            tonemap: matches!(tonemap, Tonemap::Clamp) as u32,
            background: background.rgba().map(f32::from),
            premultiplied: premultiplied as u32,
            pad: [0; 3],
        };
        let picture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("lightwarp.view.shaded"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let ubuf = compute::uniform_buffer(gpu, "lightwarp.view.shaded", &u);
        let gview = gb.texture.create_view(&Default::default());
        let pview = picture.create_view(&Default::default());
        let group = bind(
            gpu,
            &self.layout,
            &[
                ubuf.as_entire_binding(),
                wgpu::BindingResource::TextureView(&gview),
                radiance.as_entire_binding(),
                wgpu::BindingResource::TextureView(&pview),
            ],
        );
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let groups =
            (compute::groups(width, compute::WORKGROUP), compute::groups(height, compute::WORKGROUP));
        compute::dispatch(&mut enc, "lightwarp.view.shaded", (&self.pipeline, &group), groups, None);
        gpu.queue.submit([enc.finish()]);
        picture
    }
}
