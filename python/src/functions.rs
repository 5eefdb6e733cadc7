//! The module's functions: reading and writing meshes, the one-off operators (L, M, the robust
//! Laplacian) from arrays, solves with a user's operator, and the benches' timing hook.

use crate::{arrays, err, hodge_err, laplacian_kind, mass_kind, policy, run};
use arrays::{
    csc_from_arrays, csc_parts, dense, index_rows, points, read_field, read_mesh, read_values,
};
use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::MassKind;
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::path::PathBuf;

/// solve_with_operator(n, data, indices, indptr, mass, t, f, fixed, values): screened Poisson
/// (t given) or Poisson (t None) with a user's L (CSC arrays) and diagonal mass; u (n, k).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (n, data, indices, indptr, mass, t, f, fixed, values))]
pub(crate) fn solve_with_operator<'py>(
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

/// read(path) -> (V, F): a mesh file (.obj, .off, .ply, .stl); V float64 (n, 3), F int64 (m, 3).
#[pyfunction]
pub(crate) fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyTuple>> {
    let loaded = run(py, || hodge::io::read_mesh(&path))?;
    vf(py, &loaded.mesh)
}

pub(crate) fn vf<'py>(py: Python<'py>, mesh: &TriMesh) -> PyResult<Bound<'py, PyTuple>> {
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
pub(crate) fn builtin<'py>(py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyTuple>> {
    let b = match Builtin::parse(spec).map_err(hodge_err)? {
        Some(b) => b,
        None => return Err(err(format!("{spec:?} is not a built-in surface"))),
    };
    let mesh = run(py, || Ok(b.mesh()))?;
    vf(py, &mesh)
}

/// write(path, V, F, names, values): the mesh, with per-vertex float64 properties (PLY only).
#[pyfunction]
pub(crate) fn write(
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
pub(crate) fn cotan_laplacian<'py>(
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
pub(crate) fn fits_int32(nv: usize, nf: usize) -> bool {
    nf.checked_mul(6)
        .and_then(|x| x.checked_add(nv))
        .is_some_and(|x| x <= i32::MAX as usize)
}

/// mass(V, F, kind, degenerate) -> csc parts of the diagonal mass of `kind` (weak).
#[pyfunction]
pub(crate) fn mass<'py>(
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
pub(crate) fn robust_laplacian<'py>(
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
pub(crate) fn default_mass(laplacian: &str) -> PyResult<&'static str> {
    Ok(laplacian_kind(laplacian)?.default_mass().name())
}

/// _time_rust_job(V, F, job) -> seconds: for benches/python_anchors.py, the Rust side of a
/// Python call timed inside Rust on the same arrays (the mesh is built before the clock
/// starts): "laplacian" is operators::cotan_laplacian_of with 32-bit indices, as
/// `cotan_laplacian(V, F)` calls it (the array checks and the kernel, no topology),
/// "curvature" is FaceAreas + Topology + Curvature::compute (mixed), what `Mesh.curvature()`
/// runs and the anchors bench's `meancurv_pipeline`.
#[pyfunction]
pub(crate) fn _time_rust_job(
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
            // As `Mesh.curvature()` runs it (a Surface): the faces' areas, no cotangent table.
            let areas = hodge::geometry::FaceAreas::new(&mesh, DegeneratePolicy::Error)?;
            let topo = hodge::topology::Topology::new(&mesh);
            let c = hodge::curvature::Curvature::compute(&mesh, &topo, &areas, MassKind::Mixed)?;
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
