//! **style** presets: `styles/*.toml`, embedded in the binary, plus the user's own in
//! `$XDG_CONFIG_HOME/lightwarp/styles/` (or `~/.config/lightwarp/styles/`).
//!
//! A preset is a set of `[table] key = value` entries, one table per pipeline stage, that
//! stand for command-line options: `[warping] alpha = 0.3` is `--alpha 0.3`. The CLI puts a
//! preset's options first, then `--set table.key=value` overrides, then the options typed on
//! the command line, and the last one wins. So everything a preset can say, a flag can say,
//! and a preset needs no second parser of values.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// What a key's value must be.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// A number in [lo, hi].
    Number(f64, f64),
    /// A string.
    Text,
    /// true or false.
    Bool,
}

/// One preset key: `table.key`, the option it stands for, its type, the verbs that take it.
struct Key {
    name: &'static str,
    option: &'static str,
    kind: Kind,
    render_only: bool,
}

const fn key(name: &'static str, option: &'static str, kind: Kind, render_only: bool) -> Key {
    Key { name, option, kind, render_only }
}

use Kind::{Bool, Number, Text};

/// Every key a preset may hold.
const KEYS: &[Key] = &[
    key("scene.subdivide", "subdivide", Text, false),
    key("scene.crease_angle", "crease-angle", Number(0.0, 180.0), false),
    key("scene.flat", "flat", Bool, false),
    key("camera.azimuth", "azimuth", Number(-360.0, 360.0), false),
    key("camera.elevation", "elevation", Number(-90.0, 90.0), false),
    key("camera.distance", "distance", Number(0.01, 100.0), false),
    key("camera.fov", "fov", Number(0.5, 170.0), false),
    key("camera.ortho", "ortho", Bool, false),
    key("camera.up_axis", "up-axis", Text, false),
    key("image.size", "size", Text, false),
    key("image.supersample", "supersample", Number(1.0, 4.0), false),
    key("image.background", "background", Text, false),
    key("analysis.scale", "scale", Number(0.0, 0.1), false),
    key("analysis.iterations", "iterations", Number(0.0, 10000.0), false),
    key("analysis.device", "analysis", Text, false),
    key("warping.alpha", "alpha", Number(0.0, 100.0), true),
    key("shading.env", "env", Text, true),
    key("shading.env_rotate", "env-rotate", Number(-360.0, 360.0), true),
    key("shading.exposure", "exposure", Number(-30.0, 30.0), true),
    key("shading.lights", "lights", Number(1.0, 4096.0), true),
    key("shading.material", "material", Text, true),
    key("shading.color", "color", Text, true),
    key("shading.tonemap", "tonemap", Text, true),
    key("stylize.gamma", "gamma", Number(-1.0, 1.0), true),
    key("stylize.quantize", "quantize", Bool, true),
    key("stylize.levels", "levels", Number(2.0, 64.0), true),
    key("stylize.sharpness", "sharpness", Text, true),
    key("stylize.bilateral", "bilateral", Number(0.0, 16.0), true),
    key("stylize.no_dog", "no-dog", Bool, true),
    key("lines.enabled", "lines", Bool, false),
    key("lines.width", "line-width", Number(0.01, 100.0), false),
    key("lines.color", "line-color", Text, false),
    key("lines.opacity", "line-opacity", Number(0.0, 1.0), false),
    key("lines.taper", "line-taper", Number(0.0, 1.0), false),
    key("lines.crease_angle", "line-crease-angle", Number(0.0, 180.0), false),
    key("curvature.range", "range", Number(1e-6, 1e6), false),
    key("curvature.no_lines", "no-lines", Bool, false),
];

/// The verbs a preset can drive.
pub const VERBS: [&str; 3] = ["render", "curvature", "lines"];

/// The built-in presets, in the order `lightwarp styles` lists them.
pub const BUILTIN: &[(&str, &str)] = &[
    ("cartoon", include_str!("../styles/cartoon.toml")),
    ("exaggerated", include_str!("../styles/exaggerated.toml")),
    ("glossy", include_str!("../styles/glossy.toml")),
    ("diffuse", include_str!("../styles/diffuse.toml")),
    ("curvature", include_str!("../styles/curvature.toml")),
    ("ink", include_str!("../styles/ink.toml")),
    ("chrome", include_str!("../styles/chrome.toml")),
];

