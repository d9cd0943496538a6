//! Winnemöller, Olsen and Gooch 2006 ("Real-time video abstraction"): work in CIELab; an
//! iterated separable bilateral filter abstracts the image; DoG edges come from the
//! abstraction after `edge_iterations`; soft quantization of L into `levels` bins with a
//! sharpness adapted to the luminance gradient; back to RGB. GPU passes in
//! `shaders/quantize.wgsl`; [`cpu`] is their twin.

use crate::error::{Error, Result};
use crate::gpu::compute::{self, bind, storage, uniform};
use crate::gpu::{readback, Gpu};
use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;
use wgpu::util::DeviceExt;

/// The bilateral abstraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bilateral {
    /// Total x-then-y iterations (n_a, 3 to 4 in the paper).
    pub iterations: u32,
    /// Iterations before the DoG edges are taken (n_e).
    pub edge_iterations: u32,
    /// Spatial sigma, pixels.
    pub sigma_d: f32,
    /// Range sigma, Lab units.
    pub sigma_r: f32,
}

/// Difference-of-Gaussians edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dog {
    /// Inner sigma σe, pixels (the outer one is √1.6 σe).
    pub sigma_e: f32,
    /// τ, the weight of the outer blur.
    pub tau: f32,
    /// Edge sharpness φe.
    pub phi_e: f32,
}

/// Quantization settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuantizeParams {
    /// Luminance bins over L ∈ [0, 100].
    pub levels: u32,
    /// Sharpness φq in flat regions and at luminance edges (equal: no adaptation).
    pub sharpness: (f32, f32),
    /// |∇L| per pixel at which φq reaches its edge value.
    pub grad_scale: f32,
    /// Optional abstraction.
    pub bilateral: Option<Bilateral>,
    /// Optional DoG edges.
    pub dog: Option<Dog>,
}

impl Default for QuantizeParams {
    fn default() -> Self {
        QuantizeParams {
            levels: 8,
            sharpness: (3.0, 14.0),
            grad_scale: 2.0,
            bilateral: Some(Bilateral { iterations: 3, edge_iterations: 1, sigma_d: 3.0, sigma_r: 4.25 }),
            dog: Some(Dog { sigma_e: 1.0, tau: 0.98, phi_e: 1.0 }),
        }
    }
}

