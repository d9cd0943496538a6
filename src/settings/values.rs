//! The types settings hold, and how each reads itself from a flag's text or a TOML value.
//! Errors are message tails (" must be a number"), so the caller can put the key or flag
//! the user wrote in front.

use crate::pipeline::{AnalysisDevice, EnvSource};
use crate::scene::normal_image::{GreenAxis, NormalEncoding};
use crate::scene::{Subdivide, UpAxis};
use crate::shading::brdf::MATERIALS;
use crate::view::{Background, Colormap, Hatch, Quantity, Tonemap};
use glam::{Vec2, Vec3};
use std::path::PathBuf;

/// A type a setting can hold.
pub trait Value: Sized {
    /// What a value must look like, for messages and the key table.
    const EXPECTS: &'static str;
    /// Whether a flag of this type may stand alone (meaning true).
    const IS_BOOL: bool = false;

    /// Reads the text form (a flag's value, or a TOML string).
    fn parse(text: &str) -> Result<Self, String>;

    /// Reads a TOML value: strings through [`Value::parse`]; other kinds are refused with
    /// what is expected.
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::String(s) => Self::parse(s),
            _ => Err(format!(" must be a string ({})", Self::EXPECTS)),
        }
    }

    /// The value as TOML (`None`: unset).
    fn to_toml(&self) -> Option<toml::Value>;

    /// The value as a number, for range checks.
    fn number(&self) -> Option<f64> {
        None
    }
}

macro_rules! numbers {
    ($($t:ty => $expects:literal),*) => {$(
        impl Value for $t {
            const EXPECTS: &'static str = $expects;
            fn parse(text: &str) -> Result<Self, String> {
                text.trim().parse().map_err(|_| format!(": expected {}", Self::EXPECTS))
            }
            fn from_toml(v: &toml::Value) -> Result<Self, String> {
                match v {
                    toml::Value::String(s) => Self::parse(s),
                    toml::Value::Integer(i) => Self::parse(&i.to_string()),
                    toml::Value::Float(f) => Self::parse(&f.to_string()),
                    _ => Err(format!(" must be {}", Self::EXPECTS)),
                }
            }
            fn to_toml(&self) -> Option<toml::Value> {
                Some(number_toml(*self as f64))
            }
            fn number(&self) -> Option<f64> {
                Some(*self as f64)
            }
        }
    )*};
}

numbers!(f32 => "a number", u32 => "a whole number", usize => "a whole number");

/// Integers as TOML integers, the rest as floats at f32 precision (0.2, not 0.2000000029).
fn number_toml(x: f64) -> toml::Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        toml::Value::Integer(x as i64)
    } else {
        toml::Value::Float(format!("{}", x as f32).parse().unwrap_or(x))
    }
}

impl Value for bool {
    const EXPECTS: &'static str = "true or false";
    const IS_BOOL: bool = true;
    fn parse(text: &str) -> Result<Self, String> {
        match text.trim() {
            "true" | "" => Ok(true),
            "false" => Ok(false),
            _ => Err(" must be true or false".into()),
        }
    }
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Boolean(b) => Ok(*b),
            toml::Value::String(s) => Self::parse(s),
            _ => Err(" must be true or false".into()),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        Some(toml::Value::Boolean(*self))
    }
}

impl<T: Value> Value for Option<T> {
    const EXPECTS: &'static str = T::EXPECTS;
    fn parse(text: &str) -> Result<Self, String> {
        T::parse(text).map(Some)
    }
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        T::from_toml(v).map(Some)
    }
    fn to_toml(&self) -> Option<toml::Value> {
        self.as_ref().and_then(T::to_toml)
    }
    fn number(&self) -> Option<f64> {
        self.as_ref().and_then(T::number)
    }
}

