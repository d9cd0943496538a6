//! Eq. 3 on the GPU (`shaders/contrast.wgsl`).

use crate::gpu::compute::{self, bind, storage, uniform};
use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    count: u32,
    gamma: f32,
    pad: [u32; 2],
}

crate::mirrors_wgsl!(
    MIRROR,
    Uniforms,
    16,
    "Contrast",
    "contrast.wgsl",
    include_str!("../../../shaders/contrast.wgsl")
);

/// The compiled contrast pipeline.
pub struct ContrastPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl ContrastPass {
    /// Compiles the pipeline.
    pub fn new(gpu: &Gpu) -> ContrastPass {
        let layout =
            compute::layout(gpu, "lightwarp.stylize.contrast", &[uniform(0, false), storage(1, false)]);
        let pipeline = compute::pipeline(
            gpu,
            "lightwarp.stylize.contrast",
            include_str!("../../../shaders/contrast.wgsl"),
            &[&layout],
        );
        ContrastPass { pipeline, layout }
    }

    /// Applies Eq. 3 in place to a radiance buffer of (r, g, b, λu λv) per pixel.
    pub fn run(
        &self,
        gpu: &Gpu,
        radiance: &wgpu::Buffer,
        gamma: f32,
        timing: Option<&crate::gpu::timer::Timing>,
    ) {
        let count = (radiance.size() / 16) as u32;
        let u = Uniforms { count, gamma, pad: [0; 2] };
        let ubuf = compute::uniform_buffer(gpu, "lightwarp.stylize.contrast", &u);
        let group = bind(gpu, &self.layout, &[ubuf.as_entire_binding(), radiance.as_entire_binding()]);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        // 2D dispatch: a 1920x1080 image needs more than 65535 groups of WORKGROUP_1D in x.
        let n = compute::groups(count, compute::WORKGROUP_1D);
        let stamps = timing.and_then(|t| t.compute("lightwarp.stylize.contrast"));
        compute::dispatch(
            &mut enc,
            "lightwarp.stylize.contrast",
            (&self.pipeline, &group),
            (n.min(65535), n.div_ceil(65535)),
            stamps,
        );
        gpu.queue.submit([enc.finish()]);
    }
}
