//! Whole jobs, as the CLI runs them: load → gbuffer → analysis → view → export.

use crate::analysis::{cpu, AnalysisParams, Descriptor};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::scene::{CameraSpec, Mesh, NormalMode};
use crate::view::{self, curvature, CurvatureStyle};
use crate::{export, GBuffer};
use std::path::{Path, PathBuf};

/// The built-in default model: the Stanford bunny (public domain, assets/LICENSES.md).
pub const DEFAULT_MODEL: &str = include_str!("../assets/bunny.obj");

/// The built-in model as a mesh.
pub fn default_model() -> Result<Mesh> {
    Mesh::parse_obj(DEFAULT_MODEL.as_bytes(), Path::new("<built-in bunny>"))
}

/// Where the analysis runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AnalysisDevice {
    /// The CPU twin when the adapter is itself a CPU (lavapipe, llvmpipe), where it is
    /// about 4x faster (BENCHMARKS.md); the GPU passes otherwise.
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

impl std::str::FromStr for AnalysisDevice {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(Self::Auto),
            "gpu" => Ok(Self::Gpu),
            "cpu" => Ok(Self::Cpu),
            _ => Err(Error::Invalid(format!("--analysis '{s}': expected auto, gpu or cpu"))),
        }
    }
}

/// A curvature illustration: the descriptor of one view, as a picture and optionally raw.
#[derive(Clone, Debug)]
pub struct CurvatureJob {
    /// OBJ file; `None` renders the built-in bunny.
    pub model: Option<PathBuf>,
    /// How normals are made.
    pub normals: NormalMode,
    /// The camera.
    pub camera: CameraSpec,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Descriptor parameters.
    pub analysis: AnalysisParams,
    /// Where it runs.
    pub device: AnalysisDevice,
    /// Picture settings.
    pub style: CurvatureStyle,
    /// Samples per pixel along each axis for the picture (anti-aliasing), 1 to 4.
    pub supersample: u32,
    /// The PNG.
    pub output: PathBuf,
    /// Optional float EXR of every buffer.
    pub raw: Option<PathBuf>,
}

/// Loads a mesh by extension.
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    if path.is_dir() {
        return Err(Error::input(path, "is a directory, not a mesh file"));
    }
    match extension(path).as_str() {
        "obj" => Mesh::load_obj(path),
        other => Err(Error::input(path, format!("unsupported mesh format '.{other}' (expected .obj)"))),
    }
}

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

/// Refuses an output that would overwrite an input, or has the wrong extension.
pub fn check_output(output: &Path, expected_ext: &str, inputs: &[&Path]) -> Result<()> {
    if extension(output) != expected_ext {
        return Err(Error::input(output, format!("the output must be a .{expected_ext} file")));
    }
    let out = std::fs::canonicalize(output).ok();
    for input in inputs {
        if out.is_some() && std::fs::canonicalize(input).ok() == out {
            return Err(Error::input(output, "refusing to overwrite an input file"));
        }
    }
    Ok(())
}

/// Runs a curvature job: the PNG is rendered at `supersample`² samples per pixel and
/// filtered down; the raw EXR holds the descriptor at the output size itself.
pub fn curvature(engine: &Engine, job: &CurvatureJob) -> Result<()> {
    let mut inputs: Vec<&Path> = job.model.iter().map(|p| p.as_path()).collect();
    if let crate::Importance::Map(p) = &job.analysis.importance {
        inputs.push(p);
    }
    check_output(&job.output, "png", &inputs)?;
    if let Some(raw) = &job.raw {
        check_output(raw, "exr", &inputs)?;
    }
    job.analysis.check()?;
    let k = job.supersample;
    if !(1..=4).contains(&k) {
        return Err(Error::Invalid(format!("--supersample {k} is out of range (1 to 4)")));
    }
    let (w, h) = job.size;
    engine.check_size(w, h)?;
    engine.check_size(w * k, h * k)?;
    let mesh = match &job.model {
        Some(path) => load_mesh(path)?,
        None => default_model()?,
    };
    let points = mesh.referenced_positions();
    let gpu_mesh = engine.upload_mesh(&mesh, job.normals)?;
    let analyse = |scale: u32| -> Result<(GBuffer, Descriptor)> {
        let camera = job.camera.frame(&points, w * scale, h * scale)?;
        let gpu_gb = engine.gbuffer(&gpu_mesh, &camera)?;
        let gb = gpu_gb.download(&engine.gpu)?;
        let desc = match job.device.resolve(engine) {
            AnalysisDevice::Cpu => cpu::descriptor(&gb, &job.analysis)?,
            _ => engine.descriptor(&gpu_gb, &job.analysis)?,
        };
        Ok((gb, desc))
    };
    let (gb, desc) = analyse(k)?;
    let picture = view::downsample(&curvature::render(&desc, &gb, &job.style, k), k);
    let mut files = vec![(job.output.as_path(), export::encode_png(&job.output, &picture)?)];
    if let Some(raw) = &job.raw {
        let (gb, desc) = if k == 1 { (gb, desc) } else { analyse(1)? };
        files.push((raw.as_path(), export::encode_raw(raw, &gb, &desc)?));
    }
    export::write_files(&files)
}
