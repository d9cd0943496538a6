//! Eq. 2 per pixel: the GPU pass ([`ShadingPass`]) and its CPU twin ([`cpu`]).
//!
//! L'(p → e) = Σ_lights ρ(e, W⁻¹(ℓ')) ⟨n · W⁻¹(ℓ')⟩ E(ℓ') J(ℓ'), where E is a light's power and
//! both ℓ' and W⁻¹(ℓ') must lie in the hemisphere around n. Mirror and glass look the
//! environment up at the warped reflected and refracted directions instead (Eq. 1).

use super::brdf::{self, Material};
use super::env::{Environment, Light};
use crate::analysis::Descriptor;
use crate::error::Result;
use crate::gbuffer::{GBuffer, GpuGBuffer};
use crate::gpu::compute::{self, bind, sampler, storage, texture, uniform};
use crate::gpu::Gpu;
use crate::scene::{Camera, Projection};
use crate::warping::{self, Frame};
use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Vec2, Vec3};
use wgpu::util::DeviceExt;

/// What the shading needs besides the G-buffer and the descriptor.
#[derive(Clone, Copy, Debug)]
pub struct ShadeParams {
    /// Warp magnitude α (0: no warping).
    pub alpha: f32,
    /// The material.
    pub material: Material,
    /// Rotation from view space to the environment frame.
    pub env_from_view: Mat3,
    /// Orthographic projection (the eye direction is then +z everywhere).
    pub ortho: bool,
    /// tan(fov_y / 2) of a perspective camera.
    pub tan_half: f32,
    /// Width / height.
    pub aspect: f32,
}

impl ShadeParams {
    /// Parameters for `camera`, with the environment frame `env_from_world`.
    pub fn new(alpha: f32, material: Material, camera: &Camera, env_from_world: Mat3) -> ShadeParams {
        let view_rot = Mat3::from_mat4(camera.view);
        let (ortho, tan_half) = match camera.projection {
            Projection::Ortho { .. } => (true, 0.0),
            Projection::Perspective { fov_y } => (false, (fov_y.to_radians() * 0.5).tan()),
        };
        ShadeParams {
            alpha,
            material,
            env_from_view: env_from_world * view_rot.transpose(),
            ortho,
            tan_half,
            aspect: camera.width as f32 / camera.height as f32,
        }
    }

    /// The lights turned into view space.
    pub fn view_lights(&self, lights: &[Light]) -> Vec<Light> {
        let view_from_env = self.env_from_view.transpose();
        lights.iter().map(|l| Light { dir: (view_from_env * l.dir).normalize(), power: l.power }).collect()
    }

    /// Direction towards the camera through the centre of pixel (x, y) of a w x h image.
    pub fn eye(&self, x: u32, y: u32, w: u32, h: u32) -> Vec3 {
        if self.ortho {
            return Vec3::Z;
        }
        let ndc = Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
        -Vec3::new(ndc.x * self.tan_half * self.aspect, ndc.y * self.tan_half, -1.0).normalize()
    }
}

/// A tangent along the principal direction u, in the tangent plane of n.
pub fn tangent(n: Vec3, u: Vec2) -> Vec3 {
    let u3 = u.extend(0.0);
    let t = u3 - n * n.dot(u3);
    if t.length_squared() < 1e-8 {
        return n.cross(if n.x.abs() > 0.9 { Vec3::Y } else { Vec3::X }).normalize();
    }
    t.normalize()
}

