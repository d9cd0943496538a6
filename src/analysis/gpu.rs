//! GPU orchestration of the analysis passes: pipelines are compiled once per device
//! ([`AnalysisPasses::new`]); [`AnalysisPasses::run`] records edges, diffusion and hessian.

use super::{AnalysisParams, Descriptor};
use crate::error::Result;
use crate::gbuffer::GpuGBuffer;
use crate::gpu::compute::{self, bind, storage, texture, uniform, TEXEL_BYTES, WORKGROUP};
use crate::gpu::{readback, timer::Timing, Gpu};
use wgpu::util::DeviceExt;

const COMMON: &str = include_str!("../../shaders/analysis_common.wgsl");
/// Dynamic-offset stride of the per-step uniform.
const STEP_STRIDE: u64 = 256;
/// Pixels per invocation of diffusion.wgsl (BW, BH there).
const DIFFUSION_BLOCK: (u32, u32) = (8, 16);

/// The per-step uniform (`Step` in diffusion.wgsl): the step index (a `u32`), written every 256
/// bytes (`STEP_STRIDE`) and bound as 16 (the smallest uniform binding).
pub const STEP_MIRROR: crate::gpu::mirror::Mirror = crate::gpu::mirror::Mirror {
    file: "diffusion.wgsl",
    source: concat!(
        include_str!("../../shaders/analysis_common.wgsl"),
        include_str!("../../shaders/diffusion.wgsl")
    ),
    wgsl: "Step",
    size: std::mem::size_of::<u32>(),
};

/// The descriptor's buffers on the GPU.
pub struct GpuDescriptor {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// (ws, wc, c, iterations) per pixel.
    pub edges: wgpu::Buffer,
    /// Diffusion state after the last step: (gx, gy, c, count) per pixel.
    pub state: wgpu::Buffer,
    /// (κu, κv, ux, uy) per pixel.
    pub curv: wgpu::Buffer,
}

impl GpuDescriptor {
    /// Uploads the curvature of a CPU descriptor, for the passes that read it (shading).
    pub fn upload_curv(gpu: &Gpu, desc: &Descriptor) -> wgpu::Buffer {
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.analysis.curv"),
            contents: bytemuck::cast_slice(&desc.curv),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        })
    }

    /// Reads everything back.
    pub fn download(&self, gpu: &Gpu) -> Result<Descriptor> {
        Ok(Descriptor {
            width: self.width,
            height: self.height,
            edges: bytemuck::pod_collect_to_vec(&readback::read_buffer(gpu, &self.edges)?),
            g: bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&readback::read_buffer(gpu, &self.state)?)
                .into_iter()
                .map(|s| [s[0], s[1]])
                .collect(),
            curv: bytemuck::pod_collect_to_vec(&readback::read_buffer(gpu, &self.curv)?),
        })
    }
}

/// The three compiled compute pipelines and their layouts.
pub struct AnalysisPasses {
    edges: wgpu::ComputePipeline,
    diffusion: wgpu::ComputePipeline,
    hessian: wgpu::ComputePipeline,
    edges_layout: wgpu::BindGroupLayout,
    diffusion_layout: wgpu::BindGroupLayout,
    step_layout: wgpu::BindGroupLayout,
    hessian_layout: wgpu::BindGroupLayout,
}

fn pipeline(
    gpu: &Gpu,
    name: &str,
    source: &str,
    layouts: &[&wgpu::BindGroupLayout],
) -> wgpu::ComputePipeline {
    compute::pipeline(gpu, &format!("lightwarp.analysis.{name}"), &format!("{COMMON}\n{source}"), layouts)
}

fn layout(gpu: &Gpu, name: &str, entries: &[wgpu::BindGroupLayoutEntry]) -> wgpu::BindGroupLayout {
    compute::layout(gpu, &format!("lightwarp.analysis.{name}"), entries)
}

impl AnalysisPasses {
    /// Compiles the pipelines.
    pub fn new(gpu: &Gpu) -> Self {
        let texture = texture(1, wgpu::TextureSampleType::Uint);
        let edges_layout = layout(
            gpu,
            "edges",
            &[uniform(0, false), texture, storage(2, true), storage(3, false), storage(4, false)],
        );
        let diffusion_layout =
            layout(gpu, "diffusion", &[uniform(0, false), storage(1, true), storage(2, false)]);
        let step_layout = layout(gpu, "diffusion.step", &[uniform(0, true)]);
        let hessian_layout =
            layout(gpu, "hessian", &[uniform(0, false), storage(1, true), storage(2, false)]);
        AnalysisPasses {
            edges: pipeline(gpu, "edges", include_str!("../../shaders/edges.wgsl"), &[&edges_layout]),
            diffusion: pipeline(
                gpu,
                "diffusion",
                include_str!("../../shaders/diffusion.wgsl"),
                &[&diffusion_layout, &step_layout],
            ),
            hessian: pipeline(gpu, "hessian", include_str!("../../shaders/hessian.wgsl"), &[&hessian_layout]),
            edges_layout,
            diffusion_layout,
            step_layout,
            hessian_layout,
        }
    }

