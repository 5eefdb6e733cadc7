//! PETSc's binary format, read by `MatLoad` / `VecLoad` on any number of MPI ranks.
//!
//! Everything is big-endian. A matrix is the int32 header `[1211216, rows, cols, nnz]`, the
//! `rows` row lengths (int32), the column indices row by row (int32, sorted within each row)
//! and the values in the same order (float64): compressed *rows*, so hodge's column-compressed
//! matrices are transposed on the way out. A vector is `[1211214, n]` and `n` float64 values.
//! This is the layout of PETSc builds with 32-bit indices and real double scalars (Debian's
//! `petsc` packages and PETSc's default); dimensions and counts beyond $2^{31}-1$ are refused.

use super::array::{CscParts, DenseArray, DenseData};
use super::bytes::write_chunked;
use crate::error::{Error, Location, Result};
use crate::operators::SparseMatrix;
use std::io::{Read, Write};
use std::path::Path;

/// PETSc's class id of a matrix (`MAT_FILE_CLASSID`).
pub const MAT_FILE_CLASSID: i32 = 1211216;
/// PETSc's class id of a vector (`VEC_FILE_CLASSID`).
pub const VEC_FILE_CLASSID: i32 = 1211214;

fn to_i32(x: usize, what: &str, path: &Path) -> Result<i32> {
    i32::try_from(x).map_err(|_| {
        Error::arg(
            "petsc",
            format!(
                "{}: {what} = {x} exceeds PETSc's 32-bit index range",
                path.display()
            ),
        )
    })
}

fn write_i32_be<W: Write>(w: &mut W, values: impl Iterator<Item = i32>) -> std::io::Result<()> {
    write_chunked(w, values, i32::to_be_bytes)
}

/// Stream `values` (each known to fit) as big-endian int32, a chunk at a time.
fn write_usize_as_i32_be<W: Write>(w: &mut W, values: &[usize]) -> std::io::Result<()> {
    write_chunked(w, values.iter().map(|&v| v as i32), i32::to_be_bytes)
}

fn write_f64_be<W: Write>(w: &mut W, values: &[f64]) -> std::io::Result<()> {
    write_chunked(w, values.iter().copied(), f64::to_be_bytes)
}

/// Compressed-row arrays `(row_ptr, col_idx, values)` of the matrix, column indices sorted
/// within each row: a counting-sort transpose of the column-compressed arrays.
pub(crate) fn csr_of(p: &CscParts) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
    let nnz = p.row_idx.len();
    let mut row_ptr = vec![0usize; p.nrows + 1];
    for &i in p.row_idx.iter() {
        row_ptr[i + 1] += 1;
    }
    for i in 0..p.nrows {
        row_ptr[i + 1] += row_ptr[i];
    }
    let mut next = row_ptr[..p.nrows].to_vec();
    let mut col = vec![0u32; nnz];
    let mut val = vec![0.0; nnz];
    for j in 0..p.ncols {
        for k in p.col_ptr[j]..p.col_ptr[j + 1] {
            let i = p.row_idx[k];
            let t = next[i];
            col[t] = j as u32;
            val[t] = p.values[k];
            next[i] += 1;
        }
    }
    (row_ptr, col, val)
}

/// Write a sparse matrix in PETSc's binary `Mat` format (AIJ, compressed rows). An exactly
/// symmetric matrix is written straight from its columns (they are its rows); any other is
/// transposed first. (Checking symmetry costs about as much as writing; a caller that knows
/// the matrix is symmetric can use [`write_petsc_mat_symmetric`].)
///
/// # Errors
/// [`Error::InvalidArgument`] when a dimension or the number of entries exceeds $2^{31}-1$;
/// [`Error::Io`] naming `path` when writing fails.
pub fn write_petsc_mat<W: Write>(w: &mut W, m: &SparseMatrix, path: &Path) -> Result<()> {
    let p = CscParts::of(m);
    let symmetric = super::mtx::is_symmetric(&p);
    write_parts(w, &p, symmetric, path)
}

