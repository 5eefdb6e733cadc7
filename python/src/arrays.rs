//! NumPy arrays in and out: the checks and conversions of the Python API's inputs, and the
//! hand-over of results (no mathematics here).
//!
//! Inputs are read once, in parallel, the checks fused with the conversion and the copy.
//! Results are handed over without a copy where
//! the memory allows it: a vector moves into its array, a sparse matrix's indices are narrowed
//! to int32 inside their own allocation, and the arrays of a cached result (the curvature) are
//! read-only views that keep the cache entry alive ([`Owner`]).

use crate::{err, hodge_err};
use faer::sparse::SparseColMat;
use glam::DVec3;
use hodge::mesh::TriMesh;
use hodge::operators::SparseMatrix;
use numpy::ndarray::{ArrayView, Dimension};
use numpy::{
    Element, IntoPyArray, PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray,
    PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

// ---------------------------------------------------------------- input

/// The flat values of an (n, 3) C-contiguous array `name`, its shape checked: `rows` is the
/// letter of its row count in the message, `what` the noun of its rows.
fn rows3_slice<'a, T: Element>(
    a: &'a PyReadonlyArray2<'_, T>,
    name: &str,
    rows: &str,
    what: &str,
) -> PyResult<&'a [T]> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(err(format!(
            "{name}: expected shape ({rows}, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    if shape[0] == 0 {
        return Err(err(format!("{name} is empty (0 {what})")));
    }
    c_order_slice(a, name)
}

/// The flat values of the array `name` in row order: C-contiguous only. (`as_slice` also takes
/// a Fortran-ordered array, whose flat values are not its rows.)
pub(crate) fn c_order_slice<'a, T: Element, D: Dimension>(
    a: &'a PyReadonlyArray<'_, T, D>,
    name: &str,
) -> PyResult<&'a [T]> {
    if !a.is_c_contiguous() {
        return Err(err(format!("{name}: not C-contiguous")));
    }
    a.as_slice()
        .map_err(|_| err(format!("{name}: not C-contiguous")))
}

/// The flat values of `V` (n×3 float64, C-contiguous and aligned: the Python layer converts
/// other dtypes, orders and alignments once), its shape checked.
fn positions_slice<'a>(v: &'a PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    rows3_slice(v, name, "n", "vertices")
}

/// The flat values of `F` (m×3 int64, C-contiguous), its shape checked.
fn triangles_slice<'a>(f: &'a PyReadonlyArray2<'_, i64>) -> PyResult<&'a [i64]> {
    rows3_slice(f, "F", "m", "triangles")
}

/// The first non-finite entry of the flat `name` (n×3), as the error the Python API gives.
fn check_positions(s: &[f64], name: &str) -> PyResult<()> {
    match s.iter().position(|x| !x.is_finite()) {
        Some(k) => Err(err(format!(
            "{name}[{}, {}] is {} (coordinates must be finite)",
            k / 3,
            k % 3,
            s[k]
        ))),
        None => Ok(()),
    }
}

/// Whether the index `x` is negative or not below `nv` (a negative one wraps to a huge u64).
fn out_of_range(x: i64, nv: usize) -> bool {
    x as u64 >= nv as u64
}

/// The first negative or out-of-range entry of the flat `F`, as the error the Python API gives.
fn check_triangles(s: &[i64], nv: usize) -> PyResult<()> {
    match s.iter().position(|&x| out_of_range(x, nv)) {
        Some(k) => {
            let x = s[k];
            let why = if x < 0 {
                "is negative".to_string()
            } else {
                format!("is out of range (V has {nv} vertices)")
            };
            Err(err(format!("F[{}, {}] = {x} {why}", k / 3, k % 3)))
        }
        None => Ok(()),
    }
}

/// `V` as points on NumPy's memory (no copy). Not yet checked for finiteness: the crate
/// checks (see [`name_input_error`]).
pub(crate) fn positions_view<'a>(
    v: &'a PyReadonlyArray2<'_, f64>,
    name: &str,
) -> PyResult<&'a [DVec3]> {
    let s = positions_slice(v, name)?;
    if !s.as_ptr().cast::<DVec3>().is_aligned() {
        // The Python layer hands over aligned arrays only (it copies others once).
        return Err(err(format!("{name}: not aligned for float64")));
    }
    // SAFETY: DVec3 is `repr(C)` { x, y, z: f64 } (no padding, f64's alignment, checked just
    // above for this pointer), so 3n f64s in row order are n DVec3s.
    Ok(unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<DVec3>(), s.len() / 3) })
}