    /// Runs the descriptor on `gb`. With a `timing` that wants wall times, every stage is
    /// submitted and waited for on its own; otherwise one submission.
    pub fn run(
        &self,
        gpu: &Gpu,
        gb: &GpuGBuffer,
        params: &AnalysisParams,
        timing: Option<&Timing>,
    ) -> Result<GpuDescriptor> {
        params.check()?;
        let (w, h) = (gb.width(), gb.height());
        let importance = params.importance_values(w, h)?;
        let u = params.uniforms(w, h, gb.footprint, importance.is_some());
        let bufs = Buffers::new(gpu, &u, importance.as_deref(), w, h);
        let binds = self.bind_groups(gpu, gb, &bufs);
        let steps = u.iterations;
        let groups = (w.div_ceil(WORKGROUP), h.div_ceil(WORKGROUP));
        // diffusion.wgsl: each invocation walks a block of BLOCK.0 x BLOCK.1 pixels.
        let diffusion_groups =
            (w.div_ceil(DIFFUSION_BLOCK.0 * WORKGROUP), h.div_ceil(DIFFUSION_BLOCK.1 * WORKGROUP));
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let stage = |enc: &mut wgpu::CommandEncoder,
                     name: &'static str,
                     record: &dyn Fn(&mut wgpu::ComputePass)| {
            {
                let timestamp_writes = timing.and_then(|t| t.compute(name));
                let mut pass = enc
                    .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(name), timestamp_writes });
                record(&mut pass);
            }
            if let Some(t) = timing.filter(|t| t.wants_wall()) {
                let done = std::mem::replace(enc, gpu.device.create_command_encoder(&Default::default()));
                gpu.queue.submit([done.finish()]);
                gpu.wait();
                t.end_wall();
            }
        };
        stage(&mut enc, "lightwarp.analysis.edges", &|pass| {
            pass.set_pipeline(&self.edges);
            pass.set_bind_group(0, &binds.edges, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        });
        stage(&mut enc, "lightwarp.analysis.diffusion", &|pass| {
            pass.set_pipeline(&self.diffusion);
            for s in 0..steps {
                pass.set_bind_group(0, &binds.ping_pong[(s % 2) as usize], &[]);
                pass.set_bind_group(1, &binds.step, &[(s as u64 * STEP_STRIDE) as u32]);
                pass.dispatch_workgroups(diffusion_groups.0, diffusion_groups.1, 1);
            }
        });
        stage(&mut enc, "lightwarp.analysis.hessian", &|pass| {
            pass.set_pipeline(&self.hessian);
            pass.set_bind_group(0, &binds.hessian, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        });
        gpu.queue.submit([enc.finish()]);
        let last = (steps % 2) as usize;
        let Buffers { edges, state, curv, .. } = bufs;
        Ok(GpuDescriptor {
            width: w,
            height: h,
            edges,
            state: state.into_iter().nth(last).expect("two buffers"),
            curv,
        })
    }

    /// The bind groups of the three stages over `bufs`.
    fn bind_groups(&self, gpu: &Gpu, gb: &GpuGBuffer, bufs: &Buffers) -> BindGroups {
        let gb_view = gb.texture.create_view(&Default::default());
        let edges = bind(
            gpu,
            &self.edges_layout,
            &[
                bufs.params.as_entire_binding(),
                wgpu::BindingResource::TextureView(&gb_view),
                bufs.importance.as_entire_binding(),
                bufs.edges.as_entire_binding(),
                bufs.state[0].as_entire_binding(),
            ],
        );
        let ping_pong = [0, 1].map(|k| {
            let r = [
                bufs.params.as_entire_binding(),
                bufs.state[k].as_entire_binding(),
                bufs.state[1 - k].as_entire_binding(),
            ];
            bind(gpu, &self.diffusion_layout, &r)
        });
        let step = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lightwarp.analysis.diffusion.step"),
            layout: &self.step_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &bufs.step,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            }],
        });
        let last = (bufs.steps % 2) as usize;
        let hessian = bind(
            gpu,
            &self.hessian_layout,
            &[
                bufs.params.as_entire_binding(),
                bufs.state[last].as_entire_binding(),
                bufs.curv.as_entire_binding(),
            ],
        );
        BindGroups { edges, ping_pong, step, hessian }
    }
}

/// The buffers of one run: uniforms, importance, the per-step indices, and the stages'
/// outputs (the diffusion ping-pongs between two states).
struct Buffers {
    params: wgpu::Buffer,
    importance: wgpu::Buffer,
    step: wgpu::Buffer,
    steps: u32,
    edges: wgpu::Buffer,
    state: [wgpu::Buffer; 2],
    curv: wgpu::Buffer,
}

impl Buffers {
    fn new(gpu: &Gpu, u: &super::Uniforms, importance: Option<&[f32]>, w: u32, h: u32) -> Buffers {
        let device = &gpu.device;
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let n = (w * h) as u64;
        let buffer = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: n * TEXEL_BYTES,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let steps = u.iterations;
        // One step index every STEP_STRIDE bytes, picked by a dynamic offset.
        let step_data: Vec<u8> = (0..steps.max(1))
            .flat_map(|s| {
                let mut block = vec![0u8; STEP_STRIDE as usize];
                block[..4].copy_from_slice(&s.to_le_bytes());
                block
            })
            .collect();
        Buffers {
            params: init("lightwarp.analysis.params", bytemuck::bytes_of(u), wgpu::BufferUsages::UNIFORM),
            importance: init(
                "lightwarp.analysis.importance",
                bytemuck::cast_slice(importance.unwrap_or(&[0.0])),
                wgpu::BufferUsages::STORAGE,
            ),
            step: init("lightwarp.analysis.diffusion.step", &step_data, wgpu::BufferUsages::UNIFORM),
            steps,
            edges: buffer("lightwarp.analysis.edges"),
            state: [buffer("lightwarp.analysis.state0"), buffer("lightwarp.analysis.state1")],
            curv: buffer("lightwarp.analysis.curv"),
        }
    }
}

/// The bind groups of one run.
struct BindGroups {
    edges: wgpu::BindGroup,
    ping_pong: [wgpu::BindGroup; 2],
    step: wgpu::BindGroup,
    hessian: wgpu::BindGroup,
}
