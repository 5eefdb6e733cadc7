//! Matrix Market text files: sparse matrices in `coordinate` format (`general`, or `symmetric`
//! with the lower triangle only, as the standard says), dense arrays in `array` format
//! (column-major, as the standard says), all 1-based, streamed line by line.
//!
//! The banner is the exact `%%MatrixMarket matrix ...` that SciPy's `mmread`, MATLAB's
//! `mmread.m` and Julia's MatrixMarket.jl expect (nalgebra-sparse's writer emits a lowercase
//! banner that SciPy rejects, which is one reason hodge writes its own). Values are printed in
//! Rust's shortest round-trip form, so reading a file back gives the same `f64` bit for bit.

use super::array::{CscParts, DenseArray, DenseData};
use crate::error::{Error, Location, Result};
use crate::operators::SparseMatrix;
use std::io::{BufRead, Write};
use std::path::Path;

fn write_comments<W: Write>(w: &mut W, comments: &[String]) -> std::io::Result<()> {
    for c in comments {
        // A comment must stay one line: a newline inside would end it.
        for line in c.lines() {
            writeln!(w, "% {line}")?;
        }
    }
    Ok(())
}

/// Whether `p` is exactly symmetric (same pattern and bit-equal values across the diagonal).
/// Rows must be sorted within each column (hodge's matrices are).
pub(crate) fn is_symmetric(p: &CscParts) -> bool {
    if p.nrows != p.ncols {
        return false;
    }
    for j in 0..p.ncols {
        for k in p.col_ptr[j]..p.col_ptr[j + 1] {
            let i = p.row_idx[k];
            if i == j {
                continue;
            }
            let col_i = &p.row_idx[p.col_ptr[i]..p.col_ptr[i + 1]];
            match col_i.binary_search(&j) {
                Ok(t) if p.values[p.col_ptr[i] + t] == p.values[k] => {}
                _ => return false,
            }
        }
    }
    true
}

/// Write a sparse matrix in Matrix Market `coordinate real` format, with each of `comments` as
/// `%` lines after the banner. With `symmetric`, the banner says `symmetric` and only the
/// entries on or below the diagonal are written.
///
/// # Errors
/// [`Error::InvalidArgument`] if `symmetric` is asked for a matrix that is not exactly
/// symmetric (writing only its lower triangle would lose data); [`Error::Io`] naming `path`
/// when writing fails.
pub fn write_mtx_sparse<W: Write>(
    w: &mut W,
    m: &SparseMatrix,
    symmetric: bool,
    comments: &[String],
    path: &Path,
) -> Result<()> {
    let p = CscParts::of(m);
    if symmetric && !is_symmetric(&p) {
        return Err(Error::arg(
            "symmetric",
            format!(
                "{}: the matrix is not exactly symmetric; write it as general",
                path.display()
            ),
        ));
    }
    let io = |e| Error::io(path, e);
    let kind = if symmetric { "symmetric" } else { "general" };
    writeln!(w, "%%MatrixMarket matrix coordinate real {kind}").map_err(io)?;
    write_comments(w, comments).map_err(io)?;
    let stored = if symmetric {
        (0..p.ncols)
            .map(|j| {
                p.row_idx[p.col_ptr[j]..p.col_ptr[j + 1]]
                    .iter()
                    .filter(|&&i| i >= j)
                    .count()
            })
            .sum()
    } else {
        p.row_idx.len()
    };
    writeln!(w, "{} {} {}", p.nrows, p.ncols, stored).map_err(io)?;
    for j in 0..p.ncols {
        for k in p.col_ptr[j]..p.col_ptr[j + 1] {
            let i = p.row_idx[k];
            if symmetric && i < j {
                continue;
            }
            writeln!(w, "{} {} {:e}", i + 1, j + 1, p.values[k]).map_err(io)?;
        }
    }
    Ok(())
}

/// Write a dense array in Matrix Market `array` format (`real general`, or `integer general`
/// for index arrays), values in column-major order as the format requires.
///
/// # Errors
/// [`Error::Io`] naming `path` when writing fails.
pub fn write_mtx_array<W: Write>(
    w: &mut W,
    a: &DenseArray,
    comments: &[String],
    path: &Path,
) -> Result<()> {
    let io = |e| Error::io(path, e);
    let field = match a.data {
        DenseData::Real(_) => "real",
        DenseData::Index(_) => "integer",
    };
    writeln!(w, "%%MatrixMarket matrix array {field} general").map_err(io)?;
    write_comments(w, comments).map_err(io)?;
    writeln!(w, "{} {}", a.rows, a.cols).map_err(io)?;
    for j in 0..a.cols {
        for i in 0..a.rows {
            let k = i * a.cols + j;
            match &a.data {
                DenseData::Real(v) => writeln!(w, "{:e}", v[k]),
                DenseData::Index(v) => writeln!(w, "{}", v[k]),
            }
            .map_err(io)?;
        }
    }
    Ok(())
}

