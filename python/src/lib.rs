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

mod arrays;

use arrays::{
    Owner, csc_from_arrays, csc_parts, dense, index_rows, points, points_owned, read_field,
    read_mesh, read_positions, read_values, vector,
};
use glam::DVec3;
use hodge::Surface;
use hodge::export::{ExportFormat, ExportOptions, Quantity};
use hodge::flow::{Boundary, DegenerateMode, FlowKind, FlowOptions, Weights};
use hodge::geometry::DegeneratePolicy;
use hodge::intrinsic::LaplacianKind;
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::MassKind;
use hodge::spectrum::SpectrumOptions;
use hodge::steiner::SteinerOptions;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;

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

/// solve_with_operator(n, data, indices, indptr, mass, t, f, fixed, values): screened Poisson
/// (t given) or Poisson (t None) with a user's L (CSC arrays) and diagonal mass; u (n, k).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (n, data, indices, indptr, mass, t, f, fixed, values))]
fn solve_with_operator<'py>(
    py: Python<'py>,
    n: usize,
    data: PyReadonlyArray1<'py, f64>,
    indices: PyReadonlyArray1<'py, i64>,
    indptr: PyReadonlyArray1<'py, i64>,
    mass: PyReadonlyArray1<'py, f64>,
    t: Option<f64>,
    f: PyReadonlyArray2<'py, f64>,
    fixed: Vec<usize>,
    values: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let sl = |name: &str, e| err(format!("{name}: not contiguous ({e:?})"));
    let l = csc_from_arrays(
        n,
        data.as_slice().map_err(|e| sl("data", e))?,
        indices.as_slice().map_err(|e| sl("indices", e))?,
        indptr.as_slice().map_err(|e| sl("indptr", e))?,
    )?;
    let m = mass.as_slice().map_err(|e| sl("mass", e))?.to_vec();
    let rhs = read_field(&f, n)?;
    let vals = read_values(&values, fixed.len())?;
    let o = hodge::solve::CholeskyOptions::default();
    let u = run(py, || match t {
        None => hodge::solve::Poisson::from_matrix(&l, &m, &fixed, o)?
            .solve_fixed(rhs.as_ref(), vals.as_ref()),
        Some(t) => hodge::solve::ScreenedPoisson::from_matrix(&l, &m, t, &fixed, o)?
            .solve_fixed(rhs.as_ref(), vals.as_ref()),
    })?;
    dense(py, &u)
}

/// The `--json` object of the CLI: `value` with `input` and `hodge_version`.
fn envelope(input: &str, value: &impl serde::Serialize) -> PyResult<serde_json::Value> {
    hodge::report::json_envelope(input, value).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

fn json<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

// ---------------------------------------------------------------- functions

/// read(path) -> (V, F): a mesh file (.obj, .off, .ply, .stl); V float64 (n, 3), F int64 (m, 3).
#[pyfunction]
fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyTuple>> {
    let loaded = run(py, || hodge::io::read_mesh(&path))?;
    vf(py, &loaded.mesh)
}

fn vf<'py>(py: Python<'py>, mesh: &TriMesh) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        [
            points(py, &mesh.positions)?.into_any(),
            index_rows(py, &mesh.triangles)?.into_any(),
        ],
    )
}

/// builtin(spec) -> (V, F): a built-in surface such as "torus:64x32" or "icosphere:3".
#[pyfunction]
fn builtin<'py>(py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyTuple>> {
    let b = match Builtin::parse(spec).map_err(hodge_err)? {
        Some(b) => b,
        None => return Err(err(format!("{spec:?} is not a built-in surface"))),
    };
    let mesh = run(py, || Ok(b.mesh()))?;
    vf(py, &mesh)
}

