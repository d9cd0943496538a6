//! What Python hands in: meshes and normal images as numpy arrays, paths, and the
//! translation of both into the library's [`Input`].

use crate::{error, invalid};
use glam::Vec3;
use lightwarp::scene::normal_image::{self as ni, GreenAxis, NormalEncoding, NormalImageSpec, Pixels};
use lightwarp::{Input, Settings};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyUntypedArray};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// `obj` through `numpy.asarray`, with its dtype's kind and item size; only numbers.
fn as_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<(Bound<'py, PyUntypedArray>, u8, usize)> {
    let np = obj.py().import("numpy")?;
    let array =
        np.call_method1("asarray", (obj,)).map_err(|e| invalid(format!("{what}: not an array ({e})")))?;
    let array = array.cast_into::<PyUntypedArray>().map_err(|_| invalid(format!("{what}: not an array")))?;
    let dtype = array.dtype();
    let (kind, itemsize) = (dtype.kind(), dtype.itemsize());
    if !matches!(kind, b'f' | b'i' | b'u' | b'b') {
        return Err(invalid(format!("{what}: expected numbers, got dtype {dtype}")));
    }
    Ok((array, kind, itemsize))
}

/// The array's values as `T` (numpy's `dtype` name), in row-major order whatever its layout.
fn converted<T: numpy::Element + Copy>(
    array: &Bound<'_, PyUntypedArray>,
    dtype: &str,
    what: &str,
) -> PyResult<Vec<T>> {
    let values = array.call_method1("astype", (dtype,)).map_err(|e| invalid(format!("{what}: {e}")))?;
    let values = values.cast_into::<PyArrayDyn<T>>().map_err(|_| invalid(format!("{what}: not numeric")))?;
    let data = values.readonly().as_array().iter().copied().collect();
    Ok(data)
}

/// An array's values as f64 in row-major order, with its shape and dtype kind, read through
/// `numpy.asarray` (so lists and any array-like work). `what` names it in errors.
struct Values {
    shape: Vec<usize>,
    /// numpy's kind: b'f' float, b'i' signed, b'u' unsigned, b'b' bool.
    kind: u8,
    /// Bytes per element.
    itemsize: usize,
    data: Vec<f64>,
}

impl Values {
    fn read(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Values> {
        let (array, kind, itemsize) = as_array(obj, what)?;
        let shape = array.shape().to_vec();
        let data = converted::<f64>(&array, "float64", what)?;
        Ok(Values { shape, kind, itemsize, data })
    }

    /// Checks the shape against `want` (None: any length on that axis), naming the expected one.
    fn expect_shape(&self, what: &str, want: &[Option<usize>], expected: &str) -> PyResult<()> {
        let fits = self.shape.len() == want.len()
            && self.shape.iter().zip(want).all(|(s, w)| w.is_none_or(|w| *s == w));
        if fits {
            Ok(())
        } else {
            Err(invalid(format!("{what}: expected an array of shape {expected}, got {}", self.shape_text())))
        }
    }

    /// The shape as Python writes it: (3, 2), (5,).
    fn shape_text(&self) -> String {
        let dims: Vec<String> = self.shape.iter().map(usize::to_string).collect();
        match dims.len() {
            1 => format!("({},)", dims[0]),
            _ => format!("({})", dims.join(", ")),
        }
    }

    /// Refuses NaN and infinities, naming the first.
    fn expect_finite(&self, what: &str) -> PyResult<()> {
        match self.data.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(invalid(format!("{what}: value {} (element {i}) is not finite", self.data[i]))),
            None => Ok(()),
        }
    }

