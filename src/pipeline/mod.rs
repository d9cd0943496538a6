//! Whole jobs, as the CLI runs them: load → gbuffer → analysis → (shading → stylize) →
//! view → export.

mod tiled;

use crate::analysis::{cpu, AnalysisParams, Descriptor, FrameWindow, GpuDescriptor};
use crate::engine::{Engine, PreparedEnv, PreparedMesh};
use crate::error::{Error, Result};
use crate::export::FileData;
use crate::gbuffer::GpuGBuffer;
use crate::gpu::readback;
use crate::lines::stitch::Stitch;
use crate::lines::{self, stroke, svg, FeatureParams, LineKind, LineKinds, LineParams, LineStyle, Polyline};
use crate::occlusion::{self, Occlusion, RayFrame};
use crate::scene::normal_image::{GreenAxis, NormalEncoding, NormalImage, NormalImageSpec};
use crate::scene::{subdivide, Camera, CameraSpec, Mesh, NormalMode, Placement, Subdivide};
use crate::shading::{env_from_world, GpuEnv, ShadeParams};
use crate::shading::{Environment, Material};
use crate::stylize::contrast;
use crate::stylize::quantize::QuantizeParams;
use crate::tiles::Rect;
use crate::view::hatch::HatchParts;
use crate::view::{self, curvature, shaded, Background, CurvatureStyle, Decor, Tonemap};
use crate::{export, GBuffer};
use glam::Vec3;
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Host bytes per output pixel of a curvature view's raw channels, held whole until the EXR
/// is written: the G-buffer (32) and descriptor (40) at the output size, their twelve float
/// channels (48) and the encoded file (48 at most).
const RAW_BYTES_PER_PIXEL: u64 = 168;
/// The same for a render's linear radiance held whole (a frame in memory): the RGBA floats
/// and an occlusion channel. (An EXR is written a row of tiles at a time.)
const RADIANCE_BYTES_PER_PIXEL: u64 = 20;

/// The built-in default model: the Stanford bunny (public domain, assets/LICENSES.md).
pub const DEFAULT_MODEL: &str = include_str!("../../assets/bunny.obj");

/// The built-in model as a mesh.
pub fn default_model() -> Result<Mesh> {
    Mesh::parse_obj(DEFAULT_MODEL.as_bytes(), Path::new("<built-in bunny>"))
}

/// Where the analysis (and quantization) runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AnalysisDevice {
    /// The CPU twin when the adapter is itself a CPU (lavapipe, llvmpipe), where it is
    /// faster (analysis about 4x, quantization about 2x: BENCHMARKS.md); the GPU passes
    /// otherwise.
    #[default]
    Auto,
    /// The GPU passes.
    Gpu,
    /// The CPU twin (faster on machines whose only adapter is a software one).
    Cpu,
}

impl AnalysisDevice {
    /// `Auto` made concrete for `engine`'s adapter.
    pub fn resolve(self, engine: &Engine) -> AnalysisDevice {
        match self {
            AnalysisDevice::Auto if engine.gpu.info.device_type == wgpu::DeviceType::Cpu => {
                AnalysisDevice::Cpu
            }
            AnalysisDevice::Auto => AnalysisDevice::Gpu,
            other => other,
        }
    }
}

/// What every rendering verb shares: the model, the camera, the image and the descriptor.
#[derive(Clone, Debug)]
pub struct ViewSpec {
    /// What the view shows: a mesh or a normal image, from a file or from memory.
    pub input: Input,
    /// How a normal image file encodes its normals.
    pub encoding: NormalEncoding,
    /// Which way a normal image file's green channel points.
    pub green: GreenAxis,
    /// How normals are made.
    pub normals: NormalMode,
    /// Loop subdivision of the mesh before rendering (creases kept).
    pub subdivide: Subdivide,
    /// The camera.
    pub camera: CameraSpec,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Descriptor parameters.
    pub analysis: AnalysisParams,
    /// Where the analysis and quantization run.
    pub device: AnalysisDevice,
    /// Samples per pixel along each axis for the picture (anti-aliasing), 1 to 4.
    pub supersample: u32,
    /// Tile side in output pixels (`None`: tiles only for a frame too large for one pass).
    pub tile: Option<u32>,
    /// What lies behind the object.
    pub background: Background,
    /// Silhouette and crease lines.
    pub lines: LineOverlay,
}

/// What a view shows.
#[derive(Clone, Debug)]
pub enum Input {
    /// The built-in bunny.
    BuiltIn,
    /// A mesh file.
    Mesh(PathBuf),
    /// A mesh in memory (see [`crate::scene::mesh::IndexedMesh::into_mesh`] to make one from
    /// arrays); the engine keeps the last one prepared, like a file.
    MeshData(Arc<Mesh>),
    /// A normal image file with its optional companions.
    NormalImage {
        /// The normals.
        normals: PathBuf,
        /// Surface mask (white = surface).
        mask: Option<PathBuf>,
        /// Base colour.
        albedo: Option<PathBuf>,
        /// Linear depth in image heights.
        depth: Option<PathBuf>,
    },
    /// A decoded normal image in memory; it sets the picture size.
    NormalImageData(Arc<NormalImage>),
}

impl Input {
    /// Whether this is a normal image (which is not rasterized), in a file or in memory.
    pub fn is_normal_image(&self) -> bool {
        matches!(self, Input::NormalImage { .. } | Input::NormalImageData(_))
    }

    /// What one path names, for front ends that take a single path: a picture (PNG, WebP or
    /// EXR) is a normal image with no companions, anything else a mesh file.
    pub fn from_path(path: &Path) -> Input {
        match extension(path).as_str() {
            "png" | "webp" | "exr" => {
                Input::NormalImage { normals: path.to_path_buf(), mask: None, albedo: None, depth: None }
            }
            _ => Input::Mesh(path.to_path_buf()),
        }
    }

    /// The files the input reads (no output may replace them).
    fn files(&self) -> Vec<&Path> {
        match self {
            Input::Mesh(p) => vec![p.as_path()],
            Input::NormalImage { normals, mask, albedo, depth } => {
                [Some(normals), mask.as_ref(), albedo.as_ref(), depth.as_ref()]
                    .into_iter()
                    .flatten()
                    .map(|p| p.as_path())
                    .collect()
            }
            _ => vec![],
        }
    }
}

/// Vector lines over the picture, and/or beside it as SVG.
#[derive(Clone, Debug, Default)]
pub struct LineOverlay {
    /// Stroke the lines over the picture.
    pub draw: bool,
    /// The kinds found (those drawn, or the outline for an SVG when none are drawn).
    pub kinds: LineKinds,
    /// Extraction settings (in output pixels).
    pub params: LineParams,
    /// Ridge, valley and suggestive-contour thresholds (the kinds come from `kinds`).
    pub features: FeatureParams,
    /// Stroke style.
    pub style: LineStyle,
    /// Also write the lines as SVG here.
    pub svg: Option<PathBuf>,
}

/// A curvature illustration: the descriptor of one view as a picture.
#[derive(Clone, Debug)]
pub struct CurvatureJob {
    /// Model, camera, image, descriptor.
    pub view: ViewSpec,
    /// Picture settings.
    pub style: CurvatureStyle,
}

