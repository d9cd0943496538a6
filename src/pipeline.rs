//! Whole jobs, as the CLI runs them: load → gbuffer → analysis → view → export.

use crate::analysis::{cpu, AnalysisParams, Descriptor};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::scene::{CameraSpec, Mesh, NormalMode};
use crate::view::{curvature, CurvatureStyle};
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
    /// The GPU passes.
    #[default]
    Gpu,
    /// The CPU twin (faster on machines whose only adapter is a software one).
    Cpu,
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

/// Runs a curvature job; returns the descriptor and G-buffer it exported.
pub fn curvature(engine: &Engine, job: &CurvatureJob) -> Result<(GBuffer, Descriptor)> {
    let mut inputs: Vec<&Path> = job.model.iter().map(|p| p.as_path()).collect();
    if let crate::Importance::Map(p) = &job.analysis.importance {
        inputs.push(p);
    }
    check_output(&job.output, "png", &inputs)?;
    if let Some(raw) = &job.raw {
        check_output(raw, "exr", &inputs)?;
    }
    job.analysis.check()?;
    let (w, h) = job.size;
    engine.check_size(w, h)?;
    let mesh = match &job.model {
        Some(path) => load_mesh(path)?,
        None => default_model()?,
    };
    let camera = job.camera.frame(&mesh.referenced_positions(), w, h)?;
    let gpu_mesh = engine.upload_mesh(&mesh, job.normals)?;
    let gpu_gb = engine.gbuffer(&gpu_mesh, &camera)?;
    let gb = gpu_gb.download(&engine.gpu)?;
    let desc = match job.device {
        AnalysisDevice::Gpu => engine.descriptor(&gpu_gb, &job.analysis)?,
        AnalysisDevice::Cpu => cpu::descriptor(&gb, &job.analysis)?,
    };
    export::write_png(&job.output, &curvature::render(&desc, &gb, &job.style))?;
    if let Some(raw) = &job.raw {
        // One job, one outcome: without its raw file the picture goes too.
        export::write_raw(raw, &gb, &desc).inspect_err(|_| {
            let _ = std::fs::remove_file(&job.output);
        })?;
    }
    Ok((gb, desc))
}
