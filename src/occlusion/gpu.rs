//! Ambient occlusion on the GPU (`shaders/occlusion.wgsl`): the mesh's binary BVH uploaded
//! once ([`GpuBvh`]) and traversed with a stack per ray ([`OcclusionPass`]).

use super::bvh::{Bvh, GPU_DEPTH};
use super::RayFrame;
use crate::error::{Error, Result};
use crate::gbuffer::GpuGBuffer;
use crate::gpu::compute::{self, bind, storage, texture, uniform};
use crate::gpu::Gpu;
use crate::tiles::Rect;
use bytemuck::{Pod, Zeroable};

/// A mesh's BVH on the device.
pub struct GpuBvh {
    nodes: wgpu::Buffer,
    tris: wgpu::Buffer,
}

impl GpuBvh {
    /// Uploads `bvh`'s binary tree; refused where the tree is deeper than the shader's stack
    /// or larger than a storage binding (the CPU path then traces).
    pub fn upload(gpu: &Gpu, bvh: &Bvh) -> Result<GpuBvh> {
        let layout = bvh.gpu_layout();
        let limit = gpu.device.limits().max_storage_buffer_binding_size;
        let bytes = (layout.nodes.len().max(layout.tris.len()) * 16) as u64;
        if layout.depth > GPU_DEPTH || bytes > limit || layout.nodes.is_empty() {
            return Err(Error::Invalid(format!(
                "the mesh's BVH (depth {}, {} MiB) does not fit the GPU's traversal (depth {GPU_DEPTH}, {} MiB)",
                layout.depth,
                bytes >> 20,
                limit >> 20
            )));
        }
        Ok(GpuBvh {
            nodes: compute::storage_buffer(gpu, "lightwarp.occlusion.nodes", &layout.nodes),
            tris: compute::storage_buffer(gpu, "lightwarp.occlusion.tris", &layout.tris),
        })
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    size: [u32; 2],
    origin: [u32; 2],
    frame: [u32; 2],
    k: u32,
    rays: u32,
    seed: u32,
    alpha: f32,
    offset: f32,
    reach: f32,
    ortho_height: f32,
    tan_half: f32,
    footprint: [f32; 2],
    world_from_view: [[f32; 4]; 3],
    eye: [f32; 4],
    first_row: u32,
    pad: [u32; 3],
}

/// The pass's shader: the warp's functions, then the occlusion.
const SOURCE: &str =
    concat!(include_str!("../../shaders/warping.wgsl"), "\n", include_str!("../../shaders/occlusion.wgsl"));

crate::mirrors_wgsl!(MIRROR, Uniforms, 144, "Occlusion", "occlusion.wgsl", SOURCE);

/// Rays one submission traces at most: a window is cut into bands of rows (multiples of
/// the workgroup) so that no dispatch runs for seconds (Windows resets a GPU whose work
/// takes more than 2 s).
const RAYS_PER_SUBMIT: u64 = 1 << 24;

/// The compiled occlusion pipeline.
pub struct OcclusionPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl OcclusionPass {
    /// Compiles the pipeline.
    pub fn new(gpu: &Gpu) -> OcclusionPass {
        let layout = compute::layout(
            gpu,
            "lightwarp.occlusion",
            &[
                uniform(0, false),
                texture(1, wgpu::TextureSampleType::Uint),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, false),
            ],
        );
        let pipeline = compute::pipeline(gpu, "lightwarp.occlusion", SOURCE, &[&layout]);
        OcclusionPass { pipeline, layout }
    }

    /// The occlusion of every pixel of `gb` (the G-buffer of `window` of the frame `rays`
    /// describes) with its descriptor's `curv`: one f32 a pixel, 1 off the surface.
    pub fn run(
        &self,
        gpu: &Gpu,
        (gb, curv): (&GpuGBuffer, &wgpu::Buffer),
        bvh: &GpuBvh,
        rays: &RayFrame,
        window: Rect,
    ) -> wgpu::Buffer {
        let (w, h) = (gb.width(), gb.height());
        let cols = rays.world_from_view.to_cols_array_2d();
        let u = Uniforms {
            size: [w, h],
            origin: [window.x, window.y],
            frame: [rays.frame.0, rays.frame.1],
            k: rays.k,
            rays: rays.rays,
            seed: rays.seed,
            alpha: rays.alpha,
            offset: super::OFFSET_PIXELS,
            // WGSL may assume no infinities: the largest float stands for any distance.
            reach: rays.reach.min(f32::MAX),
            ortho_height: rays.ortho_height,
            tan_half: rays.tan_half,
            footprint: [rays.footprint.0, rays.footprint.1],
            world_from_view: cols.map(|c| [c[0], c[1], c[2], 0.0]),
            eye: rays.eye.extend(1.0).to_array(),
            first_row: 0,
            pad: [0; 3],
        };
        let out = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lightwarp.occlusion.ao"),
            size: (w as u64 * h as u64 * 4).max(4),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let gview = gb.texture.create_view(&Default::default());
        let per_row = (w as u64 * rays.rays as u64).max(1);
        let band = ((RAYS_PER_SUBMIT / per_row) as u32 / compute::WORKGROUP).max(1) * compute::WORKGROUP;
        for first_row in (0..h).step_by(band as usize) {
            let ubuf =
                compute::uniform_buffer(gpu, "lightwarp.occlusion.params", &Uniforms { first_row, ..u });
            let group = bind(
                gpu,
                &self.layout,
                &[
                    ubuf.as_entire_binding(),
                    wgpu::BindingResource::TextureView(&gview),
                    curv.as_entire_binding(),
                    bvh.nodes.as_entire_binding(),
                    bvh.tris.as_entire_binding(),
                    out.as_entire_binding(),
                ],
            );
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            let rows = band.min(h - first_row);
            let groups = (compute::groups(w, compute::WORKGROUP), compute::groups(rows, compute::WORKGROUP));
            compute::dispatch(&mut enc, "lightwarp.occlusion", (&self.pipeline, &group), groups, None);
            gpu.queue.submit([enc.finish()]);
        }
        out
    }
}