/// Where the lighting comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvSource {
    /// The built-in studio (key, fill and rim lights).
    Studio,
    /// The built-in sky with a sun.
    Sky,
    /// A uniform white sky of radiance 1: ambient occlusion alone, and the white furnace.
    Uniform,
    /// An equirectangular .hdr or .exr file.
    File(PathBuf),
}

/// A warped-lighting render (Sections 5 and 6).
#[derive(Clone, Debug)]
pub struct RenderJob {
    /// Model, camera, image, descriptor.
    pub view: ViewSpec,
    /// The environment.
    pub env: EnvSource,
    /// Rotation of the environment about the up axis, degrees.
    pub env_rotate: f32,
    /// Exposure in stops.
    pub exposure: f32,
    /// Number of pre-sampled lights.
    pub lights: usize,
    /// Warp magnitude α.
    pub alpha: f32,
    /// Eq. 3 contrast γ in [−1, 1].
    pub gamma: f32,
    /// The material.
    pub material: Material,
    /// Base colour override (linear RGB).
    pub color: Option<Vec3>,
    /// Unwarped | warped side by side.
    pub compare: bool,
    /// Tone mapping.
    pub tonemap: Tonemap,
    /// Cartoon quantization of the shaded picture (Figure 10, bottom).
    pub quantize: Option<QuantizeParams>,
    /// Ambient occlusion on the diffuse term.
    pub occlusion: crate::occlusion::OcclusionParams,
    /// Path tracing instead of the real-time shading (`None`: Eq. 2 on the device).
    pub trace: Option<crate::trace::TraceParams>,
}

/// Loads a normal image, saying at -v what its guesses chose.
fn load_image(spec: &NormalImageSpec) -> Result<NormalImage> {
    let image = NormalImage::load(spec)?;
    let (normals, source) = (spec.normals.display(), image.mask_source);
    log::info!("{normals}: {:?} normals, mask from {source}", image.encoding);
    Ok(image)
}

/// The files a job of `verb` writes, checked before any work or device: their extensions,
/// and that none replaces an input (`env`: the environment map a render reads).
pub fn check_outputs(
    verb: crate::Verb,
    view: &ViewSpec,
    env: Option<&Path>,
    output: &Path,
    raw: Option<&Path>,
) -> Result<()> {
    let ext = if verb == crate::Verb::Render { "png|svg|exr" } else { "png|svg" };
    let mut outputs = vec![(output, ext)];
    outputs.extend(raw.map(|r| (r, "exr")));
    view.check_files(&outputs, env.as_slice())
}

/// Loads a mesh by extension (see [`crate::scene::formats`]).
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    Mesh::load(path)
}

/// A file's size and modification time: part of a cache key, so an edited file is reloaded.
fn file_stamp(path: &Path) -> Option<(u64, Option<std::time::SystemTime>)> {
    std::fs::metadata(path).ok().map(|m| (m.len(), m.modified().ok()))
}

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

/// Refuses an output that would overwrite an input, or has the wrong extension
/// (`expected` lists the accepted ones, separated by `|`).
pub fn check_output(output: &Path, expected: &str, inputs: &[&Path]) -> Result<()> {
    if !expected.split('|').any(|e| extension(output) == e) {
        let list = expected.split('|').map(|e| format!(".{e}")).collect::<Vec<_>>().join(" or ");
        return Err(Error::input(output, format!("the output must be a {list} file")));
    }
    export::check_replaceable(output)?;
    let out = std::fs::canonicalize(output).ok();
    for input in inputs {
        if out.is_some() && std::fs::canonicalize(input).ok() == out {
            return Err(Error::input(output, "refusing to overwrite an input file"));
        }
    }
    Ok(())
}

/// What a view shows.
enum Subject {
    /// A mesh ready to rasterize.
    Mesh(Arc<PreparedMesh>),
    /// A decoded normal image.
    Image(NormalImage),
}

/// One analysed view: the G-buffer on both sides and the descriptor on both sides.
/// A frame's subject, camera and placement, shared by its tiles.
struct Part<'a> {
    subject: &'a Subject,
    camera: Camera,
    placement: Placement,
    /// The frame is `scale` times the output size.
    scale: u32,
}

struct Analysed {
    gpu_gb: GpuGBuffer,
    gb: GBuffer,
    desc: Descriptor,
    curv: wgpu::Buffer,
    camera: Camera,
    placement: Placement,
    /// The part of the frame the buffers hold.
    window: Rect,
}

impl ViewSpec {
    /// The outputs' extensions, and that no output replaces an input (`more_inputs`: the
    /// job's own inputs, such as an environment map).
    fn check_files(&self, outputs: &[(&Path, &str)], more_inputs: &[&Path]) -> Result<()> {
        let mut inputs = self.input.files();
        inputs.extend_from_slice(more_inputs);
        if let crate::Importance::Map(p) = &self.analysis.importance {
            inputs.push(p);
        }
        for (out, ext) in outputs {
            check_output(out, ext, &inputs)?;
        }
        if let Some(svg) = &self.lines.svg {
            check_output(svg, "svg", &inputs)?;
        }
        Ok(())
    }

    /// The view with a file input read into memory (a mesh, a normal image), so that a bad
    /// file is reported before any device is opened. A batch or turntable keeps the file
    /// input instead: the engine's cache then reads it once for many frames.
    pub fn loaded(&self) -> Result<ViewSpec> {
        let mut v = self.clone();
        v.input = match (&self.input, self.image_spec()) {
            (Input::Mesh(path), _) => Input::MeshData(Arc::new(load_mesh(path)?)),
            (Input::NormalImage { .. }, Some(spec)) => Input::NormalImageData(Arc::new(load_image(&spec)?)),
            (other, _) => other.clone(),
        };
        Ok(v)
    }

    /// The parameters and sizes (what a frame in memory needs checked).
    fn check_params(&self, engine: &Engine) -> Result<()> {
        self.lines.style.check()?;
        self.analysis.check()?;
        let k = self.supersample;
        crate::settings::check_range("image.supersample", k)?;
        let (w, h) = self.size;
        engine.check_sides(w, h)?;
        // The supersampled frame is what the GPU draws (tiles hold parts of it); say so in
        // the user's terms.
        engine.check_sides(w * k, h * k).map_err(|e| {
            let why = e.to_string().replace(&format!("--size {}x{} ", w * k, h * k), "");
            Error::Invalid(format!(
                "--size {w}x{h} at --supersample {k} renders {}x{}, which {why}",
                w * k,
                h * k
            ))
        })
    }

    /// The spec of a normal image file input.
    fn image_spec(&self) -> Option<NormalImageSpec> {
        match &self.input {
            Input::NormalImage { normals, mask, albedo, depth } => Some(NormalImageSpec {
                normals: normals.clone(),
                mask: mask.clone(),
                albedo: albedo.clone(),
                depth: depth.clone(),
                encoding: self.encoding,
                green: self.green,
            }),
            _ => None,
        }
    }

    /// The view with the picture size a normal image imposes.
    fn sized(&self) -> Result<ViewSpec> {
        let mut v = self.clone();
        match &self.input {
            Input::NormalImageData(image) => v.size = (image.width, image.height),
            _ => {
                if let Some(spec) = self.image_spec() {
                    v.size = spec.size()?;
                }
            }
        }
        Ok(v)
    }

