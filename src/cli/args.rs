//! Command-line arguments (clap). Parsing only: every verb calls the library.

use clap::{Args, Parser, Subcommand};
use glam::{Vec2, Vec3};
use lightwarp::analysis::{AnalysisParams, Importance};
use lightwarp::lines::{LineParams, LineStyle};
use lightwarp::pipeline::{AnalysisDevice, CurvatureJob, EnvSource, LineOverlay, RenderJob, ViewSpec};
use lightwarp::scene::normal_image::NormalImageSpec;
use lightwarp::scene::{CameraSpec, NormalMode, Subdivide, UpAxis};
use lightwarp::shading::Material;
use lightwarp::stylize::quantize::{Bilateral, QuantizeParams};
use lightwarp::view::{Background, CurvatureStyle, Tonemap};
use lightwarp::{BackendChoice, Error, Result};
use std::path::PathBuf;

/// Light warping for enhanced surface depiction: shape descriptors and curvature views.
#[derive(Parser, Debug)]
#[command(name = "lightwarp", version, about, long_about = None)]
pub struct Cli {
    /// Print the adapter and each step.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// wgpu backend: auto, vulkan, gl, metal, dx12 (default: WGPU_BACKEND, else auto).
    #[arg(long, global = true, default_value = "auto")]
    pub backend: String,
    /// The verb.
    #[command(subcommand)]
    pub command: Command,
}

/// Verbs.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render the multi-scale shape descriptor as a curvature illustration.
    ///
    /// Warm hues are concave, cold hues convex; silhouettes and creases are black.
    ///
    /// Examples:
    ///   lightwarp curvature                          (the built-in bunny)
    ///   lightwarp curvature bunny.obj -o bunny.png --raw bunny.exr
    ///   lightwarp curvature cow.obj --azimuth 60 --elevation 20 --scale 0.01
    ///   lightwarp curvature face.obj --focus 0.5,0.6 --focus-radius 0.2
    #[command(verbatim_doc_comment)]
    Curvature(Box<CurvatureArgs>),
    /// Shade the model under an environment whose light is warped by its curvature.
    ///
    /// Examples:
    ///   lightwarp render                                   (the bunny, studio light, plastic)
    ///   lightwarp render cow.obj --env courtyard.hdr --material glossy --alpha 0.5
    ///   lightwarp render bunny.obj --gamma 0.5 --material diffuse --compare
    ///   lightwarp render part.obj --material mirror --env sky --env-rotate 90
    #[command(verbatim_doc_comment)]
    Render(Box<RenderArgs>),
    /// Silhouettes and creases only, as vector polylines: PNG or SVG by extension.
    ///
    /// Examples:
    ///   lightwarp lines fandisk.obj -o fandisk.svg
    ///   lightwarp lines bunny.obj -o bunny.png --background white --line-width 2
    #[command(verbatim_doc_comment)]
    Lines(Box<LinesArgs>),
    /// Cartoon-quantize any picture (Winnemöller et al. 2006).
    ///
    /// Example:
    ///   lightwarp quantize render.png -o cartoon.png --levels 6
    #[command(verbatim_doc_comment)]
    Quantize(Box<QuantizeFileArgs>),
    /// Render many models in many styles on one device; goes on past failures.
    ///
    /// Examples:
    ///   lightwarp batch 'meshes/*.obj' --style cartoon --style glossy -o renders/
    ///   lightwarp batch --manifest models.txt --style ink --ext svg -o drawings/
    ///   lightwarp batch 'scans/*.obj' -o out/ --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT
    ///
    /// Exit code 1 if any job failed (the summary says which), 2 for usage errors.
    #[command(verbatim_doc_comment)]
    Batch(BatchArgs),
    /// N frames about the up axis: numbered PNGs and an animated PNG.
    ///
    /// Examples:
    ///   lightwarp turntable cow.obj --style glossy --frames 36 -o cow.png
    ///   (writes cow_0001.png ... cow_0036.png and the animation cow.png)
    #[command(verbatim_doc_comment)]
    Turntable(TurntableArgs),
    /// List the style presets, or show one as TOML.
    ///
    /// Examples:
    ///   lightwarp styles
    ///   lightwarp styles show cartoon > mine.toml
    ///   lightwarp render bunny.obj --style mine.toml --set warping.alpha=0.5
    #[command(verbatim_doc_comment)]
    Styles(StylesArgs),
    /// Print the adapter, its backend and the limits lightwarp uses.
    Info,
    /// Time every stage at 800x600 and 1920x1080 (GPU and CPU twin).
    Bench(BenchArgs),
}

