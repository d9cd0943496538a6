//! **settings**: every option of the pipeline, declared once.
//!
//! Each option is one line of the `settings!` table below: its section and key (the
//! preset's `[section] key`), its type, its default, its range, its command-line flag and
//! its one-line doc. From that line come the field of [`Settings`], the flag of every verb
//! that takes the section (`cli`), preset and `--set` parsing and checking ([`crate::style`]),
//! `styles show` and the key table of styles/README.md (checked by a test). Values are typed
//! ([`Value`]); a range check is part of the declaration.
//!
//! Presets, `--set` and flags all land here, in that order (the last one wins), with no
//! argument strings in between; [`Settings`] then makes the library's jobs
//! ([`Settings::view`], [`Settings::render_job`], [`Settings::curvature_job`]).

mod values;

pub use values::{MapChoice, MaterialName, Rgb8, Sharpness, Size, Value};

use crate::analysis::{AnalysisParams, Importance};
use crate::lines::{FeatureParams, LineKinds, LineParams, LineStyle};
use crate::occlusion::{Distance, Occlusion, OcclusionParams};
use crate::pipeline::{AnalysisDevice, CurvatureJob, EnvSource, Input, LineOverlay, RenderJob, ViewSpec};
use crate::scene::normal_image::{GreenAxis, NormalEncoding};
use crate::scene::{CameraSpec, NormalMode, Subdivide, UpAxis};
use crate::shading::Material;
use crate::stylize::quantize::{Bilateral, QuantizeParams};
use crate::trace::TraceParams;
use crate::view::{Background, CurvatureStyle, Hatch, Quantity, Tonemap};
use crate::{Error, Result};
use glam::{Vec2, Vec3};
use std::path::PathBuf;

/// One declared option.
pub struct Declared {
    /// The section: the preset's `[table]`.
    pub section: &'static str,
    /// The key within the section.
    pub key: &'static str,
    /// The command-line flag, without the dashes.
    pub flag: &'static str,
    /// One line on what it does.
    pub doc: &'static str,
    /// What a value must look like (for messages and the key table).
    pub expects: &'static str,
    /// The valid range of a number, inclusive.
    pub range: Option<(f64, f64)>,
    /// A flag that may stand alone (`--flat` means `--flat=true`).
    pub is_bool: bool,
    /// Sets the option from a value; the error is the tail of a message that starts with
    /// the name and the value as the user wrote them (" is out of range (0 to 4)").
    pub set: fn(&mut Settings, &toml::Value) -> std::result::Result<(), String>,
    /// The option's value as TOML.
    pub get: fn(&Settings) -> Option<toml::Value>,
}

impl Declared {
    /// `section.key`.
    pub fn name(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }
}

/// How far a bound may move when a value is rounded to f32.
fn f32_slack(bound: f64) -> f64 {
    bound.abs() * f32::EPSILON as f64
}

/// Checks a number against an option's range; the error is a message tail.
fn in_range<T: Value>(x: &T, range: Option<(f64, f64)>) -> std::result::Result<(), String> {
    match (x.number(), range) {
        // Bounds as f32 settings hold them: 0.1 is stored as 0.100000001, still in 0 to 0.1.
        (Some(v), Some((lo, hi))) if !(v >= lo - f32_slack(lo) && v <= hi + f32_slack(hi)) => {
            Err(format!(" is out of range ({lo} to {hi})"))
        }
        _ => Ok(()),
    }
}

