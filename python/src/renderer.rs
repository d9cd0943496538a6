//! `lightwarp.Renderer`: one device with its compiled pipelines, and the three verbs. Each
//! call makes its settings as the CLI does (defaults < style < settings dict < size), then
//! runs the library's frame function with the GIL released.

use crate::outputs::{self, Frame};
use crate::{error, inputs, invalid};
use lightwarp::pipeline::{self, Extras, ViewSpec};
use lightwarp::{style, BackendChoice, Engine, Input, Settings, Verb};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyString, PyTuple};
use std::sync::Arc;

/// `lightwarp.Renderer(backend="auto")`: opens a device once ("auto", "vulkan", "gl",
/// "metal" or "dx12"); every call on it reuses its pipelines and the last mesh and
/// environment it prepared. Safe to share between threads.
#[pyclass(module = "lightwarp", frozen)]
pub struct Renderer {
    engine: Arc<Engine>,
}

/// How deep a setting's lists may nest (the deepest setting is a list of numbers).
const MAX_NESTING: usize = 4;

/// A Python value as the TOML value a preset would hold (numpy scalars included).
fn toml_value(key: &str, v: &Bound<'_, PyAny>, depth: usize) -> PyResult<toml::Value> {
    let numpy_kind =
        v.getattr("dtype").and_then(|d| d.getattr("kind")).and_then(|k| k.extract::<String>()).ok();
    if v.is_instance_of::<PyBool>() || numpy_kind.as_deref() == Some("b") {
        return Ok(toml::Value::Boolean(v.is_truthy()?));
    }
    if v.is_instance_of::<PyInt>() || numpy_kind.as_deref().is_some_and(|k| k == "i" || k == "u") {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.cast::<PyString>() {
        let text = s.to_str().map_err(|_| invalid(format!("{key}: the text is not valid Unicode")))?;
        return Ok(toml::Value::String(text.to_string()));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        if depth >= MAX_NESTING {
            return Err(invalid(format!("{key}: lists nest too deep")));
        }
        let items =
            v.try_iter()?.map(|item| toml_value(key, &item?, depth + 1)).collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    Err(invalid(format!("{key}: expected a number, bool, string or list, got {}", v.get_type().name()?)))
}

/// Applies `{"section": {"key": value}}` (or `{"section.key": value}`) as `--set` would, with
/// the library's messages; returns the keys the verb does not use.
fn apply_settings(s: &mut Settings, settings: &Bound<'_, PyDict>, verb: Verb) -> PyResult<Vec<String>> {
    let mut entries = Vec::new();
    for (k, v) in settings.iter() {
        let k: String =
            k.extract().map_err(|_| invalid("settings: keys must be strings of valid Unicode"))?;
        match v.cast::<PyDict>() {
            Ok(table) => {
                for (key, value) in table.iter() {
                    let key: String = key
                        .extract()
                        .map_err(|_| invalid(format!("settings['{k}']: keys must be strings")))?;
                    entries.push((format!("{k}.{key}"), value));
                }
            }
            Err(_) => entries.push((k, v)),
        }
    }
    let mut unused = Vec::new();
    for (name, value) in entries {
        s.set(&name, &toml_value(&name, &value, 0)?).map_err(error)?;
        if lightwarp::settings::option(&name).is_some_and(|o| !verb.uses(o)) {
            unused.push(name);
        }
    }
    Ok(unused)
}

/// `(width, height)`: two whole numbers (a tuple, a list or any sequence of two).
fn size_of(size: &Bound<'_, PyAny>) -> PyResult<(i64, i64)> {
    let bad = || invalid("size: expected (width, height) in pixels");
    let items: Vec<Bound<'_, PyAny>> =
        size.try_iter().map_err(|_| bad())?.collect::<PyResult<_>>().map_err(|_| bad())?;
    match items.as_slice() {
        [w, h] if !w.is_instance_of::<PyBool>() && !h.is_instance_of::<PyBool>() => {
            Ok((w.extract().map_err(|_| bad())?, h.extract().map_err(|_| bad())?))
        }
        _ => Err(bad()),
    }
}

/// A style: a preset name or a path to a TOML file.
fn style_of(style: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    match style.filter(|s| !s.is_none()) {
        None => Ok(None),
        Some(s) => match s.extract::<std::path::PathBuf>() {
            Ok(p) => p
                .into_os_string()
                .into_string()
                .map(Some)
                .map_err(|_| invalid("style: the name is not valid Unicode")),
            Err(_) => {
                Err(invalid(format!("style: expected a preset name or a path, got {}", s.get_type().name()?)))
            }
        },
    }
}

/// Issues `message` as a Python `UserWarning`.
fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    PyErr::warn(py, &category, &std::ffi::CString::new(message).unwrap_or_default(), 1)
}

/// One call's translated arguments: the verb that runs, its settings and the view.
struct Job {
    verb: Verb,
    settings: Settings,
    view: ViewSpec,
}

impl Job {
    /// The settings of `typed` as the CLI makes them: the style (a style for another verb
    /// runs that verb under `render`), then the dict, then the size.
    fn new(
        py: Python<'_>,
        typed: Verb,
        input: Option<&Bound<'_, PyAny>>,
        style_name: Option<&Bound<'_, PyAny>>,
        size: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Job> {
        let input: Input = inputs::input(input)?;
        let preset = style_of(style_name)?.as_deref().map(style::load).transpose().map_err(error)?;
        let verb = style::verb_for(typed, preset.as_ref());
        let mut s = Settings::default();
        if let Some(p) = &preset {
            let skipped = p.apply(&mut s, verb).map_err(error)?;
            if !skipped.is_empty() {
                let (name, own) = (&p.name, p.verb.name());
                warn(
                    py,
                    &format!(
                        "style '{name}' is for `{own}`: {} do not apply to `{}` (ignored)",
                        skipped.join(", "),
                        verb.name()
                    ),
                )?;
            }
        }
        if let Some(settings) = settings {
            let unused = apply_settings(&mut s, settings, verb)?;
            if !unused.is_empty() {
                warn(
                    py,
                    &format!("settings {} do not apply to `{}` (ignored)", unused.join(", "), verb.name()),
                )?;
            }
        }
        if let Some(size) = size.filter(|s| !s.is_none()) {
            let (w, h) = size_of(size)?;
            s.set("image.size", &toml::Value::String(format!("{w}x{h}"))).map_err(error)?;
        }
        let view = s.view(&input, None, None).map_err(error)?;
        Ok(Job { verb, settings: s, view })
    }

    /// Runs the job: the library's frame of the verb, with `extras`.
    fn run(&self, engine: &Engine, extras: Extras) -> lightwarp::Result<pipeline::Frame> {
        pipeline::frame(engine, self.verb, &self.settings, &self.view, extras)
    }
}

type Args<'a, 'py> = (
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyDict>>,
);

impl Renderer {
    /// Translates, runs `verb` with the GIL released, and hands the frame with its finished
    /// picture to `done`.
    fn call<'py, T>(
        &self,
        py: Python<'py>,
        typed: Verb,
        (input, style, size, settings): Args<'_, 'py>,
        extras: Extras,
        done: impl FnOnce(Python<'py>, &Job, pipeline::Frame, image::RgbaImage) -> PyResult<T>,
    ) -> PyResult<T> {
        let job = Job::new(py, typed, input, style, size, settings)?;
        let engine = &self.engine;
        let (frame, picture) = py
            .detach(|| {
                let frame = job.run(engine, extras)?;
                let picture = frame.finished(&job.view);
                Ok((frame, picture))
            })
            .map_err(error)?;
        for w in &frame.warnings {
            warn(py, w)?;
        }
        done(py, &job, frame, picture)
    }
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (backend="auto"))]
    fn new(py: Python<'_>, backend: &str) -> PyResult<Renderer> {
        let choice: BackendChoice = backend.parse().map_err(error)?;
        let engine = py.detach(|| Engine::new(choice)).map_err(error)?;
        Ok(Renderer { engine: Arc::new(engine) })
    }

    /// The adapter, its backend and driver, as `lightwarp info` names it.
    #[getter]
    fn adapter(&self) -> String {
        self.engine.gpu.describe()
    }

    /// Warped lighting (the `render` verb): the picture as an (H, W, 4) uint8 array equal
    /// to the PNG `lightwarp render` writes with the same input, style, size and settings.
    #[pyo3(signature = (input=None, style=None, size=None, settings=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        input: Option<&Bound<'py, PyAny>>,
        style: Option<&Bound<'py, PyAny>>,
        size: Option<&Bound<'py, PyAny>>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = (input, style, size, settings);
        self.call(py, Verb::Render, args, Extras::default(), |py, _, _, picture| {
            Ok(outputs::picture(py, picture)?.into_any())
        })
    }

    /// A curvature view: a dict holding "picture" ((H, W, 4) uint8, as `lightwarp
    /// curvature` writes it) and the descriptor's channels by raw EXR name ("depth", "nx",
    /// "ny", "nz", "coverage", "ws", "wc", "ku", "kv", "ux", "uy", "H"), (H, W) float32.
    #[pyo3(signature = (input=None, style=None, size=None, settings=None))]
    fn curvature<'py>(
        &self,
        py: Python<'py>,
        input: Option<&Bound<'py, PyAny>>,
        style: Option<&Bound<'py, PyAny>>,
        size: Option<&Bound<'py, PyAny>>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let extras = Extras { descriptor: true, ..Default::default() };
        self.call(py, Verb::Curvature, (input, style, size, settings), extras, |py, _, frame, picture| {
            let dict = outputs::descriptor(py, frame.descriptor)?;
            dict.set_item("picture", outputs::picture(py, picture)?)?;
            Ok(dict)
        })
    }

    /// Line drawing (the `lines` verb): the polylines as a list of `lightwarp.Line`, in
    /// output pixels.
    #[pyo3(signature = (input=None, style=None, size=None, settings=None))]
    fn lines<'py>(
        &self,
        py: Python<'py>,
        input: Option<&Bound<'py, PyAny>>,
        style: Option<&Bound<'py, PyAny>>,
        size: Option<&Bound<'py, PyAny>>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyList>> {
        self.call(py, Verb::Lines, (input, style, size, settings), Extras::default(), |py, _, frame, _| {
            outputs::lines(py, &frame.lines)
        })
    }

    /// Everything one call of `verb` ("render", "curvature" or "lines") makes, as a
    /// `lightwarp.Frame`: picture, linear radiance and occlusion (renders), descriptor channels
    /// (curvature views), lines and the SVG document.
    #[pyo3(signature = (input=None, verb="render", style=None, size=None, settings=None))]
    fn frame<'py>(
        &self,
        py: Python<'py>,
        input: Option<&Bound<'py, PyAny>>,
        verb: &str,
        style: Option<&Bound<'py, PyAny>>,
        size: Option<&Bound<'py, PyAny>>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Frame> {
        let typed = match Verb::named(verb) {
            Some(v @ (Verb::Render | Verb::Curvature | Verb::Lines)) => v,
            _ => return Err(invalid(format!("verb '{verb}': expected render, curvature or lines"))),
        };
        let extras = Extras { lines: true, radiance: true, descriptor: true };
        self.call(py, typed, (input, style, size, settings), extras, |py, job, mut frame, picture| {
            let size = frame.picture.dimensions();
            let svg = py.detach(|| frame.svg(&job.view)).map_err(error)?;
            let radiance = frame.radiance.take().map(|r| outputs::radiance(py, r, size)).transpose()?;
            let occlusion = frame.occlusion.take().map(|a| outputs::plane(py, a, size)).transpose()?;
            let channels = outputs::descriptor(py, frame.descriptor.take())?;
            Ok(Frame {
                verb: frame.verb.name(),
                picture: outputs::picture(py, picture)?.unbind(),
                radiance: radiance.map(Bound::unbind),
                occlusion: occlusion.map(Bound::unbind),
                channels: channels.unbind(),
                lines: outputs::lines(py, &frame.lines)?.unbind(),
                svg,
                warnings: frame.warnings,
            })
        })
    }
}