/// Camera options shared by the rendering verbs.
#[derive(Args, Debug)]
pub struct CameraArgs {
    /// Orbit angle about the up axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub azimuth: f32,
    /// Angle above the horizon, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub elevation: f32,
    /// Distance, as a factor of the distance that fits the model.
    #[arg(long, default_value_t = 1.0)]
    pub distance: f32,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = 30.0)]
    pub fov: f32,
    /// Orthographic projection.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub ortho: bool,
    /// World units spanning the image height (implies --ortho).
    #[arg(long)]
    pub ortho_height: Option<f32>,
    /// The model's up axis: y or z.
    #[arg(long, default_value = "y")]
    pub up_axis: String,
    /// Explicit eye position X,Y,Z (with --target and --up).
    #[arg(long, allow_hyphen_values = true)]
    pub eye: Option<String>,
    /// Explicit target X,Y,Z.
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Explicit up vector X,Y,Z.
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
}

/// Model, camera, image and descriptor options shared by the rendering verbs.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// Mesh file (.obj, .ply, .off, .gltf, .glb); without it, the built-in Stanford bunny.
    pub model: Option<PathBuf>,
    /// A normal image (PNG, WebP, EXR) instead of a mesh: view-space normals as the camera
    /// sees them; the picture takes its size.
    #[arg(long, conflicts_with = "model")]
    pub normals: Option<PathBuf>,
    /// Surface mask for --normals, white = surface (default: its alpha, pixels without a
    /// normal, or a flat background around the corners).
    #[arg(long, requires = "normals")]
    pub mask: Option<PathBuf>,
    /// Base colour image for --normals (sRGB PNG/WebP or linear EXR).
    #[arg(long, requires = "normals")]
    pub albedo: Option<PathBuf>,
    /// Linear depth for --normals, EXR, in image heights (silhouettes from depth jumps).
    #[arg(long, requires = "normals")]
    pub depth: Option<PathBuf>,
    /// How --normals colours encode normals: auto, linear (n/2 + 1/2), srgb or signed.
    #[arg(long, default_value = "auto")]
    pub normal_encoding: String,
    /// Green channel of --normals: auto (from the normals' curl), up (OpenGL) or down (DirectX).
    #[arg(long, default_value = "auto")]
    pub green: String,
    /// Image size WxH (with --normals, the image's own size is used).
    #[arg(long, default_value = "800x600")]
    pub size: String,
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Face normals instead of smooth ones.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub flat: bool,
    /// Mesh edges sharper than this (degrees) keep split normals, so they show as creases.
    #[arg(long, default_value_t = 60.0)]
    pub crease_angle: f32,
    /// Loop subdivision levels, or auto (coarse meshes up to ~100k triangles).
    #[arg(long, default_value = "auto")]
    pub subdivide: String,
    /// Feature scale: the diffusion's blur radius as a fraction of the image height.
    #[arg(long, default_value_t = 0.005)]
    pub scale: f32,
    /// Diffusion iterations (overrides --scale).
    #[arg(long)]
    pub iterations: Option<u32>,
    /// Greyscale importance map: white keeps fine detail, black gets the full --scale.
    #[arg(long)]
    pub importance: Option<PathBuf>,
    /// Keep fine detail around X,Y (fractions of width and height, 0,0 top left).
    #[arg(long)]
    pub focus: Option<String>,
    /// Radius of the focus, as a fraction of the image height.
    #[arg(long, default_value_t = 0.25)]
    pub focus_radius: f32,
    /// Where the analysis and quantization run: auto (the CPU twin on software adapters), gpu or cpu.
    #[arg(long, default_value = "auto")]
    pub analysis: String,
    /// Anti-aliasing: samples per pixel along each axis (1 to 4).
    #[arg(long, default_value_t = 2)]
    pub supersample: u32,
    /// transparent, white, black or #rrggbb.
    #[arg(long, default_value = "transparent")]
    pub background: String,
    /// Stroke silhouette and crease lines over the picture.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub lines: bool,
    /// Silhouette line width in pixels (creases are 0.7 of it).
    #[arg(long, default_value_t = 1.6)]
    pub line_width: f32,
    /// Line colour: #rrggbb, white or black.
    #[arg(long, default_value = "black")]
    pub line_color: String,
    /// Line opacity, 0 to 1.
    #[arg(long, default_value_t = 1.0)]
    pub line_opacity: f32,
    /// Taper line width with depth, 0 to 1 (the farthest lines get 1 − taper of the width).
    #[arg(long, default_value_t = 0.0)]
    pub line_taper: f32,
    /// Normals turning by more than this (degrees) between pixels draw a crease line.
    #[arg(long, default_value_t = 40.0)]
    pub line_crease_angle: f32,
    /// Also write the lines as SVG paths to this file.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// A style preset (built-in name, user preset, or .toml path); see `lightwarp styles`.
    /// Options typed on the command line override it.
    #[arg(long)]
    pub style: Option<String>,
    /// Override one preset key, e.g. --set warping.alpha=0.5 (repeatable).
    #[arg(long)]
    pub set: Vec<String>,
}