/// `F` as triangles on NumPy's memory (no copy). Not yet checked for range: the crate checks
/// (see [`name_input_error`]).
pub(crate) fn triangles_view<'a>(f: &'a PyReadonlyArray2<'_, i64>) -> PyResult<&'a [[i64; 3]]> {
    let s = triangles_slice(f)?;
    // SAFETY: `s` holds m rows of 3 i64s (its shape was checked); [i64; 3] has i64's alignment
    // and no padding.
    Ok(unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<[i64; 3]>(), s.len() / 3) })
}

/// The Python API's error for the first bad entry of `V` or `F` (a non-finite coordinate,
/// a negative or out-of-range index), or `e` when both are fine: for a crate error on
/// borrowed arrays ([`positions_view`], [`triangles_view`]), which names the vertex or face
/// but not the argument and column.
pub(crate) fn name_input_error(
    e: PyErr,
    v: &PyReadonlyArray2<'_, f64>,
    f: &PyReadonlyArray2<'_, i64>,
) -> PyErr {
    let checks = || -> PyResult<()> {
        let s = positions_slice(v, "V")?;
        check_positions(s, "V")?;
        check_triangles(triangles_slice(f)?, s.len() / 3)
    };
    checks().err().unwrap_or(e)
}

/// `V` (n×3 float64, C-contiguous) copied into points, naming the first non-finite entry. The
/// copy runs without the GIL (other Python threads go on meanwhile).
pub(crate) fn read_positions(
    py: Python<'_>,
    v: &PyReadonlyArray2<'_, f64>,
    name: &str,
) -> PyResult<Vec<DVec3>> {
    let s = positions_slice(v, name)?;
    py.detach(|| positions_of(s, name))
}

/// The flat `s` (n×3) as points, in one pass that converts and notes whether anything was not
/// finite (then named by [`check_positions`]).
fn positions_of(s: &[f64], name: &str) -> PyResult<Vec<DVec3>> {
    let bad = AtomicBool::new(false);
    let points = s
        .par_chunks_exact(3)
        .map(|c| {
            let p = DVec3::new(c[0], c[1], c[2]);
            if !p.is_finite() {
                bad.store(true, Ordering::Relaxed);
            }
            p
        })
        .collect();
    if bad.into_inner() {
        check_positions(s, name)?;
    }
    Ok(points)
}

/// The flat `s` (m×3 int64) as triangles, naming the first negative or out-of-range index.
fn triangles_of(s: &[i64], nv: usize) -> PyResult<Vec<[u32; 3]>> {
    let bad = AtomicBool::new(false);
    let triangles = s
        .par_chunks_exact(3)
        .map(|c| {
            if out_of_range(c[0], nv) | out_of_range(c[1], nv) | out_of_range(c[2], nv) {
                bad.store(true, Ordering::Relaxed);
            }
            [c[0] as u32, c[1] as u32, c[2] as u32]
        })
        .collect();
    if bad.into_inner() {
        check_triangles(s, nv)?;
    }
    Ok(triangles)
}

/// `V` and `F` copied into a mesh, their shapes checked with the GIL held and the copies and
/// the mesh's checks made without it.
pub(crate) fn read_mesh(
    py: Python<'_>,
    v: &PyReadonlyArray2<'_, f64>,
    f: &PyReadonlyArray2<'_, i64>,
) -> PyResult<TriMesh> {
    let (vs, fs) = (positions_slice(v, "V")?, triangles_slice(f)?);
    py.detach(|| {
        let positions = positions_of(vs, "V")?;
        let triangles = triangles_of(fs, positions.len())?;
        TriMesh::new(positions, triangles).map_err(hodge_err)
    })
}

// ---------------------------------------------------------------- output

/// The owner of Rust memory that NumPy arrays view: the arrays' base object, so that the
/// memory lives as long as the last array on it.
#[pyclass(frozen, module = "hodge._hodge")]
pub(crate) struct Owner(#[allow(dead_code)] Box<dyn std::any::Any + Send + Sync>);

impl Owner {
    pub(crate) fn wrap<'py>(
        py: Python<'py>,
        x: impl std::any::Any + Send + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(Bound::new(py, Owner(Box::new(x)))?.into_any())
    }
}

