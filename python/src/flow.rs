//! `Flow`: a running smoothing flow.

use crate::{arrays, err, run};
use arrays::points;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A running smoothing flow (hodge::flow::Flow; behind a mutex so that the class is Sync).
#[pyclass(module = "hodge._hodge")]
pub(crate) struct Flow {
    pub(crate) inner: std::sync::Mutex<hodge::flow::Flow>,
}

impl Flow {
    /// The flow, or an error if another thread is stepping it (waiting for the lock while
    /// holding the GIL could deadlock with that thread's return from its step).
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, hodge::flow::Flow>> {
        match self.inner.try_lock() {
            Ok(g) => Ok(g),
            // A panic inside a step is caught by `run` with the flow unchanged.
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => {
                Err(err("this flow is being stepped by another thread"))
            }
        }
    }
}

#[pymethods]
impl Flow {
    /// One step: (report dict, V after the step). On error the flow keeps its last state.
    fn step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let mut guard = self.lock()?;
        let f: &mut hodge::flow::Flow = &mut guard;
        let r = run(py, || f.step())?;
        let d = PyDict::new(py);
        d.set_item("step", r.step)?;
        d.set_item("time", r.time)?;
        d.set_item("area", r.area)?;
        d.set_item("volume", r.volume)?;
        d.set_item("max_displacement", r.max_displacement)?;
        d.set_item("solve_ms", r.solve_ms)?;
        d.set_item("degenerate_faces", r.degenerate_faces)?;
        PyTuple::new(
            py,
            [d.into_any(), points(py, &f.mesh().positions)?.into_any()],
        )
    }

    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points(py, &self.lock()?.mesh().positions)
    }

    fn steps_done(&self) -> PyResult<usize> {
        Ok(self.lock()?.steps_done())
    }
}