    /// Loads what the view shows: the mesh (kept by the engine for the next view of it) or
    /// the normal image; `color` overrides the base colour.
    fn prepare(&self, engine: &Engine, color: Option<Vec3>) -> Result<Subject> {
        let image = match (&self.input, self.image_spec()) {
            (Input::NormalImageData(image), _) => Some(NormalImage::clone(image)),
            (_, Some(spec)) => Some(load_image(&spec)?),
            _ => None,
        };
        if let Some(mut image) = image {
            if let (Some(c), None) = (color, &image.albedo) {
                let n = (image.width * image.height) as usize;
                image.albedo = Some(vec![c; n]);
            }
            return Ok(Subject::Image(image));
        }
        // The source's identity and everything that shapes the uploaded mesh.
        let source = match &self.input {
            Input::Mesh(p) => format!("{p:?} {:?}", file_stamp(p)),
            // The prepared mesh holds the Arc, so the address names this mesh while cached.
            Input::MeshData(m) => format!("memory {:p}", Arc::as_ptr(m)),
            _ => "built-in".to_string(),
        };
        let key = format!("{source} {:?} {:?} {color:?}", self.normals, self.subdivide);
        Ok(Subject::Mesh(engine.prepared_mesh(key, || self.load_prepared(engine, color))?))
    }

    fn load_prepared(&self, engine: &Engine, color: Option<Vec3>) -> Result<PreparedMesh> {
        let (mesh, source) = match &self.input {
            Input::Mesh(path) => (load_mesh(path)?, None),
            Input::MeshData(m) => (Mesh::clone(m), Some(m.clone())),
            _ => (default_model()?, None),
        };
        // Subdivision, normals and framing all work on the moved mesh.
        let (mesh, placement) = mesh.into_placed();
        let mesh = match (self.normals, self.subdivide.levels(mesh.triangle_count())) {
            // Face normals ask for the facets: nothing to smooth.
            (NormalMode::Flat, _) | (_, 0) => mesh,
            (NormalMode::Auto { crease_angle }, levels) => subdivide::subdivide(&mesh, levels, crease_angle),
        };
        let gpu = engine.upload_mesh(&mesh, self.normals, color)?;
        Ok(PreparedMesh::new(mesh, (gpu, (self.normals, color)), placement, source))
    }

    /// The line settings at the G-buffer's resolution (`supersample` times the output's).
    fn line_params(&self) -> LineParams {
        let k = self.supersample as f32;
        let p = &self.lines.params;
        LineParams {
            tolerance: p.tolerance * k,
            min_length: p.min_length * k,
            creases: self.lines.kinds.has(LineKind::Crease),
            ..*p
        }
    }

    /// Lines found in a G-buffer rendered at `k` times the output size (and its descriptor,
    /// for ridges, valleys and suggestive contours), in output pixels.
    fn find_lines(&self, gb: &GBuffer, desc: Option<&Descriptor>) -> Vec<Polyline> {
        let (params, kinds) = (self.line_params(), self.lines.kinds);
        let mut found: Vec<Polyline> = if self.wants_outlines() {
            lines::extract(gb, &params).into_iter().filter(|l| kinds.has(l.kind)).collect()
        } else {
            vec![]
        };
        let features = self.feature_params(gb.height);
        if let (true, Some(desc)) = (features.any(), desc) {
            found.splice(0..0, lines::features::extract(gb, desc, &features, &params));
        }
        stroke::scaled(found, 1.0 / self.supersample as f32)
    }

    /// Whether silhouettes or creases are among the kinds drawn.
    fn wants_outlines(&self) -> bool {
        self.lines.kinds.has(LineKind::Silhouette) || self.lines.kinds.has(LineKind::Crease)
    }

    /// Whether the frame finds lines: the view draws them, or `extras` asks.
    fn finds_lines(&self, extras: Extras) -> bool {
        extras.lines || self.lines.draw
    }

    /// The feature lines' settings for a frame `height` pixels tall.
    fn feature_params(&self, height: u32) -> FeatureParams {
        FeatureParams {
            // One and a half times the diffusion's blur radius, in the G-buffer's pixels.
            margin: 1.5 * self.analysis.scale * height as f32,
            ..self.lines.features.for_kinds(self.lines.kinds)
        }
    }

    /// The lines a tiled frame gathered, in output pixels.
    fn stitched_lines(&self, stitch: Stitch) -> Vec<Polyline> {
        let kinds = self.lines.kinds;
        let found = stitch.lines(&self.line_params()).into_iter().filter(|l| kinds.has(l.kind)).collect();
        stroke::scaled(found, 1.0 / self.supersample as f32)
    }

    /// Whether the lines need the descriptor.
    fn lines_need_descriptor(&self) -> bool {
        self.lines.features.for_kinds(self.lines.kinds).any()
    }

    /// The picture as written: hatching, then the lines, then the legend.
    fn composed(&self, picture: RgbaImage, lines: &[Polyline], decor: &Decor) -> RgbaImage {
        decor.over(self.overlay(decor.under(picture), lines))
    }

    /// Strokes the lines over `picture` when asked to.
    fn overlay(&self, mut picture: RgbaImage, lines: &[Polyline]) -> RgbaImage {
        if self.lines.draw {
            stroke::draw_over(&mut picture, lines, &self.lines.style);
        }
        picture
    }