impl QuantizeParams {
    /// Checks ranges.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Invalid(format!("quantize: {what}")));
        if !(2..=64).contains(&self.levels) {
            return bad(&format!("{} levels is out of range (2 to 64)", self.levels));
        }
        if !(self.sharpness.0 > 0.0 && self.sharpness.1 >= self.sharpness.0 && self.sharpness.1 <= 1000.0) {
            return bad("sharpness must satisfy 0 < flat <= edge <= 1000");
        }
        if let Some(b) = self.bilateral {
            if b.iterations > 16
                || b.edge_iterations > b.iterations
                || !(b.sigma_d > 0.0 && b.sigma_d <= 20.0 && b.sigma_r > 0.0)
            {
                return bad("bilateral needs 0 <= edge iterations <= iterations <= 16, 0 < sigma_d <= 20, sigma_r > 0");
            }
        }
        if let Some(d) = self.dog {
            if !(d.sigma_e > 0.0 && d.sigma_e <= 10.0 && d.tau > 0.0 && d.phi_e > 0.0) {
                return bad("DoG needs 0 < sigma_e <= 10, tau > 0, phi_e > 0");
            }
        }
        Ok(())
    }

    fn uniforms(&self, w: u32, h: u32, axis: u32, radius: i32) -> Uniforms {
        let b = self.bilateral.unwrap_or(Bilateral {
            iterations: 0,
            edge_iterations: 0,
            sigma_d: 1.0,
            sigma_r: 1.0,
        });
        let d = self.dog.unwrap_or(Dog { sigma_e: 1.0, tau: 1.0, phi_e: 1.0 });
        Uniforms {
            size: [w, h],
            axis,
            radius,
            sigma_d: b.sigma_d,
            sigma_r: b.sigma_r,
            sigma_e: d.sigma_e,
            levels: self.levels as f32,
            phi_lo: self.sharpness.0,
            phi_hi: self.sharpness.1,
            grad_scale: self.grad_scale,
            tau: d.tau,
            phi_e: d.phi_e,
            dog: self.dog.is_some() as u32,
            pad: [0; 2],
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Uniforms {
    size: [u32; 2],
    axis: u32,
    radius: i32,
    sigma_d: f32,
    sigma_r: f32,
    sigma_e: f32,
    levels: f32,
    phi_lo: f32,
    phi_hi: f32,
    grad_scale: f32,
    tau: f32,
    phi_e: f32,
    dog: u32,
    pad: [u32; 2],
}

fn bilateral_radius(b: &Bilateral) -> i32 {
    (2.0 * b.sigma_d).ceil() as i32
}

fn dog_radius(d: &Dog) -> i32 {
    (2.0 * 1.6f32.sqrt() * d.sigma_e).ceil() as i32
}

// ---------------------------------------------------------------- CPU twin

const D: f32 = 6.0 / 29.0;

fn lab_f_exact(t: f32) -> f32 {
    if t > D * D * D {
        t.cbrt()
    } else {
        t / (3.0 * D * D) + 4.0 / 29.0
    }
}

/// A smooth function of one variable tabled on [lo, hi] with linear interpolation; exact
/// outside the range. libm's cbrtf and tanhf cost 50 and 38 ns a call on this machine.
struct Table {
    lo: f32,
    scale: f32,
    values: Vec<f32>,
    exact: fn(f32) -> f32,
}

impl Table {
    fn new(lo: f32, hi: f32, steps: usize, exact: fn(f32) -> f32) -> Table {
        let values = (0..=steps).map(|i| exact(lo + (hi - lo) * i as f32 / steps as f32)).collect();
        Table { lo, scale: steps as f32 / (hi - lo), values, exact }
    }

    fn get(&self, x: f32) -> f32 {
        let t = (x - self.lo) * self.scale;
        if !(t >= 0.0 && t < (self.values.len() - 1) as f32) {
            return (self.exact)(x);
        }
        let i = t as usize;
        let f = t - i as f32;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Lab's f (cube root above (6/29)³), tabled over the range RGB in [0, 1.5] reaches.
fn lab_f(t: f32) -> f32 {
    static TABLE: std::sync::OnceLock<Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| Table::new(0.0, 1.6, 16384, lab_f_exact)).get(t)
}

/// tanh, tabled over [−8, 8] (beyond, exact).
fn tanh(x: f32) -> f32 {
    static TABLE: std::sync::OnceLock<Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| Table::new(-8.0, 8.0, 16384, f32::tanh)).get(x)
}

fn lab_finv(t: f32) -> f32 {
    if t > D {
        t * t * t
    } else {
        3.0 * D * D * (t - 4.0 / 29.0)
    }
}

/// Linear RGB → CIELab (D65).
pub fn rgb_to_lab(c: [f32; 3]) -> [f32; 3] {
    let x = (0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2]) / 0.95047;
    let y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
    let z = (0.0193339 * c[0] + 0.119_192 * c[1] + 0.9503041 * c[2]) / 1.08883;
    let fy = lab_f(y);
    [116.0 * fy - 16.0, 500.0 * (lab_f(x) - fy), 200.0 * (fy - lab_f(z))]
}

/// CIELab → linear RGB (D65).
pub fn lab_to_rgb(l: [f32; 3]) -> [f32; 3] {
    let fy = (l[0] + 16.0) / 116.0;
    let x = lab_finv(fy + l[1] / 500.0) * 0.95047;
    let y = lab_finv(fy);
    let z = lab_finv(fy - l[2] / 200.0) * 1.08883;
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.969_266 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// Soft quantization of one L value (Winnemöller's Eq. for Q).
pub fn soft_quantize(l: f32, levels: u32, phi: f32) -> f32 {
    let dq = 100.0 / levels as f32;
    let qn = (l / dq + 0.5).floor() * dq;
    qn + 0.5 * dq * tanh(phi * (l - qn))
}

struct Img<'a> {
    w: i32,
    h: i32,
    px: &'a [[f32; 4]],
}

impl Img<'_> {
    fn at(&self, x: i32, y: i32) -> [f32; 4] {
        self.px[(y.clamp(0, self.h - 1) * self.w + x.clamp(0, self.w - 1)) as usize]
    }
}