/// A loaded preset.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// Its name (file stem).
    pub name: String,
    /// One line on what it is for.
    pub description: String,
    /// The verb it drives: render, curvature or lines.
    pub verb: String,
    /// (table.key, value as the option's text), in file order.
    pub entries: Vec<(String, String)>,
}

impl Preset {
    /// The command-line options the preset stands for.
    pub fn args(&self) -> Vec<String> {
        self.entries.iter().flat_map(|(k, v)| option_args(k, v)).collect()
    }

    /// The preset as TOML that loads back to the same preset.
    pub fn to_toml(&self) -> String {
        let mut out = format!("description = {}\nverb = {}\n", quote(&self.description), quote(&self.verb));
        let mut table = "";
        for (k, v) in &self.entries {
            let (t, name) = k.split_once('.').expect("keys are table.key");
            if t != table {
                out.push_str(&format!("\n[{t}]\n"));
                table = t;
            }
            let spec = KEYS.iter().find(|s| s.name == k).expect("validated key");
            let value = if spec.kind == Text { quote(v) } else { v.clone() };
            out.push_str(&format!("{name} = {value}\n"));
        }
        out
    }
}

fn quote(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// `--option value`, or `--flag=true|false` for booleans.
fn option_args(key: &str, value: &str) -> Vec<String> {
    let spec = KEYS.iter().find(|s| s.name == key).expect("validated key");
    match spec.kind {
        Bool => vec![format!("--{}={value}", spec.option)],
        _ => vec![format!("--{}", spec.option), value.to_string()],
    }
}

/// Folders searched for user presets.
pub fn user_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(x) = std::env::var_os("XDG_CONFIG_HOME").filter(|v| !v.is_empty()) {
        dirs.push(PathBuf::from(x).join("lightwarp/styles"));
    } else if let Some(h) = std::env::var_os("HOME") {
        dirs.push(PathBuf::from(h).join(".config/lightwarp/styles"));
    }
    dirs
}

/// Loads a preset by built-in name, user preset name, or path to a .toml file.
pub fn load(name_or_path: &str) -> Result<Preset> {
    if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return parse(text, Path::new(&format!("<built-in style {name}>")), name);
    }
    let path = Path::new(name_or_path);
    let candidates: Vec<PathBuf> = if path.extension().is_some() || path.components().count() > 1 {
        vec![path.to_path_buf()]
    } else {
        user_dirs().into_iter().map(|d| d.join(format!("{name_or_path}.toml"))).collect()
    };
    for c in &candidates {
        if c.is_file() {
            let text = std::fs::read_to_string(c).map_err(|e| Error::io(c, e))?;
            let stem = c.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            return parse(&text, c, &stem);
        }
    }
    if path.extension().is_some() {
        return Err(Error::io(path, std::io::Error::from(std::io::ErrorKind::NotFound)));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    Err(Error::Invalid(format!(
        "unknown style '{name_or_path}' (built-in: {}; or a user preset in {}; or a .toml path)",
        names.join(", "),
        user_dirs().iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
    )))
}

/// Every preset `lightwarp styles` can list: built-in first, then the user's.
pub fn list() -> Vec<Result<Preset>> {
    let mut out: Vec<Result<Preset>> = BUILTIN.iter().map(|(n, _)| load(n)).collect();
    for dir in user_dirs() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        let mut paths: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        out.extend(paths.iter().map(|p| load(&p.to_string_lossy())));
    }
    out
}

/// 1-based line of `key` inside `[table]` in `text` (for error messages).
fn line_of(text: &str, table: &str, key: &str) -> usize {
    let mut in_table = table.is_empty();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            in_table = t.trim_matches(|c| c == '[' || c == ']').trim() == table;
        } else if in_table && t.split('=').next().is_some_and(|k| k.trim() == key) {
            return i + 1;
        }
    }
    1
}

