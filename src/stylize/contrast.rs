//! Eq. 3: L'γ = (λu λv)^γ L', the curvature-dependent contrast exaggeration (Section 6.2).
//! γ ∈ [−1, 1]; where κu = κv = 0 (or α = 0) λu λv = 1 and nothing changes.
//! `shaders/contrast.wgsl` is the GPU pass; [`cpu`] its twin.

use crate::error::{Error, Result};
use crate::gpu::compute::{self, bind, storage, uniform};
use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};

/// Checks γ's range.
pub fn check_gamma(gamma: f32) -> Result<()> {
    if !(-1.0..=1.0).contains(&gamma) {
        return Err(Error::Invalid(format!("--gamma {gamma} is out of range (-1 to 1)")));
    }
    Ok(())
}

/// The CPU twin: scales each (r, g, b, λu λv) in place.
pub fn cpu(radiance: &mut [[f32; 4]], gamma: f32) {
    for r in radiance {
        let k = r[3].powf(gamma);
        r[0] *= k;
        r[1] *= k;
        r[2] *= k;
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    count: u32,
    gamma: f32,
    pad: [u32; 2],
}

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
            include_str!("../../shaders/contrast.wgsl"),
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
        timer: Option<(&crate::gpu::timer::Timer, u32)>,
    ) {
        let count = (radiance.size() / 16) as u32;
        let u = Uniforms { count, gamma, pad: [0; 2] };
        let ubuf = compute::uniform_buffer(gpu, "lightwarp.stylize.contrast", &u);
        let group = bind(gpu, &self.layout, &[ubuf.as_entire_binding(), radiance.as_entire_binding()]);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        // 2D dispatch: a 1920x1080 image needs more than 65535 groups of 64 in x.
        let n = compute::groups(count, 64);
        let stamps = timer.map(|(t, k)| t.compute(k));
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