macro_rules! settings {
    ($(
        $(#[doc = $sdoc:literal])*
        $section:ident : $Section:ident {
            $( $field:ident : $ty:ty = $default:expr $(, $lo:literal ..= $hi:literal)? ; $flag:literal, $doc:literal; )*
        }
    )*) => {
        $(
            $(#[doc = $sdoc])*
            #[derive(Clone, Debug, PartialEq)]
            pub struct $Section {
                $( #[doc = $doc] pub $field: $ty, )*
            }

            impl Default for $Section {
                fn default() -> Self {
                    $Section { $( $field: $default, )* }
                }
            }
        )*

        /// Every setting of the pipeline, by section.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Settings {
            $( $(#[doc = $sdoc])* pub $section: $Section, )*
        }

        /// Every option, in declaration order.
        pub static OPTIONS: &[Declared] = &[ $( $( Declared {
            section: stringify!($section),
            key: stringify!($field),
            flag: $flag,
            doc: $doc,
            expects: <$ty as Value>::EXPECTS,
            range: settings!(@range $($lo, $hi)?),
            is_bool: <$ty as Value>::IS_BOOL,
            set: |s: &mut Settings, v: &toml::Value| {
                let x = <$ty as Value>::from_toml(v)?;
                in_range(&x, settings!(@range $($lo, $hi)?))?;
                s.$section.$field = x;
                Ok(())
            },
            get: |s: &Settings| s.$section.$field.to_toml(),
        }, )* )* ];
    };
    (@range) => { None };
    (@range $lo:literal, $hi:literal) => { Some(($lo as f64, $hi as f64)) };
}

settings! {
    /// The picture.
    image: ImageSettings {
        size: Size = Size(800, 600); "size", "Image size WxH (normal images keep their own)";
        supersample: u32 = 2, 1 ..= 4; "supersample", "Anti-aliasing: samples per pixel along each axis";
        background: Background = Background::Transparent; "background", "What lies behind the object";
        tile: Option<u32> = None, 16 ..= 16384; "tile", "Cut the frame into tiles of at most this many output pixels a side (default: only a frame too large for one pass, in tiles as large as the adapter holds)";
    }
    /// The camera. The default is a three-quarter view from the front right and slightly
    /// above, as thumbnails are taken (Blender's default camera sits there too).
    camera: CameraSettings {
        azimuth: f32 = 30.0, -1e6 ..= 1e6; "azimuth", "Orbit angle about the up axis, degrees (0 looks at the model's front, +z; positive turns the eye to +x)";
        elevation: f32 = 20.0, -90 ..= 90; "elevation", "Angle above the horizon, degrees";
        distance: f32 = 1.0, 0.001 ..= 1e6; "distance", "Distance, as a factor of the distance that fits the model";
        fov: f32 = 30.0, 0.5 ..= 170; "fov", "Vertical field of view, degrees";
        ortho: bool = false; "ortho", "Orthographic projection";
        ortho_height: Option<f32> = None, 1e-30 ..= 1e30; "ortho-height", "World units spanning the image height (implies --ortho)";
        up_axis: UpAxis = UpAxis::Y; "up-axis", "The model's up axis: y or z";
        eye: Option<Vec3> = None; "eye", "Explicit eye position X,Y,Z (with --target and --up)";
        target: Option<Vec3> = None; "target", "Explicit target X,Y,Z (needs --eye)";
        up: Option<Vec3> = None; "up", "Explicit up vector X,Y,Z (needs --eye)";
        pan: Vec2 = Vec2::ZERO; "pan", "Move the model across the picture by X,Y image heights (x right, y up)";
    }
    /// The mesh: normals and subdivision.
    scene: SceneSettings {
        subdivide: Subdivide = Subdivide::Auto; "subdivide", "Loop subdivision levels (0 to 4), or auto (coarse meshes up to ~100k triangles)";
        crease_angle: f32 = 60.0, 0 ..= 180; "crease-angle", "Mesh edges sharper than this (degrees) stay creases";
        flat: bool = false; "flat", "Face normals instead of smooth ones (no subdivision)";
    }
    /// How normal images are read.
    normal_image: NormalImageSettings {
        encoding: NormalEncoding = NormalEncoding::Auto; "normal-encoding", "How normal images encode normals: auto, linear (n/2 + 1/2), srgb or signed";
        green: GreenAxis = GreenAxis::Auto; "green", "Green channel of normal images: auto (from the normals' curl), up (OpenGL) or down (DirectX)";
    }
    /// The shape descriptor.
    analysis: AnalysisSettings {
        scale: f32 = 0.005, 0 ..= 0.1; "scale", "Feature scale: the diffusion's blur radius as a fraction of the image height";
        iterations: Option<u32> = None, 0 ..= 10000; "iterations", "Diffusion iterations (overrides --scale)";
        diffusion: crate::analysis::DiffusionMode = crate::analysis::DiffusionMode::Auto; "diffusion", "auto (beyond 64 steps, a pyramid: the same blur at a cost per pixel that does not grow with --scale or the size) or exact (every step at full resolution, the paper's; slow at print sizes)";
        device: AnalysisDevice = AnalysisDevice::Auto; "analysis", "Where the analysis and quantization run: auto (the CPU twin on software adapters), gpu or cpu";
        focus: Option<Vec2> = None; "focus", "Keep fine detail around X,Y (fractions of width and height, 0,0 top left)";
        focus_radius: f32 = 0.25, 1e-6 ..= 1e6; "focus-radius", "Radius of the focus, as a fraction of the image height";
    }
    /// Light warping (Section 5).
    warping: WarpingSettings {
        alpha: f32 = 0.2, 0 ..= 100; "alpha", "Warp magnitude α (0 turns warping off; curvatures are per image height)";
    }
    /// Environment lighting and materials (Eq. 2).
    shading: ShadingSettings {
        env: EnvSource = EnvSource::Studio; "env", "Environment: studio, sky, uniform (white, radiance 1: occlusion alone), or an equirectangular .hdr / .exr file";
        env_rotate: f32 = 0.0, -1e6 ..= 1e6; "env-rotate", "Turn the environment about the up axis, degrees";
        exposure: f32 = 0.0, -30 ..= 30; "exposure", "Exposure in stops";
        lights: usize = 54, 1 ..= 4096; "lights", "Pre-sampled environment lights (median cut)";
        material: MaterialName = MaterialName::default(); "material", "diffuse, plastic, glossy, metal, brushed, mirror or glass";
        color: Option<Rgb8> = None; "color", "Base colour #rrggbb (sRGB); default: the mesh's own, else light grey";
        tonemap: Tonemap = Tonemap::Filmic; "tonemap", "filmic or clamp";
        compare: bool = false; "compare", "Unwarped | warped side by side (Figure 9)";
    }
    /// Ambient occlusion by rays against the mesh (Section 6.1's off-line renderer).
    occlusion: OcclusionSettings {
        mode: Occlusion = Occlusion::Off; "ao", "Ambient occlusion on the diffuse term: off, plain, or warped (the rays whose light the warp of Eq. 2 sends below the horizon are dark; Figure 9)";
        samples: u32 = 32, 1 ..= 4096; "ao-samples", "Occlusion rays per output pixel, spread over its supersamples (at least one each)";
        distance: Distance = Distance::Unbounded, 1e-6 ..= 1e6; "ao-distance", "How far occluders count, as a fraction of the model's bounding radius, or unbounded";
        seed: u32 = 0; "seed", "Seed of the rays' sample sequences (a seed gives the same picture every time)";
    }
    /// Path tracing (Section 6.1's off-line renderer).
    trace: TraceSettings {
        enabled: bool = false; "trace", "Path trace: the lights with shadows along their warped directions (Eq. 2), one indirect bounce by Eq. 1 (warped at the first bounce only), mirror and glass paths through the mesh";
        samples: u32 = 64, 1 ..= 65536; "spp", "Paths per output pixel with --trace, spread over its supersamples (at least one each)";
        no_shadows: bool = false; "no-shadows", "Trace without shadow rays (meant with --no-indirect: then the real-time image, by sampling)";
        no_indirect: bool = false; "no-indirect", "Trace without the indirect bounce";
    }
    /// Contrast (Eq. 3) and cartoon quantization (Winnemöller et al. 2006).
    stylize: StylizeSettings {
        gamma: f32 = 0.0, -1 ..= 1; "gamma", "Eq. 3 contrast γ in [-1, 1] (needs α > 0)";
        quantize: bool = false; "quantize", "Cartoon look: soft luminance quantization, bilateral abstraction, DoG edges";
        levels: u32 = 8, 2 ..= 64; "levels", "Luminance bins";
        sharpness: Sharpness = Sharpness(3.0, 14.0); "sharpness", "Sharpness of the steps: flat regions,edges (3 is soft, 14 hard)";
        bilateral: u32 = 3, 0 ..= 16; "bilateral", "Bilateral abstraction iterations (0: none)";
        no_dog: bool = false; "no-dog", "No difference-of-Gaussians edges";
    }
    /// Silhouette and crease lines.
    lines: LinesSettings {
        enabled: LineKinds = LineKinds::NONE; "lines", "Stroke lines over the picture: --lines (silhouettes and creases) or --lines=KINDS from silhouettes,creases,ridges,valleys,suggestive";
        ridge_threshold: f32 = 6.0, 0 ..= 1e6; "line-ridge-threshold", "|κ| (per image height) a ridge must exceed";
        valley_threshold: f32 = 6.0, 0 ..= 1e6; "line-valley-threshold", "|κ| (per image height) a valley must exceed";
        suggestive_threshold: f32 = 60.0, 0 ..= 1e9; "line-suggestive-threshold", "How sharply n·v must curve across a suggestive contour (per image height²)";
        width: f32 = 1.6, 0.01 ..= 100; "line-width", "Silhouette line width in pixels (creases are 0.7 of it)";
        color: Rgb8 = Rgb8([0, 0, 0]); "line-color", "Line colour: #rrggbb, white or black";
        opacity: f32 = 1.0, 0 ..= 1; "line-opacity", "Line opacity, 0 to 1";
        taper: f32 = 0.0, 0 ..= 1; "line-taper", "Taper line width with depth, 0 to 1 (the farthest lines get 1 - taper of the width)";
        strength_width: f32 = 0.0, 0 ..= 1; "line-strength-width", "How far ridge, valley and suggestive-contour widths follow their strength (|κ| over its threshold), 0 to 1: at 1 a line is drawn 1 - threshold/|κ| as wide";
        strength_opacity: f32 = 0.0, 0 ..= 1; "line-strength-opacity", "How far their opacity follows it, 0 to 1, the same way: weak lines fade out";
        crease_angle: f32 = 40.0, 0 ..= 180; "line-crease-angle", "Normals turning by more than this (degrees) between pixels draw a crease line";
    }
    /// The curvature illustration.
    curvature: CurvatureSettings {
        quantity: Quantity = Quantity::Mean; "quantity", "What the colours show: mean, gaussian, max, min, shape-index, curvedness, directions, or none (paper white)";
        map: MapChoice = MapChoice::Auto; "map", "Colour map: auto (by quantity), warm-cold, blue-orange, purple-green (diverging), ember, grey (sequential), hue, hue-dark (cyclic)";
        range: f32 = 8.0, 1e-6 ..= 1e6; "range", "Curvature (per image height) at about three quarters of the colour scale (K: its square; S: not used)";
        legend: bool = false; "legend", "Draw a colour bar with ticks and units";
        hatch: Hatch = Hatch::None; "hatch", "Hatching along principal directions: none, u (across the largest curvature), v (the other) or both";
        hatch_spacing: f32 = 6.0, 2 ..= 200; "hatch-spacing", "Distance between hatching strokes, output pixels";
        no_lines: bool = false; "no-lines", "No black silhouettes and creases";
        lic: bool = false; "lic", "Streaks along the principal direction u over the colours (line integral convolution; with --quantity directions, a flow picture)";
    }
}

/// The pipeline's verbs that settings drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verb {
    /// Warped lighting.
    Render,
    /// The curvature illustration.
    Curvature,
    /// Lines only.
    Lines,
    /// Quantize a picture.
    Quantize,
}

impl Verb {
    /// Every verb a preset can name.
    pub const PRESET_VERBS: [Verb; 3] = [Verb::Render, Verb::Curvature, Verb::Lines];

    /// The verb's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Verb::Render => "render",
            Verb::Curvature => "curvature",
            Verb::Lines => "lines",
            Verb::Quantize => "quantize",
        }
    }

    /// The verb called `name`.
    pub fn named(name: &str) -> Option<Verb> {
        [Verb::Render, Verb::Curvature, Verb::Lines, Verb::Quantize].into_iter().find(|v| v.name() == name)
    }

    /// The sections whose settings this verb uses.
    pub fn sections(self) -> &'static [&'static str] {
        const VIEW: [&str; 6] = ["image", "camera", "scene", "normal_image", "analysis", "lines"];
        match self {
            Verb::Render => &[
                "image",
                "camera",
                "scene",
                "normal_image",
                "analysis",
                "lines",
                "warping",
                "shading",
                "occlusion",
                "trace",
                "stylize",
            ],
            Verb::Curvature => {
                &["image", "camera", "scene", "normal_image", "analysis", "lines", "curvature"]
            }
            Verb::Lines => &VIEW,
            Verb::Quantize => &["stylize"],
        }
    }

    /// Whether this verb uses `option` (`quantize` always quantizes, and has no Eq. 3).
    pub fn uses(self, option: &Declared) -> bool {
        let not_for_quantize = self == Verb::Quantize && matches!(option.key, "gamma" | "quantize");
        self.sections().contains(&option.section) && !not_for_quantize
    }
}