/// Comma-separated numbers.
fn floats<const N: usize>(text: &str) -> Result<[f32; N], String> {
    let bad = || format!(": expected {N} comma-separated numbers");
    let v: Vec<f32> =
        text.split(',').map(|p| p.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(": NaN and infinite numbers are refused".into());
    }
    v.try_into().map_err(|_| bad())
}

fn text_toml(s: impl Into<String>) -> Option<toml::Value> {
    Some(toml::Value::String(s.into()))
}

impl Value for Vec2 {
    const EXPECTS: &'static str = "X,Y";
    fn parse(text: &str) -> Result<Self, String> {
        floats::<2>(text).map(Vec2::from)
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(format!("{},{}", self.x, self.y))
    }
}

impl Value for Vec3 {
    const EXPECTS: &'static str = "X,Y,Z";
    fn parse(text: &str) -> Result<Self, String> {
        floats::<3>(text).map(Vec3::from)
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(format!("{},{}", self.x, self.y) + &format!(",{}", self.z))
    }
}

/// An image size in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size(pub u32, pub u32);

impl Value for Size {
    const EXPECTS: &'static str = "WIDTHxHEIGHT";
    fn parse(text: &str) -> Result<Self, String> {
        let bad = || ": expected WIDTHxHEIGHT, e.g. 800x600".to_string();
        let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        Ok(Size(w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?))
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(format!("{}x{}", self.0, self.1))
    }
}

/// The two sharpnesses of soft quantization: flat regions, edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sharpness(pub f32, pub f32);

impl Value for Sharpness {
    const EXPECTS: &'static str = "FLAT,EDGES";
    fn parse(text: &str) -> Result<Self, String> {
        floats::<2>(text).map(|[a, b]| Sharpness(a, b))
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(format!("{},{}", self.0, self.1))
    }
}

/// An opaque sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb8(pub [u8; 3]);

impl Rgb8 {
    /// The colour in linear RGB.
    pub fn linear(self) -> Vec3 {
        Vec3::from(self.0.map(crate::color::from_srgb8))
    }
}

impl Value for Rgb8 {
    const EXPECTS: &'static str = "#rrggbb, white or black";
    fn parse(text: &str) -> Result<Self, String> {
        match Background::parse(text) {
            Ok(Background::Color(c)) => Ok(Rgb8(c)),
            _ => Err(format!(": expected {}", Self::EXPECTS)),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        Background::Color(self.0).to_toml()
    }
}

impl Value for Background {
    const EXPECTS: &'static str = "transparent, white, black or #rrggbb";
    fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!(": expected {}", Self::EXPECTS);
        match text.trim().to_ascii_lowercase().as_str() {
            "transparent" | "none" => Ok(Background::Transparent),
            "white" => Ok(Background::Color([255; 3])),
            "black" => Ok(Background::Color([0; 3])),
            // ASCII first: the slices below are by byte (cargo fuzz found '#dțǛc').
            hex if hex.len() == 7 && hex.starts_with('#') && hex.is_ascii() => {
                let c = |k: usize| u8::from_str_radix(&hex[k..k + 2], 16).map_err(|_| bad());
                Ok(Background::Color([c(1)?, c(3)?, c(5)?]))
            }
            _ => Err(bad()),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(match self {
            Background::Transparent => "transparent".to_string(),
            Background::Color([255, 255, 255]) => "white".to_string(),
            Background::Color([0, 0, 0]) => "black".to_string(),
            Background::Color([r, g, b]) => format!("#{r:02x}{g:02x}{b:02x}"),
        })
    }
}

impl Value for Subdivide {
    const EXPECTS: &'static str = "auto or 0 to 4 levels";
    fn parse(text: &str) -> Result<Self, String> {
        match text.trim() {
            "auto" => Ok(Subdivide::Auto),
            n => match n.parse::<u32>() {
                Ok(k) if k <= 4 => Ok(Subdivide::Levels(k)),
                _ => Err(format!(": expected {}", Self::EXPECTS)),
            },
        }
    }
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::String(s) => Self::parse(s),
            toml::Value::Integer(i) => Self::parse(&i.to_string()),
            _ => Err(format!(": expected {}", Self::EXPECTS)),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(match self {
            Subdivide::Auto => "auto".to_string(),
            Subdivide::Levels(k) => k.to_string(),
        })
    }
}