/// `lightwarp curvature`.
#[derive(Args, Debug)]
pub struct CurvatureArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output PNG.
    #[arg(short, long, default_value = "curvature.png")]
    pub output: PathBuf,
    /// Also write every buffer as float32 OpenEXR channels.
    #[arg(long)]
    pub raw: Option<PathBuf>,
    /// |H| (per image height) at about three quarters of the colour scale.
    #[arg(long, default_value_t = 8.0)]
    pub range: f32,
    /// No black silhouettes and creases.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub no_lines: bool,
}

/// `lightwarp render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output PNG.
    #[arg(short, long, default_value = "render.png")]
    pub output: PathBuf,
    /// Environment: studio, sky, or an equirectangular .hdr / .exr file.
    #[arg(long, default_value = "studio")]
    pub env: String,
    /// Turn the environment about the up axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub env_rotate: f32,
    /// Exposure in stops.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Pre-sampled environment lights (median cut).
    #[arg(long, default_value_t = 54)]
    pub lights: usize,
    /// Warp magnitude α (0 turns warping off; curvatures are per image height).
    #[arg(long, default_value_t = 0.2)]
    pub alpha: f32,
    /// Eq. 3 contrast γ in [-1, 1] (needs α > 0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub gamma: f32,
    /// diffuse, plastic, glossy, metal, brushed, mirror or glass.
    #[arg(long, default_value = "plastic")]
    pub material: String,
    /// Base colour #rrggbb (sRGB); default: the mesh's own, else light grey.
    #[arg(long)]
    pub color: Option<String>,
    /// Unwarped | warped side by side (Figure 9).
    #[arg(long)]
    pub compare: bool,
    /// filmic or clamp.
    #[arg(long, default_value = "filmic")]
    pub tonemap: String,
    #[command(flatten)]
    pub quantize: QuantizeArgs,
}

