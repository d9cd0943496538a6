//! GPU orchestration of the analysis passes: pipelines are compiled once per device
//! ([`AnalysisPasses::new`]); [`AnalysisPasses::run`] records edges, diffusion and hessian.

use super::{AnalysisParams, Descriptor, Pyramid, SMOOTH_STEPS};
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
            edges: readback::read_buffer(gpu, &self.edges)?,
            g: readback::read_buffer::<[f32; 4]>(gpu, &self.state)?
                .into_iter()
                .map(|s| [s[0], s[1]])
                .collect(),
            curv: readback::read_buffer(gpu, &self.curv)?,
        })
    }
}

/// The three compiled compute pipelines and their layouts, and the diffusion's pyramid.
pub struct AnalysisPasses {
    edges: wgpu::ComputePipeline,
    diffusion: wgpu::ComputePipeline,
    hessian: wgpu::ComputePipeline,
    edges_layout: wgpu::BindGroupLayout,
    diffusion_layout: wgpu::BindGroupLayout,
    step_layout: wgpu::BindGroupLayout,
    hessian_layout: wgpu::BindGroupLayout,
    pyramid: PyramidPasses,
}

/// The uniform of diffusion_pyramid.wgsl: the sizes of a finer and a coarser level.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Pair {
    fine: [u32; 2],
    coarse: [u32; 2],
    fine_full: u32,
    pad: [u32; 3],
}

crate::mirrors_wgsl!(
    PAIR_MIRROR,
    Pair,
    32,
    "Pair",
    "diffusion_pyramid.wgsl",
    include_str!("../../shaders/diffusion_pyramid.wgsl")
);

/// The pyramid's pipelines (one per entry point of diffusion_pyramid.wgsl) and their
/// layouts, each holding only the bindings its entry point reads or writes.
struct PyramidPasses {
    members: (wgpu::ComputePipeline, wgpu::BindGroupLayout),
    coarsen: (wgpu::ComputePipeline, wgpu::BindGroupLayout),
    step: (wgpu::ComputePipeline, wgpu::BindGroupLayout),
    prolong: (wgpu::ComputePipeline, wgpu::BindGroupLayout),
}

/// The bindings of diffusion_pyramid.wgsl.
const PAIR: u32 = 0;
const FINE: u32 = 1;
const FINE_MASS: u32 = 2;
const FINE_MEMBER: u32 = 3;
const COARSE: u32 = 4;
const COARSE_MASS: u32 = 5;
const COARSE_MASK: u32 = 6;
const OUT: u32 = 7;

impl PyramidPasses {
    fn new(gpu: &Gpu) -> Self {
        let label = "lightwarp.analysis.diffusion.pyramid";
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/diffusion_pyramid.wgsl").into()),
        });
        let entry = |name: &str, bindings: &[(u32, bool)]| {
            let mut entries = vec![uniform(PAIR, false)];
            entries.extend(bindings.iter().map(|&(b, read_only)| storage(b, read_only)));
            let layout = layout(gpu, &format!("diffusion.{name}"), &entries);
            let label = format!("lightwarp.analysis.diffusion.{name}");
            (compute::pipeline_with(gpu, &label, &module, name, &[&layout]), layout)
        };
        PyramidPasses {
            members: entry("members", &[(FINE, true), (FINE_MASS, true), (COARSE_MASK, false)]),
            coarsen: entry(
                "coarsen",
                &[
                    (FINE, true),
                    (FINE_MASS, true),
                    (FINE_MEMBER, false),
                    (COARSE_MASS, false),
                    (COARSE_MASK, false),
                    (OUT, false),
                ],
            ),
            step: entry("step", &[(FINE, true), (FINE_MASS, true), (OUT, false)]),
            prolong: entry(
                "prolong",
                &[
                    (FINE, true),
                    (FINE_MASS, true),
                    (FINE_MEMBER, false),
                    (COARSE, true),
                    (COARSE_MASS, false),
                    (OUT, false),
                ],
            ),
        }
    }
}

/// A bind group of explicitly numbered buffers.
fn bind_buffers(
    gpu: &Gpu,
    layout: &wgpu::BindGroupLayout,
    buffers: &[(u32, &wgpu::Buffer)],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .map(|&(binding, b)| wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() })
        .collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout, entries: &entries })
}

