//! Conversions between hodge's [`SparseMatrix`] (faer, column-compressed) and the sparse types
//! of nalgebra-sparse and sprs. Every conversion copies the three arrays unchanged: values are
//! bit-identical, and faer → other → faer gives back the same matrix.

#[cfg(any(feature = "nalgebra", feature = "sprs"))]
use super::array::CscParts;
#[cfg(any(feature = "nalgebra", feature = "sprs"))]
use crate::operators::SparseMatrix;
#[cfg(any(feature = "nalgebra", feature = "sprs"))]
use crate::operators::csc_from_parts;

/// Convert to nalgebra-sparse's [`CscMatrix`](nalgebra_sparse::CscMatrix) (same shape, same
/// entries; rows sorted within each column).
#[cfg(feature = "nalgebra")]
pub fn to_nalgebra_csc(m: &SparseMatrix) -> nalgebra_sparse::CscMatrix<f64> {
    let p = CscParts::of(m);
    nalgebra_sparse::CscMatrix::try_from_csc_data(
        p.nrows,
        p.ncols,
        p.col_ptr.into_owned(),
        p.row_idx.into_owned(),
        p.values.into_owned(),
    )
    .expect("a faer matrix with sorted rows is a valid CSC matrix")
}

/// Convert from nalgebra-sparse's [`CscMatrix`](nalgebra_sparse::CscMatrix).
#[cfg(feature = "nalgebra")]
pub fn from_nalgebra_csc(m: &nalgebra_sparse::CscMatrix<f64>) -> SparseMatrix {
    let (ptr, idx, val) = m.csc_data();
    csc_from_parts(
        m.nrows(),
        m.ncols(),
        ptr.to_vec(),
        idx.to_vec(),
        val.to_vec(),
    )
}

/// Convert to sprs's [`CsMat`](sprs::CsMat) in CSC storage (same shape, same entries).
#[cfg(feature = "sprs")]
pub fn to_sprs(m: &SparseMatrix) -> sprs::CsMat<f64> {
    let p = CscParts::of(m);
    sprs::CsMat::new_csc(
        (p.nrows, p.ncols),
        p.col_ptr.into_owned(),
        p.row_idx.into_owned(),
        p.values.into_owned(),
    )
}

/// Convert from sprs's [`CsMat`](sprs::CsMat), in CSC or CSR storage (a CSR matrix is
/// converted to CSC; the entries are the same).
#[cfg(feature = "sprs")]
pub fn from_sprs(m: &sprs::CsMat<f64>) -> SparseMatrix {
    let csc;
    let m = if m.is_csc() {
        m
    } else {
        csc = m.to_csc();
        &csc
    };
    // The index pointer of a sprs matrix may start past 0 (a view into larger storage).
    let raw = m.indptr();
    let raw = raw.raw_storage();
    let (lo, hi) = (raw[0], raw[raw.len() - 1]);
    let ptr: Vec<usize> = raw.iter().map(|&p| p - lo).collect();
    csc_from_parts(
        m.rows(),
        m.cols(),
        ptr,
        m.indices()[lo..hi].to_vec(),
        m.data()[lo..hi].to_vec(),
    )
}