    /// Rows of three as vectors.
    fn vec3s(&self) -> Vec<Vec3> {
        self.data.chunks_exact(3).map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)).collect()
    }

    /// The values over the dtype's range: integers (the CLI's 8- and 16-bit encodings) over
    /// their maximum, floats and booleans as they are.
    fn unit(&self, what: &str) -> PyResult<Vec<f64>> {
        let max = match (self.kind, self.itemsize) {
            (b'u', 1) => 255.0,
            (b'u', 2) => 65535.0,
            (b'f' | b'b', _) => 1.0,
            _ => return Err(invalid(format!("{what}: expected uint8, uint16 or float values"))),
        };
        Ok(self.data.iter().map(|v| v / max).collect())
    }
}

/// `lightwarp.Mesh(vertices, faces, normals=None, colors=None)`: a triangle mesh from arrays,
/// checked and welded as a file is.
#[pyclass(module = "lightwarp", frozen)]
pub struct Mesh {
    pub(crate) mesh: Arc<lightwarp::scene::Mesh>,
}

#[pymethods]
impl Mesh {
    /// vertices: (N, 3) floats; faces: (M, 3) integers indexing them; normals: (N, 3) floats;
    /// colors: (N, 3) linear RGB in [0, 1], or uint8 sRGB.
    #[new]
    #[pyo3(signature = (vertices, faces, normals=None, colors=None))]
    fn new(
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        colors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Mesh> {
        let rows = |obj: &Bound<'_, PyAny>, what: &str| -> PyResult<Values> {
            let v = Values::read(obj, what)?;
            v.expect_shape(what, &[None, Some(3)], "(N, 3)")?;
            v.expect_finite(what)?;
            Ok(v)
        };
        let positions = rows(vertices, "vertices")?.vec3s();
        let faces = face_indices(faces)?;
        let normals = normals.map(|n| rows(n, "normals")).transpose()?.map(|n| n.vec3s());
        let colors = match colors {
            Some(c) => {
                let c = rows(c, "colors")?;
                // Integers are sRGB, as in pictures; floats are linear.
                let srgb = c.kind == b'u';
                let unit: Vec<Vec3> = Values { data: c.unit("colors")?, ..c }.vec3s();
                Some(if srgb {
                    unit.into_iter().map(|v| v.map(lightwarp::color::srgb_to_linear)).collect()
                } else {
                    unit
                })
            }
            None => None,
        };
        let mesh = py
            .detach(|| lightwarp::scene::Mesh::from_arrays(positions, faces, normals, colors))
            .map_err(error)?;
        Ok(Mesh { mesh: Arc::new(mesh) })
    }

    /// Vertices after welding.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.mesh.positions.len()
    }

    /// Triangles after dropping degenerate ones.
    #[getter]
    fn face_count(&self) -> usize {
        self.mesh.triangle_count()
    }

    fn __repr__(&self) -> String {
        format!("lightwarp.Mesh({} vertices, {} faces)", self.vertex_count(), self.face_count())
    }
}

/// (M, 3) integer indices; each must fit the library's u32 indices.
fn face_indices(faces: &Bound<'_, PyAny>) -> PyResult<Vec<[u32; 3]>> {
    let (array, kind, _) = as_array(faces, "faces")?;
    let shape = array.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        let v = Values { shape, kind, itemsize: 0, data: vec![] };
        return Err(invalid(format!("faces: expected an array of shape (M, 3), got {}", v.shape_text())));
    }
    if !matches!(kind, b'i' | b'u') {
        return Err(invalid("faces: expected integer indices"));
    }
    let data = converted::<i64>(&array, "int64", "faces")?;
    if let Some(i) = data.iter().position(|&v| !(0..u32::MAX as i64).contains(&v)) {
        return Err(invalid(format!("faces: index {} (face {}) is out of range", data[i], i / 3)));
    }
    Ok(data.chunks_exact(3).map(|c| [c[0] as u32, c[1] as u32, c[2] as u32]).collect())
}