/// Winnemöller quantization options.
#[derive(Args, Debug)]
pub struct QuantizeArgs {
    /// Cartoon look: soft luminance quantization, bilateral abstraction, DoG edges.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub quantize: bool,
    /// Luminance bins.
    #[arg(long, default_value_t = 8)]
    pub levels: u32,
    /// Sharpness of the steps: flat regions,edges (3 is soft, 14 hard).
    #[arg(long, default_value = "3,14")]
    pub sharpness: String,
    /// Bilateral abstraction iterations (0: none).
    #[arg(long, default_value_t = 3)]
    pub bilateral: u32,
    /// No difference-of-Gaussians edges.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set, default_value_t = false)]
    pub no_dog: bool,
}

impl QuantizeArgs {
    /// The parameters, or `None` when quantization is off (unless `force`).
    pub fn params(&self, force: bool) -> Result<Option<QuantizeParams>> {
        if !(self.quantize || force) {
            return Ok(None);
        }
        let [lo, hi] = parse_floats::<2>("sharpness", &self.sharpness)?;
        let d = QuantizeParams::default();
        let bilateral = (self.bilateral > 0).then(|| Bilateral {
            iterations: self.bilateral,
            edge_iterations: 1.min(self.bilateral),
            ..d.bilateral.expect("default has one")
        });
        let q = QuantizeParams {
            levels: self.levels,
            sharpness: (lo, hi),
            bilateral,
            dog: if self.no_dog { None } else { d.dog },
            ..d
        };
        q.check()?;
        Ok(Some(q))
    }
}

/// `lightwarp quantize`.
#[derive(Args, Debug)]
pub struct QuantizeFileArgs {
    /// Any picture (PNG).
    pub input: PathBuf,
    /// Output PNG.
    #[arg(short, long, default_value = "cartoon.png")]
    pub output: PathBuf,
    #[command(flatten)]
    pub quantize: QuantizeArgs,
}

/// `lightwarp batch`.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// Mesh files, normal images (.png, .webp, .exr) or glob patterns (quote them to let
    /// lightwarp expand them).
    pub inputs: Vec<String>,
    /// A file listing models, one per line (# comments).
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Style presets to cross with the inputs (repeatable; default glossy).
    #[arg(long)]
    pub style: Vec<String>,
    /// Key overrides for every job, as with render (repeatable).
    #[arg(long)]
    pub set: Vec<String>,
    /// Output folder; files are named MODEL-STYLE.EXT.
    #[arg(short = 'o', long = "outdir", default_value = "batch")]
    pub outdir: PathBuf,
    /// Output format: png or svg.
    #[arg(long, default_value = "png")]
    pub ext: String,
    /// Picture size (normal images keep their own).
    #[arg(long, default_value = "800x600")]
    pub size: String,
    /// How normal images encode normals: auto, linear, srgb or signed.
    #[arg(long, default_value = "auto")]
    pub normal_encoding: String,
    /// Green channel of normal images: auto, up (OpenGL) or down (DirectX).
    #[arg(long, default_value = "auto")]
    pub green: String,
    /// Render only the K-th of N slices of the job list (K/N, 1-based).
    #[arg(long)]
    pub shard: Option<String>,
    /// Jobs in flight at once on the device.
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// No per-job progress lines.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `lightwarp turntable`.
#[derive(Args, Debug)]
pub struct TurntableArgs {
    /// Mesh file (.obj, .ply, .off, .gltf, .glb); without it, the built-in bunny.
    pub model: Option<PathBuf>,
    /// The animated PNG; frames go beside it as NAME_0001.png, …
    #[arg(short, long, default_value = "turntable.png")]
    pub output: PathBuf,
    /// Number of frames over one turn.
    #[arg(long, default_value_t = 36)]
    pub frames: u32,
    /// Frames per second of the animation.
    #[arg(long, default_value_t = 12)]
    pub fps: u16,
    /// Style preset.
    #[arg(long, default_value = "glossy")]
    pub style: String,
    /// Key overrides, as with render (repeatable).
    #[arg(long)]
    pub set: Vec<String>,
    /// Picture size.
    #[arg(long, default_value = "480x360")]
    pub size: String,
    /// Starting azimuth, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub azimuth: f32,
    /// No per-frame progress lines.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `lightwarp styles`.
#[derive(Args, Debug)]
pub struct StylesArgs {
    /// `show NAME` prints one preset as TOML.
    pub action: Option<String>,
    /// The preset to show.
    pub name: Option<String>,
}

/// `lightwarp lines`.
#[derive(Args, Debug)]
pub struct LinesArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output PNG or SVG.
    #[arg(short, long, default_value = "lines.svg")]
    pub output: PathBuf,
}

