//! `lightwarp bench`: per-stage times of the pipeline at stated sizes, GPU beside the CPU
//! twin. Wall time per stage (each stage submitted and waited for on its own) after a
//! warm-up frame, median of several runs. Never asserted in tests.

use crate::analysis::{cpu, AnalysisParams};
use crate::engine::Engine;
use crate::error::Result;
use crate::gpu::timer::Timing;
use crate::lines::{self, LineParams, LineStyle};
use crate::scene::{procedural, CameraSpec, NormalMode};
use crate::shading::{Environment, Material};
use crate::shading::{GpuEnv, ShadeParams};
use crate::stylize::quantize::QuantizeParams;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchSpec {
    /// Image sizes.
    pub sizes: Vec<(u32, u32)>,
    /// Diffusion iterations.
    pub iterations: u32,
    /// Cube-face subdivision of the sculpture (12 n² triangles).
    pub detail: u32,
    /// Timed runs per size (after one warm-up).
    pub runs: usize,
}

impl Default for BenchSpec {
    fn default() -> Self {
        BenchSpec { sizes: vec![(800, 600), (1920, 1080)], iterations: 20, detail: 91, runs: 7 }
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Runs the benchmark and returns a printable report.
pub fn run(engine: &Engine, spec: &BenchSpec) -> Result<String> {
    let mesh = procedural::sculpture(spec.detail);
    let gpu_mesh = engine.upload_mesh(&mesh, NormalMode::default(), None)?;
    let params = AnalysisParams { iterations: Some(spec.iterations), ..Default::default() };
    let mut out = String::new();
    let _ = writeln!(out, "adapter: {}", engine.gpu.describe());
    let _ = writeln!(
        out,
        "mesh: procedural sculpture, {} triangles; {} diffusion iterations; median of {} runs after a warm-up; CPU twin on {} threads",
        mesh.triangle_count(),
        spec.iterations,
        spec.runs,
        rayon::current_num_threads()
    );
    let studio = Environment::studio();
    let env = GpuEnv::upload(&engine.gpu, &studio, &studio.median_cut(54));
    for &(w, h) in &spec.sizes {
        let camera = CameraSpec::default().frame(&mesh.positions, w, h)?;
        let mut rows = Rows::default();
        for run in 0..=spec.runs {
            let t = Instant::now();
            let gb = engine.gbuffer(&gpu_mesh, &camera)?;
            engine.gpu.wait();
            let t_gbuffer = t.elapsed();
            let timing = Timing::new(&engine.gpu, 3, true);
            let desc = engine.analyse(&gb, &params, Some(&timing))?;
            let times = timing.read(&engine.gpu)?;
            let (t_shading, t_contrast) = time_shading(engine, &gb, &desc.curv, &env, &camera)?;
            let t = Instant::now();
            let cpu_desc = desc.download(&engine.gpu)?;
            let t_readback = t.elapsed();
            let cpu_gb = gb.download(&engine.gpu)?;
            let view_times = view_stages(&cpu_desc, &cpu_gb);
            let cpu_times = cpu_stages(&cpu_gb, &params);
            let style_times = stylize_stages(engine, &cpu_gb)?;
            let input_times = input_stages(&cpu_gb, &mesh)?;
            let t = Instant::now();
            let bvh = crate::occlusion::bvh::Bvh::build(&mesh.positions, &mesh.faces);
            let bvh = (&bvh, t.elapsed());
            let occlusion_times =
                occlusion_stages(engine, (&gb, &cpu_gb), (&desc.curv, &cpu_desc), bvh, &camera);
            let trace_times = trace_stages((&cpu_gb, &cpu_desc), (&mesh, bvh.0), (&studio, &env), &camera);
            if run == 0 {
                continue; // warm-up: lazy shader compilation, first allocations
            }
            rows.add("gpu gbuffer", t_gbuffer, None);
            for st in times {
                let wall = st.wall.expect("the timing asked for wall times");
                rows.add(&format!("gpu {}", st.name.trim_start_matches("lightwarp.")), wall, st.gpu);
            }
            rows.add("gpu shading (54 lights, plastic)", t_shading.0, t_shading.1);
            rows.add("gpu stylize.contrast (Eq. 3)", t_contrast.0, t_contrast.1);
            rows.add("gpu readback (descriptor)", t_readback, None);
            for (name, d) in style_times
                .into_iter()
                .chain(input_times)
                .chain(view_times)
                .chain(occlusion_times)
                .chain(trace_times)
            {
                rows.add(name, d, None);
            }
            for (name, d) in cpu_times {
                rows.add(&format!("cpu {name}"), d, None);
            }
        }
        let _ = writeln!(out, "\n{w}x{h}:  {:<38} {:>9} {:>12}", "stage", "wall ms", "timestamp ms");
        let (mut gpu_total, mut cpu_total) = (0.0, 0.0);
        for (name, wall, ts) in &rows.0 {
            let m = ms(median(wall.clone()));
            let t = if ts.is_empty() { f64::NAN } else { ms(median(ts.clone())) };
            let per_iter = if name.ends_with("diffusion") && spec.iterations > 0 {
                let best = if t.is_nan() { m } else { t };
                format!("  ({:.2} ms per iteration)", best / spec.iterations as f64)
            } else {
                String::new()
            };
            let ts_text = if t.is_nan() { "-".to_string() } else { format!("{t:.2}") };
            let _ = writeln!(out, "  {name:<46} {m:9.2} {ts_text:>12}{per_iter}");
            if name.starts_with("gpu") && !name.contains("readback") && !name.contains("quantize") {
                gpu_total += m;
            } else if name.starts_with("cpu analysis") {
                cpu_total += m;
            }
        }
        let _ = writeln!(out, "  {:<46} {gpu_total:9.2}", "gpu frame total (wall, no readback)");
        let _ = writeln!(out, "  {:<46} {cpu_total:9.2}", "cpu analysis total");
    }
    Ok(out)
}

type Timed = (Duration, Option<Duration>);

/// Quantization (GPU, upload and readback included) and lines (CPU) on one frame.
fn stylize_stages(engine: &Engine, gb: &crate::GBuffer) -> Result<Vec<(&'static str, Duration)>> {
    // A stand-in picture with structure: the normals as colours.
    let picture = image::RgbaImage::from_fn(gb.width, gb.height, |x, y| {
        let t = gb.texels[(y * gb.width + x) as usize];
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        image::Rgba([q(t[0] * 0.5 + 0.5), q(t[1] * 0.5 + 0.5), q(t[2]), 255])
    });
    let full = QuantizeParams::default();
    let light = QuantizeParams { bilateral: None, ..full };
    let t = Instant::now();
    engine.quantize.run(&engine.gpu, &picture, &full, None)?;
    let t_full = t.elapsed();
    let t = Instant::now();
    engine.quantize.run(&engine.gpu, &picture, &light, None)?;
    let t_light = t.elapsed();
    let t = Instant::now();
    crate::stylize::quantize::cpu_image(&picture, &full);
    let t_cpu_full = t.elapsed();
    let t = Instant::now();
    crate::stylize::quantize::cpu_image(&picture, &light);
    let t_cpu_light = t.elapsed();
    let t = Instant::now();
    let found = lines::extract(gb, &LineParams::default());
    let t_extract = t.elapsed();
    let t = Instant::now();
    let mut canvas = image::RgbaImage::new(gb.width, gb.height);
    lines::stroke::draw_over(&mut canvas, &found, &LineStyle::default());
    let t_stroke = t.elapsed();
    Ok(vec![
        ("gpu quantize: Lab, 3 bilateral, DoG, quantize", t_full),
        ("gpu quantize: no bilateral (DoG + quantize)", t_light),
        ("cpu quantize: Lab, 3 bilateral, DoG, quantize", t_cpu_full),
        ("cpu quantize: no bilateral (DoG + quantize)", t_cpu_light),
        ("cpu lines.extract", t_extract),
        ("cpu lines.stroke (tiny-skia)", t_stroke),
    ])
}

/// The curvature view of each quantity (colours only: the analysis is timed above), and
/// principal-direction hatching (seeding, tracing and stroking).
fn view_stages(desc: &crate::Descriptor, gb: &crate::GBuffer) -> Vec<(&'static str, Duration)> {
    use crate::view::{curvature, hatch, Hatch, Quantity};
    let quantities: [(&'static str, Quantity); 7] = [
        ("cpu view.curvature mean", Quantity::Mean),
        ("cpu view.curvature gaussian", Quantity::Gaussian),
        ("cpu view.curvature max", Quantity::Max),
        ("cpu view.curvature shape-index", Quantity::ShapeIndex),
        ("cpu view.curvature curvedness", Quantity::Curvedness),
        ("cpu view.curvature directions", Quantity::Directions),
        ("cpu view.curvature none", Quantity::None),
    ];
    let mut rows: Vec<(&'static str, Duration)> = quantities
        .into_iter()
        .map(|(name, quantity)| {
            let style = curvature::CurvatureStyle { quantity, lines: false, ..Default::default() };
            let t = Instant::now();
            let _ = curvature::render(desc, gb, &style, (1, (0, 0)));
            (name, t.elapsed())
        })
        .collect();
    let t = Instant::now();
    let _ = crate::view::lic::factors(desc, gb, 8.0, (1, (0, 0)));
    rows.push(("cpu view.lic: streaks along u", t.elapsed()));
    let t = Instant::now();
    let params = hatch::HatchParams { which: Hatch::U, spacing: 6.0, range: 8.0 };
    let strokes = hatch::trace(desc, gb, &params, 1);
    let traced = t.elapsed();
    hatch::paint(&mut image::RgbaImage::new(gb.width, gb.height), &strokes);
    rows.push(("cpu view.hatch u: seed and trace", traced));
    rows.push(("cpu view.hatch u: seed, trace and stroke", t.elapsed()));
    let t = Instant::now();
    let all =
        crate::lines::FeatureParams { ridges: true, valleys: true, suggestive: true, ..Default::default() };
    let _ = crate::lines::features::extract(gb, desc, &all, &LineParams::default());
    rows.push(("cpu lines.features: ridges, valleys, suggestive", t.elapsed()));
    rows
}

/// Rays a pixel of the occlusion rows.
const BENCH_RAYS: u32 = 8;

/// The occlusion stage on the bench mesh: its BVH (built by the caller in `built`), and plain and warped occlusion with
/// [`BENCH_RAYS`] rays a pixel, on the CPU and (on a real GPU: on a software adapter it is
/// an order of magnitude slower than the CPU path) the device.
fn occlusion_stages(
    engine: &Engine,
    (gpu_gb, gb): (&crate::gbuffer::GpuGBuffer, &crate::GBuffer),
    (curv, desc): (&wgpu::Buffer, &crate::Descriptor),
    (bvh, built): (&crate::occlusion::bvh::Bvh, Duration),
    camera: &crate::scene::Camera,
) -> Vec<(&'static str, Duration)> {
    use crate::occlusion::{self, Occlusion, OcclusionParams, RayFrame};
    let mut rows = vec![("cpu occlusion.bvh: build", built)];
    let window = crate::tiles::Rect::whole(gb.width, gb.height);
    let gpu_bvh = (engine.gpu.info.device_type != wgpu::DeviceType::Cpu)
        .then(|| occlusion::gpu::GpuBvh::upload(&engine.gpu, bvh).ok())
        .flatten();
    for (name, gpu_name, mode) in [
        ("cpu occlusion: plain, 8 rays a pixel", "gpu occlusion: plain, 8 rays a pixel", Occlusion::Plain),
        ("cpu occlusion: warped, 8 rays a pixel", "gpu occlusion: warped, 8 rays a pixel", Occlusion::Warped),
    ] {
        let params = OcclusionParams { mode, samples: BENCH_RAYS, ..Default::default() };
        let rays = RayFrame::new(camera, 1, bvh.radius, &params, 0.2);
        let t = Instant::now();
        let _ = occlusion::cpu::occlusion(bvh, &rays, (gb, &desc.curv), window);
        rows.push((name, t.elapsed()));
        if let Some(g) = &gpu_bvh {
            let t = Instant::now();
            let _ = engine.occlusion.run(&engine.gpu, (gpu_gb, curv), g, &rays, window);
            engine.gpu.wait();
            rows.push((gpu_name, t.elapsed()));
        }
    }
    rows
}

/// Paths a pixel of the trace rows.
const BENCH_PATHS: u32 = 4;

/// Path tracing on the bench mesh ([`BENCH_PATHS`] paths a pixel, plastic under the studio,
/// α = 0.2): whole paths, and the direct light alone (shadow rays, no bounce).
fn trace_stages(
    (gb, desc): (&crate::GBuffer, &crate::Descriptor),
    (mesh, bvh): (&crate::scene::Mesh, &crate::occlusion::bvh::Bvh),
    (map, env): (&Environment, &GpuEnv),
    camera: &crate::scene::Camera,
) -> Vec<(&'static str, Duration)> {
    use crate::trace::{cpu, TraceParams};
    let shading = crate::engine::SurfaceShading {
        normals: crate::scene::normals::corner_normals(mesh, NormalMode::default()),
        colors: crate::gbuffer::corner_colors(mesh, None),
    };
    let material = crate::shading::Material::named("plastic").expect("a built-in material");
    let params = crate::shading::ShadeParams::new(0.2, material, camera, glam::Mat3::IDENTITY);
    let window = crate::tiles::Rect::whole(gb.width, gb.height);
    let mut rows = vec![];
    for (name, indirect) in
        [("cpu trace: 4 paths a pixel, plastic", true), ("cpu trace: direct only, 4 paths", false)]
    {
        let trace = TraceParams { samples: BENCH_PATHS, shadows: true, indirect, seed: 0 };
        let rays = crate::occlusion::RayFrame::for_paths(camera, 1, 0.2, 0);
        let scene =
            cpu::Scene { bvh, mesh, shading: &shading, map, lights: env.lights(), params, rays, trace };
        let t = Instant::now();
        let _ = cpu::trace(&scene, (gb, desc), window, &|_, _| {});
        rows.push((name, t.elapsed()));
    }
    rows
}

/// The inputs: a 16-bit PNG normal image of the frame (decode, mask and green guesses, and
/// the G-buffer it makes), the mesh as OBJ and binary PLY (parse, check, weld), one level of
/// subdivision and the smooth normals of the result.
fn input_stages(gb: &crate::GBuffer, mesh: &crate::scene::Mesh) -> Result<Vec<(&'static str, Duration)>> {
    use crate::scene::normal_image::{NormalImage, NormalImageSpec};
    let dir = std::env::temp_dir().join(format!("lightwarp-bench-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| crate::Error::io(&dir, e))?;
    let png = dir.join("normals.png");
    let q = |v: f32| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 65535.0).round() as u16;
    let img = image::ImageBuffer::<image::Rgba<u16>, _>::from_fn(gb.width, gb.height, |x, y| {
        let t = gb.texels[(y * gb.width + x) as usize];
        image::Rgba([q(t[0]), q(t[1]), q(t[2]), if t[3] > 0.0 { 65535 } else { 0 }])
    });
    img.save(&png).map_err(|e| crate::Error::input(&png, e.to_string()))?;
    let spec = NormalImageSpec {
        normals: png,
        mask: None,
        albedo: None,
        depth: None,
        encoding: Default::default(),
        green: Default::default(),
    };
    let t = Instant::now();
    let image = NormalImage::load(&spec)?;
    let t_decode = t.elapsed();
    let t = Instant::now();
    let _ = image.gbuffer(1);
    let t_gbuffer = t.elapsed();
    let (obj, ply) = (dir.join("mesh.obj"), dir.join("mesh.ply"));
    write_obj_ply(mesh, &obj, &ply)?;
    let t = Instant::now();
    crate::scene::Mesh::load(&obj)?;
    let t_obj = t.elapsed();
    let t = Instant::now();
    crate::scene::Mesh::load(&ply)?;
    let t_ply = t.elapsed();
    let _ = std::fs::remove_dir_all(&dir);
    let t = Instant::now();
    let fine = crate::scene::subdivide::loop_once(mesh, 60.0);
    let t_subdivide = t.elapsed();
    let t = Instant::now();
    let _ = crate::scene::normals::corner_normals(&fine, NormalMode::default());
    let t_normals = t.elapsed();
    Ok(vec![
        ("cpu scene.normal_image: decode 16-bit PNG", t_decode),
        ("cpu scene.normal_image: gbuffer", t_gbuffer),
        ("cpu scene.formats: OBJ (bench mesh)", t_obj),
        ("cpu scene.formats: binary PLY (bench mesh)", t_ply),
        ("cpu scene.subdivide: 1 level (bench mesh)", t_subdivide),
        ("cpu scene.normals: subdivided bench mesh", t_normals),
    ])
}

fn write_obj_ply(mesh: &crate::scene::Mesh, obj: &std::path::Path, ply: &std::path::Path) -> Result<()> {
    let mut text = String::new();
    mesh.positions.iter().for_each(|p| _ = writeln!(text, "v {} {} {}", p.x, p.y, p.z));
    mesh.faces.iter().for_each(|f| _ = writeln!(text, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1));
    std::fs::write(obj, text).map_err(|e| crate::Error::io(obj, e))?;
    let mut bin = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.faces.len()
    )
    .into_bytes();
    mesh.positions.iter().for_each(|p| bin.extend(p.to_array().iter().flat_map(|v| v.to_le_bytes())));
    for f in &mesh.faces {
        bin.push(3);
        bin.extend(f.iter().flat_map(|i| i.to_le_bytes()));
    }
    std::fs::write(ply, bin).map_err(|e| crate::Error::io(ply, e))
}

/// Wall and timestamp times of the shading pass and of Eq. 3 (each submitted alone).
fn time_shading(
    engine: &Engine,
    gb: &crate::gbuffer::GpuGBuffer,
    curv: &wgpu::Buffer,
    env: &GpuEnv,
    camera: &crate::scene::Camera,
) -> Result<(Timed, Timed)> {
    let params = ShadeParams::new(0.2, Material::named("plastic")?, camera, glam::Mat3::IDENTITY);
    let timing = Timing::new(&engine.gpu, 2, false);
    let t = Instant::now();
    let radiance = engine.shading.run(&engine.gpu, gb, (curv, None), env, &params, Some(&timing))?;
    engine.gpu.wait();
    let t_shading = t.elapsed();
    let t = Instant::now();
    engine.contrast.run(&engine.gpu, &radiance, 0.5, Some(&timing));
    engine.gpu.wait();
    let t_contrast = t.elapsed();
    let ts: Vec<Option<Duration>> = timing.read(&engine.gpu)?.into_iter().map(|p| p.gpu).collect();
    Ok(((t_shading, ts[0]), (t_contrast, ts[1])))
}

/// Samples per row name, in first-seen order: (name, wall times, timestamp times).
#[derive(Default)]
struct Rows(Vec<(String, Vec<Duration>, Vec<Duration>)>);

impl Rows {
    fn add(&mut self, name: &str, wall: Duration, gpu: Option<Duration>) {
        let k = match self.0.iter().position(|r| r.0 == name) {
            Some(k) => k,
            None => {
                self.0.push((name.to_string(), Vec::new(), Vec::new()));
                self.0.len() - 1
            }
        };
        self.0[k].1.push(wall);
        self.0[k].2.extend(gpu);
    }
}

fn cpu_stages(gb: &crate::GBuffer, params: &AnalysisParams) -> Vec<(&'static str, Duration)> {
    let u = params.uniforms(gb.width, gb.height, gb.footprint, false);
    let t = Instant::now();
    let (edges, g0) = cpu::edges(gb, &u, None);
    let t_edges = t.elapsed();
    let t = Instant::now();
    let g = cpu::diffusion(&u, &edges, g0, u.iterations(), params.pyramid(u.iterations()));
    let t_diff = t.elapsed();
    let t = Instant::now();
    let _ = cpu::hessian(&u, &edges, &g);
    let t_hess = t.elapsed();
    vec![("analysis.edges", t_edges), ("analysis.diffusion", t_diff), ("analysis.hessian", t_hess)]
}
