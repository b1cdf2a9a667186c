//! The GPU bindings of a build without the `gpu` feature: the same names, no adapter, and
//! every GPU render raising one `RuntimeError` that says how to get the backend.
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

const MISSING: &str = "this gridweave was built without the GPU backend (cargo feature 'gpu'); \
                       install a build with it or use backend='cpu'";

/// The error every GPU entry point of this build raises.
pub(crate) fn missing() -> PyErr {
    PyRuntimeError::new_err(MISSING)
}

/// No adapters in a build without the backend.
#[pyfunction]
fn gpu_adapters(py: Python<'_>) -> Vec<Bound<'_, PyDict>> {
    let _ = py;
    Vec::new()
}

#[pyfunction]
#[pyo3(signature = (*_args, **_kwargs))]
fn gpu_adapter(_args: &Bound<'_, PyTuple>, _kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    Err(missing())
}

#[pyfunction]
#[pyo3(signature = (*_args, **_kwargs))]
fn gpu_interleave(_args: &Bound<'_, PyTuple>, _kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    Err(missing())
}

#[pyfunction]
#[pyo3(signature = (*_args, **_kwargs))]
fn gpu_render_triangles(
    _args: &Bound<'_, PyTuple>,
    _kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    Err(missing())
}

#[pyfunction]
#[pyo3(signature = (*_args, **_kwargs))]
fn gpu_render_volume(
    _args: &Bound<'_, PyTuple>,
    _kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    Err(missing())
}

#[pyfunction]
#[pyo3(signature = (*_args, **_kwargs))]
fn gpu_radiosity(_args: &Bound<'_, PyTuple>, _kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    Err(missing())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(gpu_radiosity, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_adapters, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_adapter, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_interleave, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_render_triangles, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_render_volume, m)?)?;
    Ok(())
}
