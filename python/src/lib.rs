//! `lightwarp` for Python: a front end that translates Python values (paths, numpy arrays,
//! dicts of settings) into the library's inputs and settings, calls the library with the GIL
//! released, and hands the results back as numpy arrays that own the Rust buffers.

use pyo3::create_exception;
use pyo3::prelude::*;

mod inputs;
mod outputs;
mod renderer;

create_exception!(
    lightwarp,
    Error,
    pyo3::exceptions::PyValueError,
    "Bad input, settings or device: the message is the one the command line prints."
);

/// A library error as `lightwarp.Error`, with the CLI's message.
pub(crate) fn error(e: lightwarp::Error) -> PyErr {
    Error::new_err(e.to_string())
}

/// A front-end message (wrong shape, dtype or type) as `lightwarp.Error`.
pub(crate) fn invalid(message: impl Into<String>) -> PyErr {
    Error::new_err(message.into())
}

#[pymodule]
fn _lightwarp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<inputs::Mesh>()?;
    m.add_class::<inputs::NormalImage>()?;
    m.add_class::<renderer::Renderer>()?;
    m.add_class::<outputs::Frame>()?;
    m.add_class::<outputs::Line>()?;
    Ok(())
}