/// exp(−x) for x in [0, RANGE_MAX) by linear interpolation in a table (the bilateral's range
/// weight is most of its cost); beyond it the weight is taken as 0 (e^−18 ≈ 1.5e−8).
struct ExpTable(Vec<f32>);

const RANGE_MAX: f32 = 18.0;
const RANGE_STEPS: usize = 8192;

impl ExpTable {
    fn new() -> ExpTable {
        ExpTable((0..=RANGE_STEPS).map(|i| (-(i as f32) * RANGE_MAX / RANGE_STEPS as f32).exp()).collect())
    }

    fn exp_neg(&self, x: f32) -> f32 {
        let t = x * (RANGE_STEPS as f32 / RANGE_MAX);
        if t >= RANGE_STEPS as f32 {
            return 0.0;
        }
        let i = t as usize;
        let f = t - i as f32;
        self.0[i] * (1.0 - f) + self.0[i + 1] * f
    }
}

/// A 1D filter of radius `r` along `axis` (0: x, 1: y), rows in parallel, edges clamped.
/// `tap(centre, sample, k)` gives one tap's weights per output channel.
#[allow(clippy::too_many_arguments)] // the three closures are the filter; grouping them hides it
fn separable<const N: usize>(
    px: &[[f32; 4]],
    w: u32,
    h: u32,
    axis: u32,
    r: i32,
    value: impl Fn(&[f32; 4]) -> [f32; N] + Sync,
    tap: impl Fn(&[f32; 4], &[f32; 4], i32) -> [f32; N] + Sync,
    finish: impl Fn(&[f32; 4], [f32; N], [f32; N]) -> [f32; 4] + Sync,
) -> Vec<[f32; 4]> {
    let (w, h) = (w as usize, h as usize);
    let mut out = vec![[0.0f32; 4]; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let c = &px[y * w + x];
            let (mut sum, mut weight) = ([0.0f32; N], [0.0f32; N]);
            for k in -r..=r {
                let s = if axis == 0 {
                    &px[y * w + (x as i32 + k).clamp(0, w as i32 - 1) as usize]
                } else {
                    &px[(y as i32 + k).clamp(0, h as i32 - 1) as usize * w + x]
                };
                let (v, wt) = (value(s), tap(c, s, k));
                for j in 0..N {
                    sum[j] += wt[j] * v[j];
                    weight[j] += wt[j];
                }
            }
            *o = finish(c, sum, weight);
        }
    });
    out
}

/// One direction of the bilateral filter (CPU twin of `bilateral`).
pub fn bilateral_pass(px: &[[f32; 4]], w: u32, h: u32, b: &Bilateral, axis: u32) -> Vec<[f32; 4]> {
    let r = bilateral_radius(b);
    let spatial: Vec<f32> =
        (-r..=r).map(|k| (-((k * k) as f32) / (2.0 * b.sigma_d * b.sigma_d)).exp()).collect();
    let table = ExpTable::new();
    let inv_range = 1.0 / (2.0 * b.sigma_r * b.sigma_r);
    separable::<3>(
        px,
        w,
        h,
        axis,
        r,
        |s| [s[0], s[1], s[2]],
        |c, s, k| {
            let d2 =
                (s[0] - c[0]) * (s[0] - c[0]) + (s[1] - c[1]) * (s[1] - c[1]) + (s[2] - c[2]) * (s[2] - c[2]);
            [spatial[(k + r) as usize] * table.exp_neg(d2 * inv_range); 3]
        },
        |c, sum, wt| [sum[0] / wt[0], sum[1] / wt[1], sum[2] / wt[2], c[3]],
    )
}