/// The option called `section.key`.
pub fn option(name: &str) -> Option<&'static Declared> {
    OPTIONS.iter().find(|o| o.name() == name)
}

/// The option with command-line flag `flag` (no dashes).
pub fn by_flag(flag: &str) -> Option<&'static Declared> {
    OPTIONS.iter().find(|o| o.flag == flag)
}

/// Text as a TOML value, as `--set` reads it: a TOML literal where it is one, else a
/// string (so `--set shading.material=glossy` needs no quotes).
pub fn toml_value(text: &str) -> toml::Value {
    format!("v = {}", text.trim())
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("v").cloned())
        .unwrap_or_else(|| toml::Value::String(text.trim().to_string()))
}

impl Settings {
    /// Sets `section.key` from `value`; errors name the key and the value as written.
    pub fn set(&mut self, name: &str, value: &toml::Value) -> Result<()> {
        let o = option(name).ok_or_else(|| Error::Invalid(unknown_key(name)))?;
        (o.set)(self, value).map_err(|tail| Error::Invalid(format!("{name} = {}{tail}", shown(value))))
    }

    /// Sets an option from its flag's text; errors name the flag.
    pub fn set_flag(&mut self, o: &Declared, text: &str) -> Result<()> {
        (o.set)(self, &toml::Value::String(text.to_string()))
            .map_err(|tail| Error::Invalid(format!("--{} {text}{tail}", o.flag)))
    }