/// Read a sparse Matrix Market `coordinate real` file (`general` or `symmetric`), such as one
/// written by [`write_mtx_sparse`] and possibly edited, through sprs's reader. Duplicate
/// entries are summed, as the format intends.
///
/// # Errors
/// [`Error::Io`] when the file cannot be opened; [`Error::Parse`] naming the file when sprs
/// rejects it (bad banner, a non-real field, a malformed entry, an index out of range).
#[cfg(feature = "sprs")]
pub fn read_mtx(path: &Path) -> Result<SparseMatrix> {
    // sprs panics on an index beyond the declared shape; check the entries' range first with a
    // light scan so that a bad file is an error, not a panic.
    check_coordinate_ranges(path)?;
    let tri: sprs::TriMat<f64> = sprs::io::read_matrix_market(path).map_err(|e| match e {
        sprs::io::IoError::Io(e) => Error::io(path, e),
        e => Error::parse(path, Location::None, format!("Matrix Market: {e}")),
    })?;
    let csc: sprs::CsMat<f64> = tri.to_csc();
    Ok(super::interop::from_sprs(&csc))
}

/// Scan a coordinate file for entries outside the declared shape (naming the line).
#[cfg(feature = "sprs")]
fn check_coordinate_ranges(path: &Path) -> Result<()> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let r = std::io::BufReader::new(f);
    let mut size: Option<(usize, usize)> = None;
    for (n, line) in r.lines().enumerate() {
        let line = line.map_err(|e| Error::io(path, e))?;
        let t = line.trim();
        if n == 0 {
            if !t.to_ascii_lowercase().contains("coordinate") {
                return Err(Error::parse(
                    path,
                    Location::Line(1),
                    "expected a `%%MatrixMarket matrix coordinate` banner (use read_mtx_array for dense arrays)",
                ));
            }
            continue;
        }
        if t.is_empty() || t.starts_with('%') {
            continue;
        }
        let mut it = t.split_whitespace().map(|s| s.parse::<usize>());
        let (a, b) = (it.next(), it.next());
        let (Some(Ok(a)), Some(Ok(b))) = (a, b) else {
            return Err(Error::parse(
                path,
                Location::Line(n + 1),
                "expected two positive integer indices",
            ));
        };
        match size {
            None => size = Some((a, b)),
            Some((r, c)) => {
                if a == 0 || b == 0 || a > r || b > c {
                    return Err(Error::parse(
                        path,
                        Location::Line(n + 1),
                        format!(
                            "entry ({a}, {b}) outside the declared {r}×{c} (indices are 1-based)"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Read a dense Matrix Market `array` file (`real` or `integer`, `general`), as written by
/// [`write_mtx_array`].
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::Parse`] naming the file and line when
/// the banner, the size line or a value is malformed, or values are missing or extra.
pub fn read_mtx_array(path: &Path) -> Result<DenseArray> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let r = std::io::BufReader::new(f);
    let mut lines = r.lines().enumerate();
    let perr = |n: usize, m: String| Error::parse(path, Location::Line(n + 1), m);
    let (_, banner) = lines.next().ok_or_else(|| perr(0, "empty file".into()))?;
    let banner = banner.map_err(|e| Error::io(path, e))?;
    let b: Vec<String> = banner
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    if b.len() != 5 || b[0] != "%%matrixmarket" || b[1] != "matrix" || b[2] != "array" {
        return Err(perr(
            0,
            format!(
                "expected `%%MatrixMarket matrix array real|integer general`, found {banner:?}"
            ),
        ));
    }
    let integer = match b[3].as_str() {
        "real" | "double" => false,
        "integer" => true,
        f => return Err(perr(0, format!("unsupported field {f:?}"))),
    };
    if b[4] != "general" {
        return Err(perr(0, format!("unsupported symmetry {:?}", b[4])));
    }
    let mut size: Option<(usize, usize)> = None;
    let mut reals = Vec::new();
    let mut ints = Vec::new();
    for (n, line) in lines {
        let line = line.map_err(|e| Error::io(path, e))?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') {
            continue;
        }
        match size {
            None => {
                let v: Vec<usize> = t
                    .split_whitespace()
                    .map(|s| s.parse())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| perr(n, format!("bad size line {t:?}")))?;
                let [r, c] = v[..] else {
                    return Err(perr(n, format!("expected `rows cols`, found {t:?}")));
                };
                size = Some((r, c));
                if integer {
                    ints.reserve(r * c);
                } else {
                    reals.reserve(r * c);
                }
            }
            Some(_) => {
                if integer {
                    ints.push(
                        t.parse::<i64>()
                            .map_err(|_| perr(n, format!("bad integer {t:?}")))?,
                    );
                } else {
                    reals.push(
                        t.parse::<f64>()
                            .map_err(|_| perr(n, format!("bad real {t:?}")))?,
                    );
                }
            }
        }
    }
    let (rows, cols) = size.ok_or_else(|| perr(0, "no size line".into()))?;
    let got = if integer { ints.len() } else { reals.len() };
    if got != rows * cols {
        return Err(Error::parse(
            path,
            Location::None,
            format!("{got} values for a {rows}×{cols} array"),
        ));
    }
    // Column-major on disk, row-major in memory.
    fn transpose<T: Copy>(v: &[T], rows: usize, cols: usize) -> Vec<T> {
        (0..rows * cols)
            .map(|k| v[(k % cols) * rows + k / cols])
            .collect()
    }
    let data = if integer {
        DenseData::Index(transpose(&ints, rows, cols))
    } else {
        DenseData::Real(transpose(&reals, rows, cols))
    };
    Ok(DenseArray {
        rows,
        cols,
        vector: false,
        data,
    })
}
