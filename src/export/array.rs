//! The arrays that every format writes: a sparse matrix's compressed columns ([`CscParts`]) and
//! dense row-major arrays of reals or indices ([`DenseArray`]). The formats (`npy`, `mtx`,
//! `petsc`) import these; nothing here knows a format.

use crate::operators::SparseMatrix;
use std::borrow::Cow;

/// The compact column-compressed arrays of a matrix, rows sorted within each column: borrowed
/// when the faer matrix already is so (hodge's always are), copied otherwise.
pub(crate) struct CscParts<'a> {
    pub nrows: usize,
    pub ncols: usize,
    pub col_ptr: Cow<'a, [usize]>,
    pub row_idx: Cow<'a, [usize]>,
    pub values: Cow<'a, [f64]>,
}

impl<'a> CscParts<'a> {
    pub fn of(m: &'a SparseMatrix) -> CscParts<'a> {
        let (sym, vals) = m.parts();
        let (nrows, ncols) = (m.nrows(), m.ncols());
        let ptr = sym.col_ptr();
        let rows = sym.row_idx();
        let sorted = (0..ncols).all(|j| {
            let r = sym.col_range(j);
            rows[r].windows(2).all(|w| w[0] < w[1])
        });
        if sym.col_nnz().is_none() && ptr[0] == 0 && sorted {
            let end = ptr[ncols];
            return CscParts {
                nrows,
                ncols,
                col_ptr: Cow::Borrowed(ptr),
                row_idx: Cow::Borrowed(&rows[..end]),
                values: Cow::Borrowed(&vals[..end]),
            };
        }
        let mut col_ptr = Vec::with_capacity(ncols + 1);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        col_ptr.push(0);
        for j in 0..ncols {
            let r = sym.col_range(j);
            let mut col: Vec<(usize, f64)> = rows[r.clone()]
                .iter()
                .copied()
                .zip(vals[r].iter().copied())
                .collect();
            col.sort_by_key(|e| e.0);
            for (i, v) in col {
                row_idx.push(i);
                values.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        CscParts {
            nrows,
            ncols,
            col_ptr: Cow::Owned(col_ptr),
            row_idx: Cow::Owned(row_idx),
            values: Cow::Owned(values),
        }
    }
}

/// The values of a dense array: real, or 0-based indices.
#[derive(Debug, Clone, PartialEq)]
pub enum DenseData {
    /// float64 values.
    Real(Vec<f64>),
    /// Integer values (vertex indices of F and E).
    Index(Vec<i64>),
}

/// A dense array, row-major: `rows × cols`, entry `(i, j)` at `i * cols + j`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseArray {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Written to `.npy` with shape `(rows,)` rather than `(rows, 1)` (requires `cols == 1`).
    pub vector: bool,
    /// The values.
    pub data: DenseData,
}

impl DenseArray {
    /// A per-element vector (npy shape `(n,)`).
    pub fn vector(v: Vec<f64>) -> DenseArray {
        DenseArray {
            rows: v.len(),
            cols: 1,
            vector: true,
            data: DenseData::Real(v),
        }
    }

    /// A real `n × k` array from rows.
    pub fn from_rows<const K: usize>(rows: &[[f64; K]]) -> DenseArray {
        DenseArray {
            rows: rows.len(),
            cols: K,
            vector: false,
            data: DenseData::Real(rows.iter().flatten().copied().collect()),
        }
    }

    /// An integer `n × k` array from rows.
    pub fn index_rows<const K: usize>(rows: &[[u32; K]]) -> DenseArray {
        DenseArray {
            rows: rows.len(),
            cols: K,
            vector: false,
            data: DenseData::Index(rows.iter().flatten().map(|&x| x as i64).collect()),
        }
    }

    /// A real `n × k` array from a matrix; with `vector` and `k = 1` it is written with npy
    /// shape `(n,)`.
    pub fn from_mat(m: faer::MatRef<'_, f64>, vector: bool) -> DenseArray {
        let (rows, cols) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            data.extend((0..cols).map(|j| m[(i, j)]));
        }
        DenseArray {
            rows,
            cols,
            vector: vector && cols == 1,
            data: DenseData::Real(data),
        }
    }

    /// The array as a `rows × cols` matrix; `None` for integer data.
    pub fn to_mat(&self) -> Option<faer::Mat<f64>> {
        match &self.data {
            DenseData::Real(v) => Some(faer::Mat::from_fn(self.rows, self.cols, |i, j| {
                v[i * self.cols + j]
            })),
            DenseData::Index(_) => None,
        }
    }

    /// The shape as `.npy` records it: `[rows]` for a vector, else `[rows, cols]`.
    pub fn npy_shape(&self) -> Vec<usize> {
        if self.vector && self.cols == 1 {
            vec![self.rows]
        } else {
            vec![self.rows, self.cols]
        }
    }
}