/// [`write_petsc_mat`] for a matrix the caller knows to be symmetric (L, the mass matrices,
/// the Hodge stars): its columns are written as its rows without checking. If `m` is not
/// symmetric the file holds $m^\top$.
///
/// # Errors
/// As [`write_petsc_mat`].
pub fn write_petsc_mat_symmetric<W: Write>(w: &mut W, m: &SparseMatrix, path: &Path) -> Result<()> {
    let p = CscParts::of(m);
    if p.nrows != p.ncols {
        return Err(Error::arg(
            "petsc",
            format!(
                "{}: a {}x{} matrix cannot be symmetric",
                path.display(),
                p.nrows,
                p.ncols
            ),
        ));
    }
    debug_assert!(super::mtx::is_symmetric(&p), "matrix is not symmetric");
    write_parts(w, &p, true, path)
}

fn write_parts<W: Write>(w: &mut W, p: &CscParts, symmetric: bool, path: &Path) -> Result<()> {
    let nnz = p.row_idx.len();
    let header = [
        MAT_FILE_CLASSID,
        to_i32(p.nrows, "rows", path)?,
        to_i32(p.ncols, "columns", path)?,
        to_i32(nnz, "nonzeros", path)?,
    ];
    let io = |e| Error::io(path, e);
    write_i32_be(w, header.into_iter()).map_err(io)?;
    // CscParts has sorted rows, so a symmetric matrix's columns are its sorted rows.
    if symmetric {
        let lens = (0..p.ncols).map(|j| (p.col_ptr[j + 1] - p.col_ptr[j]) as i32);
        write_i32_be(w, lens).map_err(io)?;
        write_usize_as_i32_be(w, &p.row_idx).map_err(io)?;
        write_f64_be(w, &p.values).map_err(io)?;
    } else {
        let (row_ptr, col, val) = csr_of(p);
        let lens = (0..p.nrows).map(|i| (row_ptr[i + 1] - row_ptr[i]) as i32);
        write_i32_be(w, lens).map_err(io)?;
        write_i32_be(w, col.iter().map(|&j| j as i32)).map_err(io)?;
        write_f64_be(w, &val).map_err(io)?;
    }
    Ok(())
}

/// Write a vector in PETSc's binary `Vec` format.
///
/// # Errors
/// As [`write_petsc_mat`].
pub fn write_petsc_vec<W: Write>(w: &mut W, v: &[f64], path: &Path) -> Result<()> {
    let io = |e| Error::io(path, e);
    write_i32_be(
        w,
        [VEC_FILE_CLASSID, to_i32(v.len(), "length", path)?].into_iter(),
    )
    .map_err(io)?;
    write_f64_be(w, v).map_err(io)
}

/// Write a dense array in PETSc's format: a single column as a `Vec`; several columns as an
/// AIJ `Mat` with every entry stored (so `MatLoad` reads it as `MATAIJ` or `MATDENSE`). Index
/// arrays are written as float64 (PETSc files hold scalars; integers below $2^{53}$ are exact).
///
/// # Errors
/// As [`write_petsc_mat`].
pub fn write_petsc_array<W: Write>(w: &mut W, a: &DenseArray, path: &Path) -> Result<()> {
    let vals: Vec<f64> = match &a.data {
        DenseData::Real(v) => v.clone(),
        DenseData::Index(v) => v.iter().map(|&x| x as f64).collect(),
    };
    if a.cols == 1 {
        return write_petsc_vec(w, &vals, path);
    }
    let io = |e| Error::io(path, e);
    let nnz = a.rows * a.cols;
    let header = [
        MAT_FILE_CLASSID,
        to_i32(a.rows, "rows", path)?,
        to_i32(a.cols, "columns", path)?,
        to_i32(nnz, "nonzeros", path)?,
    ];
    write_i32_be(w, header.into_iter()).map_err(io)?;
    write_i32_be(w, std::iter::repeat_n(a.cols as i32, a.rows)).map_err(io)?;
    write_i32_be(w, (0..nnz).map(|k| (k % a.cols) as i32)).map_err(io)?;
    write_f64_be(w, &vals).map_err(io)
}

/// What a PETSc binary file holds.
#[derive(Debug, Clone)]
pub enum PetscObject {
    /// A matrix.
    Mat(SparseMatrix),
    /// A vector.
    Vec(Vec<f64>),
}