/// A NumPy array on the memory of `view`, kept alive by `owner`; read-only unless
/// `writeable`.
///
/// # Safety
/// `view`'s memory must belong to what `owner` holds, stay where it is while `owner` lives, and
/// not be written by Rust afterwards (a read-only view of a cache entry), or be `owner`'s alone
/// (a writeable array).
unsafe fn borrow<'py, T: Element, D: Dimension>(
    owner: &Bound<'py, PyAny>,
    view: ArrayView<'_, T, D>,
    writeable: bool,
) -> PyResult<Bound<'py, PyArray<T, D>>> {
    // SAFETY: as the caller promises.
    let a = unsafe { PyArray::borrow_from_array(&view, owner.clone()) };
    if !writeable {
        let kw = PyDict::new(owner.py());
        kw.set_item("write", false)?;
        a.call_method("setflags", (), Some(&kw))?;
    }
    Ok(a)
}

/// A read-only (n,) view of `x`, which `owner` keeps alive and nobody writes.
///
/// # Safety
/// As [`borrow`]: `x` lies in what `owner` holds, immutable from now on.
pub(crate) unsafe fn shared_vector<'py, T: Element>(
    owner: &Bound<'py, PyAny>,
    x: &[T],
) -> PyResult<Bound<'py, PyArray1<T>>> {
    // SAFETY: as the caller promises.
    unsafe { borrow(owner, ArrayView::from(x), false) }
}

/// `p` as an (n, 3) float64 array on the same memory (`DVec3` is three `f64`s, `repr(C)`).
fn rows3(p: &[DVec3]) -> ArrayView<'_, f64, numpy::ndarray::Ix2> {
    const _: () = assert!(std::mem::size_of::<DVec3>() == 3 * std::mem::size_of::<f64>());
    // SAFETY: DVec3 is `repr(C)` { x, y, z: f64 } with no padding (asserted above), so `p` is
    // 3·len f64s in row order, with DVec3's (f64's) alignment.
    let flat = unsafe { std::slice::from_raw_parts(p.as_ptr().cast::<f64>(), 3 * p.len()) };
    ArrayView::from_shape((p.len(), 3), flat).expect("3·n values make n rows of 3")
}

/// A read-only (n, 3) view of `p`, which `owner` keeps alive and nobody writes.
///
/// # Safety
/// As [`shared_vector`].
pub(crate) unsafe fn shared_points<'py>(
    owner: &Bound<'py, PyAny>,
    p: &[DVec3],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    // SAFETY: as the caller promises.
    unsafe { borrow(owner, rows3(p), false) }
}

/// `p` moved into an (n, 3) float64 array (no copy).
pub(crate) fn points_owned<'py>(
    py: Python<'py>,
    p: Vec<DVec3>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (ptr, n) = (p.as_ptr(), p.len());
    let owner = Owner::wrap(py, p)?;
    // SAFETY: the Vec moved into `owner` keeps its buffer at `ptr`, and nobody else sees it.
    let p = unsafe { std::slice::from_raw_parts(ptr, n) };
    unsafe { borrow(&owner, rows3(p), true) }
}

/// A writeable (n,) array of the first `n` values of type `U` in `v`'s buffer, which moves into
/// the array's owner (no copy).
///
/// # Safety
/// The buffer's first `n` slots of `U` must hold valid `U` values (written as `U`, or the same
/// bits as `T`'s), and lie inside the buffer with `U`'s alignment.
unsafe fn owned_as<'py, T: Send + Sync + 'static, U: Element>(
    py: Python<'py>,
    v: Vec<T>,
    n: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let ptr = v.as_ptr().cast::<U>();
    let owner = Owner::wrap(py, v)?;
    // SAFETY: as the caller promises; the Vec moved into `owner` keeps its buffer at `ptr`,
    // and nobody else sees it.
    let view = unsafe { std::slice::from_raw_parts(ptr, n) };
    Ok(unsafe { borrow(&owner, ArrayView::from(view), true) }?.into_any())
}