/// A named material (see [`crate::shading::Material::named`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaterialName(pub String);

impl Default for MaterialName {
    fn default() -> Self {
        MaterialName("plastic".into())
    }
}

impl Value for MaterialName {
    const EXPECTS: &'static str = "diffuse, plastic, glossy, metal, brushed, mirror or glass";
    fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        MATERIALS
            .contains(&t)
            .then(|| MaterialName(t.to_string()))
            .ok_or_else(|| format!(": expected one of {}", MATERIALS.join(", ")))
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(self.0.clone())
    }
}

impl Value for crate::occlusion::Distance {
    const EXPECTS: &'static str = "unbounded or a number";
    fn parse(text: &str) -> Result<Self, String> {
        match text.trim() {
            "unbounded" | "inf" => Ok(crate::occlusion::Distance::Unbounded),
            t => f32::parse(t)
                .map(crate::occlusion::Distance::Radius)
                .map_err(|_| format!(": expected {}", Self::EXPECTS)),
        }
    }
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::String(s) => Self::parse(s),
            other => f32::from_toml(other).map(crate::occlusion::Distance::Radius),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        match self {
            crate::occlusion::Distance::Unbounded => text_toml("unbounded"),
            crate::occlusion::Distance::Radius(d) => d.to_toml(),
        }
    }
    fn number(&self) -> Option<f64> {
        match self {
            crate::occlusion::Distance::Unbounded => None,
            crate::occlusion::Distance::Radius(d) => d.number(),
        }
    }
}

impl Value for EnvSource {
    const EXPECTS: &'static str = "studio, sky, uniform or a .hdr / .exr file";
    fn parse(text: &str) -> Result<Self, String> {
        Ok(match text.trim() {
            "studio" => EnvSource::Studio,
            "sky" => EnvSource::Sky,
            "uniform" => EnvSource::Uniform,
            "" => return Err(format!(": expected {}", Self::EXPECTS)),
            path => EnvSource::File(PathBuf::from(path)),
        })
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(match self {
            EnvSource::Studio => "studio".to_string(),
            EnvSource::Sky => "sky".to_string(),
            EnvSource::Uniform => "uniform".to_string(),
            EnvSource::File(p) => p.to_string_lossy().into_owned(),
        })
    }
}

/// `Value` for an enum of named choices: (variant, name, other accepted names…).
macro_rules! choices {
    ($t:ty, $expects:literal, $( $v:expr => $name:literal $(| $alias:literal)* ),* ) => {
        impl Value for $t {
            const EXPECTS: &'static str = $expects;
            fn parse(text: &str) -> Result<Self, String> {
                match text.trim().to_ascii_lowercase().as_str() {
                    $( $name $(| $alias)* => Ok($v), )*
                    _ => Err(format!(": expected {}", Self::EXPECTS)),
                }
            }
            fn to_toml(&self) -> Option<toml::Value> {
                $( if *self == $v { return text_toml($name); } )*
                None
            }
        }
    };
}

choices!(crate::occlusion::Occlusion, "off, plain or warped",
    crate::occlusion::Occlusion::Off => "off" | "false" | "none",
    crate::occlusion::Occlusion::Plain => "plain" | "true",
    crate::occlusion::Occlusion::Warped => "warped");
choices!(UpAxis, "y or z", UpAxis::Y => "y", UpAxis::Z => "z");
choices!(Tonemap, "filmic or clamp", Tonemap::Filmic => "filmic", Tonemap::Clamp => "clamp");
choices!(AnalysisDevice, "auto, gpu or cpu",
    AnalysisDevice::Auto => "auto", AnalysisDevice::Gpu => "gpu", AnalysisDevice::Cpu => "cpu");