fn read_i32s<R: Read>(r: &mut R, n: usize, path: &Path) -> Result<Vec<i32>> {
    let mut b = vec![0u8; n * 4];
    r.read_exact(&mut b)
        .map_err(|e| Error::parse(path, Location::None, format!("truncated PETSc file: {e}")))?;
    Ok(b.chunks_exact(4)
        .map(|c| i32::from_be_bytes(c.try_into().unwrap()))
        .collect())
}

fn read_f64s<R: Read>(r: &mut R, n: usize, path: &Path) -> Result<Vec<f64>> {
    let mut b = vec![0u8; n * 8];
    r.read_exact(&mut b)
        .map_err(|e| Error::parse(path, Location::None, format!("truncated PETSc file: {e}")))?;
    Ok(b.chunks_exact(8)
        .map(|c| f64::from_be_bytes(c.try_into().unwrap()))
        .collect())
}

/// Read a PETSc binary file holding one `Mat` (AIJ layout) or one `Vec`.
///
/// # Errors
/// [`Error::Io`] when the file cannot be opened; [`Error::Parse`] naming the file when the
/// class id is unknown, a count is negative, the file is truncated or has trailing bytes, or
/// the row lengths and column indices are inconsistent.
pub fn read_petsc(path: &Path) -> Result<PetscObject> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut r = std::io::BufReader::new(f);
    let bad = |m: String| Error::parse(path, Location::None, m);
    let id = read_i32s(&mut r, 1, path)?[0];
    let obj = match id {
        VEC_FILE_CLASSID => {
            let n = read_i32s(&mut r, 1, path)?[0];
            let n = usize::try_from(n).map_err(|_| bad(format!("negative length {n}")))?;
            PetscObject::Vec(read_f64s(&mut r, n, path)?)
        }
        MAT_FILE_CLASSID => {
            let h = read_i32s(&mut r, 3, path)?;
            let [m, n, nz] = [h[0], h[1], h[2]].map(|x| usize::try_from(x).ok());
            let (Some(m), Some(n), Some(nz)) = (m, n, nz) else {
                return Err(bad(format!(
                    "negative header entry {h:?} (dense-format matrices are not supported)"
                )));
            };
            let lens = read_i32s(&mut r, m, path)?;
            let cols = read_i32s(&mut r, nz, path)?;
            let vals = read_f64s(&mut r, nz, path)?;
            let mut row_ptr = Vec::with_capacity(m + 1);
            row_ptr.push(0usize);
            for (i, &l) in lens.iter().enumerate() {
                let l = usize::try_from(l).map_err(|_| bad(format!("row {i} has length {l}")))?;
                row_ptr.push(row_ptr[i] + l);
            }
            if row_ptr[m] != nz {
                return Err(bad(format!(
                    "row lengths add up to {}, header says {nz} nonzeros",
                    row_ptr[m]
                )));
            }
            let mut col_idx = Vec::with_capacity(nz);
            for i in 0..m {
                let row = &cols[row_ptr[i]..row_ptr[i + 1]];
                if row.iter().any(|&c| c < 0 || c as usize >= n)
                    || row.windows(2).any(|w| w[0] >= w[1])
                {
                    return Err(bad(format!(
                        "row {i}: column indices out of range or not increasing"
                    )));
                }
                col_idx.extend(row.iter().map(|&c| c as usize));
            }
            // CSR of A = CSC of Aᵀ.
            let at = crate::operators::csc_from_parts(n, m, row_ptr, col_idx, vals);
            PetscObject::Mat(
                at.into_transpose()
                    .to_col_major()
                    .map_err(|_| Error::Numerical {
                        operation: "PETSc read".into(),
                        message: "out of memory transposing".into(),
                    })?,
            )
        }
        id => return Err(bad(format!("unknown PETSc class id {id}"))),
    };
    let mut rest = [0u8; 1];
    if r.read(&mut rest).map_err(|e| Error::io(path, e))? != 0 {
        return Err(bad("trailing bytes after the object".into()));
    }
    Ok(obj)
}
