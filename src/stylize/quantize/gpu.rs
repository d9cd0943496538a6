//! The quantization passes on the GPU (`shaders/quantize.wgsl`).

use super::{bilateral_radius, dog_radius, QuantizeParams};
use crate::error::{Error, Result};
use crate::gpu::compute::{self, bind, storage, uniform};
use crate::gpu::{readback, Gpu};
use wgpu::util::DeviceExt;

/// The compiled quantization pipelines, and the buffers of the last picture size (a batch
/// or a turntable quantizes many frames of one size; allocating and zeroing ~20 MB a frame
/// cost more than the passes on software adapters).
pub struct QuantizePass {
    /// One pipeline per [`Stage`], in its order.
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    lut: wgpu::Buffer,
    buffers: std::sync::Mutex<Option<Buffers>>,
}

/// Working buffers for one picture size: the sRGB8 input and output, two Lab planes each
/// (L; a b) to ping-pong the bilateral passes, and the DoG's x-blurred pair.
struct Buffers {
    size: (u32, u32),
    input: wgpu::Buffer,
    l: [wgpu::Buffer; 2],
    ab: [wgpu::Buffer; 2],
    pair: wgpu::Buffer,
    output: wgpu::Buffer,
}

impl Buffers {
    fn new(gpu: &Gpu, w: u32, h: u32) -> Buffers {
        let n = w as u64 * h as u64;
        let buf = |label: &str, bytes: u64| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: n * bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Buffers {
            size: (w, h),
            input: buf("lightwarp.stylize.quantize.input", 4),
            l: [buf("lightwarp.stylize.quantize.l0", 4), buf("lightwarp.stylize.quantize.l1", 4)],
            ab: [buf("lightwarp.stylize.quantize.ab0", 8), buf("lightwarp.stylize.quantize.ab1", 8)],
            pair: buf("lightwarp.stylize.quantize.pair", 8),
            output: buf("lightwarp.stylize.quantize.output", 4),
        }
    }
}

impl QuantizePass {
    /// Compiles the pipelines.
    pub fn new(gpu: &Gpu) -> QuantizePass {
        let layout = compute::layout(
            gpu,
            "lightwarp.stylize.quantize",
            &[
                uniform(0, false),
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, false),
                storage(5, false),
                storage(6, false),
                storage(7, false),
                storage(8, true),
            ],
        );
        let source = include_str!("../../../shaders/quantize.wgsl");
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lightwarp.stylize.quantize"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let make =
            |stage: &Stage| compute::pipeline_with(gpu, stage.label(), &module, stage.entry(), &[&layout]);
        let table: Vec<f32> = (0..=255u8).map(crate::color::from_srgb8).collect();
        let lut = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.stylize.quantize.srgb_lut"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::STORAGE,
        });
        QuantizePass {
            pipelines: Stage::ALL.iter().map(make).collect(),
            layout,
            lut,
            buffers: std::sync::Mutex::new(None),
        }
    }

    /// Stylizes an sRGB8 picture on the GPU (alpha passes through); `timing` records each
    /// pass (up to 2 + 2 × 16 + 1 of them).
    pub fn run(
        &self,
        gpu: &Gpu,
        picture: &image::RgbaImage,
        p: &QuantizeParams,
        timing: Option<&crate::gpu::timer::Timing>,
    ) -> Result<image::RgbaImage> {
        p.check()?;
        let (w, h) = picture.dimensions();
        let mut cache = self.buffers.lock().unwrap_or_else(|e| e.into_inner());
        if cache.as_ref().is_none_or(|b| b.size != (w, h)) {
            *cache = Some(Buffers::new(gpu, w, h));
        }
        let bufs = cache.as_ref().expect("made above");
        gpu.queue.write_buffer(&bufs.input, 0, picture.as_raw());
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let groups = (compute::groups(w, compute::WORKGROUP), compute::groups(h, compute::WORKGROUP));
        let base = p.uniforms(w, h);
        // Lab is in plane 0 between passes (each bilateral iteration goes 0 → 1 → 0); a pass
        // reads plane `read` and writes the other.
        let pass = |enc: &mut wgpu::CommandEncoder, stage: Stage, read: usize, axis: u32, radius: i32| {
            let ubuf =
                compute::uniform_buffer(gpu, "lightwarp.stylize.quantize.params", &base.at(axis, radius));
            let write = 1 - read;
            let group = bind(
                gpu,
                &self.layout,
                &[
                    ubuf.as_entire_binding(),
                    bufs.input.as_entire_binding(),
                    bufs.l[read].as_entire_binding(),
                    bufs.ab[read].as_entire_binding(),
                    bufs.l[write].as_entire_binding(),
                    bufs.ab[write].as_entire_binding(),
                    bufs.pair.as_entire_binding(),
                    bufs.output.as_entire_binding(),
                    self.lut.as_entire_binding(),
                ],
            );
            let pipeline = &self.pipelines[stage as usize];
            let stamps = timing.and_then(|t| t.compute(stage.label()));
            compute::dispatch(enc, "lightwarp.stylize.quantize", (pipeline, &group), groups, stamps);
        };
        pass(&mut enc, Stage::ToLab, 1, 0, 0);
        let blur = |enc: &mut wgpu::CommandEncoder| {
            if let Some(d) = &p.dog {
                pass(enc, Stage::Blur, 0, 0, dog_radius(d));
            }
        };
        // The DoG sees the picture after `edge_iterations` bilateral iterations.
        let (iterations, edge_at) = p.bilateral.map_or((0, 0), |b| (b.iterations, b.edge_iterations));
        let radius = p.bilateral.as_ref().map_or(0, bilateral_radius);
        for it in 0..iterations {
            if it == edge_at {
                blur(&mut enc);
            }
            pass(&mut enc, Stage::Bilateral, 0, 0, radius);
            pass(&mut enc, Stage::Bilateral, 1, 1, radius);
        }
        if edge_at >= iterations {
            blur(&mut enc);
        }
        pass(&mut enc, Stage::Combine, 0, 1, 0);
        gpu.queue.submit([enc.finish()]);
        let bytes = readback::read_buffer(gpu, &bufs.output)?;
        let img = image::RgbaImage::from_raw(w, h, bytes)
            .ok_or_else(|| Error::Gpu("quantize: short readback".into()))?;
        Ok(img)
    }
}

/// The entry points of quantize.wgsl.
#[derive(Clone, Copy)]
enum Stage {
    ToLab,
    Bilateral,
    Blur,
    Combine,
}

impl Stage {
    const ALL: [Stage; 4] = [Stage::ToLab, Stage::Bilateral, Stage::Blur, Stage::Combine];

    /// The entry point in quantize.wgsl: the label's last part.
    fn entry(self) -> &'static str {
        self.label().rsplit('.').next().expect("labels have parts")
    }

    /// The pass's GPU label.
    fn label(self) -> &'static str {
        match self {
            Stage::ToLab => "lightwarp.stylize.quantize.to_lab",
            Stage::Bilateral => "lightwarp.stylize.quantize.bilateral",
            Stage::Blur => "lightwarp.stylize.quantize.blur",
            Stage::Combine => "lightwarp.stylize.quantize.combine",
        }
    }
}