    /// The files a picture makes: `output` as PNG (lines stroked in when asked), or as SVG
    /// (the picture embedded, lines as paths), and the lines-only SVG beside it if asked.
    fn picture_files<'a>(
        &'a self,
        output: &'a Path,
        picture: RgbaImage,
        lines: &[Polyline],
        decor: &Decor,
    ) -> Result<Vec<(&'a Path, FileData)>> {
        let (w, h) = picture.dimensions();
        let mut files = Vec::new();
        if extension(output) == "svg" {
            files.push((output, self.svg(Some(&picture), lines, decor, (w, h))?.into_bytes().into()));
        } else {
            files.push((output, FileData::Png(self.composed(picture, lines, decor))));
        }
        if let Some(path) = &self.lines.svg {
            files.push((path.as_path(), self.svg(None, lines, decor, (w, h))?.into_bytes().into()));
        }
        Ok(files)
    }

    /// An SVG document of `size`: `picture` embedded as PNG under the lines and the decor's
    /// hatching and legend, or the lines alone.
    fn svg(
        &self,
        picture: Option<&RgbaImage>,
        lines: &[Polyline],
        decor: &Decor,
        size: (u32, u32),
    ) -> Result<String> {
        let style = &self.lines.style;
        Ok(match picture {
            Some(p) => {
                let png = export::encode_png(Path::new("<svg picture>"), p)?;
                svg::document(lines, style, size.0, size.1, Some(&png), &decor.svg())
            }
            None => svg::document(lines, style, size.0, size.1, None, ""),
        })
    }

    /// Whether any output needs the lines.
    fn wants_lines(&self, output: &Path) -> bool {
        self.lines.draw || self.lines.svg.is_some() || extension(output) == "svg"
    }

    /// What every tile of a frame at `scale` times the output size shares: the subject, the
    /// whole frame's camera (framed once) and how the model was moved for it.
    fn part<'a>(&self, subject: &'a Subject, scale: u32) -> Result<Part<'a>> {
        let (w, h) = (self.size.0 * scale, self.size.1 * scale);
        let (camera, placement) = match subject {
            Subject::Mesh(prepared) => {
                (self.camera.placed(&prepared.placement).frame(&prepared.points, w, h)?, prepared.placement)
            }
            Subject::Image(image) => (image.camera(scale)?, Placement::IDENTITY),
        };
        Ok(Part { subject, camera, placement, scale })
    }

    /// The `window` of the G-buffer of `part`'s frame (lengths in moved units).
    fn gbuffer(
        &self,
        engine: &Engine,
        part: &Part,
        window: Rect,
        timings: &mut Timings,
    ) -> Result<(GpuGBuffer, GBuffer)> {
        let t = std::time::Instant::now();
        let out = match part.subject {
            Subject::Mesh(prepared) => {
                let gpu_gb = engine.gbuffer_window(&prepared.mesh, &part.camera, window)?;
                let gb = gpu_gb.download(&engine.gpu)?;
                (gpu_gb, gb)
            }
            Subject::Image(image) => {
                engine.check_size(window.w, window.h)?;
                let gb = image.gbuffer_window(part.scale, window);
                (GpuGBuffer::upload(&engine.gpu, &gb), gb)
            }
        };
        timings.add("gbuffer", t);
        Ok(out)
    }

    /// The normals and depths of `window` of `part`'s frame on the host, with no albedo:
    /// what the descriptor reads.
    fn surface(&self, engine: &Engine, part: &Part, window: Rect, timings: &mut Timings) -> Result<GBuffer> {
        let t = std::time::Instant::now();
        let gb = match part.subject {
            Subject::Mesh(prepared) => {
                engine.gbuffer_window(&prepared.mesh, &part.camera, window)?.download_surface(&engine.gpu)?
            }
            Subject::Image(image) => image.gbuffer_window(part.scale, window),
        };
        timings.add("gbuffer", t);
        Ok(gb)
    }

    /// The analysis parameters of `window` of `part`'s frame.
    fn window_params(&self, part: &Part, window: Rect) -> AnalysisParams {
        let frame = (part.camera.width, part.camera.height);
        AnalysisParams {
            window: (window != Rect::whole(frame.0, frame.1)).then_some(FrameWindow { frame, rect: window }),
            ..self.analysis.clone()
        }
    }

    /// G-buffer and descriptor of `window` of `part`'s frame; `coarse`, the frame's
    /// coarsest pyramid level where its tiles take it from the frame.
    fn analyse(
        &self,
        engine: &Engine,
        part: &Part,
        window: Rect,
        timings: &mut Timings,
        coarse: Option<&cpu::Coarse>,
    ) -> Result<Analysed> {
        let (gpu_gb, gb) = self.gbuffer(engine, part, window, timings)?;
        let params = self.window_params(part, window);
        let t = std::time::Instant::now();
        let (desc, curv) = match self.device.resolve(engine) {
            AnalysisDevice::Cpu => {
                let desc = match coarse {
                    Some(coarse) => cpu::descriptor_from(&gb, &params, coarse)?,
                    None => cpu::descriptor(&gb, &params)?,
                };
                let curv = GpuDescriptor::upload_curv(&engine.gpu, &desc);
                (desc, curv)
            }
            _ => {
                let g = engine.analyse(&gpu_gb, &params, None)?;
                (g.download(&engine.gpu)?, g.curv)
            }
        };
        timings.add("analysis", t);
        Ok(Analysed { gpu_gb, gb, desc, curv, camera: part.camera, placement: part.placement, window })
    }
}

/// Wall time of each stage of a frame, in milliseconds, in the order the stages ran (a
/// stage that ran twice, as the unwarped picture of a comparison, is listed twice).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timings(pub Vec<(&'static str, f64)>);

impl Timings {
    /// Records `stage` as having run since `since` (and logs it at -v).
    fn add(&mut self, stage: &'static str, since: std::time::Instant) {
        let ms = since.elapsed().as_secs_f64() * 1e3;
        log::info!("{stage}: {ms:.1} ms");
        self.0.push((stage, ms));
    }

    /// Runs `f` as `stage`.
    fn time<T>(&mut self, stage: &'static str, f: impl FnOnce() -> T) -> T {
        let t = std::time::Instant::now();
        let out = f();
        self.add(stage, t);
        out
    }

    /// The sum over the stages.
    pub fn total(&self) -> f64 {
        self.0.iter().map(|(_, ms)| ms).sum()
    }
}

/// A frame in memory: what a job makes before anything is written.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The verb that made it (render, curvature or lines).
    pub verb: crate::Verb,
    /// The picture at the output size, sRGB8 RGBA, lines not stroked in
    /// ([`Frame::finished`] strokes them as the view asks).
    pub picture: RgbaImage,
    /// The unwarped picture, for a render with `compare`.
    pub unwarped: Option<RgbaImage>,
    /// Linear radiance RGBA at the output size (renders asked for [`Extras::radiance`]).
    pub radiance: Option<Vec<[f32; 4]>>,
    /// Ambient occlusion at the output size, premultiplied by coverage like the radiance
    /// (renders with occlusion on, asked for [`Extras::radiance`]).
    pub occlusion: Option<Vec<f32>>,
    /// The G-buffer and the descriptor at the output size (curvature views asked for
    /// [`Extras::descriptor`]).
    pub descriptor: Option<(GBuffer, Descriptor)>,
    /// Silhouette and crease polylines in output pixels (when the view draws them or
    /// [`Extras::lines`] asks).
    pub lines: Vec<Polyline>,
    /// Hatching and legend, in output pixels ([`Frame::finished`] draws them).
    pub decor: Decor,
    /// Warnings for the user (clamped environment texels).
    pub warnings: Vec<String>,
    /// Time per stage.
    pub timings: Timings,
}

/// What a frame holds beyond its picture.
#[derive(Clone, Copy, Debug, Default)]
pub struct Extras {
    /// The polylines, even when the view does not stroke them.
    pub lines: bool,
    /// The linear radiance (renders).
    pub radiance: bool,
    /// The G-buffer and descriptor at the output size (curvature views).
    pub descriptor: bool,
}

impl Frame {
    fn new(verb: crate::Verb, picture: RgbaImage, lines: Vec<Polyline>) -> Frame {
        Frame {
            verb,
            picture,
            unwarped: None,
            radiance: None,
            occlusion: None,
            descriptor: None,
            lines,
            decor: Decor::default(),
            warnings: vec![],
            timings: Timings::default(),
        }
    }

    /// The picture as `render` and `curvature` write it: lines stroked in when the view
    /// asks, unwarped | warped side by side for `compare`.
    pub fn finished(&self, view: &ViewSpec) -> RgbaImage {
        if self.verb == crate::Verb::Lines {
            return self.picture.clone(); // already the strokes on the background
        }
        let picture = view.composed(self.picture.clone(), &self.lines, &self.decor);
        match &self.unwarped {
            Some(u) => shaded::side_by_side(&view.overlay(u.clone(), &self.lines), &picture),
            None => picture,
        }
    }
}

impl Frame {
    /// The frame as the CLI writes it to an `.svg` file: the picture embedded under its
    /// lines, hatching and legend, or, for a lines-only frame, the lines alone.
    pub fn svg(&self, view: &ViewSpec) -> Result<String> {
        let picture = (self.verb != crate::Verb::Lines).then_some(&self.picture);
        view.svg(picture, &self.lines, &self.decor, self.picture.dimensions())
    }
}