/// The whole stylization on the CPU (rows in parallel): linear RGBA in, linear RGBA out.
pub fn cpu(rgba: &[[f32; 4]], w: u32, h: u32, p: &QuantizeParams) -> Vec<[f32; 4]> {
    let mut lab: Vec<[f32; 4]> = rgba
        .iter()
        .map(|c| {
            let l = rgb_to_lab([c[0], c[1], c[2]]);
            [l[0], l[1], l[2], c[3]]
        })
        .collect();
    let mut edges_from = lab.clone();
    if let Some(b) = &p.bilateral {
        for it in 0..b.iterations {
            if it == b.edge_iterations {
                edges_from = lab.clone();
            }
            lab = bilateral_pass(&lab, w, h, b, 0);
            lab = bilateral_pass(&lab, w, h, b, 1);
        }
        if b.edge_iterations == b.iterations {
            edges_from = lab.clone();
        }
    }
    let blurred = p.dog.map(|d| dog_blurs(&edges_from, w, h, &d));
    let img = Img { w: w as i32, h: h as i32, px: &lab };
    (0..(w * h) as i32)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % img.w, i / img.w);
            let c = img.at(x, y);
            let gx = img.at(x + 1, y)[0] - img.at(x - 1, y)[0];
            let gy = img.at(x, y + 1)[0] - img.at(x, y - 1)[0];
            let grad = 0.5 * (gx * gx + gy * gy).sqrt();
            let t = (grad / p.grad_scale).clamp(0.0, 1.0);
            let phi = p.sharpness.0 + (p.sharpness.1 - p.sharpness.0) * t;
            let mut l = soft_quantize(c[0], p.levels, phi);
            if let (Some(s), Some(d)) = (&blurred, &p.dog) {
                let s = s[i as usize];
                let diff = s[0] - d.tau * s[1];
                if diff <= 0.0 {
                    l *= 1.0 + tanh(d.phi_e * diff);
                }
            }
            let rgb = lab_to_rgb([l, c[1], c[2]]);
            [rgb[0].max(0.0), rgb[1].max(0.0), rgb[2].max(0.0), c[3]]
        })
        .collect()
}

/// S(σe) and S(√1.6 σe) of L (CPU twin of the two `blur` passes).
fn dog_blurs(lab: &[[f32; 4]], w: u32, h: u32, d: &Dog) -> Vec<[f32; 2]> {
    let r = dog_radius(d);
    let (se, sr) = (d.sigma_e, 1.6f32.sqrt() * d.sigma_e);
    let weights: Vec<[f32; 2]> = (-r..=r)
        .map(|k| {
            let k2 = (k * k) as f32;
            [(-k2 / (2.0 * se * se)).exp(), (-k2 / (2.0 * sr * sr)).exp()]
        })
        .collect();
    let pass = |src: &[[f32; 4]], axis: u32| {
        separable::<2>(
            src,
            w,
            h,
            axis,
            r,
            |s| if axis == 0 { [s[0], s[0]] } else { [s[0], s[1]] },
            |_, _, k| weights[(k + r) as usize],
            |_, sum, wt| [sum[0] / wt[0], sum[1] / wt[1], 0.0, 0.0],
        )
    };
    pass(&pass(lab, 0), 1).into_iter().map(|v| [v[0], v[1]]).collect()
}

// ---------------------------------------------------------------- GPU