/// A normal image array as the library's pixels: sides checked before any copy, values
/// converted once to f32 and scaled as the CLI scales 8- and 16-bit files.
fn normal_pixels(array: &Bound<'_, PyAny>) -> PyResult<Pixels> {
    let what = "normal image";
    let (array, kind, itemsize) = as_array(array, what)?;
    let shape = array.shape().to_vec();
    let text = Values { shape: shape.clone(), kind, itemsize, data: vec![] }.shape_text();
    let [h, w, c] = shape[..] else {
        return Err(invalid(format!(
            "{what}: expected an array of shape (H, W, 3) or (H, W, 4), got {text}"
        )));
    };
    if !(3..=4).contains(&c) {
        return Err(invalid(format!(
            "{what}: expected an array of shape (H, W, 3) or (H, W, 4), got {text}"
        )));
    }
    let max_side = lightwarp::engine::MAX_SIDE as usize;
    if w == 0 || h == 0 || w > max_side || h > max_side {
        return Err(invalid(format!("{what}: {w}x{h} pixels; each side must be 1 to {max_side}")));
    }
    let scale = match (kind, itemsize) {
        (b'u', 1) => 255.0,
        (b'u', 2) => 65535.0,
        (b'f', _) => 1.0,
        (b'b', _) => {
            return Err(invalid(format!("{what}: expected uint8, uint16 or float values, got booleans")))
        }
        _ => return Err(invalid(format!("{what}: expected uint8, uint16 or float values"))),
    };
    let values = converted::<f32>(&array, "float32", what)?;
    let raw = values
        .chunks_exact(c)
        .map(|p| [p[0] / scale, p[1] / scale, p[2] / scale, if c == 4 { p[3] / scale } else { 1.0 }])
        .collect();
    Ok(Pixels { width: w as u32, height: h as u32, raw, is_float: kind == b'f', has_alpha: c == 4 })
}

/// The value of setting `key` named `text` (an encoding or green axis), checked as the CLI
/// checks `--set key=text`.
fn named_setting<T>(key: &str, text: &str, get: impl Fn(&Settings) -> T) -> PyResult<T> {
    let mut s = Settings::default();
    s.set(key, &toml::Value::String(text.to_string())).map_err(error)?;
    Ok(get(&s))
}

/// `lightwarp.NormalImage(array, mask=None, albedo=None, depth=None, encoding="auto",
/// green="auto")`: a picture of view-space normals, decoded as the CLI decodes a file.
#[pyclass(module = "lightwarp", frozen)]
pub struct NormalImage {
    pub(crate) image: Arc<ni::NormalImage>,
}

