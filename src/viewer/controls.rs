//! The viewer's settings panel, generated from the settings model: one control a declared
//! option (a slider over its declared range, a checkbox, a choice among the names its
//! declaration lists, or a text field checked as `--set` checks it), so that a new option
//! appears here without UI code. Also the preset picker, "save as preset" and "export".

use crate::settings::{self, Declared, Settings, Size, Verb};
use crate::style::{self, Preset};
use crate::Error;
use std::collections::HashMap;
use std::path::PathBuf;

/// The verbs the viewer shows.
pub const VERBS: [Verb; 3] = [Verb::Render, Verb::Curvature, Verb::Lines];

/// What the user asked for in one pass of the panel.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Nothing new.
    None,
    /// A setting, the verb or the preset changed: render again.
    Changed,
    /// Write the current frame's files here (as `render -o` does).
    Export(PathBuf),
}

/// The panel's state: the settings it edits and what is being typed.
pub struct Controls {
    /// The settings the frames use (the picture size is the viewer's).
    pub settings: Settings,
    /// The verb the frames run.
    pub verb: Verb,
    /// Text being typed into an option's field, by option name, until it is applied.
    edits: HashMap<String, String>,
    /// The last refused value, or what the last action did.
    pub status: String,
    /// The preset name "save as preset" writes.
    pub preset_name: String,
    /// The file "export" writes.
    pub export_path: String,
    /// Where each option's row was laid out in the last pass, by option name (for tests
    /// that steer the panel with the pointer).
    pub rows: HashMap<String, egui::Rect>,
}

impl Controls {
    /// A panel on `settings` for `verb`.
    pub fn new(settings: Settings, verb: Verb) -> Controls {
        Controls {
            settings,
            verb,
            edits: HashMap::new(),
            status: String::new(),
            preset_name: "my-style".into(),
            export_path: "view.png".into(),
            rows: HashMap::new(),
        }
    }