/// A frame of `verb` (render, curvature or lines) of `view` with `settings`, as every front
/// end makes one.
pub fn frame(
    engine: &Engine,
    verb: crate::Verb,
    settings: &crate::Settings,
    view: &ViewSpec,
    extras: Extras,
) -> Result<Frame> {
    match verb {
        crate::Verb::Render => render_frame(engine, &settings.render_job(view.clone())?, extras),
        crate::Verb::Curvature => curvature_frame(engine, &settings.curvature_job(view.clone()), extras),
        crate::Verb::Lines => lines_frame(engine, view),
        crate::Verb::Quantize => Err(Error::Invalid("quantize makes no frame of a view".into())),
    }
}

/// Runs `verb` on `view` with `settings` into its files (`raw`: a curvature view's float
/// EXR), as the `render`, `curvature` and `lines` verbs do; returns warnings for the user.
pub fn write(
    engine: &Engine,
    verb: crate::Verb,
    settings: &crate::Settings,
    view: ViewSpec,
    output: &Path,
    raw: Option<&Path>,
) -> Result<Vec<String>> {
    match verb {
        crate::Verb::Curvature => {
            curvature(engine, &settings.curvature_job(view), output, raw).map(|()| vec![])
        }
        crate::Verb::Render => render(engine, &settings.render_job(view)?, output),
        crate::Verb::Lines => lines_only(engine, &view, output).map(|()| vec![]),
        crate::Verb::Quantize => Err(Error::Invalid("quantize is not a view".into())),
    }
}

/// A curvature illustration in memory: rendered at `supersample`² samples per pixel and
/// filtered down; the descriptor, when asked, at the output size itself.
pub fn curvature_frame(engine: &Engine, job: &CurvatureJob, extras: Extras) -> Result<Frame> {
    let v = &job.view.sized()?;
    v.check_params(engine)?;
    curvature_of(engine, job, v, &v.prepare(engine, None)?, extras)
}

/// [`curvature_frame`] of the sized view `v` of `job` and its prepared `subject`.
fn curvature_of(
    engine: &Engine,
    job: &CurvatureJob,
    v: &ViewSpec,
    subject: &Subject,
    extras: Extras,
) -> Result<Frame> {
    let k = v.supersample;
    let mut timings = Timings::default();
    let style = CurvatureStyle { background: v.background, ..job.style };
    if extras.descriptor {
        let bytes = v.size.0 as u64 * v.size.1 as u64 * RAW_BYTES_PER_PIXEL;
        crate::files::check_budget(v.size, bytes, "the raw channels")?;
    }
    let plan = v.plan(engine, k, v.halo(engine, k, extras, curvature::reach(&style, k)), 0)?;
    // Hatching follows the whole frame's field: tiles gather it (where the frame is cut).
    let frame_size = (v.size.0 * k, v.size.1 * k);
    let mut hatch = match (curvature::hatching(&style), plan.is_whole()) {
        (Some(params), false) => {
            let bytes = frame_size.0 as u64 * frame_size.1 as u64 * view::hatch::BYTES_PER_PIXEL;
            crate::files::check_budget(v.size, bytes, "the hatching's field")?;
            Some((params, HatchParts::new(frame_size)))
        }
        _ => None,
    };
    let mut picture = RgbaImage::new(v.size.0, v.size.1);
    let mut decor = Decor { hatching: vec![], legend: curvature::legend(&style, v.size) };
    // The view costs little beside the analysis: it runs on the whole window rather than
    // on a copy of its part.
    let lines = v.each_tile(engine, subject, (&plan, extras, false), &mut timings, |tile, a, t| {
        let window = t.time("view", || {
            view::downsample(&curvature::render(&a.desc, &a.gb, &style, (k, (a.window.x, a.window.y))), k)
        });
        tiled::paste_picture(&mut picture, &tile.core, &tiled::core_of(&window, &a.window, k, &tile.core));
        match &mut hatch {
            Some((_, parts)) => {
                t.time("view", || parts.add((&a.desc, &a.gb), (a.window, tile.core.scaled(k)), style.range))
            }
            None if plan.is_whole() => decor = t.time("view", || curvature::decor(&a.desc, &a.gb, &style, k)),
            None => {}
        }
        Ok(())
    })?;
    if let Some((params, parts)) = hatch {
        decor.hatching = timings.time("view", || parts.trace(&params, k));
    }
    let mut frame = Frame::new(crate::Verb::Curvature, picture, lines);
    frame.decor = decor;
    if extras.descriptor {
        frame.descriptor = Some(v.output_descriptor(engine, subject, &mut timings)?);
    }
    frame.timings = timings;
    Ok(frame)
}

/// Runs a curvature job into `output` (PNG or SVG) and, if asked, every buffer into `raw`
/// (float EXR).
pub fn curvature(engine: &Engine, job: &CurvatureJob, output: &Path, raw: Option<&Path>) -> Result<()> {
    let v = &job.view.sized()?;
    check_outputs(crate::Verb::Curvature, v, None, output, raw)?;
    v.check_params(engine)?;
    let extras = Extras { lines: v.wants_lines(output), ..Default::default() };
    let subject = v.prepare(engine, None)?;
    // The raw channels first, band by band into a file of their own beside the target (so
    // the picture is not held meanwhile), then moved into place with the picture.
    let written = raw.map(|raw| v.write_raw(engine, &subject, raw, &mut Timings::default())).transpose()?;
    let frame = curvature_of(engine, job, v, &subject, extras)?;
    let mut files = v.picture_files(output, frame.picture, &frame.lines, &frame.decor)?;
    if let (Some(raw), Some(written)) = (raw, written) {
        files.push((raw, FileData::Written(written)));
    }
    export::write_files(&files)
}

/// Loads (or builds) the environment, exposed; returns it and warnings for the user.
pub fn load_env(source: &EnvSource, exposure: f32) -> Result<(Environment, Vec<String>)> {
    let (mut env, warnings) = match source {
        EnvSource::Studio => (Environment::studio(), vec![]),
        EnvSource::Sky => (Environment::sky(), vec![]),
        EnvSource::Uniform => (Environment::uniform(), vec![]),
        EnvSource::File(path) => {
            let (env, bad) = Environment::load(path)?;
            let w = (bad > 0)
                .then(|| format!("{}: {bad} negative, NaN or infinite texels were clamped", path.display()))
                .into_iter()
                .collect();
            (env, w)
        }
    };
    crate::settings::check_range("shading.exposure", exposure)?;
    env.expose(exposure);
    Ok((env, warnings))
}

impl RenderJob {
    /// Whether ambient occlusion is on (plain or warped).
    fn occluded(&self) -> bool {
        self.occlusion.mode != Occlusion::Off
    }