#[pymethods]
impl NormalImage {
    /// array: (H, W, 3) or (H, W, 4) uint8, uint16 or float; mask: (H, W), surface where
    /// ≥ 0.5 of the dtype's range (or True); albedo: (H, W, 3 or 4), uint8/uint16 sRGB or
    /// float linear; depth: (H, W) floats in image heights, ≤ 0 is background.
    #[new]
    #[pyo3(signature = (array, mask=None, albedo=None, depth=None, encoding="auto", green="auto"))]
    fn new(
        py: Python<'_>,
        array: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
        albedo: Option<&Bound<'_, PyAny>>,
        depth: Option<&Bound<'_, PyAny>>,
        encoding: &str,
        green: &str,
    ) -> PyResult<NormalImage> {
        let encoding = named_setting("normal_image.encoding", encoding, |s| s.normal_image.encoding)?;
        let green = named_setting("normal_image.green", green, |s| s.normal_image.green)?;
        let pixels = normal_pixels(array)?;
        let (width, height) = (pixels.width, pixels.height);
        let (h, w) = (height as usize, width as usize);
        let plane = |obj: &Bound<'_, PyAny>, what: &str| -> PyResult<Vec<f64>> {
            let p = Values::read(obj, what)?;
            p.expect_shape(what, &[Some(h), Some(w)], &format!("({h}, {w})"))?;
            p.expect_finite(what)?;
            Ok(p.data.clone())
        };
        let mask = match mask {
            Some(m) => {
                let m = Values::read(m, "mask")?;
                m.expect_shape("mask", &[Some(h), Some(w)], &format!("({h}, {w})"))?;
                Some(m.unit("mask")?.iter().map(|&v| v >= 0.5).collect())
            }
            None => None,
        };
        let depth =
            depth.map(|d| plane(d, "depth")).transpose()?.map(|d| d.iter().map(|&v| v as f32).collect());
        let albedo = match albedo {
            Some(a) => {
                let a = Values::read(a, "albedo")?;
                let ac = a.shape.get(2).copied().unwrap_or(0);
                a.expect_shape(
                    "albedo",
                    &[Some(h), Some(w), Some(ac)],
                    &format!("({h}, {w}, 3) or ({h}, {w}, 4)"),
                )?;
                if !(3..=4).contains(&ac) {
                    return Err(invalid(format!(
                        "albedo: expected an array of shape ({h}, {w}, 3) or ({h}, {w}, 4), got {}",
                        a.shape_text()
                    )));
                }
                a.expect_finite("albedo")?;
                let unit = a.unit("albedo")?;
                let rgb = unit.chunks_exact(ac).map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]);
                Some(ni::albedo_from(rgb, a.kind == b'f'))
            }
            None => None,
        };
        let image = py
            .detach(|| ni::NormalImage::from_pixels(pixels, encoding, green, mask, depth, albedo))
            .map_err(error)?;
        Ok(NormalImage { image: Arc::new(image) })
    }

    /// Reads a normal image file (PNG, WebP or EXR) with its optional companion files, as
    /// `--normals`, `--mask`, `--albedo` and `--depth` do.
    #[staticmethod]
    #[pyo3(signature = (normals, mask=None, albedo=None, depth=None, encoding="auto", green="auto"))]
    fn open(
        py: Python<'_>,
        normals: PathBuf,
        mask: Option<PathBuf>,
        albedo: Option<PathBuf>,
        depth: Option<PathBuf>,
        encoding: &str,
        green: &str,
    ) -> PyResult<NormalImage> {
        let encoding = named_setting("normal_image.encoding", encoding, |s| s.normal_image.encoding)?;
        let green = named_setting("normal_image.green", green, |s| s.normal_image.green)?;
        let spec = NormalImageSpec { normals, mask, albedo, depth, encoding, green };
        let image = py.detach(|| ni::NormalImage::load(&spec)).map_err(error)?;
        Ok(NormalImage { image: Arc::new(image) })
    }

    /// (width, height) in pixels.
    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.image.width, self.image.height)
    }

    /// The encoding used: "linear", "srgb" or "signed" (guessed when given "auto").
    #[getter]
    fn encoding(&self) -> &'static str {
        match self.image.encoding {
            NormalEncoding::Srgb => "srgb",
            NormalEncoding::Signed => "signed",
            NormalEncoding::Linear | NormalEncoding::Auto => "linear",
        }
    }

    /// The green convention used: "up" or "down" (guessed when given "auto").
    #[getter]
    fn green(&self) -> &'static str {
        match self.image.green {
            GreenAxis::Down => "down",
            GreenAxis::Up | GreenAxis::Auto => "up",
        }
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.size();
        format!("lightwarp.NormalImage({w}x{h}, {} normals, green {})", self.encoding(), self.green())
    }
}

/// What a render call's `input` names: a path (a picture is a normal image, anything else a
/// mesh file), a `Mesh`, a `NormalImage`, or None for the built-in bunny.
pub fn input(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Input> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Input::BuiltIn);
    };
    if let Ok(m) = obj.cast::<Mesh>() {
        return Ok(Input::MeshData(m.get().mesh.clone()));
    }
    if let Ok(n) = obj.cast::<NormalImage>() {
        return Ok(Input::NormalImageData(n.get().image.clone()));
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => Ok(Input::from_path(&path)),
        Err(_) => Err(invalid(format!(
            "input: expected a path, a lightwarp.Mesh or a lightwarp.NormalImage, got {}",
            obj.get_type().name()?
        ))),
    }
}