    /// Applies `--set table.key=value` overrides.
    pub fn apply_sets(&mut self, sets: &[String]) -> Result<()> {
        for s in sets {
            let (k, v) = s
                .split_once('=')
                .filter(|(k, _)| k.contains('.'))
                .ok_or_else(|| Error::Invalid(format!("--set '{s}': expected table.key=value")))?;
            self.set(k.trim(), &toml_value(v)).map_err(|e| Error::Invalid(format!("--set '{s}': {e}")))?;
        }
        Ok(())
    }

    /// The camera the settings describe.
    pub fn camera(&self) -> Result<CameraSpec> {
        let c = &self.camera;
        let look_at = match (c.eye, c.target, c.up) {
            (None, None, None) => None,
            (Some(e), t, u) => Some((e, t.unwrap_or(Vec3::ZERO), u.unwrap_or(Vec3::Y))),
            _ => return Err(Error::Invalid("--target and --up need --eye".into())),
        };
        Ok(CameraSpec {
            azimuth: c.azimuth,
            elevation: c.elevation,
            distance: c.distance,
            fov_y: c.fov,
            ortho: (c.ortho || c.ortho_height.is_some()).then_some(c.ortho_height),
            up_axis: c.up_axis,
            look_at,
            pan: c.pan,
        })
    }

