//! **style** presets: `styles/*.toml`, embedded in the binary, plus the user's own in
//! `$XDG_CONFIG_HOME/lightwarp/styles/` (or `~/.config/lightwarp/styles/`).
//!
//! A preset is a set of `[section] key = value` entries of the settings model
//! ([`crate::settings`]): `[warping] alpha = 0.3` sets `settings.warping.alpha`. Each value
//! is checked against its declaration when the preset loads (file, line, key, range), and
//! [`Preset::apply`] sets them on typed [`Settings`]; `--set` and flags come after it.

use crate::error::{Error, Result};
use crate::settings::{self, Settings, Verb};
use std::path::{Path, PathBuf};

/// The built-in presets, in the order `lightwarp styles` lists them.
pub const BUILTIN: &[(&str, &str)] = &[
    ("cartoon", include_str!("../styles/cartoon.toml")),
    ("exaggerated", include_str!("../styles/exaggerated.toml")),
    ("glossy", include_str!("../styles/glossy.toml")),
    ("diffuse", include_str!("../styles/diffuse.toml")),
    ("curvature", include_str!("../styles/curvature.toml")),
    ("ink", include_str!("../styles/ink.toml")),
    ("chrome", include_str!("../styles/chrome.toml")),
    ("hatch", include_str!("../styles/hatch.toml")),
    ("technical", include_str!("../styles/technical.toml")),
    ("occlusion", include_str!("../styles/occlusion.toml")),
    ("directions", include_str!("../styles/directions.toml")),
];

/// The verb a style runs under `typed`: a `render` with a preset for another verb
/// (curvature, lines) runs that verb; any other verb applies what of the style applies.
pub fn verb_for(typed: Verb, preset: Option<&Preset>) -> Verb {
    match preset {
        Some(p) if typed == Verb::Render => p.verb,
        _ => typed,
    }
}

/// A loaded preset.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// Its name (file stem).
    pub name: String,
    /// One line on what it is for.
    pub description: String,
    /// The verb it is for: render, curvature or lines.
    pub verb: Verb,
    /// (section.key, value), in file order; every one checked against its declaration.
    pub entries: Vec<(String, toml::Value)>,
}

impl Preset {
    /// Sets the preset's values on `settings`. Keys of sections that `verb` does not use
    /// are skipped and returned (the caller says so once).
    pub fn apply(&self, settings: &mut Settings, verb: Verb) -> Result<Vec<String>> {
        let mut skipped = Vec::new();
        for (k, v) in &self.entries {
            let o = settings::option(k).ok_or_else(|| Error::Invalid(settings::unknown_key(k)))?;
            if verb.uses(o) {
                settings.set(k, v)?;
            } else {
                skipped.push(k.clone());
            }
        }
        Ok(skipped)
    }

    /// The preset as TOML that loads back to the same preset.
    pub fn to_toml(&self) -> String {
        let mut out =
            format!("description = {}\nverb = {}\n", quote(&self.description), quote(self.verb.name()));
        let mut table = "";
        for (k, v) in &self.entries {
            let (t, name) = k.split_once('.').expect("keys are table.key");
            if t != table {
                out.push_str(&format!("\n[{t}]\n"));
                table = t;
            }
            out.push_str(&format!("{name} = {v}\n"));
        }
        out
    }
}

fn quote(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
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
            let text = crate::files::read_text(c)?;
            let stem = c.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            return parse(&text, c, &stem);
        }
    }
    if path.extension().is_some() {
        return Err(Error::input(path, "no such style file"));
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
        Preset { name: name.to_string(), description: String::new(), verb: Verb::Render, entries: vec![] };
    let mut scratch = Settings::default();
    let verbs: Vec<&str> = Verb::PRESET_VERBS.iter().map(|v| v.name()).collect();
    for (k, v) in &doc {
        match (k.as_str(), v) {
            ("description", toml::Value::String(s)) => preset.description = s.clone(),
            ("verb", v) => {
                preset.verb = v
                    .as_str()
                    .and_then(Verb::named)
                    .filter(|verb| Verb::PRESET_VERBS.contains(verb))
                    .ok_or_else(|| err("", k, format!("verb must be one of {}", verbs.join(", "))))?
            }
            (_, toml::Value::Table(t)) => {
                for (key, value) in t {
                    let name = format!("{k}.{key}");
                    scratch.set(&name, value).map_err(|e| err(k, key, e.to_string()))?;
                    preset.entries.push((name, value.clone()));
                }
            }
            _ => {
                let mut tables: Vec<&str> = settings::OPTIONS.iter().map(|o| o.section).collect();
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
    if let Some((k, _)) =
        preset.entries.iter().find(|(k, _)| settings::option(k).is_some_and(|o| !preset.verb.uses(o)))
    {
        let (t, key) = k.split_once('.').expect("table.key");
        return Err(err(t, key, format!("'{k}' does not apply to verb = \"{}\"", preset.verb.name())));
    }
    Ok(preset)
}