/// One coarse level of the pyramid on the GPU: its size, cells (two, to ping-pong: the
/// coarsened level is the first), masses, the member masks of its cells, and the
/// membership of the finer level's cells.
struct GpuLevel {
    size: (u32, u32),
    cells: [wgpu::Buffer; 2],
    mass: wgpu::Buffer,
    mask: wgpu::Buffer,
}

/// Records a [`Pyramid`] of the diffusion in `pass`: the level-0 state is `state[0]`
/// (after analysis.edges) and the result lands in `state[1]`, after `diffusion`'s
/// [`SMOOTH_STEPS`] at full resolution.
struct PyramidRun<'a> {
    gpu: &'a Gpu,
    passes: &'a AnalysisPasses,
    levels: Vec<GpuLevel>,
    members: Vec<wgpu::Buffer>,
    dummy: wgpu::Buffer,
}

impl<'a> PyramidRun<'a> {
    fn new(gpu: &'a Gpu, passes: &'a AnalysisPasses, (w, h): (u32, u32), p: Pyramid) -> Self {
        let buffer = |label: &str, n: u64, bytes: u64| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (n * bytes).max(16),
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let mut size = (w, h);
        let mut members = Vec::new();
        let mut levels = Vec::new();
        for _ in 0..p.levels {
            members.push(buffer("lightwarp.analysis.diffusion.member", size.0 as u64 * size.1 as u64, 4));
            size = (size.0.div_ceil(2), size.1.div_ceil(2));
            let n = size.0 as u64 * size.1 as u64;
            levels.push(GpuLevel {
                size,
                cells: [0, 1].map(|_| buffer("lightwarp.analysis.diffusion.cells", n, TEXEL_BYTES)),
                mass: buffer("lightwarp.analysis.diffusion.mass", n, 4),
                mask: buffer("lightwarp.analysis.diffusion.mask", n, 4),
            });
        }
        let dummy = buffer("lightwarp.analysis.diffusion.none", 4, 4);
        PyramidRun { gpu, passes, levels, members, dummy }
    }