/// write(path, V, F, names, values): the mesh, with per-vertex float64 properties (PLY only).
#[pyfunction]
fn write(
    py: Python<'_>,
    path: PathBuf,
    v: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray2<'_, i64>,
    names: Vec<String>,
    values: Vec<numpy::PyReadonlyArray1<'_, f64>>,
) -> PyResult<()> {
    let mesh = read_mesh(py, &v, &f)?;
    let cols: Vec<&[f64]> = values
        .iter()
        .zip(&names)
        .map(|(a, n)| {
            a.as_slice()
                .map_err(|_| err(format!("fields[{n:?}]: not contiguous")))
        })
        .collect::<PyResult<_>>()?;
    if names.is_empty() {
        return run(py, || hodge::io::write_mesh(&path, &mesh));
    }
    if hodge::io::extension_lowercase(&path) != "ply" {
        return Err(err(format!(
            "{}: per-vertex fields need a .ply file",
            path.display()
        )));
    }
    let props: Vec<(&str, &[f64])> = names.iter().map(|s| s.as_str()).zip(cols).collect();
    run(py, || hodge::io::ply::write_ply(&path, &mesh, &props))
}

/// cotan_laplacian(V, F, degenerate) -> csc parts of L (V×V, PSD, weak; igl.cotmatrix = −L).
#[pyfunction]
fn cotan_laplacian<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    degenerate: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let pol = policy(degenerate)?;
    // NumPy's memory as it is: no copy of V or F (the crate checks them).
    let positions = arrays::positions_view(&v, "V")?;
    let triangles = arrays::triangles_view(&f)?;
    let name = |e| arrays::name_input_error(e, &v, &f);
    use hodge::operators::cotan_laplacian_of;
    if fits_int32(positions.len(), triangles.len()) {
        // SciPy's int32 indices straight from the assembly.
        let l = run(py, || {
            cotan_laplacian_of::<_, u32>(positions, triangles, pol)
        })
        .map_err(name)?;
        arrays::csc_parts_u32(py, l)
    } else {
        let l = run(py, || {
            cotan_laplacian_of::<_, usize>(positions, triangles, pol)
        })
        .map_err(name)?;
        csc_parts(py, l)
    }
}

/// Whether the entries of the L of `nv` vertices and `nf` faces (at most one per face side and
/// vertex, 6F + V, before merging) are sure to fit SciPy's int32 indices.
fn fits_int32(nv: usize, nf: usize) -> bool {
    nf.checked_mul(6)
        .and_then(|x| x.checked_add(nv))
        .is_some_and(|x| x <= i32::MAX as usize)
}

/// mass(V, F, kind, degenerate) -> csc parts of the diagonal mass of `kind` (weak).
#[pyfunction]
fn mass<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    kind: &str,
    degenerate: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let pol = policy(degenerate)?;
    let mesh = read_mesh(py, &v, &f)?;
    let m = match kind {
        "galerkin" | "full" => run(py, move || {
            Ok(Surface::new(mesh, pol)?.galerkin_mass().clone())
        })?,
        _ => {
            let k = mass_kind(kind)?;
            run(py, move || {
                let me = hodge::geometry::Measures::new(&mesh, pol)?;
                Ok(hodge::operators::star0(&mesh, &me, k))
            })?
        }
    };
    csc_parts(py, m)
}

/// robust_laplacian(V, F, mollify_factor) -> (csc parts of L, csc parts of M, n_flips): the
/// robust Laplacian of Sharp and Crane 2020 (hodge::intrinsic::robust_laplacian).
#[pyfunction]
fn robust_laplacian<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    mollify_factor: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let mesh = read_mesh(py, &v, &f)?;
    let r = run(py, move || {
        let topo = hodge::topology::Topology::new(&mesh);
        hodge::intrinsic::robust_laplacian(&mesh, &topo, mollify_factor)
    })?;
    let n = r.n_flips.into_pyobject(py)?.into_any();
    PyTuple::new(
        py,
        [
            csc_parts(py, r.laplacian)?.into_any(),
            csc_parts(py, r.mass_matrix)?.into_any(),
            n,
        ],
    )
}