    /// The environment, loaded, exposed, median-cut and uploaded (kept by the engine).
    fn environment(&self, engine: &Engine) -> Result<Arc<PreparedEnv>> {
        let env_path = match &self.env {
            EnvSource::File(p) => Some(p.as_path()),
            _ => None,
        };
        let traces = self.trace.is_some();
        let key = format!(
            "{:?} {:?} {} {} {traces}",
            self.env,
            env_path.map(file_stamp),
            self.exposure,
            self.lights
        );
        engine.prepared_env(key, || {
            let t = std::time::Instant::now();
            let (env, warnings) = load_env(&self.env, self.exposure)?;
            let lights = env.median_cut(self.lights);
            let gpu = GpuEnv::upload(&engine.gpu, &env, &lights);
            log::info!("environment: {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
            Ok(PreparedEnv { env: gpu, warnings, map: traces.then_some(env) })
        })
    }

    /// The shading's parameters for `window` of `camera`'s frame at warp magnitude `alpha`.
    fn shade_params(&self, env: &PreparedEnv, alpha: f32, camera: &Camera, window: Rect) -> ShadeParams {
        let frame = env_from_world(self.view.camera.up_axis, self.env_rotate);
        ShadeParams { sky: env.env.sky, ..ShadeParams::new(alpha, self.material, camera, frame) }
            .in_window(window)
    }

    /// Eq. 2 with warp magnitude `alpha`, then Eq. 3 with `gamma`, on the device: the
    /// radiance buffer of the G-buffer, curvature and ambient occlusion given.
    fn shade(
        &self,
        engine: &Engine,
        (gb, buffers, camera, window): (&GpuGBuffer, (&wgpu::Buffer, Option<&wgpu::Buffer>), &Camera, Rect),
        env: &PreparedEnv,
        (alpha, gamma): (f32, f32),
    ) -> Result<wgpu::Buffer> {
        let params = self.shade_params(env, alpha, camera, window);
        let radiance = engine.shading.run(&engine.gpu, gb, buffers, &env.env, &params, None)?;
        if gamma != 0.0 {
            engine.contrast.run(&engine.gpu, &radiance, gamma, None);
        }
        Ok(radiance)
    }

    /// The radiance of the analysed window `a` (of `subject`, supersampled `k` times) by
    /// path tracing, with warp magnitude `alpha`, then Eq. 3 with `gamma`, on the host.
    fn trace(
        &self,
        engine: &Engine,
        (subject, a, k): (&Subject, &Analysed, u32),
        env: &PreparedEnv,
        (alpha, gamma): (f32, f32),
    ) -> Result<Vec<[f32; 4]>> {
        let (Some(trace), Subject::Mesh(prepared), Some(map)) = (self.trace, subject, &env.map) else {
            return Err(crate::trace::needs_mesh());
        };
        let scene = crate::trace::cpu::Scene {
            bvh: prepared.bvh(),
            mesh: &prepared.surface,
            shading: prepared.shading(),
            map,
            lights: env.env.lights(),
            params: self.shade_params(env, alpha, &a.camera, a.window),
            rays: RayFrame::for_paths(&a.camera, k, alpha, trace.seed),
            trace,
        };
        let listener = engine.progress();
        let progress = |done: u64, all: u64| {
            if let Some(l) = &listener {
                l("trace", done, all);
            }
        };
        let mut values = crate::trace::cpu::trace(&scene, (&a.gb, &a.desc), a.window, &progress);
        if gamma != 0.0 {
            contrast::cpu::cpu(&mut values, gamma);
        }
        Ok(values)
    }

    /// The ambient occlusion of the analysed window `a` (of `subject`, supersampled `k`
    /// times) at warp magnitude `alpha`, or `None` with occlusion off: traced on the device
    /// where the analysis runs there and the BVH fits it, else on the CPU.
    fn occlusion(
        &self,
        engine: &Engine,
        subject: &Subject,
        a: &Analysed,
        (k, alpha): (u32, f32),
    ) -> Result<Option<Occluded>> {
        if self.occlusion.mode == Occlusion::Off {
            return Ok(None);
        }
        let Subject::Mesh(prepared) = subject else { return Err(occlusion::needs_mesh()) };
        let rays = RayFrame::new(&a.camera, k, prepared.bvh().radius, &self.occlusion, alpha);
        if self.view.device.resolve(engine) == AnalysisDevice::Gpu {
            match prepared.gpu_bvh(&engine.gpu) {
                Ok(bvh) => {
                    let buffer =
                        engine.occlusion.run(&engine.gpu, (&a.gpu_gb, &a.curv), bvh, &rays, a.window);
                    return Ok(Some(Occluded { buffer, values: None }));
                }
                Err(e) => log::info!("occlusion on the CPU: {e}"),
            }
        }
        let values = occlusion::cpu::occlusion(prepared.bvh(), &rays, (&a.gb, &a.desc.curv), a.window);
        let buffer = crate::gpu::compute::storage_buffer(&engine.gpu, "lightwarp.occlusion.ao", &values);
        Ok(Some(Occluded { buffer, values: Some(values) }))
    }

    /// Whether a frame of this job can stay on the device ([`resident_frame`]): quantization,
    /// lines, the comparison and occlusion need the picture or the rays on the host.
    pub fn stays_on_device(&self) -> bool {
        self.quantize.is_none()
            && !self.view.lines.draw
            && !self.compare
            && self.occlusion.mode == Occlusion::Off
            && self.trace.is_none()
    }

    /// Checks the job's numbers and that its occlusion has a mesh to trace (before any
    /// device opens, so the error comes where no adapter exists too).
    pub fn check(&self) -> Result<()> {
        self.occlusion.check()?;
        let image = self.view.input.is_normal_image();
        if image && self.occluded() {
            return Err(occlusion::needs_mesh());
        }
        if let Some(trace) = &self.trace {
            trace.check()?;
            if image {
                return Err(crate::trace::needs_mesh());
            }
            if self.occluded() {
                return Err(Error::Invalid(
                    "--trace casts shadow rays itself: --ao is the real-time shading's; give --ao off".into(),
                ));
            }
        }
        crate::settings::check_range("warping.alpha", self.alpha)?;
        contrast::check_gamma(self.gamma)?;
        crate::settings::check_range("shading.lights", self.lights as f64)?;
        Ok(())
    }
}

/// A window's ambient occlusion: on the device for the shading, and on the host where it was
/// traced there.
struct Occluded {
    buffer: wgpu::Buffer,
    values: Option<Vec<f32>>,
}

impl Occluded {
    /// The values on the host (read back where they were traced on the device).
    fn values(&self, engine: &Engine) -> Result<Vec<f32>> {
        match &self.values {
            Some(v) => Ok(v.clone()),
            None => readback::read_buffer(&engine.gpu, &self.buffer),
        }
    }
}

/// A warped-lighting render in memory: the picture (quantized when asked), the unwarped
/// one for `compare`, and the linear radiance (and ambient occlusion) when asked, from one
/// shading pass each.
pub fn render_frame(engine: &Engine, job: &RenderJob, extras: Extras) -> Result<Frame> {
    let v = &job.view.sized()?;
    let (w, h) = v.size;
    if extras.radiance {
        crate::files::check_budget(
            v.size,
            w as u64 * h as u64 * RADIANCE_BYTES_PER_PIXEL,
            "the linear radiance",
        )?;
    }
    let n = if extras.radiance { (w * h) as usize } else { 0 };
    let occluded = job.occluded();
    let (mut radiance, mut occlusion) =
        (Vec::with_capacity(n), Vec::with_capacity(if occluded { n } else { 0 }));
    let mut frame = render_in_rows(engine, job, (extras, true), |rows| {
        radiance.extend(rows.rgba);
        occlusion.extend(rows.occlusion.into_iter().flatten());
        Ok(())
    })?;
    if extras.radiance {
        frame.occlusion = occluded.then_some(occlusion);
        frame.radiance = Some(radiance);
    }
    Ok(frame)
}

/// A row of tiles' linear radiance at the output size, rows downwards, the whole width.
pub struct RadianceRows {
    /// RGBA, premultiplied by coverage.
    pub rgba: Vec<[f32; 4]>,
    /// Ambient occlusion, premultiplied by coverage like the radiance (occlusion on).
    pub occlusion: Option<Vec<f32>>,
}

impl RadianceRows {
    /// The EXR channels' names, in the order of [`RadianceRows::channels`].
    const CHANNELS: [&str; 5] = ["R", "G", "B", "A", "ao"];