    fn pair(&self, fine: (u32, u32), coarse: (u32, u32), fine_full: bool) -> wgpu::Buffer {
        let pair = Pair {
            fine: [fine.0, fine.1],
            coarse: [coarse.0, coarse.1],
            fine_full: fine_full as u32,
            pad: [0; 3],
        };
        self.gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.analysis.diffusion.pair"),
            contents: bytemuck::bytes_of(&pair),
            usage: wgpu::BufferUsages::UNIFORM,
        })
    }

    /// Bind groups for every dispatch, in order, with their pipelines and sizes; the full
    /// resolution's smoothing steps are left to the caller.
    fn dispatches(
        &self,
        full: (u32, u32),
        state: &[wgpu::Buffer; 2],
        coarse_steps: u32,
    ) -> Vec<(&'a wgpu::ComputePipeline, wgpu::BindGroup, (u32, u32))> {
        let passes = &self.passes.pyramid;
        let mut out = Vec::new();
        let n = self.levels.len();
        // Level ℓ's cells before its steps, size and mass (full resolution: the state, no mass).
        let fine = |l: usize| {
            if l == 0 {
                (&state[0], full, &self.dummy)
            } else {
                let lv = &self.levels[l - 1];
                (&lv.cells[0], lv.size, &lv.mass)
            }
        };
        for l in 0..n {
            let (cells, size, mass) = fine(l);
            let coarse = &self.levels[l];
            let pair = self.pair(size, coarse.size, l == 0);
            let members = bind_buffers(
                self.gpu,
                &passes.members.1,
                &[(PAIR, &pair), (FINE, cells), (FINE_MASS, mass), (COARSE_MASK, &coarse.mask)],
            );
            out.push((&passes.members.0, members, coarse.size));
            let coarsen = bind_buffers(
                self.gpu,
                &passes.coarsen.1,
                &[
                    (PAIR, &pair),
                    (FINE, cells),
                    (FINE_MASS, mass),
                    (FINE_MEMBER, &self.members[l]),
                    (COARSE_MASS, &coarse.mass),
                    (COARSE_MASK, &coarse.mask),
                    (OUT, &coarse.cells[0]),
                ],
            );
            out.push((&passes.coarsen.0, coarsen, coarse.size));
        }
        // Steps on a coarse level, ping-ponging from cells[from]; returns where they end.
        let steps = |out: &mut Vec<_>, level: &GpuLevel, from: usize, count: u32| {
            let pair = self.pair(level.size, (0, 0), false);
            // Two bind groups, one for each way of the ping-pong.
            let binds = [0, 1].map(|k| {
                let (a, b) = (&level.cells[(from + k) % 2], &level.cells[(from + k + 1) % 2]);
                bind_buffers(
                    self.gpu,
                    &passes.step.1,
                    &[(PAIR, &pair), (FINE, a), (FINE_MASS, &level.mass), (OUT, b)],
                )
            });
            for s in 0..count as usize {
                out.push((&passes.step.0, binds[s % 2].clone(), level.size));
            }
            (from + count as usize) % 2
        };
        let mut at = steps(&mut out, &self.levels[n - 1], 0, coarse_steps);
        for l in (0..n).rev() {
            let coarse = &self.levels[l];
            let (cells, size, mass) = fine(l);
            let target = if l == 0 { &state[1] } else { &self.levels[l - 1].cells[1] };
            let pair = self.pair(size, coarse.size, l == 0);
            let prolong = bind_buffers(
                self.gpu,
                &passes.prolong.1,
                &[
                    (PAIR, &pair),
                    (FINE, cells),
                    (FINE_MASS, mass),
                    (FINE_MEMBER, &self.members[l]),
                    (COARSE, &coarse.cells[at]),
                    (COARSE_MASS, &coarse.mass),
                    (OUT, target),
                ],
            );
            out.push((&passes.prolong.0, prolong, size));
            if l > 0 {
                at = steps(&mut out, &self.levels[l - 1], 1, SMOOTH_STEPS);
            }
        }
        out
    }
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
            pyramid: PyramidPasses::new(gpu),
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
        let pyramid = params.pyramid(u.iterations);
        // Steps at full resolution: all of them, or the pyramid's smoothing after its last
        // level (which leaves the state in state[1]).
        let (steps, first) = pyramid.map_or((u.iterations, 0), |_| (SMOOTH_STEPS, 1));
        let last = (first + steps as usize) % 2;
        let bufs = Buffers::new(gpu, &u, importance.as_deref(), (w, h), steps);
        let binds = self.bind_groups(gpu, gb, &bufs, last);
        let run = pyramid.map(|p| (PyramidRun::new(gpu, self, (w, h), p), p.coarse_steps));
        let coarse = run.as_ref().map(|(r, n)| r.dispatches((w, h), &bufs.state, *n)).unwrap_or_default();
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
            for (pipeline, bind, size) in &coarse {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, bind, &[]);
                pass.dispatch_workgroups(size.0.div_ceil(WORKGROUP), size.1.div_ceil(WORKGROUP), 1);
            }
            pass.set_pipeline(&self.diffusion);
            for s in 0..steps {
                pass.set_bind_group(0, &binds.ping_pong[(first + s as usize) % 2], &[]);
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
        let Buffers { edges, state, curv, .. } = bufs;
        Ok(GpuDescriptor {
            width: w,
            height: h,
            edges,
            state: state.into_iter().nth(last).expect("two buffers"),
            curv,
        })
    }

    /// The bind groups of the three stages over `bufs`; the diffusion ends in
    /// `state[last]`.
    fn bind_groups(&self, gpu: &Gpu, gb: &GpuGBuffer, bufs: &Buffers, last: usize) -> BindGroups {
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
    edges: wgpu::Buffer,
    state: [wgpu::Buffer; 2],
    curv: wgpu::Buffer,
}

impl Buffers {
    /// The buffers of a run whose diffusion takes `steps` steps at full resolution.
    fn new(
        gpu: &Gpu,
        u: &super::Uniforms,
        importance: Option<&[f32]>,
        (w, h): (u32, u32),
        steps: u32,
    ) -> Buffers {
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