/// `v[..n]` as a NumPy index array: int32, narrowed inside `v`'s own allocation (which then
/// shrinks to the int32 size), when `narrow`; else int64 on the same memory (usize and i64
/// have the same bits below 2^63). No new memory is written either way.
fn index_array<'py>(
    py: Python<'py>,
    mut v: Vec<usize>,
    n: usize,
    narrow: bool,
) -> PyResult<Bound<'py, PyAny>> {
    v.truncate(n);
    if !narrow {
        // SAFETY: the n usizes (< 2^63: they index memory) are n i64s with the same bits and
        // alignment.
        return unsafe { owned_as::<_, i64>(py, v, n) };
    }
    // Block by block: read a block of usizes, then write it as i32s at half the byte offset.
    // Writes reach bytes [4k, 4(k+m)), inside what has been read (bytes up to 8(k+m)).
    const B: usize = 2048;
    let p = v.as_mut_ptr();
    let mut buf = [0i32; B];
    let mut k = 0;
    while k < n {
        let m = B.min(n - k);
        for (j, b) in buf[..m].iter_mut().enumerate() {
            // SAFETY: k + j < n = v.len(); this entry was not overwritten (see above).
            *b = unsafe { p.add(k + j).read() } as i32;
        }
        // SAFETY: the i32 slots [k, k + m) lie in bytes [4k, 4(k + m)) of v's buffer, all read.
        unsafe { std::ptr::copy_nonoverlapping(buf.as_ptr(), p.cast::<i32>().add(k), m) };
        k += m;
    }
    // Keep the first 4n bytes (ceil(n/2) usizes) and give the rest back.
    v.truncate(n.div_ceil(2));
    v.shrink_to_fit();
    // SAFETY: the first n i32 slots of the buffer (4n bytes of the ceil(n/2) usizes kept)
    // were written above.
    unsafe { owned_as::<_, i32>(py, v, n) }
}

/// `v` (every entry below 2³¹) as an int32 array on the same memory.
fn int32_array<'py>(py: Python<'py>, v: Vec<u32>) -> PyResult<Bound<'py, PyAny>> {
    let n = v.len();
    // SAFETY: u32s below 2³¹ are i32s with the same bits and alignment.
    unsafe { owned_as::<_, i32>(py, v, n) }
}

/// As [`csc_parts`] for a matrix built with 32-bit indices (`cotan_laplacian_of::<_, u32>`,
/// called only when every index fits below 2³¹): its indices are SciPy's int32 as they are.
///
/// # Panics
/// If `m` is not compact or an index does not fit int32 (the caller's check was wrong).
pub(crate) fn csc_parts_u32<'py>(
    py: Python<'py>,
    m: SparseColMat<u32, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (nrows, ncols) = (m.nrows(), m.ncols());
    let nnz = m.compute_nnz();
    assert!(
        m.symbolic().col_nnz().is_none() && nnz.max(nrows).max(ncols) <= i32::MAX as usize,
        "a 32-bit matrix for SciPy must be compact with int32 indices"
    );
    let (sym, mut vals) = m.into_parts();
    let (_, _, col_ptr, _, mut row_idx) = sym.into_parts();
    vals.truncate(nnz);
    row_idx.truncate(nnz);
    PyTuple::new(
        py,
        [
            vals.into_pyarray(py).into_any(),
            int32_array(py, row_idx)?,
            int32_array(py, col_ptr)?,
            PyTuple::new(py, [nrows, ncols])?.into_any(),
        ],
    )
}

/// The compressed-column arrays `(data, indices, indptr, (nrows, ncols))` of `m`, with no
/// copy: the values move into their array, the indices are narrowed to int32 in place (int64
/// when they do not fit, as SciPy would choose).
pub(crate) fn csc_parts<'py>(py: Python<'py>, m: SparseMatrix) -> PyResult<Bound<'py, PyTuple>> {
    let (nrows, ncols) = (m.nrows(), m.ncols());
    let (sym, vals) = m.into_parts();
    let (_, _, col_ptr, col_nnz, row_idx) = sym.into_parts();
    let (col_ptr, row_idx, mut vals) = match col_nnz {
        None => (col_ptr, row_idx, vals),
        Some(nnz) => {
            // Not compact: copy each column's stored entries.
            let mut p = Vec::with_capacity(ncols + 1);
            let (mut r, mut v) = (Vec::new(), Vec::new());
            p.push(0);
            for j in 0..ncols {
                let range = col_ptr[j]..col_ptr[j] + nnz[j];
                r.extend_from_slice(&row_idx[range.clone()]);
                v.extend_from_slice(&vals[range]);
                p.push(r.len());
            }
            (p, r, v)
        }
    };
    let nnz = col_ptr[ncols];
    vals.truncate(nnz); // faer may keep spare entries past the last column
    let narrow = nnz <= i32::MAX as usize && nrows.max(ncols) <= i32::MAX as usize;
    let indices = index_array(py, row_idx, nnz, narrow)?;
    let indptr = index_array(py, col_ptr, ncols + 1, narrow)?;
    PyTuple::new(
        py,
        [
            vals.into_pyarray(py).into_any(),
            indices,
            indptr,
            PyTuple::new(py, [nrows, ncols])?.into_any(),
        ],
    )
}