/// Parses preset text; `source` names it in errors.
pub fn parse(text: &str, source: &Path, name: &str) -> Result<Preset> {
    let doc: toml::Table = toml::from_str(text).map_err(|e| {
        // toml's message spans several lines (a source excerpt); keep the position and the cause.
        let msg = e.to_string();
        let lines: Vec<&str> = msg
            .lines()
            .map(str::trim)
            .filter(|l| {
                !l.is_empty() && !l.starts_with('|') && !l.chars().next().is_some_and(|c| c.is_ascii_digit())
            })
            .collect();
        Error::input(source, format!("not a valid style: {}", lines.join(": ")))
    })?;
    let err = |table: &str, key: &str, msg: String| {
        Error::input(source, format!("line {}: {msg}", line_of(text, table, key)))
    };
    let mut preset =
        Preset { name: name.to_string(), description: String::new(), verb: "render".into(), entries: vec![] };
    for (k, v) in &doc {
        match (k.as_str(), v) {
            ("description", toml::Value::String(s)) => preset.description = s.clone(),
            ("verb", toml::Value::String(s)) if VERBS.contains(&s.as_str()) => preset.verb = s.clone(),
            ("verb", _) => return Err(err("", k, format!("verb must be one of {}", VERBS.join(", ")))),
            (_, toml::Value::Table(t)) => {
                for (key, value) in t {
                    preset.entries.push((
                        format!("{k}.{key}"),
                        check_value(k, key, value).map_err(|m| err(k, key, m))?,
                    ));
                }
            }
            _ => {
                let tables: Vec<&str> = KEYS.iter().map(|s| s.name.split('.').next().unwrap_or("")).collect();
                let mut tables = tables;
                tables.dedup();
                return Err(err(
                    "",
                    k,
                    format!(
                        "unknown key '{k}' (top level: description, verb; tables: {})",
                        tables.join(", ")
                    ),
                ));
            }
        }
    }
    if preset.verb != "render" {
        if let Some((k, _)) =
            preset.entries.iter().find(|(k, _)| KEYS.iter().any(|s| s.name == k && s.render_only))
        {
            let (t, key) = k.split_once('.').expect("table.key");
            return Err(err(t, key, format!("'{k}' only applies to verb = \"render\"")));
        }
    }
    Ok(preset)
}

/// Checks one `table.key = value` and returns the value as option text.
fn check_value(table: &str, key: &str, value: &toml::Value) -> std::result::Result<String, String> {
    let name = format!("{table}.{key}");
    let Some(spec) = KEYS.iter().find(|s| s.name == name) else {
        let valid: Vec<&str> =
            KEYS.iter().filter_map(|s| s.name.strip_prefix(&format!("{table}."))).collect();
        return Err(if valid.is_empty() {
            format!("unknown table [{table}]")
        } else {
            format!("unknown key '{name}' (valid in [{table}]: {})", valid.join(", "))
        });
    };
    match (spec.kind, value) {
        (Number(lo, hi), toml::Value::Integer(_) | toml::Value::Float(_)) => {
            let x = value.as_float().or_else(|| value.as_integer().map(|i| i as f64)).unwrap_or(f64::NAN);
            if !(lo..=hi).contains(&x) {
                return Err(format!("{name} = {x} is out of range ({lo} to {hi})"));
            }
            Ok(value.to_string())
        }
        (Number(lo, hi), _) => Err(format!("{name} must be a number ({lo} to {hi})")),
        (Text, toml::Value::String(s)) => Ok(s.clone()),
        (Text, _) => Err(format!("{name} must be a string")),
        (Bool, toml::Value::Boolean(b)) => Ok(b.to_string()),
        (Bool, _) => Err(format!("{name} must be true or false")),
    }
}

/// `--set table.key=value` as options; values are TOML (strings may go unquoted).
pub fn set_args(sets: &[String]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| Error::Invalid(format!("--set '{s}': expected table.key=value")))?;
        let (table, key) = k
            .trim()
            .split_once('.')
            .ok_or_else(|| Error::Invalid(format!("--set '{s}': expected table.key=value")))?;
        let value: toml::Value = format!("v = {}", v.trim())
            .parse::<toml::Table>()
            .ok()
            .and_then(|t| t.get("v").cloned())
            .unwrap_or_else(|| toml::Value::String(v.trim().to_string()));
        let text =
            check_value(table, key, &value).map_err(|m| Error::Invalid(format!("--set '{s}': {m}")))?;
        out.extend(option_args(&format!("{table}.{key}"), &text));
    }
    Ok(out)
}