    /// The rows as EXR channels: R, G, B, A, then the occlusion if any.
    fn channels(self) -> Vec<Vec<f32>> {
        let rgba = (0..4).map(|c| self.rgba.iter().map(|p| p[c]).collect());
        rgba.chain(self.occlusion).collect()
    }

    fn new(w: u32, h: u32, occluded: bool) -> RadianceRows {
        let n = (w * h) as usize;
        RadianceRows { rgba: vec![[0.0; 4]; n], occlusion: occluded.then(|| vec![0.0; n]) }
    }
}

/// [`render_frame`] without the radiance held: with [`Extras::radiance`], each row of tiles'
/// radiance goes to `rows` as it is finished, top to bottom. Without `paint` the frame's
/// picture is left empty (an EXR needs only the radiance: 1 GiB less at 16384²).
fn render_in_rows(
    engine: &Engine,
    job: &RenderJob,
    (extras, paint): (Extras, bool),
    mut rows: impl FnMut(RadianceRows) -> Result<()>,
) -> Result<Frame> {
    let v = &job.view.sized()?;
    job.check()?;
    v.check_params(engine)?;
    let prepared_env = job.environment(engine)?;
    let subject = v.prepare(engine, job.color)?;
    let k = v.supersample;
    let mut timings = Timings::default();
    let plan =
        v.plan(engine, k, v.halo(engine, k, extras, 0), job.quantize.as_ref().map_or(0, |q| q.reach()))?;
    let (w, h) = v.size;
    let mut picture = if paint { RgbaImage::new(w, h) } else { RgbaImage::new(0, 0) };
    let mut unwarped = job.compare.then(|| RgbaImage::new(w, h));
    let occluded = job.occluded();
    let mut band: Option<RadianceRows> = None;
    // Everything after the analysis reads no farther than quantization's region.
    let lines = v.each_tile(engine, &subject, (&plan, extras, true), &mut timings, |tile, a, t| {
        let ao = t.time("occlusion", || job.occlusion(engine, &subject, a, (k, job.alpha)))?;
        let shade = |alpha: f32, gamma: f32, ao: Option<&Occluded>| -> Result<Vec<[f32; 4]>> {
            if job.trace.is_some() {
                return job.trace(engine, (&subject, a, k), &prepared_env, (alpha, gamma));
            }
            let on = (&a.gpu_gb, (&a.curv, ao.map(|o| &o.buffer)), &a.camera, a.window);
            let radiance = job.shade(engine, on, &prepared_env, (alpha, gamma))?;
            readback::read_buffer(&engine.gpu, &radiance)
        };
        // The window's picture, then the region that quantization reads, then the core.
        let finish = |values: &[[f32; 4]]| -> Result<RgbaImage> {
            let window = view::downsample(&shaded::render(values, &a.gb, job.tonemap, v.background), k);
            let region = tiled::core_of(&window, &a.window, k, &tile.region);
            let region = match &job.quantize {
                Some(q) => quantize_image(engine, &region, q, v.device)?,
                None => region,
            };
            Ok(tiled::core_of(&region, &tile.region.scaled(k), k, &tile.core))
        };
        let values = t.time("shading", || shade(job.alpha, job.gamma, ao.as_ref()))?;
        if paint {
            tiled::paste_picture(&mut picture, &tile.core, &t.time("stylize", || finish(&values))?);
        }
        if extras.radiance {
            // Tiles come a row at a time, left to right: a row starts at x = 0.
            let (window, at) = (a.window.scaled_down(k), Rect { y: 0, ..tile.core });
            let b = band.get_or_insert_with(|| RadianceRows::new(w, tile.core.h, occluded));
            let part = window.crop(&shaded::downsample_radiance(&values, &a.gb, k), &tile.core);
            crate::tiles::paste(&mut b.rgba, w, &at, &part);
            if let (Some(out), Some(ao)) = (&mut b.occlusion, &ao) {
                let part =
                    window.crop(&shaded::downsample_covered(&ao.values(engine)?, &a.gb, k), &tile.core);
                crate::tiles::paste(out, w, &at, &part);
            }
            if tile.core.x + tile.core.w == w {
                rows(band.take().expect("made above"))?;
            }
        }
        if let Some(u) = &mut unwarped {
            // Warped occlusion at α = 0 is plain occlusion.
            let plain = match job.occlusion.mode {
                Occlusion::Warped => t.time("occlusion", || job.occlusion(engine, &subject, a, (k, 0.0)))?,
                _ => None,
            };
            let values = t.time("shading", || shade(0.0, 0.0, plain.as_ref().or(ao.as_ref())))?;
            tiled::paste_picture(u, &tile.core, &t.time("stylize", || finish(&values))?);
        }
        Ok(())
    })?;
    let mut frame = Frame::new(crate::Verb::Render, picture, lines);
    frame.unwarped = unwarped;
    frame.warnings = prepared_env.warnings.clone();
    frame.timings = timings;
    Ok(frame)
}

/// A render that stays on the device, for a window on a real GPU: the G-buffer, the GPU
/// analysis, Eq. 2, Eq. 3 and the picture ([`crate::view::shaded::gpu`], an `Rgba8Unorm`
/// texture; `premultiplied` for a compositor) with nothing read back. Quantization, lines and `compare` need the picture on
/// the host, so such jobs are refused; the picture equals [`render_frame`]'s with the
/// analysis on the GPU within one 8-bit level (the shader's `pow`). The stage times are
/// those of the submissions (the device runs them after, without the host waiting).
pub fn resident_frame(
    engine: &Engine,
    job: &RenderJob,
    premultiplied: bool,
) -> Result<(wgpu::Texture, Timings)> {
    let v = &job.view.sized()?;
    job.check()?;
    v.check_params(engine)?;
    if !job.stays_on_device() {
        return Err(Error::Invalid(
            "a frame kept on the device has no quantization, lines, comparison or occlusion".into(),
        ));
    }
    let env = job.environment(engine)?;
    let k = v.supersample;
    let mut timings = Timings::default();
    let t = std::time::Instant::now();
    let whole = Rect::whole(v.size.0 * k, v.size.1 * k);
    let (gb, camera) = match v.prepare(engine, job.color)? {
        Subject::Mesh(prepared) => {
            let (w, h) = (whole.w, whole.h);
            let camera = v.camera.placed(&prepared.placement).frame(&prepared.points, w, h)?;
            (engine.gbuffer(&prepared.mesh, &camera)?, camera)
        }
        Subject::Image(image) => (GpuGBuffer::upload(&engine.gpu, &image.gbuffer(k)), image.camera(k)?),
    };
    timings.add("gbuffer", t);
    let curv = timings.time("analysis", || engine.analyse(&gb, &v.analysis, None))?.curv;
    let on = (&gb, (&curv, None), &camera, whole);
    let radiance = timings.time("shading", || job.shade(engine, on, &env, (job.alpha, job.gamma)))?;
    let picture = timings.time("view", || {
        engine.shaded.run(&engine.gpu, &gb, &radiance, (job.tonemap, v.background), (k, premultiplied))
    });
    Ok((picture, timings))
}

/// Runs a render job into `output`: PNG or SVG, or float EXR of the linear radiance;
/// returns warnings for the user (e.g. clamped environment texels).
pub fn render(engine: &Engine, job: &RenderJob, output: &Path) -> Result<Vec<String>> {
    let v = &job.view.sized()?;
    job.check()?;
    let env_path = match &job.env {
        EnvSource::File(p) => Some(p.as_path()),
        _ => None,
    };
    check_outputs(crate::Verb::Render, v, env_path, output, None)?;
    v.check_params(engine)?;
    let exr = extension(output) == "exr";
    if job.compare && extension(output) != "png" {
        return Err(Error::input(output, "--compare writes a PNG"));
    }
    if exr && (job.quantize.is_some() || v.lines.draw) {
        return Err(Error::input(
            output,
            "an EXR holds linear radiance: --quantize and --lines need a PNG or SVG",
        ));
    }
    let extras = Extras { lines: v.wants_lines(output), radiance: exr, ..Default::default() };
    if exr {
        return render_exr(engine, job, extras, output);
    }
    let mut frame = render_frame(engine, job, extras)?;
    let files = match job.compare {
        true => vec![(output, FileData::Png(frame.finished(v)))],
        // The picture moves on (at print sizes it is gigabytes).
        false => v.picture_files(output, std::mem::take(&mut frame.picture), &frame.lines, &frame.decor)?,
    };
    export::write_files(&files)?;
    Ok(frame.warnings)
}

/// [`render`] into an EXR of the linear radiance (and occlusion), written a row of tiles at
/// a time as they are shaded: a writer thread takes the rows, so only a row is held.
fn render_exr(engine: &Engine, job: &RenderJob, extras: Extras, output: &Path) -> Result<Vec<String>> {
    let occluded = job.occluded();
    let names = &RadianceRows::CHANNELS[..if occluded { 5 } else { 4 }];
    let size = job.view.sized()?.size;
    // One row waits while the writer compresses the one before.
    let (send, take) = std::sync::mpsc::sync_channel::<RadianceRows>(1);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || {
            export::TempFile::write(output, |out| {
                // A closed channel (the render failed) ends the rows early: the file is refused.
                export::write_exr_bands(out, output, size, names, || {
                    Ok(take.recv().map(RadianceRows::channels).unwrap_or_default())
                })
            })
        });
        let mut stopped = false;
        let frame = render_in_rows(engine, job, (extras, false), |rows| {
            stopped |= send.send(rows).is_err();
            if stopped {
                return Err(Error::input(output, "the EXR writer stopped"));
            }
            Ok(())
        });
        drop(send);
        let written = writer.join().unwrap_or_else(|_| Err(Error::input(output, "the EXR writer failed")));
        // A writer that stopped says why; else the render's error says what the rows lack.
        let (frame, written) = match (frame, written) {
            (Err(_), Err(e)) if stopped => return Err(e),
            pair => pair,
        };
        let (frame, written) = (frame?, written?);
        export::write_files(&[(output, FileData::Written(written))])?;
        Ok(frame.warnings)
    })
}