/// default_mass(laplacian) -> the mass kind used when none is named
/// (hodge::intrinsic::LaplacianKind::default_mass): "mixed" with the cotan L, "barycentric"
/// (robust-laplacian's M) with an intrinsic one.
#[pyfunction]
fn default_mass(laplacian: &str) -> PyResult<&'static str> {
    Ok(laplacian_kind(laplacian)?.default_mass().name())
}

/// _time_rust_job(V, F, job) -> seconds: for benches/python_anchors.py, the Rust side of a
/// Python call timed inside Rust on the same arrays (the mesh is built before the clock
/// starts): "laplacian" is operators::cotan_laplacian_of with 32-bit indices, as
/// `cotan_laplacian(V, F)` calls it (the array checks and the kernel, no topology),
/// "curvature" is Topology + Measures + Curvature::compute (mixed), the anchors bench's
/// `meancurv_pipeline`.
#[pyfunction]
fn _time_rust_job(
    py: Python<'_>,
    v: PyReadonlyArray2<'_, f64>,
    f: PyReadonlyArray2<'_, i64>,
    job: &str,
) -> PyResult<f64> {
    let mesh = read_mesh(py, &v, &f)?;
    let curvature = match job {
        "laplacian" => false,
        "curvature" => true,
        o => {
            return Err(err(format!(
                "job: expected 'laplacian' or 'curvature', got {o:?}"
            )));
        }
    };
    run(py, move || {
        let t0 = std::time::Instant::now();
        let (topo, l, c) = if curvature {
            let topo = hodge::topology::Topology::new(&mesh);
            let me = hodge::geometry::Measures::new(&mesh, DegeneratePolicy::Error)?;
            let c = hodge::curvature::Curvature::compute(&mesh, &topo, &me, MassKind::Mixed)?;
            (Some(topo), None, Some(c))
        } else {
            // What `cotan_laplacian(V, F)` runs in Rust: the checks and the kernel, 32-bit.
            let l = hodge::operators::cotan_laplacian_of::<_, u32>(
                &mesh.positions,
                &mesh.triangles,
                DegeneratePolicy::Error,
            )?;
            (None, Some(l), None)
        };
        let t = t0.elapsed().as_secs_f64();
        // Dropped after the clock stops, as the Python side's results are.
        drop(std::hint::black_box((topo, l, c)));
        Ok(t)
    })
}

// ---------------------------------------------------------------- Mesh

/// A triangle mesh with its topology, measures and cached operators (hodge::Surface).
#[pyclass(module = "hodge._hodge", name = "Mesh")]
struct Mesh {
    surface: Surface,
    /// The heat-method solver of the last `geodesic` call, with its t_factor's bits and its
    /// boundary condition.
    #[allow(clippy::type_complexity)]
    geodesic: std::sync::Mutex<
        Option<(
            u64,
            hodge::geodesic::HeatBoundary,
            std::sync::Arc<hodge::geodesic::HeatGeodesic>,
        )>,
    >,
}

#[pymethods]
impl Mesh {
    #[new]
    #[pyo3(signature = (v, f, degenerate = "error"))]
    fn new(
        py: Python<'_>,
        v: PyReadonlyArray2<'_, f64>,
        f: PyReadonlyArray2<'_, i64>,
        degenerate: &str,
    ) -> PyResult<Mesh> {
        let pol = policy(degenerate)?;
        let mesh = read_mesh(py, &v, &f)?;
        let surface = run(py, move || Surface::new(mesh, pol))?;
        Ok(Mesh {
            surface,
            geodesic: Default::default(),
        })
    }

    /// load(spec, degenerate) -> Mesh: a mesh file or a built-in surface, keeping its name.
    #[staticmethod]
    #[pyo3(signature = (spec, degenerate = "error"))]
    fn load(py: Python<'_>, spec: String, degenerate: &str) -> PyResult<Mesh> {
        let pol = policy(degenerate)?;
        let surface = run(py, move || Surface::load(&spec, pol))?;
        Ok(Mesh {
            surface,
            geodesic: Default::default(),
        })
    }