/// `lightwarp bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Sizes to time, comma separated.
    #[arg(long, default_value = "800x600,1920x1080")]
    pub sizes: String,
    /// Diffusion iterations.
    #[arg(long, default_value_t = 20)]
    pub iterations: u32,
    /// Timed runs per size.
    #[arg(long, default_value_t = 7)]
    pub runs: usize,
    /// Instead of the stages, time whole frames of this style preset (built-in bunny).
    #[arg(long)]
    pub style: Option<String>,
}

/// Parses "auto" or a level count (0 to 4).
pub fn parse_subdivide(s: &str) -> Result<Subdivide> {
    match s {
        "auto" => Ok(Subdivide::Auto),
        n => match n.parse::<u32>() {
            Ok(k) if k <= 4 => Ok(Subdivide::Levels(k)),
            _ => Err(Error::Invalid(format!("--subdivide '{s}': expected auto or 0 to 4 levels"))),
        },
    }
}

/// Parses "WxH".
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let bad = || Error::Invalid(format!("--size '{s}': expected WIDTHxHEIGHT, e.g. 800x600"));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?))
}

fn parse_floats<const N: usize>(name: &str, s: &str) -> Result<[f32; N]> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::Invalid(format!("--{name} '{s}': expected {N} comma-separated numbers")))?;
    v.try_into().map_err(|_| Error::Invalid(format!("--{name} '{s}': expected {N} comma-separated numbers")))
}

impl CameraArgs {
    /// The camera the options describe.
    pub fn spec(&self) -> Result<CameraSpec> {
        let up_axis = match self.up_axis.to_ascii_lowercase().as_str() {
            "y" => UpAxis::Y,
            "z" => UpAxis::Z,
            other => return Err(Error::Invalid(format!("--up-axis '{other}': expected y or z"))),
        };
        let look_at = match (&self.eye, &self.target, &self.up) {
            (None, None, None) => None,
            (Some(e), t, u) => Some((
                Vec3::from(parse_floats::<3>("eye", e)?),
                t.as_deref()
                    .map(|t| parse_floats::<3>("target", t))
                    .transpose()?
                    .map(Vec3::from)
                    .unwrap_or(Vec3::ZERO),
                u.as_deref()
                    .map(|u| parse_floats::<3>("up", u))
                    .transpose()?
                    .map(Vec3::from)
                    .unwrap_or(Vec3::Y),
            )),
            _ => return Err(Error::Invalid("--target and --up need --eye".into())),
        };
        Ok(CameraSpec {
            azimuth: self.azimuth,
            elevation: self.elevation,
            distance: self.distance,
            fov_y: self.fov,
            ortho: (self.ortho || self.ortho_height.is_some()).then_some(self.ortho_height),
            up_axis,
            look_at,
        })
    }
}

