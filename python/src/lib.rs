//! `hodge._hodge`: the native half of the Python package `hodge`.
//!
//! This module holds no mathematics: it checks and converts NumPy arrays, calls the `hodge`
//! crate (mostly through [`hodge::Surface`]) without the GIL, and hands the results back as
//! NumPy arrays (sparse matrices as their compressed-column arrays, which `hodge/__init__.py`
//! wraps in `scipy.sparse.csc_array` without a copy). Every error of the crate becomes
//! `hodge.HodgeError` (a `ValueError`) with the crate's message; a panic becomes a
//! `RuntimeError` instead of aborting the interpreter.
//!
//! Conventions are the crate's: L is positive semidefinite (libigl's `cotmatrix` is −L) and
//! weak (integrated), as are the masses and angle defects; H, K and M⁻¹L are pointwise.
//!
//! Files: `functions` (the module's functions: files, the one-off operators from arrays, solves
//! with a user's operator), `mesh` (the `Mesh` class), `flow` (the `Flow` class), `arrays` (the
//! NumPy checks and conversions); here, the errors, the GIL-free runner and the module.

mod arrays;
mod flow;
mod functions;
mod mesh;

use hodge::geometry::DegeneratePolicy;
use hodge::intrinsic::LaplacianKind;
use hodge::operators::MassKind;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::AssertUnwindSafe;

/// Rust's allocations in the extension (meshes, operators, results handed to NumPy without a
/// copy) on huge pages from 4 MiB on: the crate's memory policy (`hodge::memory`).
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

create_exception!(
    _hodge,
    HodgeError,
    PyValueError,
    "Bad input to hodge (a shape, an index, a coordinate, a file, a parameter): the message names the argument or file and the element."
);

fn err(msg: impl Into<String>) -> PyErr {
    HodgeError::new_err(msg.into())
}

fn hodge_err(e: hodge::Error) -> PyErr {
    err(e.to_string())
}

/// Run `f` without the GIL (so other Python threads run meanwhile); the crate's errors become
/// `HodgeError`, a panic a `RuntimeError`.
fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> hodge::Result<T> + Send) -> PyResult<T> {
    match py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(hodge_err(e)),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "hodge internal error (please report): {msg}"
            )))
        }
    }
}

fn policy(name: &str) -> PyResult<DegeneratePolicy> {
    name.parse().map_err(hodge_err)
}

fn laplacian_kind(name: &str) -> PyResult<LaplacianKind> {
    name.parse::<LaplacianKind>().map_err(hodge_err)
}

fn mass_kind(name: &str) -> PyResult<MassKind> {
    name.parse().map_err(hodge_err)
}

/// The `--json` object of the CLI: `value` with `input` and `hodge_version`.
fn envelope(input: &str, value: &impl serde::Serialize) -> PyResult<serde_json::Value> {
    hodge::report::json_envelope(input, value).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

fn json<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[pymodule]
fn _hodge(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HodgeError", m.py().get_type::<HodgeError>())?;
    m.add("__version__", hodge::export::HODGE_VERSION)?;
    m.add("CONVENTION", hodge::export::CONVENTION)?;
    m.add("DEFAULT_SAMPLES", hodge::steiner::DEFAULT_SAMPLES)?;
    m.add_function(wrap_pyfunction!(functions::read, m)?)?;
    m.add_function(wrap_pyfunction!(functions::builtin, m)?)?;
    m.add_function(wrap_pyfunction!(functions::write, m)?)?;
    m.add_function(wrap_pyfunction!(functions::cotan_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(functions::mass, m)?)?;
    m.add_function(wrap_pyfunction!(functions::solve_with_operator, m)?)?;
    m.add_function(wrap_pyfunction!(functions::robust_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(functions::_time_rust_job, m)?)?;
    m.add_function(wrap_pyfunction!(functions::default_mass, m)?)?;
    m.add_class::<mesh::Mesh>()?;
    m.add_class::<flow::Flow>()?;
    Ok(())
}