    fn set_positions(&mut self, py: Python<'_>, v: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let p = read_positions(py, &v, "V")?;
        let s = &mut self.surface;
        run(py, move || s.set_positions(p))?;
        *self.geodesic.lock().unwrap_or_else(|e| e.into_inner()) = None;
        Ok(())
    }

    fn source(&self) -> Option<String> {
        self.surface.source().map(str::to_string)
    }

    fn n_vertices(&self) -> usize {
        self.surface.mesh().n_vertices()
    }

    fn n_faces(&self) -> usize {
        self.surface.mesh().n_faces()
    }

    fn n_edges(&self) -> usize {
        self.surface.topology().n_edges()
    }

    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points(py, &self.surface.mesh().positions)
    }

    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        index_rows(py, &self.surface.mesh().triangles)
    }

    fn edges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        index_rows(py, &self.surface.topology().edges)
    }

    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.surface;
        let r = run(py, || s.report())?;
        json(py, &envelope(&s.loaded().source, &r)?)
    }

    fn d0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.d0().clone()))?)
    }

    fn d1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.d1().clone()))?)
    }

    fn star0<'py>(
        &self,
        py: Python<'py>,
        mass: &str,
        inverse: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star0_inv(k)?.clone()
            } else {
                s.star0(k).clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn star1<'py>(&self, py: Python<'py>, inverse: bool) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star1_inv()?.clone()
            } else {
                s.star1().clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn star2<'py>(&self, py: Python<'py>, inverse: bool) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star2_inv()?.clone()
            } else {
                s.star2()?.clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn laplacian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.laplacian().clone()))?)
    }

    fn gradient<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.gradient().clone()))?)
    }

    fn divergence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.divergence().clone()))?)
    }

    fn curl<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.curl().clone()))?)
    }

    fn face_areas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vector(py, self.surface.face_areas().to_vec()))
    }

    fn face_normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points(py, self.surface.face_normals())
    }

    /// The distance from `sources` with t = t_factor·h² and the heat step's `boundary`
    /// ("neumann" or "averaged"), the solver cached per (t_factor, boundary).
    fn geodesic<'py>(
        &self,
        py: Python<'py>,
        sources: Vec<i64>,
        t_factor: f64,
        boundary: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let boundary: hodge::geodesic::HeatBoundary = boundary
            .parse()
            .map_err(|e: hodge::Error| err(e.to_string()))?;
        let sources: Vec<usize> = sources
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                usize::try_from(v).map_err(|_| err(format!("source {k} is vertex {v}, negative")))
            })
            .collect::<PyResult<_>>()?;
        let cached = self
            .geodesic
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .filter(|(bits, b, _)| *bits == t_factor.to_bits() && *b == boundary)
            .map(|(_, _, g)| g.clone());
        let s = &self.surface;
        let solver = match cached {
            Some(g) => g,
            None => {
                let g = std::sync::Arc::new(run(py, || {
                    hodge::geodesic::HeatGeodesic::with_boundary(s, t_factor, boundary)
                })?);
                *self.geodesic.lock().unwrap_or_else(|e| e.into_inner()) =
                    Some((t_factor.to_bits(), boundary, g.clone()));
                g
            }
        };
        Ok(vector(py, run(py, || solver.distance(&sources))?))
    }

    /// laplacian_of(laplacian, mass) -> (csc parts of L, mass vector) of the Laplacian kind.
    fn laplacian_of<'py>(
        &self,
        py: Python<'py>,
        laplacian: &str,
        mass: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (lk, kind) = (laplacian_kind(laplacian)?, mass_kind(mass)?);
        let s = &self.surface;
        let (l, m) = run(py, || {
            let (l, m) = s.laplacian_of(lk, kind)?;
            Ok((l.clone(), m.to_vec()))
        })?;
        PyTuple::new(py, [csc_parts(py, l)?.into_any(), vector(py, m).into_any()])
    }

    /// intrinsic_delaunay() -> (csc parts of L, csc parts of M, n_flips).
    fn intrinsic_delaunay<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let (l, m, n) = run(py, || {
            let r = s.intrinsic_delaunay()?;
            Ok((r.laplacian.clone(), r.mass_matrix.clone(), r.n_flips))
        })?;
        let n = n.into_pyobject(py)?.into_any();
        PyTuple::new(
            py,
            [
                csc_parts(py, l)?.into_any(),
                csc_parts(py, m)?.into_any(),
                n,
            ],
        )
    }

    fn galerkin_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.galerkin_mass().clone()))?)
    }

    fn cotan_weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.cotan_weights().to_vec()))?))
    }

    fn mass_diagonal<'py>(
        &self,
        py: Python<'py>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.mass_diagonal(k).to_vec()))?))
    }

    fn angle_defects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.angle_defects().to_vec()))?))
    }

    /// The curvature fields (NumPy arrays).
    fn curvature<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyDict>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let (hn, c) = run(py, || {
            let c = s.curvature_shared(k)?;
            Ok((c.mean_curvature_normal(), c))
        })?;
        // The cached arrays are handed over as read-only views, kept alive by `owner` (an
        // `Arc` of the cache entry: it outlives set_positions and the Mesh).
        let owner = Owner::wrap(py, c.clone())?;
        let d = PyDict::new(py);
        d.set_item("HN", points_owned(py, hn)?)?;
        // κ₁, κ₂ are computed on demand (the Curvature does not store them): owned arrays.
        let (k1, k2): (Vec<f64>, Vec<f64>) = c
            .principal_curvatures()
            .into_iter()
            .map(|k| (k[0], k[1]))
            .unzip();
        d.set_item("k1", vector(py, k1))?;
        d.set_item("k2", vector(py, k2))?;
        // SAFETY: every slice below lies in the Curvature `owner` holds, which is immutable.
        unsafe {
            d.set_item("H", arrays::shared_vector(&owner, &c.mean_curvature)?)?;
            d.set_item("K", arrays::shared_vector(&owner, &c.gaussian_curvature)?)?;

            d.set_item("normals", arrays::shared_points(&owner, &c.normals)?)?;
            d.set_item(
                "angle_defect",
                arrays::shared_vector(&owner, &c.angle_defect)?,
            )?;
            d.set_item("area", arrays::shared_vector(&owner, &c.mass)?)?;
            d.set_item("boundary", arrays::shared_vector(&owner, &c.boundary)?)?;
        }
        Ok(d)
    }

    /// The summary of `hodge curvature --json` (a dict; the flip count is in `info()`).
    fn curvature_summary<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyAny>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let r = run(py, || hodge::report::CurvatureReport::new(s, k, false))?;
        json(py, &envelope(&r.summary.source, &r)?)
    }

    fn steiner<'py>(
        &self,
        py: Python<'py>,
        eps: Option<Vec<f64>>,
        samples: u64,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.surface;
        let opts = SteinerOptions { eps, samples, seed };
        let r = run(py, || hodge::steiner::steiner(s.mesh(), &opts, &()))?;
        json(py, &r)
    }

    fn spectrum<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        mass: &str,
        laplacian: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let kind = mass_kind(mass)?;
        let lk = laplacian_kind(laplacian)?;
        let s = &self.surface;
        let o = SpectrumOptions::default();
        let sp = run(py, || {
            if lk.is_intrinsic() {
                let (l, m) = s.laplacian_of(lk, kind)?;
                hodge::spectrum::eigenpairs_matrix(l, m, k, o, &())
            } else {
                s.spectrum(k, kind, o)
            }
        })?;
        PyTuple::new(
            py,
            [
                vector(py, sp.eigenvalues.clone()).into_any(),
                dense(py, &sp.eigenvectors)?.into_any(),
            ],
        )
    }

    fn hodge_laplacian1<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyTuple>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.hodge_laplacian1(k)?.clone()))?)
    }

    fn hodge_laplacian2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.hodge_laplacian2()?.clone()))?)
    }

    /// (negative, zero, positive) counts of the cotan weights.
    fn weight_signs(&self) -> (usize, usize, usize) {
        let w = self.surface.weight_signs();
        (w.negative, w.zero, w.positive)
    }

    /// The Whitney mass matrix of 1-forms M1 (E×E).
    fn whitney_mass1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.whitney_mass1()))?)
    }

    #[pyo3(signature = (omega, inner_product = "whitney"))]
    fn decompose<'py>(
        &self,
        py: Python<'py>,
        omega: numpy::PyReadonlyArray1<'py, f64>,
        inner_product: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let om = omega
            .as_slice()
            .map_err(|_| err("omega: not contiguous"))?
            .to_vec();
        let r = run(py, || {
            s.hodge_decomposer_with(
                inner_product.parse()?,
                hodge::solve::CholeskyOptions::default(),
            )?
            .decompose(&om)
        })?;
        PyTuple::new(
            py,
            [
                vector(py, r.exact).into_any(),
                vector(py, r.coexact).into_any(),
                vector(py, r.harmonic).into_any(),
                vector(py, r.alpha).into_any(),
                vector(py, r.beta).into_any(),
            ],
        )
    }

    #[pyo3(signature = (inner_product = "whitney"))]
    fn harmonic_basis<'py>(
        &self,
        py: Python<'py>,
        inner_product: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.surface;
        let b = run(py, || {
            s.harmonic_basis_with(
                inner_product.parse()?,
                hodge::solve::CholeskyOptions::default(),
            )
        })?;
        dense(py, &b.forms)
    }

    fn whitney<'py>(
        &self,
        py: Python<'py>,
        omega: numpy::PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.surface;
        let om = omega
            .as_slice()
            .map_err(|_| err("omega: not contiguous"))?
            .to_vec();
        let v = run(py, || s.whitney_field(&om))?;
        points(py, &v)
    }

    fn integrate_face_field<'py>(
        &self,
        py: Python<'py>,
        field: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        let shape = field.shape();
        if shape[1] != 3 {
            return Err(err(format!(
                "field: expected shape (F, 3), got ({}, {})",
                shape[0], shape[1]
            )));
        }
        let flat = field
            .as_slice()
            .map_err(|_| err("field: not C-contiguous"))?;
        let v: Vec<DVec3> = flat
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        Ok(vector(py, run(py, || s.integrate_face_field(&v))?))
    }

    fn screened_poisson<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let u = run(py, || s.screened_poisson(t, kind)?.solve(rhs.as_ref()))?;
        dense(py, &u)
    }

    fn poisson<'py>(
        &self,
        py: Python<'py>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let u = run(py, || s.poisson(kind)?.solve(rhs.as_ref()))?;
        dense(py, &u)
    }

    /// (M + tL)_II u_I = (M f)_I − t L_IB u_B with u = values on `fixed`.
    fn screened_poisson_fixed<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.solve_fixed(py, Some(t), f, mass, fixed, values)
    }

    /// L_II u_I = (M f)_I − L_IB u_B with u = values on `fixed` (f = 0: harmonic interpolation).
    fn poisson_fixed<'py>(
        &self,
        py: Python<'py>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.solve_fixed(py, None, f, mass, fixed, values)
    }

    #[allow(clippy::too_many_arguments)]
    fn flow(
        &self,
        py: Python<'_>,
        flow: &str,
        dt: f64,
        mass: &str,
        explicit: bool,
        weights: Option<&str>,
        lambda_: f64,
        mu: f64,
        boundary: &str,
        degenerate: &str,
        pins: Vec<usize>,
        laplacian: &str,
    ) -> PyResult<Flow> {
        let w = |d: Weights| -> PyResult<Weights> {
            match weights {
                None => Ok(d),
                Some("cotan") => Ok(Weights::Cotan),
                Some("uniform") => Ok(Weights::Uniform),
                Some(o) => Err(err(format!(
                    "weights: expected 'cotan' or 'uniform', got {o:?}"
                ))),
            }
        };
        let kind = match flow {
            "mcf" => FlowKind::Mcf,
            "cmcf" => FlowKind::Cmcf,
            "laplacian" if explicit => FlowKind::LaplacianExplicit(w(Weights::Cotan)?),
            "laplacian" => FlowKind::LaplacianImplicit(w(Weights::Cotan)?),
            "taubin" => FlowKind::Taubin {
                lambda: lambda_,
                mu,
                weights: w(Weights::Uniform)?,
            },
            o => {
                return Err(err(format!(
                    "flow: expected 'mcf', 'cmcf', 'laplacian' or 'taubin', got {o:?}"
                )));
            }
        };
        let mut opts = FlowOptions::new(kind);
        opts.dt = dt;
        opts.mass = mass_kind(mass)?;
        opts.laplacian = laplacian_kind(laplacian)?;
        opts.boundary = match boundary {
            "fixed" => Boundary::Fixed,
            "free" => Boundary::Free,
            o => {
                return Err(err(format!(
                    "boundary: expected 'fixed' or 'free', got {o:?}"
                )));
            }
        };
        opts.degenerate = match degenerate {
            "stop" | "error" => DegenerateMode::Stop,
            "clamp" => DegenerateMode::Clamp,
            "drop" => DegenerateMode::Drop,
            o => {
                return Err(err(format!(
                    "degenerate: expected 'stop', 'drop' or 'clamp', got {o:?}"
                )));
            }
        };
        let s = &self.surface;
        let inner = run(py, || {
            hodge::flow::Flow::with_pins(s.mesh().clone(), opts, &pins)
        })?;
        Ok(Flow {
            inner: std::sync::Mutex::new(inner),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn export<'py>(
        &self,
        py: Python<'py>,
        dir: PathBuf,
        ops: &str,
        format: &str,
        mass: &str,
        force: bool,
        compress: bool,
        laplacian: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let requests = Quantity::parse_requests(ops).map_err(hodge_err)?;
        let opts = ExportOptions {
            format: format.parse::<ExportFormat>().map_err(hodge_err)?,
            mass: mass_kind(mass)?,
            force,
            compress,
            laplacian: laplacian_kind(laplacian)?,
        };
        let s = &self.surface;
        let manifest = run(py, || {
            hodge::export::export_requests(s, &requests, &dir, &opts)
        })?;
        json(py, &manifest)
    }
}

/// A running smoothing flow (hodge::flow::Flow; behind a mutex so that the class is Sync).
#[pyclass(module = "hodge._hodge")]
struct Flow {
    inner: std::sync::Mutex<hodge::flow::Flow>,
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

#[pymodule]
fn _hodge(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HodgeError", m.py().get_type::<HodgeError>())?;
    m.add("__version__", hodge::export::HODGE_VERSION)?;
    m.add("CONVENTION", hodge::export::CONVENTION)?;
    m.add("DEFAULT_SAMPLES", hodge::steiner::DEFAULT_SAMPLES)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(builtin, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_function(wrap_pyfunction!(cotan_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(mass, m)?)?;
    m.add_function(wrap_pyfunction!(solve_with_operator, m)?)?;
    m.add_function(wrap_pyfunction!(robust_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(_time_rust_job, m)?)?;
    m.add_function(wrap_pyfunction!(default_mass, m)?)?;
    m.add_class::<Mesh>()?;
    m.add_class::<Flow>()?;
    Ok(())
}

impl Mesh {
    /// The screened (`t`) or plain Poisson solve with values fixed on `fixed`.
    fn solve_fixed<'py>(
        &self,
        py: Python<'py>,
        t: Option<f64>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let vals = read_values(&values, fixed.len())?;
        let u = run(py, || match t {
            Some(t) => s
                .screened_poisson_fixed(t, kind, &fixed)?
                .solve_fixed(rhs.as_ref(), vals.as_ref()),
            None => s
                .poisson_fixed(kind, &fixed)?
                .solve_fixed(rhs.as_ref(), vals.as_ref()),
        })?;
        dense(py, &u)
    }
}
