//! What Python gets back: numpy arrays that take over the library's buffers (no copy), lines
//! as point arrays, and whole frames.

use lightwarp::lines::Polyline;
use lightwarp::{Descriptor, GBuffer};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// An sRGB8 RGBA picture as an (H, W, 4) uint8 array that owns the picture's buffer.
pub fn picture<'py>(py: Python<'py>, image: image::RgbaImage) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let (w, h) = image.dimensions();
    PyArray1::from_vec(py, image.into_raw()).reshape([h as usize, w as usize, 4])
}

/// Linear RGBA per pixel as an (H, W, 4) float32 array.
pub fn radiance<'py>(
    py: Python<'py>,
    rgba: Vec<[f32; 4]>,
    (w, h): (u32, u32),
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    // Same alignment, four floats a pixel: the buffer is reinterpreted, not copied.
    let flat: Vec<f32> = bytemuck::allocation::try_cast_vec(rgba).unwrap_or_else(|(_, v)| v.concat());
    PyArray1::from_vec(py, flat).reshape([h as usize, w as usize, 4])
}

/// One float per pixel as an (H, W) float32 array that owns the buffer.
pub fn plane<'py>(
    py: Python<'py>,
    values: Vec<f32>,
    (w, h): (u32, u32),
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    PyArray1::from_vec(py, values).reshape([h as usize, w as usize])
}

/// The descriptor's channels by their raw EXR names, each an (H, W) float32 array (an
/// empty dict without a descriptor).
pub fn descriptor<'py>(
    py: Python<'py>,
    descriptor: Option<(GBuffer, Descriptor)>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    if let Some((gb, desc)) = descriptor {
        let (w, h) = (gb.width as usize, gb.height as usize);
        for (name, values) in lightwarp::export::raw_channels(&gb, &desc) {
            dict.set_item(name, PyArray1::from_vec(py, values).reshape([h, w])?)?;
        }
    }
    Ok(dict)
}

/// One polyline: `points` (K, 2) float32 in output pixels (x right, y down), its `kind`
/// ("silhouette", "crease", "ridge", "valley" or "suggestive") and whether it is `closed`
/// (the last point joins the first, which is not repeated).
#[pyclass(module = "lightwarp", frozen)]
pub struct Line {
    /// (K, 2) float32 points in output pixels.
    #[pyo3(get)]
    points: Py<PyArray2<f32>>,
    /// The line's kind.
    #[pyo3(get)]
    kind: &'static str,
    /// Whether the last point joins the first.
    #[pyo3(get)]
    closed: bool,
}

#[pymethods]
impl Line {
    fn __len__(&self) -> usize {
        Python::attach(|py| self.points.bind(py).shape()[0])
    }

    fn __repr__(&self) -> String {
        let shape = if self.closed { "closed" } else { "open" };
        format!("lightwarp.Line({}, {shape}, {} points)", self.kind, self.__len__())
    }
}

/// Polylines as a list of `Line`.
pub fn lines<'py>(py: Python<'py>, lines: &[Polyline]) -> PyResult<Bound<'py, PyList>> {
    let items = lines.iter().map(|l| {
        let flat: Vec<f32> = l.points.iter().flat_map(|p| [p.x, p.y]).collect();
        let points = PyArray1::from_vec(py, flat).reshape([l.points.len(), 2])?.unbind();
        Py::new(py, Line { points, kind: l.kind.name(), closed: l.closed })
    });
    PyList::new(py, items.collect::<PyResult<Vec<_>>>()?)
}

/// Everything one call makes (`Renderer.frame`): the finished picture, and what the verb has
/// beyond it.
#[pyclass(module = "lightwarp", frozen)]
pub struct Frame {
    /// "render", "curvature" or "lines": the verb that ran (a style for another verb runs
    /// that verb, as on the command line).
    #[pyo3(get)]
    pub verb: &'static str,
    /// The picture as the CLI writes it to PNG: (H, W, 4) uint8, sRGB, straight alpha.
    #[pyo3(get)]
    pub picture: Py<PyArray3<u8>>,
    /// Linear radiance (H, W, 4) float32 before tone mapping (renders), else None.
    #[pyo3(get)]
    pub radiance: Option<Py<PyArray3<f32>>>,
    /// Ambient occlusion (H, W) float32, premultiplied by coverage like the radiance
    /// (renders with `occlusion.mode` on), else None.
    #[pyo3(get)]
    pub occlusion: Option<Py<PyArray2<f32>>>,
    /// The descriptor's channels by raw EXR name (curvature views), else an empty dict.
    #[pyo3(get)]
    pub channels: Py<PyDict>,
    /// The polylines found, in output pixels.
    #[pyo3(get)]
    pub lines: Py<PyList>,
    /// The SVG document the CLI writes for `-o x.svg`.
    #[pyo3(get)]
    pub svg: String,
    /// Warnings for the user (also issued through Python's `warnings`).
    #[pyo3(get)]
    pub warnings: Vec<String>,
}

#[pymethods]
impl Frame {
    fn __repr__(&self) -> String {
        Python::attach(|py| {
            let shape = self.picture.bind(py).shape().to_vec();
            format!(
                "lightwarp.Frame({}, {}x{}, {} lines)",
                self.verb,
                shape[1],
                shape[0],
                self.lines.bind(py).len()
            )
        })
    }
}