    /// The view of `input` the settings describe; `importance` is an importance map, `svg`
    /// a file for the lines beside the picture.
    pub fn view(&self, input: &Input, importance: Option<PathBuf>, svg: Option<PathBuf>) -> Result<ViewSpec> {
        let a = &self.analysis;
        let importance = match (importance, a.focus) {
            (Some(_), Some(_)) => {
                return Err(Error::Invalid("--importance and --focus exclude each other".into()))
            }
            (Some(p), None) => Importance::Map(p),
            (None, Some(center)) => Importance::Focus { center, radius: a.focus_radius },
            (None, None) => Importance::Uniform,
        };
        let l = &self.lines;
        Ok(ViewSpec {
            input: input.clone(),
            encoding: self.normal_image.encoding,
            green: self.normal_image.green,
            normals: if self.scene.flat {
                NormalMode::Flat
            } else {
                NormalMode::Auto { crease_angle: self.scene.crease_angle }
            },
            subdivide: self.scene.subdivide,
            camera: self.camera()?,
            size: (self.image.size.0, self.image.size.1),
            analysis: AnalysisParams {
                scale: a.scale,
                iterations: a.iterations,
                importance,
                diffusion: a.diffusion,
                ..Default::default()
            },
            device: a.device,
            supersample: self.image.supersample,
            tile: self.image.tile,
            background: self.image.background,
            lines: LineOverlay {
                draw: !l.enabled.is_empty(),
                kinds: if l.enabled.is_empty() { LineKinds::OUTLINE } else { l.enabled },
                params: LineParams { crease_angle: l.crease_angle, ..Default::default() },
                features: FeatureParams {
                    ridge_threshold: l.ridge_threshold,
                    valley_threshold: l.valley_threshold,
                    suggestive_threshold: l.suggestive_threshold,
                    ..Default::default()
                },
                style: LineStyle {
                    width: l.width,
                    color: l.color.0,
                    opacity: l.opacity,
                    taper: l.taper,
                    strength_width: l.strength_width,
                    strength_opacity: l.strength_opacity,
                    ..Default::default()
                },
                svg,
            },
        })
    }