/// One pixel of Eq. 2 with the BRDF materials (the CPU twin of shading.wgsl's loop).
pub fn shade_brdf(p: &ShadeParams, n: Vec3, e: Vec3, base: Vec3, curv: [f32; 4], lights: &[Light]) -> Vec3 {
    let (rd, rs) = p.material.reflectances(base);
    let frame = Frame { u: Vec2::new(curv[2], curv[3]) };
    let lam = warping::lambdas(p.alpha, curv[0], curv[1]);
    let t = tangent(n, frame.u);
    let mut out = Vec3::ZERO;
    for light in lights {
        if n.dot(light.dir) <= 0.0 {
            continue;
        }
        let local = frame.to_local(light.dir);
        // No warp, no round trip through the frame: α = 0 is exactly the unwarped sum.
        let l = if lam == Vec2::ONE { light.dir } else { frame.to_view(warping::warp_inv(local, lam)) };
        if n.dot(l) <= 0.0 {
            continue;
        }
        out += brdf::ashikhmin(&p.material, rd, rs, n, t, l, e) * light.power * warping::jacobian(local, lam);
    }
    out
}

/// The CPU twin of the shading pass for BRDF materials: (radiance, λu λv) per pixel.
pub fn cpu(gb: &GBuffer, desc: &Descriptor, params: &ShadeParams, lights: &[Light]) -> Vec<[f32; 4]> {
    let view_lights = params.view_lights(lights);
    (0..gb.texels.len())
        .map(|i| {
            let t = gb.texels[i];
            if t[3] <= 0.0 {
                return [0.0, 0.0, 0.0, 1.0];
            }
            let (x, y) = (i as u32 % gb.width, i as u32 / gb.width);
            let e = params.eye(x, y, gb.width, gb.height);
            let base = Vec3::from_slice(&gb.albedo[i][..3]);
            let c = desc.curv[i];
            let l = shade_brdf(params, Vec3::new(t[0], t[1], t[2]), e, base, c, &view_lights);
            let lam = warping::lambdas(params.alpha, c[0], c[1]);
            [l.x, l.y, l.z, lam.x * lam.y]
        })
        .collect()
}

/// An environment on the GPU: the map (half float, for mirror and glass); its lights stay
/// in the environment frame and are turned into view space for each view.
pub struct GpuEnv {
    view: wgpu::TextureView,
    lights: Vec<Light>,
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
        GpuEnv { view: tex.create_view(&Default::default()), lights: lights.to_vec() }
    }

    /// The lights in view space as the shader reads them: (dir, 0), (power, 0) pairs.
    fn light_buffer(&self, gpu: &Gpu, p: &ShadeParams) -> wgpu::Buffer {
        let mut data: Vec<[f32; 4]> = Vec::new();
        for l in p.view_lights(&self.lights) {
            data.push(l.dir.extend(0.0).to_array());
            data.push(l.power.extend(0.0).to_array());
        }
        data.resize(data.len().max(2), [0.0; 4]);
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.shading.lights"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::STORAGE,
        })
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
    pad: [f32; 3],
    env_from_view: [[f32; 4]; 3],
}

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
            ],
        );
        let source = format!(
            "{}\n{}",
            include_str!("../../shaders/warping.wgsl"),
            include_str!("../../shaders/shading.wgsl")
        );
        let pipeline = compute::pipeline(gpu, "lightwarp.shading", &source, &[&layout]);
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
    pub fn run(
        &self,
        gpu: &Gpu,
        gb: &GpuGBuffer,
        curv: &wgpu::Buffer,
        env: &GpuEnv,
        p: &ShadeParams,
        timer: Option<(&crate::gpu::timer::Timer, u32)>,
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
            pad: [0.0; 3],
            env_from_view: cols.map(|c| [c[0], c[1], c[2], 0.0]),
        };
        let ubuf = compute::uniform_buffer(gpu, "lightwarp.shading.params", &u);
        let out = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lightwarp.shading.radiance"),
            size: w as u64 * h as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let lights = env.light_buffer(gpu, p);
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
            ],
        );
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let groups = (compute::groups(w, 8), compute::groups(h, 8));
        let stamps = timer.map(|(t, k)| t.compute(k));
        compute::dispatch(&mut enc, "lightwarp.shading", (&self.pipeline, &group), groups, stamps);
        gpu.queue.submit([enc.finish()]);
        Ok(out)
    }
}