choices!(crate::analysis::DiffusionMode, "auto or exact",
    crate::analysis::DiffusionMode::Auto => "auto", crate::analysis::DiffusionMode::Exact => "exact");
choices!(NormalEncoding, "auto, linear, srgb or signed",
    NormalEncoding::Auto => "auto", NormalEncoding::Linear => "linear",
    NormalEncoding::Srgb => "srgb", NormalEncoding::Signed => "signed");
choices!(GreenAxis, "auto, up (OpenGL) or down (DirectX)",
    GreenAxis::Auto => "auto", GreenAxis::Up => "up" | "opengl", GreenAxis::Down => "down" | "directx");

choices!(Quantity, "mean, gaussian, max, min, shape-index, curvedness, directions or none",
    Quantity::Mean => "mean" | "h", Quantity::Gaussian => "gaussian" | "k", Quantity::Max => "max",
    Quantity::Min => "min", Quantity::ShapeIndex => "shape-index", Quantity::Curvedness => "curvedness",
    Quantity::Directions => "directions", Quantity::None => "none");
choices!(Hatch, "none, u, v or both",
    Hatch::None => "none", Hatch::U => "u", Hatch::V => "v", Hatch::Both => "both");

/// A colour map by name, or `auto`: the first map of the kind the quantity needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum MapChoice {
    /// By quantity.
    #[default]
    Auto,
    /// One of [`crate::view::colormap::MAPS`].
    Named(Colormap),
}

impl MapChoice {
    /// The chosen map, `None` for auto.
    pub fn colormap(self) -> Option<Colormap> {
        match self {
            MapChoice::Auto => None,
            MapChoice::Named(m) => Some(m),
        }
    }
}

impl Value for MapChoice {
    const EXPECTS: &'static str = "auto, warm-cold, blue-orange, purple-green, ember, grey, hue or hue-dark";
    fn parse(text: &str) -> Result<Self, String> {
        match text.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(MapChoice::Auto),
            name => Colormap::named(name)
                .map(MapChoice::Named)
                .ok_or_else(|| format!(": expected {}", Self::EXPECTS)),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        text_toml(match self {
            MapChoice::Auto => "auto",
            MapChoice::Named(m) => m.name,
        })
    }
}

impl Value for crate::lines::LineKinds {
    const EXPECTS: &'static str =
        "true (silhouettes and creases), false, or kinds: silhouettes,creases,ridges,valleys,suggestive";
    const IS_BOOL: bool = true;
    fn parse(text: &str) -> Result<Self, String> {
        use crate::lines::{LineKind, LineKinds};
        match text.trim() {
            "true" | "" => return Ok(LineKinds::OUTLINE),
            "false" | "none" => return Ok(LineKinds::NONE),
            _ => {}
        }
        let kinds = text
            .split(',')
            .map(|k| {
                let k = k.trim().to_ascii_lowercase();
                LineKind::ALL
                    .into_iter()
                    .find(|kind| kind.name() == k || kind.name().trim_end_matches('s') == k)
                    .ok_or_else(|| format!(": unknown line kind '{k}' (expected {})", Self::EXPECTS))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LineKinds::of(&kinds))
    }
    fn from_toml(v: &toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Boolean(b) => Self::parse(if *b { "true" } else { "false" }),
            toml::Value::String(s) => Self::parse(s),
            _ => Err(format!(" must be {}", Self::EXPECTS)),
        }
    }
    fn to_toml(&self) -> Option<toml::Value> {
        match *self {
            k if k == crate::lines::LineKinds::OUTLINE => Some(toml::Value::Boolean(true)),
            k if k.is_empty() => Some(toml::Value::Boolean(false)),
            k => text_toml(k.kinds().iter().map(|k| k.name()).collect::<Vec<_>>().join(",")),
        }
    }
}