    /// The quantization the settings describe (`force`: even with `quantize` off).
    pub fn quantize(&self, force: bool) -> Result<Option<QuantizeParams>> {
        let s = &self.stylize;
        if !(s.quantize || force) {
            return Ok(None);
        }
        let d = QuantizeParams::default();
        let bilateral = (s.bilateral > 0).then(|| Bilateral {
            iterations: s.bilateral,
            edge_iterations: 1.min(s.bilateral),
            ..d.bilateral.expect("default has one")
        });
        let q = QuantizeParams {
            levels: s.levels,
            sharpness: (s.sharpness.0, s.sharpness.1),
            bilateral,
            dog: if s.no_dog { None } else { d.dog },
            ..d
        };
        q.check()?;
        Ok(Some(q))
    }

    /// A warped-lighting render of `view`.
    pub fn render_job(&self, view: ViewSpec) -> Result<RenderJob> {
        let s = &self.shading;
        Ok(RenderJob {
            view,
            env: s.env.clone(),
            env_rotate: s.env_rotate,
            exposure: s.exposure,
            lights: s.lights,
            alpha: self.warping.alpha,
            gamma: self.stylize.gamma,
            material: Material::named(&s.material.0)?,
            color: s.color.map(Rgb8::linear),
            compare: s.compare,
            tonemap: s.tonemap,
            quantize: self.quantize(false)?,
            occlusion: OcclusionParams {
                mode: self.occlusion.mode,
                samples: self.occlusion.samples,
                distance: self.occlusion.distance,
                seed: self.occlusion.seed,
            },
            trace: self.trace.enabled.then_some(TraceParams {
                samples: self.trace.samples,
                shadows: !self.trace.no_shadows,
                indirect: !self.trace.no_indirect,
                seed: self.occlusion.seed,
            }),
        })
    }

    /// A curvature illustration of `view`.
    pub fn curvature_job(&self, view: ViewSpec) -> CurvatureJob {
        CurvatureJob { style: self.curvature_style(view.background), view }
    }

    /// The curvature view's style on `background`.
    pub fn curvature_style(&self, background: Background) -> CurvatureStyle {
        let c = &self.curvature;
        CurvatureStyle {
            quantity: c.quantity,
            map: c.map.colormap(),
            range: c.range,
            background,
            lines: !c.no_lines,
            legend: c.legend,
            hatch: c.hatch,
            hatch_spacing: c.hatch_spacing,
            lic: c.lic,
        }
    }
}

/// `unknown key 'table.key' (valid in [table]: …)` or `unknown table [t]`.
pub fn unknown_key(name: &str) -> String {
    let table = name.split('.').next().unwrap_or("");
    let valid: Vec<&str> = OPTIONS.iter().filter(|o| o.section == table).map(|o| o.key).collect();
    if valid.is_empty() {
        format!("unknown table [{table}]")
    } else {
        format!("unknown key '{name}' (valid in [{table}]: {})", valid.join(", "))
    }
}

/// A TOML value as a user wrote it: strings without quotes.
fn shown(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The key table of styles/README.md, made from the declarations: key, flag, type and
/// range, default, meaning (one Markdown row an option).
pub fn key_table() -> String {
    let defaults = Settings::default();
    let mut out = String::from("| key | option | type, range | default | meaning |\n|---|---|---|---|---|\n");
    for o in OPTIONS {
        let kind = match o.range {
            Some((lo, hi)) => format!("{}, {lo} to {hi}", o.expects),
            None => o.expects.to_string(),
        };
        let default = (o.get)(&defaults).map_or("unset".to_string(), |v| v.to_string());
        let doc = o.doc.replace('|', "\\|");
        out.push_str(&format!("| `{}` | `--{}` | {kind} | {default} | {doc} |\n", o.name(), o.flag));
    }
    out
}

/// Checks `value` against the range declared for option `name`, for jobs a program builds
/// without [`Settings`]; the message names the option's flag. So every range is declared
/// once, in the table above.
pub fn check_range(name: &str, value: impl Into<f64> + Copy + std::fmt::Display) -> Result<()> {
    let o = option(name).unwrap_or_else(|| panic!("'{name}' is not a declared option"));
    let v: f64 = value.into();
    match o.range {
        Some((lo, hi)) if !(v >= lo - f32_slack(lo) && v <= hi + f32_slack(hi)) => {
            Err(Error::Invalid(format!("--{} {value} is out of range ({lo} to {hi})", o.flag)))
        }
        _ => Ok(()),
    }
}
