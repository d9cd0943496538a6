//! Command-line arguments (clap). Inputs, outputs and verb options are declared here; every
//! setting's flag comes from its one declaration in `lightwarp::settings` ([`settings_flags`]).
//! Parsing only: every verb calls the library.

use clap::{Arg, ArgAction, ArgMatches, Args, Parser, Subcommand};
use lightwarp::settings::{self, Declared, Settings, Verb};
use lightwarp::{Input, Result};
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
    /// Every setting's flag applies to every job, after the job's style.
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
    /// A window on the pipeline: drag to orbit (left), pan (right), wheel to zoom; every
    /// setting in the panel; drop a mesh, normal image or environment onto it.
    ///
    /// Examples:
    ///   lightwarp view bunny.obj --style glossy
    ///   lightwarp view --normals face.png --style curvature
    ///   lightwarp view fandisk.obj --size 640x480 --no-ui --screenshot shot.png --frames 2
    #[command(verbatim_doc_comment)]
    View(Box<ViewerArgs>),
    /// Print the adapter, its backend and the limits lightwarp uses.
    Info,
    /// Time every stage at 800x600 and 1920x1080 (GPU and CPU twin).
    Bench(BenchArgs),
}

/// The subcommands that take settings flags, and the verbs whose sections they take (a
/// `render` with a curvature or lines style runs that verb, so it takes their flags too).
pub const SETTINGS_VERBS: [(&str, &[Verb]); 7] = [
    ("render", &[Verb::Render, Verb::Curvature]),
    ("curvature", &[Verb::Curvature]),
    ("lines", &[Verb::Lines]),
    ("quantize", &[Verb::Quantize]),
    ("batch", &[Verb::Render, Verb::Curvature]),
    ("turntable", &[Verb::Render, Verb::Curvature]),
    ("view", &[Verb::Render, Verb::Curvature, Verb::Lines]),
];

/// The flags of every setting `verbs` use, from their declarations: values are read as
/// text and checked by the settings model, so errors name the flag and the range. A bool
/// flag stands alone or takes `=true|false` (so it never swallows the model's path).
pub fn settings_flags(verbs: &[Verb]) -> Vec<Arg> {
    let defaults = Settings::default();
    settings::OPTIONS
        .iter()
        .filter(|o| verbs.iter().any(|v| v.uses(o)))
        .map(|o| {
            let help = match (o.get)(&defaults) {
                Some(v) => {
                    format!("{} [default: {}]", o.doc, v.as_str().map_or(v.to_string(), str::to_string))
                }
                None => o.doc.to_string(),
            };
            let arg = Arg::new(o.flag).long(o.flag).help(help).action(ArgAction::Set);
            if o.is_bool {
                arg.num_args(0..=1).require_equals(true).default_missing_value("true").value_name("BOOL")
            } else {
                // Values may start with '-': negative angles, "-1,0,2" eyes.
                arg.value_name(o.expects).allow_hyphen_values(true)
            }
        })
        .collect()
}

/// The settings flags typed on the command line, in declaration order.
pub fn typed_flags(m: &ArgMatches) -> Vec<(&'static Declared, String)> {
    settings::OPTIONS
        .iter()
        .filter_map(|o| m.try_get_one::<String>(o.flag).ok().flatten().map(|v| (o, v.clone())))
        .collect()
}

/// Settings from the defaults (`base`), a preset, `--set` overrides and typed flags, in that
/// order (the last one wins). Keys of the preset or `--set` that `verb` does not use are
/// named once.
pub fn settings_for(
    verb: Verb,
    base: Settings,
    preset: Option<&lightwarp::style::Preset>,
    sets: &[String],
    flags: &[(&'static Declared, String)],
) -> Result<Settings> {
    let mut s = base;
    if let Some(p) = preset {
        let skipped = p.apply(&mut s, verb)?;
        if !skipped.is_empty() {
            log::warn!(
                "style '{}' is for `{}`: {} do not apply to `{}` (ignored)",
                p.name,
                p.verb.name(),
                skipped.join(", "),
                verb.name()
            );
        }
    }
    s.apply_sets(sets)?;
    let unused: Vec<&str> = sets
        .iter()
        .filter_map(|set| set.split_once('=').map(|(k, _)| k.trim()))
        .filter(|k| settings::option(k).is_some_and(|o| !verb.uses(o)))
        .collect();
    if !unused.is_empty() {
        log::warn!("--set {} do not apply to `{}` (ignored)", unused.join(", "), verb.name());
    }
    for (o, text) in flags {
        s.set_flag(o, text)?;
    }
    Ok(s)
}

/// What the rendering verbs take besides settings: the input and its companions.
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
    /// Greyscale importance map: white keeps fine detail, black gets the full --scale.
    #[arg(long)]
    pub importance: Option<PathBuf>,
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

impl ViewArgs {
    /// The input the arguments name.
    pub fn input(&self) -> Input {
        match (&self.model, &self.normals) {
            (_, Some(normals)) => Input::NormalImage {
                normals: normals.clone(),
                mask: self.mask.clone(),
                albedo: self.albedo.clone(),
                depth: self.depth.clone(),
            },
            (Some(m), None) => Input::Mesh(m.clone()),
            (None, None) => Input::BuiltIn,
        }
    }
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
}

/// `lightwarp render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output PNG, SVG or EXR [default: render.png; with a curvature style curvature.png,
    /// with a lines style lines.svg].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// With a curvature style: also write every buffer as float32 OpenEXR channels.
    #[arg(long)]
    pub raw: Option<PathBuf>,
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

/// `lightwarp view`.
#[derive(Args, Debug)]
pub struct ViewerArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Write the window's picture to this PNG after --frames full frames, then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Full frames to render before --screenshot.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub frames: u32,
    /// No settings panel: the picture fills the window (--size is its size).
    #[arg(long)]
    pub no_ui: bool,
}

/// `lightwarp quantize`.
#[derive(Args, Debug)]
pub struct QuantizeFileArgs {
    /// Any picture (PNG).
    pub input: PathBuf,
    /// Output PNG.
    #[arg(short, long, default_value = "cartoon.png")]
    pub output: PathBuf,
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

/// Parses "WxH" (bench sizes).
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    use lightwarp::settings::Value;
    let size = lightwarp::settings::Size::parse(s)
        .map_err(|tail| lightwarp::Error::Invalid(format!("--sizes '{s}'{tail}")))?;
    Ok((size.0, size.1))
}