pub(crate) fn vector<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

pub(crate) fn points<'py>(py: Python<'py>, p: &[DVec3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = p.iter().flat_map(|q| q.to_array()).collect();
    flat.into_pyarray(py).reshape([p.len(), 3])
}

pub(crate) fn index_rows<'py, const K: usize>(
    py: Python<'py>,
    rows: &[[u32; K]],
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let flat: Vec<i64> = rows.iter().flatten().map(|&i| i as i64).collect();
    flat.into_pyarray(py).reshape([rows.len(), K])
}

/// A faer matrix as an (n, k) C-ordered array.
pub(crate) fn dense<'py>(
    py: Python<'py>,
    m: &faer::Mat<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (n, k) = (m.nrows(), m.ncols());
    let mut flat = Vec::with_capacity(n * k);
    for i in 0..n {
        flat.extend((0..k).map(|j| m[(i, j)]));
    }
    flat.into_pyarray(py).reshape([n, k])
}

/// The flat values and column count of `a` (`rows` × k float64, C-contiguous), its row count
/// checked: `name` is the argument, `per` what a row stands for (in the message).
fn rows_slice<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    name: &str,
    rows: usize,
    per: &str,
) -> PyResult<(&'a [f64], usize)> {
    let shape = a.shape();
    if shape[0] != rows {
        return Err(err(format!(
            "{name}: expected {rows} rows (one per {per}), got {}",
            shape[0]
        )));
    }
    Ok((c_order_slice(a, name)?, shape[1]))
}

/// `rows` × `cols` values in row order as a faer matrix.
fn to_mat(s: &[f64], rows: usize, cols: usize) -> faer::Mat<f64> {
    faer::Mat::from_fn(rows, cols, |i, j| s[i * cols + j])
}

/// `f` (n×c float64, C-contiguous) as a faer matrix, naming the first non-finite entry.
pub(crate) fn read_field(f: &PyReadonlyArray2<'_, f64>, n: usize) -> PyResult<faer::Mat<f64>> {
    let (s, cols) = rows_slice(f, "f", n, "vertex")?;
    if let Some(k) = s.iter().position(|x| !x.is_finite()) {
        let c = cols.max(1);
        return Err(err(format!("f[{}, {}] is {}", k / c, k % c, s[k])));
    }
    Ok(to_mat(s, n, cols))
}

/// Fixed values: `rows` × k, C-contiguous, finite (checked again by the library).
pub(crate) fn read_values(v: &PyReadonlyArray2<'_, f64>, rows: usize) -> PyResult<faer::Mat<f64>> {
    let (s, cols) = rows_slice(v, "values", rows, "fixed vertex")?;
    Ok(to_mat(s, rows, cols))
}

/// A square CSC matrix from SciPy's arrays, its indices checked.
pub(crate) fn csc_from_arrays(
    n: usize,
    data: &[f64],
    indices: &[i64],
    indptr: &[i64],
) -> PyResult<SparseMatrix> {
    if indptr.len() != n + 1 || indptr[0] != 0 || indptr[n] as usize != data.len() {
        return Err(err(format!(
            "L: indptr must have {} entries from 0 to nnz = {}",
            n + 1,
            data.len()
        )));
    }
    if indices.len() != data.len() {
        return Err(err("L: indices and data differ in length"));
    }
    let mut t = Vec::with_capacity(data.len());
    for j in 0..n {
        let (a, b) = (indptr[j], indptr[j + 1]);
        if a > b || b as usize > data.len() {
            return Err(err(format!("L: indptr decreases at column {j}")));
        }
        for p in a as usize..b as usize {
            let i = indices[p];
            if i < 0 || i as usize >= n {
                return Err(err(format!(
                    "L: row index {i} of column {j} is out of range"
                )));
            }
            t.push(faer::sparse::Triplet::new(i as usize, j, data[p]));
        }
    }
    SparseMatrix::try_new_from_triplets(n, n, &t).map_err(|e| err(format!("L: {e:?}")))
}
