//! Eq. 2 on the GPU (`shaders/shading.wgsl`): the environment uploaded ([`GpuEnv`]) and the
//! compiled pass ([`ShadingPass`]).

use super::env::{Environment, Light};
use super::ShadeParams;
use crate::error::Result;
use crate::gbuffer::GpuGBuffer;
use crate::gpu::compute::{self, bind, sampler, storage, texture, uniform};
use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// An environment on the GPU: the map (half float, for mirror and glass); its lights stay
/// in the environment frame and are turned into view space for each view.
pub struct GpuEnv {
    view: wgpu::TextureView,
    lights: Vec<Light>,
    /// The radiance of a uniform map ([`Environment::constant`]).
    pub sky: Option<glam::Vec3>,
}

impl GpuEnv {
    /// Uploads `env` and its pre-sampled `lights` (environment frame).
    pub fn upload(gpu: &Gpu, env: &Environment, lights: &[Light]) -> GpuEnv {
        let texels: Vec<half::f16> =
            env.texels.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]).map(half::f16::from_f32).collect();
        let size = wgpu::Extent3d { width: env.width, height: env.height, depth_or_array_layers: 1 };
        let tex = gpu.device.create_texture_with_data(
            &gpu.queue,
            &wgpu::TextureDescriptor {
                label: Some("lightwarp.shading.env"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba16Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytemuck::cast_slice(&texels),
        );
        GpuEnv { view: tex.create_view(&Default::default()), lights: lights.to_vec(), sky: env.constant() }
    }

    /// The pre-sampled lights (environment frame).
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The lights in view space as the shader reads them: (dir, 0), (power, 0) pairs.
    fn light_buffer(&self, gpu: &Gpu, p: &ShadeParams) -> wgpu::Buffer {
        let mut data: Vec<[f32; 4]> = Vec::new();
        for l in p.view_lights(&self.lights) {
            data.push(l.dir.extend(0.0).to_array());
            data.push(l.power.extend(0.0).to_array());
        }
        data.resize(data.len().max(2), [0.0; 4]);
        compute::storage_buffer(gpu, "lightwarp.shading.lights", &data)
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    size: [u32; 2],
    light_count: u32,
    kind: u32,
    alpha: f32,
    diffuse: f32,
    specular: f32,
    metallic: u32,
    nu: f32,
    nv: f32,
    ortho: u32,
    tan_half: f32,
    aspect: f32,
    occluded: u32,
    uniform_sky: u32,
    pad: f32,
    frame: [u32; 2],
    origin: [u32; 2],
    env_from_view: [[f32; 4]; 3],
    sky: [f32; 4],
}

/// The pass's shader: the warp's functions, then Eq. 2.
const SOURCE: &str =
    concat!(include_str!("../../shaders/warping.wgsl"), "\n", include_str!("../../shaders/shading.wgsl"));

crate::mirrors_wgsl!(MIRROR, Uniforms, 144, "Shade", "shading.wgsl", SOURCE);

/// The compiled shading pipeline.
pub struct ShadingPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl ShadingPass {
    /// Compiles the pipeline.
    pub fn new(gpu: &Gpu) -> ShadingPass {
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let layout = compute::layout(
            gpu,
            "lightwarp.shading",
            &[
                uniform(0, false),
                texture(1, wgpu::TextureSampleType::Uint),
                texture(2, float),
                storage(3, true),
                storage(4, true),
                texture(5, float),
                sampler(6),
                storage(7, false),
                storage(8, true),
            ],
        );
        let pipeline = compute::pipeline(gpu, "lightwarp.shading", SOURCE, &[&layout]);
        let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("lightwarp.shading.env"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        ShadingPass { pipeline, layout, sampler }
    }

    /// Shades every pixel; returns the radiance buffer ((r, g, b, λu λv) per pixel).
    /// `ao`, one f32 a pixel ([`crate::occlusion`]), multiplies the diffuse reflectance.
    pub fn run(
        &self,
        gpu: &Gpu,
        gb: &GpuGBuffer,
        (curv, ao): (&wgpu::Buffer, Option<&wgpu::Buffer>),
        env: &GpuEnv,
        p: &ShadeParams,
        timing: Option<&crate::gpu::timer::Timing>,
    ) -> Result<wgpu::Buffer> {
        let (w, h) = (gb.width(), gb.height());
        let m = &p.material;
        let cols = p.env_from_view.to_cols_array_2d();
        let u = Uniforms {
            size: [w, h],
            light_count: env.lights.len() as u32,
            kind: m.kind as u32,
            alpha: p.alpha,
            diffuse: m.diffuse,
            specular: m.specular,
            metallic: m.metallic as u32,
            nu: m.nu,
            nv: m.nv,
            ortho: p.ortho as u32,
            tan_half: p.tan_half,
            aspect: p.aspect,
            occluded: ao.is_some() as u32,
            uniform_sky: p.sky.is_some() as u32,
            pad: 0.0,
            frame: [p.frame.0, p.frame.1],
            origin: [p.origin.0, p.origin.1],
            env_from_view: cols.map(|c| [c[0], c[1], c[2], 0.0]),
            sky: p.sky.unwrap_or_default().extend(0.0).to_array(),
        };
        let ubuf = compute::uniform_buffer(gpu, "lightwarp.shading.params", &u);
        let out = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lightwarp.shading.radiance"),
            size: w as u64 * h as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let lights = env.light_buffer(gpu, p);
        // Without occlusion the shader reads no value: a 4-byte stand-in fills the binding.
        let open;
        let ao = match ao {
            Some(buffer) => buffer,
            None => {
                open = compute::storage_buffer(gpu, "lightwarp.shading.no-ao", &[0f32]);
                &open
            }
        };
        let gview = gb.texture.create_view(&Default::default());
        let aview = gb.albedo.create_view(&Default::default());
        let group = bind(
            gpu,
            &self.layout,
            &[
                ubuf.as_entire_binding(),
                wgpu::BindingResource::TextureView(&gview),
                wgpu::BindingResource::TextureView(&aview),
                curv.as_entire_binding(),
                lights.as_entire_binding(),
                wgpu::BindingResource::TextureView(&env.view),
                wgpu::BindingResource::Sampler(&self.sampler),
                out.as_entire_binding(),
                ao.as_entire_binding(),
            ],
        );
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let groups = (compute::groups(w, compute::WORKGROUP), compute::groups(h, compute::WORKGROUP));
        let stamps = timing.and_then(|t| t.compute("lightwarp.shading"));
        compute::dispatch(&mut enc, "lightwarp.shading", (&self.pipeline, &group), groups, stamps);
        gpu.queue.submit([enc.finish()]);
        Ok(out)
    }
}