/// Winnemöller quantization of an sRGB picture, where `device` says (on a software
/// adapter `Auto` takes the CPU twin, about 2x faster there: BENCHMARKS.md).
pub fn quantize_image(
    engine: &Engine,
    picture: &RgbaImage,
    q: &QuantizeParams,
    device: AnalysisDevice,
) -> Result<RgbaImage> {
    q.check()?;
    match device.resolve(engine) {
        AnalysisDevice::Cpu => Ok(crate::stylize::quantize::cpu_image(picture, q)),
        _ => engine.quantize.run(&engine.gpu, picture, q, None),
    }
}

/// The `quantize` verb: any picture in, its cartoon version out.
pub fn quantize_file(engine: &Engine, input: &Path, output: &Path, q: &QuantizeParams) -> Result<()> {
    check_output(output, "png", &[input])?;
    q.check()?;
    let img = crate::picture::read(input, "picture")?.to_rgba8();
    engine.check_size(img.width(), img.height())?;
    let out = quantize_image(engine, &img, q, AnalysisDevice::Auto)?;
    export::write_files(&[(output, export::FileData::Png(out))])
}

/// Lines only, in memory: the polylines and their strokes on the background.
pub fn lines_frame(engine: &Engine, v: &ViewSpec) -> Result<Frame> {
    let v = &v.sized()?;
    v.check_params(engine)?;
    let subject = v.prepare(engine, None)?;
    let (w, h) = v.size;
    let mut timings = Timings::default();
    let k = v.supersample;
    let extras = Extras { lines: true, ..Default::default() };
    let lines = if v.lines_need_descriptor() {
        let plan = v.plan(engine, k, v.halo(engine, k, extras, 0), 0)?;
        v.each_tile(engine, &subject, (&plan, extras, false), &mut timings, |_, _, _| Ok(()))?
    } else {
        // Silhouettes and creases need the G-buffer alone.
        let plan = v.plan(engine, k, v.line_params().reach(), 0)?;
        if plan.is_whole() {
            let gb = v.gbuffer(engine, &v.part(&subject, k)?, plan.tiles[0].window, &mut timings)?.1;
            timings.time("lines", || v.find_lines(&gb, None))
        } else {
            let (part, mut stitch) = (v.part(&subject, k)?, Stitch::new((w * k, h * k)));
            for tile in &plan.tiles {
                let gb = v.gbuffer(engine, &part, tile.window, &mut timings)?.1;
                timings.time("lines", || stitch.add(&gb, tile.window, tile.core.scaled(k), &v.line_params()));
            }
            timings.time("lines", || v.stitched_lines(stitch))
        }
    };
    let mut picture = RgbaImage::from_pixel(w, h, image::Rgba(v.background.rgba()));
    timings.time("lines", || stroke::draw_over(&mut picture, &lines, &v.lines.style));
    let mut frame = Frame::new(crate::Verb::Lines, picture, lines);
    frame.timings = timings;
    Ok(frame)
}

/// Lines only (the `lines` verb): silhouettes and creases on the background, as PNG or SVG.
pub fn lines_only(engine: &Engine, v: &ViewSpec, output: &Path) -> Result<()> {
    let v = &v.sized()?;
    check_outputs(crate::Verb::Lines, v, None, output, None)?;
    v.check_params(engine)?;
    let frame = lines_frame(engine, v)?;
    let files = if extension(output) == "svg" {
        vec![(output, frame.svg(v)?.into_bytes().into())]
    } else {
        vec![(output, FileData::Png(frame.picture))]
    };
    export::write_files(&files)
}