impl ViewArgs {
    /// The view the options describe.
    pub fn spec(&self) -> Result<ViewSpec> {
        let importance = match (&self.importance, &self.focus) {
            (Some(_), Some(_)) => {
                return Err(Error::Invalid("--importance and --focus exclude each other".into()))
            }
            (Some(p), None) => Importance::Map(p.clone()),
            (None, Some(f)) => Importance::Focus {
                center: Vec2::from(parse_floats::<2>("focus", f)?),
                radius: self.focus_radius,
            },
            (None, None) => Importance::Uniform,
        };
        if !(self.crease_angle >= 0.0 && self.crease_angle <= 180.0) {
            return Err(Error::Invalid(format!(
                "--crease-angle {} is out of range (0 to 180)",
                self.crease_angle
            )));
        }
        let image = self.normals.as_ref().map(|normals| -> Result<NormalImageSpec> {
            Ok(NormalImageSpec {
                normals: normals.clone(),
                mask: self.mask.clone(),
                albedo: self.albedo.clone(),
                depth: self.depth.clone(),
                encoding: self.normal_encoding.parse()?,
                green: self.green.parse()?,
            })
        });
        Ok(ViewSpec {
            model: self.model.clone(),
            image: image.transpose()?,
            normals: if self.flat {
                NormalMode::Flat
            } else {
                NormalMode::Auto { crease_angle: self.crease_angle }
            },
            subdivide: parse_subdivide(&self.subdivide)?,
            camera: self.camera.spec()?,
            size: parse_size(&self.size)?,
            analysis: AnalysisParams {
                scale: self.scale,
                iterations: self.iterations,
                importance,
                ..Default::default()
            },
            device: self.analysis.parse::<AnalysisDevice>()?,
            supersample: self.supersample,
            background: self.background.parse::<Background>()?,
            lines: self.line_overlay()?,
        })
    }

    fn line_overlay(&self) -> Result<LineOverlay> {
        let color = match self.line_color.parse::<Background>() {
            Ok(Background::Color(c)) => c,
            _ => {
                return Err(Error::Invalid(format!(
                    "--line-color '{}': expected #rrggbb, white or black",
                    self.line_color
                )))
            }
        };
        if !(0.0..=180.0).contains(&self.line_crease_angle) {
            return Err(Error::Invalid(format!(
                "--line-crease-angle {} is out of range (0 to 180)",
                self.line_crease_angle
            )));
        }
        Ok(LineOverlay {
            draw: self.lines,
            params: LineParams { crease_angle: self.line_crease_angle, ..Default::default() },
            style: LineStyle {
                width: self.line_width,
                color,
                opacity: self.line_opacity,
                ..Default::default()
            },
            svg: self.svg.clone(),
        })
    }
}

impl CurvatureArgs {
    /// The job the options describe.
    pub fn job(&self) -> Result<CurvatureJob> {
        if !(self.range > 0.0 && self.range.is_finite()) {
            return Err(Error::Invalid(format!("--range {} must be positive", self.range)));
        }
        let view = self.view.spec()?;
        Ok(CurvatureJob {
            style: CurvatureStyle { range: self.range, background: view.background, lines: !self.no_lines },
            view,
            output: self.output.clone(),
            raw: self.raw.clone(),
        })
    }
}

/// Parses an sRGB "#rrggbb" colour into linear RGB.
pub fn parse_color(s: &str) -> Result<Vec3> {
    match s.parse::<Background>() {
        Ok(Background::Color(c)) => Ok(Vec3::from(c.map(lightwarp::view::curvature::from_srgb8))),
        _ => Err(Error::Invalid(format!("--color '{s}': expected #rrggbb, white or black"))),
    }
}

impl RenderArgs {
    /// The job the options describe.
    pub fn job(&self) -> Result<RenderJob> {
        Ok(RenderJob {
            view: self.view.spec()?,
            env: self.env.parse::<EnvSource>()?,
            env_rotate: self.env_rotate,
            exposure: self.exposure,
            lights: self.lights,
            alpha: self.alpha,
            gamma: self.gamma,
            material: Material::named(&self.material)?,
            color: self.color.as_deref().map(parse_color).transpose()?,
            compare: self.compare,
            tonemap: self.tonemap.parse::<Tonemap>()?,
            quantize: self.quantize.params(false)?,
            output: self.output.clone(),
        })
    }
}

/// Parses the backend name.
pub fn backend(s: &str) -> Result<BackendChoice> {
    s.parse()
}