    /// Draws the panel into `ui`.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Action {
        let mut action = Action::None;
        ui.horizontal(|ui| {
            for v in VERBS {
                if ui.selectable_label(self.verb == v, v.name()).clicked() && self.verb != v {
                    self.verb = v;
                    action = Action::Changed;
                }
            }
        });
        if self.presets(ui) {
            action = Action::Changed;
        }
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.preset_name).desired_width(150.0));
            if ui.button("save as preset").clicked() {
                self.status = match self.save_preset() {
                    Ok(p) => format!("saved {}", p.display()),
                    Err(e) => e.to_string(),
                };
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.export_path).desired_width(150.0));
            if ui.button("export").clicked() {
                action = Action::Export(PathBuf::from(self.export_path.trim()));
            }
        });
        if !self.status.is_empty() {
            ui.label(egui::RichText::new(&self.status).small());
        }
        ui.separator();
        egui::ScrollArea::vertical().show(ui, |ui| {
            for section in sections(self.verb) {
                egui::CollapsingHeader::new(section)
                    .default_open(matches!(section, "warping" | "stylize" | "analysis"))
                    .show(ui, |ui| {
                        for o in settings::OPTIONS.iter().filter(|o| o.section == section && shown(o)) {
                            let row = ui.scope(|ui| self.option(ui, o));
                            self.rows.insert(o.name(), row.response.rect);
                            if row.inner {
                                action = Action::Changed;
                            }
                        }
                    });
            }
        });
        action
    }

    /// The preset picker: a preset's values replace the settings (the size stays).
    fn presets(&mut self, ui: &mut egui::Ui) -> bool {
        let mut picked = None;
        egui::ComboBox::from_label("preset").selected_text("load…").show_ui(ui, |ui| {
            for p in style::list().into_iter().flatten() {
                if ui.selectable_label(false, &p.name).on_hover_text(&p.description).clicked() {
                    picked = Some(p);
                }
            }
        });
        match picked {
            Some(p) => {
                self.load_preset(&p);
                true
            }
            None => false,
        }
    }

    /// Replaces the settings with the defaults and `preset`'s values, and takes its verb.
    pub fn load_preset(&mut self, preset: &Preset) {
        let size = self.settings.image.size;
        let mut s = Settings::default();
        s.image.size = size;
        match preset.apply(&mut s, preset.verb) {
            Ok(_) => {
                self.settings = s;
                self.verb = preset.verb;
                self.edits.clear();
                self.status = format!("style {}", preset.name);
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// The settings as a preset: every option that differs from its default.
    pub fn as_preset(&self, name: &str) -> Preset {
        let defaults = Settings::default();
        let entries = settings::OPTIONS
            .iter()
            .filter(|o| self.verb.uses(o) && o.section != "image" || o.name() == "image.background")
            .filter_map(|o| {
                Some((o.name(), (o.get)(&self.settings).filter(|v| Some(v) != (o.get)(&defaults).as_ref())?))
            })
            .collect();
        Preset {
            name: name.into(),
            description: "saved from lightwarp view".into(),
            verb: self.verb,
            entries,
        }
    }

    /// Writes the settings as a preset into the user's preset folder.
    fn save_preset(&self) -> crate::Result<PathBuf> {
        let name = self.preset_name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(Error::Invalid(format!("preset name '{name}': use letters, digits, - and _")));
        }
        let dir = style::user_dirs()
            .into_iter()
            .next()
            .ok_or_else(|| Error::Invalid("no HOME for user presets".into()))?;
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let path = dir.join(format!("{name}.toml"));
        crate::export::write_files(&[(&path, self.as_preset(name).to_toml().into_bytes().into())])?;
        Ok(path)
    }

    /// One option's control; true when it changed the settings.
    fn option(&mut self, ui: &mut egui::Ui, o: &'static Declared) -> bool {
        let value = (o.get)(&self.settings);
        let new = match (&value, o.range) {
            (Some(toml::Value::Boolean(b)), _) => {
                let mut b = *b;
                ui.checkbox(&mut b, o.key).on_hover_text(o.doc).changed().then_some(toml::Value::Boolean(b))
            }
            (Some(toml::Value::Float(f)), Some(range)) => {
                let mut v = *f;
                number(ui, o, &mut v, range).then_some(toml::Value::Float(v))
            }
            (Some(toml::Value::Integer(i)), Some(range)) => {
                let mut v = *i;
                number(ui, o, &mut v, (range.0.round() as i64, range.1.round() as i64))
                    .then_some(toml::Value::Integer(v))
            }
            _ => match choices(o.expects) {
                Some(names) => choice(ui, o, value.as_ref(), &names),
                None => self.text(ui, o, value.as_ref()),
            },
        };
        match new {
            Some(v) => match self.settings.set(&o.name(), &v) {
                Ok(()) => true,
                Err(e) => {
                    self.status = e.to_string();
                    false
                }
            },
            None => false,
        }
    }

    /// A text field, applied when the user presses Enter or leaves it (checked as `--set`).
    fn text(
        &mut self,
        ui: &mut egui::Ui,
        o: &'static Declared,
        value: Option<&toml::Value>,
    ) -> Option<toml::Value> {
        let name = o.name();
        let shown = value.map(shown_text).unwrap_or_default();
        let text = self.edits.entry(name.clone()).or_insert_with(|| shown.clone());
        let r = ui.horizontal(|ui| {
            ui.label(o.key).on_hover_text(o.doc);
            ui.add(egui::TextEdit::singleline(text).hint_text(o.expects).desired_width(140.0))
        });
        let response = r.inner;
        if !response.has_focus() && !response.lost_focus() && *text != shown && !response.changed() {
            // Not being edited: follow the settings (a preset or a drop changed them).
            *text = shown.clone();
        }
        if response.lost_focus() && *text != shown {
            let typed = text.trim().to_string();
            if typed.is_empty() {
                return None;
            }
            return Some(settings::toml_value(&typed));
        }
        None
    }
}

/// A slider over the declared range, or a drag value where the range is too wide to slide.
fn number<T: egui::emath::Numeric>(ui: &mut egui::Ui, o: &Declared, v: &mut T, (lo, hi): (T, T)) -> bool {
    let wide = hi.to_f64() - lo.to_f64() > 1000.0;
    ui.horizontal(|ui| {
        let r = if wide {
            ui.add(egui::DragValue::new(v).range(lo..=hi).speed(0.1))
        } else {
            // Wide ranges from zero (α: 0 to 100) slide logarithmically.
            let log = lo.to_f64() >= 0.0 && hi.to_f64() - lo.to_f64() > 20.0;
            ui.add(egui::Slider::new(v, lo..=hi).clamping(egui::SliderClamping::Always).logarithmic(log))
        };
        ui.label(o.key);
        r.on_hover_text(o.doc).changed()
    })
    .inner
}

/// A choice among `names`.
fn choice(
    ui: &mut egui::Ui,
    o: &Declared,
    value: Option<&toml::Value>,
    names: &[String],
) -> Option<toml::Value> {
    let current = value.map(shown_text).unwrap_or_default();
    let mut picked = None;
    egui::ComboBox::from_label(o.key).selected_text(&current).show_ui(ui, |ui| {
        for n in names {
            if ui.selectable_label(*n == current, n).clicked() && *n != current {
                picked = Some(toml::Value::String(n.clone()));
            }
        }
    });
    picked
}

/// A value as the user would type it: `glossy`, `0.5,0.5`.
fn shown_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Array(items) => items.iter().map(shown_text).collect::<Vec<_>>().join(","),
        other => other.to_string(),
    }
}

/// The names a declaration lists ("auto, linear, srgb or signed"), when it is a list of
/// plain names.
pub fn choices(expects: &str) -> Option<Vec<String>> {
    let names: Vec<String> = expects.replace(" or ", ", ").split(", ").map(str::to_string).collect();
    let plain = |n: &String| {
        !n.is_empty() && n.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    };
    (names.len() >= 2 && names.iter().all(plain)).then_some(names)
}

/// The sections whose options `verb` uses, in declaration order.
fn sections(verb: Verb) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for o in settings::OPTIONS.iter().filter(|o| verb.uses(o) && shown(o)) {
        if !out.contains(&o.section) {
            out.push(o.section);
        }
    }
    out
}

/// Options the window sets itself (the picture size) are not controls.
fn shown(o: &Declared) -> bool {
    o.name() != "image.size"
}

/// The size of the picture area in pixels, at least 1x1.
pub fn area_size(width: f32, height: f32) -> Size {
    Size((width.round() as u32).max(1), (height.round() as u32).max(1))
}