/// The compiled quantization pipelines.
pub struct QuantizePass {
    to_lab: wgpu::ComputePipeline,
    bilateral: wgpu::ComputePipeline,
    blur: wgpu::ComputePipeline,
    combine: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl QuantizePass {
    /// Compiles the pipelines.
    pub fn new(gpu: &Gpu) -> QuantizePass {
        let layout = compute::layout(
            gpu,
            "lightwarp.stylize.quantize",
            &[uniform(0, false), storage(1, true), storage(2, false), storage(3, true)],
        );
        let source = include_str!("../../shaders/quantize.wgsl");
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lightwarp.stylize.quantize"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let make = |entry: &str| {
            compute::pipeline_with(
                gpu,
                &format!("lightwarp.stylize.quantize.{entry}"),
                &module,
                entry,
                &[&layout],
            )
        };
        QuantizePass {
            to_lab: make("to_lab"),
            bilateral: make("bilateral"),
            blur: make("blur"),
            combine: make("combine"),
            layout,
        }
    }

    /// Stylizes linear RGBA pixels (`w` x `h`) on the GPU.
    pub fn run(
        &self,
        gpu: &Gpu,
        rgba: &[[f32; 4]],
        w: u32,
        h: u32,
        p: &QuantizeParams,
    ) -> Result<Vec<[f32; 4]>> {
        p.check()?;
        let device = &gpu.device;
        let size = w as u64 * h as u64 * 16;
        let buf = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.stylize.quantize.input"),
            contents: bytemuck::cast_slice(rgba),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let (a, b, edges, dog1, dog2) = (buf("qa"), buf("qb"), buf("qedges"), buf("qdog1"), buf("qdog2"));
        let mut enc = device.create_command_encoder(&Default::default());
        let groups = (w.div_ceil(8), h.div_ceil(8));
        let pass = |enc: &mut wgpu::CommandEncoder,
                    pipe: &wgpu::ComputePipeline,
                    src: &wgpu::Buffer,
                    dst: &wgpu::Buffer,
                    aux: &wgpu::Buffer,
                    axis: u32,
                    radius: i32| {
            let u = p.uniforms(w, h, axis, radius);
            let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("lightwarp.stylize.quantize.params"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let group = bind(
                gpu,
                &self.layout,
                &[
                    ubuf.as_entire_binding(),
                    src.as_entire_binding(),
                    dst.as_entire_binding(),
                    aux.as_entire_binding(),
                ],
            );
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("lightwarp.stylize.quantize"),
                timestamp_writes: None,
            });
            cp.set_pipeline(pipe);
            cp.set_bind_group(0, &group, &[]);
            cp.dispatch_workgroups(groups.0, groups.1, 1);
        };
        pass(&mut enc, &self.to_lab, &input, &a, &input, 0, 0);
        // `a` holds the current Lab image; `b` is scratch.
        let mut edges_src = &a;
        if let Some(bl) = &p.bilateral {
            let r = bilateral_radius(bl);
            for it in 0..bl.iterations {
                if it == bl.edge_iterations && p.dog.is_some() {
                    enc.copy_buffer_to_buffer(&a, 0, &edges, 0, size);
                    edges_src = &edges;
                }
                pass(&mut enc, &self.bilateral, &a, &b, &input, 0, r);
                pass(&mut enc, &self.bilateral, &b, &a, &input, 1, r);
            }
        }
        if let Some(d) = &p.dog {
            let r = dog_radius(d);
            pass(&mut enc, &self.blur, edges_src, &dog1, &input, 0, r);
            pass(&mut enc, &self.blur, &dog1, &dog2, &input, 1, r);
        }
        pass(&mut enc, &self.combine, &a, &b, &dog2, 0, 0);
        gpu.queue.submit([enc.finish()]);
        Ok(bytemuck::pod_collect_to_vec(&readback::read_buffer(gpu, &b)?))
    }
}
