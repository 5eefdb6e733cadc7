//! NumPy `.npy` (format 1.0) and SciPy sparse `.npz` files, written and read without a crate
//! beyond `zip`; hodge's one implementation of both (used by `hodge export`, `hodge solve` and
//! `hodge spectrum`).
//!
//! The `.npy` header is written byte for byte as NumPy's `np.save` writes it (the dict with
//! sorted keys, NumPy's spare room for growing the first axis, space padding so that the data
//! starts on a 64-byte boundary, a final newline). A sparse matrix goes into a `.npz` as
//! `scipy.sparse.save_npz` writes a CSC matrix: the zip members `indices.npy`, `indptr.npy`,
//! `format.npy` (`b'csc'`), `shape.npy` (int64, length 2) and `data.npy` (float64), in that
//! order, stored (uncompressed) by default or deflated on request. Index arrays are int32 when
//! every index and the number of entries fit, int64 otherwise, as SciPy chooses. Named dense
//! arrays go into a `.npz` as `numpy.savez` writes them ([`write_npz_arrays`], [`save_npz`]).
//!
//! The readers take what NumPy writes for these element types: versions 1.0 to 3.0, either
//! byte order, C or Fortran order (converted to C order), float64 and float32 (widened to
//! float64), int64 and int32.

use super::array::{CscParts, DenseArray, DenseData};
use super::bytes::write_chunked;
use crate::error::{Error, Location, Result};
use crate::io::atomic::write_atomic;
use crate::operators::SparseMatrix;
use std::io::{Read, Seek, Write};
use std::path::Path;

/// The npy element types hodge writes and reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// Little-endian float64, `<f8`.
    F64,
    /// Little-endian float32, `<f4` (read only: hodge writes float64).
    F32,
    /// Little-endian int64, `<i8`.
    I64,
    /// Little-endian int32, `<i4`.
    I32,
    /// A fixed-width byte string of this many bytes, `|S<n>`.
    Bytes(usize),
}

impl Dtype {
    /// NumPy's `descr` string.
    pub fn descr(&self) -> String {
        match self {
            Dtype::F64 => "<f8".into(),
            Dtype::F32 => "<f4".into(),
            Dtype::I64 => "<i8".into(),
            Dtype::I32 => "<i4".into(),
            Dtype::Bytes(n) => format!("|S{n}"),
        }
    }

    fn size(&self) -> usize {
        match self {
            Dtype::F64 | Dtype::I64 => 8,
            Dtype::F32 | Dtype::I32 => 4,
            Dtype::Bytes(n) => *n,
        }
    }
}

/// NumPy's `repr` of a shape tuple: `()`, `(3,)`, `(3, 2)`.
fn shape_repr(shape: &[usize]) -> String {
    match shape {
        [] => "()".into(),
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The complete `.npy` version 1.0 header (magic, version, length, dict, padding, newline) for
/// a C-order array, exactly as NumPy ≥ 1.24 writes it. Its length is a multiple of 64.
///
/// # Errors
/// [`Error::InvalidArgument`] if the header would not fit version 1.0's 16-bit length (a shape
/// with thousands of axes).
pub fn npy_header(dtype: Dtype, shape: &[usize]) -> Result<Vec<u8>> {
    let mut dict = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        dtype.descr(),
        shape_repr(shape)
    );
    // NumPy leaves room to rewrite the first axis in place with up to 21 digits.
    if let Some(first) = shape.first() {
        let digits = first.to_string().len();
        dict.extend(std::iter::repeat_n(' ', 21usize.saturating_sub(digits)));
    }
    let hlen = dict.len() + 1; // with the newline
    let pad = 64 - ((10 + hlen) % 64); // NumPy pads even when already aligned (1..=64)
    let total = dict.len() + pad + 1;
    let total16 = u16::try_from(total).map_err(|_| {
        Error::arg(
            "shape",
            format!("npy header of {total} bytes does not fit format 1.0"),
        )
    })?;
    let mut h = Vec::with_capacity(10 + total);
    h.extend_from_slice(b"\x93NUMPY\x01\x00");
    h.extend_from_slice(&total16.to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.extend(std::iter::repeat_n(b' ', pad));
    h.push(b'\n');
    debug_assert_eq!(h.len() % 64, 0);
    Ok(h)
}

/// Stream `values` as little-endian float64.
pub(crate) fn write_f64_le<W: Write>(w: &mut W, values: &[f64]) -> std::io::Result<()> {
    write_chunked(w, values.iter().copied(), f64::to_le_bytes)
}

/// Integers that npy index arrays are made from.
pub(crate) trait ToI64 {
    fn to_i64(self) -> i64;
}
impl ToI64 for usize {
    #[inline]
    fn to_i64(self) -> i64 {
        self as i64
    }
}
impl ToI64 for i64 {
    #[inline]
    fn to_i64(self) -> i64 {
        self
    }
}

/// Stream `values` as little-endian integers of the given width (4 or 8 bytes). The caller has
/// checked that every value fits.
pub(crate) fn write_index_le<W: Write, T: Copy + ToI64>(
    w: &mut W,
    values: &[T],
    dtype: Dtype,
) -> std::io::Result<()> {
    let v = values.iter().map(|&v| v.to_i64());
    match dtype {
        Dtype::I32 => write_chunked(w, v.map(|x| x as i32), i32::to_le_bytes),
        _ => write_chunked(w, v, i64::to_le_bytes),
    }
}

/// Write a dense array as a `.npy` stream: float64 or int64, C order, shape `(rows, cols)` (or
/// `(rows,)` when the array is a vector, `cols == 1` and [`DenseArray::vector`] is set).
///
/// # Errors
/// [`Error::Io`] naming `path` (used only for the message) when writing fails.
pub fn write_npy<W: Write>(w: &mut W, a: &DenseArray, path: &Path) -> Result<()> {
    let shape = a.npy_shape();
    let io = |e| Error::io(path, e);
    match &a.data {
        DenseData::Real(v) => {
            w.write_all(&npy_header(Dtype::F64, &shape)?).map_err(io)?;
            write_f64_le(w, v).map_err(io)
        }
        DenseData::Index(v) => {
            w.write_all(&npy_header(Dtype::I64, &shape)?).map_err(io)?;
            write_index_le(w, v, Dtype::I64).map_err(io)
        }
    }
}

/// The index dtype SciPy would use: int32 when the dimensions and the number of entries fit.
fn index_dtype(nrows: usize, ncols: usize, nnz: usize) -> Dtype {
    if nrows.max(ncols).max(nnz) <= i32::MAX as usize {
        Dtype::I32
    } else {
        Dtype::I64
    }
}

/// Zip options for one member of about `bytes` bytes: stored or deflated, and Zip64 only when
/// the member may not fit 32-bit sizes.
fn member_options(compress: bool, bytes: usize) -> zip::write::SimpleFileOptions {
    let method = if compress {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    zip::write::SimpleFileOptions::default()
        .compression_method(method)
        .large_file(bytes as u64 >= u32::MAX as u64 - 4096)
}

fn zip_err(path: &Path) -> impl Fn(zip::result::ZipError) -> Error + '_ {
    move |e| Error::io(path, std::io::Error::other(e))
}

/// Write `m` as a SciPy `.npz` (CSC), readable by `scipy.sparse.load_npz`. `compress` deflates
/// each member (as `save_npz(compressed=True)` does); otherwise members are stored.
///
/// # Errors
/// [`Error::Io`] naming `path` when writing fails.
pub fn write_npz<W: Write + Seek>(
    w: W,
    m: &SparseMatrix,
    compress: bool,
    path: &Path,
) -> Result<()> {
    let p = CscParts::of(m);
    let nnz = p.row_idx.len();
    let idx = index_dtype(p.nrows, p.ncols, nnz);
    let zip_err = zip_err(path);
    let io = |e| Error::io(path, e);
    let mut z = zip::ZipWriter::new(w);
    let opts = |bytes: usize| member_options(compress, bytes);
    let isz = idx.size();
    z.start_file("indices.npy", opts(64 + nnz * isz))
        .map_err(&zip_err)?;
    z.write_all(&npy_header(idx, &[nnz])?).map_err(io)?;
    write_index_le(&mut z, &p.row_idx, idx).map_err(io)?;
    z.start_file("indptr.npy", opts(64 + (p.ncols + 1) * isz))
        .map_err(&zip_err)?;
    z.write_all(&npy_header(idx, &[p.ncols + 1])?).map_err(io)?;
    write_index_le(&mut z, &p.col_ptr, idx).map_err(io)?;
    z.start_file("format.npy", opts(128)).map_err(&zip_err)?;
    z.write_all(&npy_header(Dtype::Bytes(3), &[])?)
        .map_err(io)?;
    z.write_all(b"csc").map_err(io)?;
    z.start_file("shape.npy", opts(128)).map_err(&zip_err)?;
    z.write_all(&npy_header(Dtype::I64, &[2])?).map_err(io)?;
    write_index_le(&mut z, &[p.nrows, p.ncols], Dtype::I64).map_err(io)?;
    z.start_file("data.npy", opts(64 + nnz * 8))
        .map_err(&zip_err)?;
    z.write_all(&npy_header(Dtype::F64, &[nnz])?).map_err(io)?;
    write_f64_le(&mut z, &p.values).map_err(io)?;
    z.finish().map_err(&zip_err)?;
    Ok(())
}

/// Write named dense arrays as a `.npz`, as `numpy.savez` (stored) or `numpy.savez_compressed`
/// (`compress`) writes them: one member `NAME.npy` per array, in the order given, each written
/// by [`write_npy`]. `np.load(path)[NAME]` gives the array back.
///
/// # Errors
/// [`Error::Io`] naming `path` when writing fails.
pub fn write_npz_arrays<W: Write + Seek>(
    w: W,
    arrays: &[(&str, &DenseArray)],
    compress: bool,
    path: &Path,
) -> Result<()> {
    let zip_err = zip_err(path);
    let mut z = zip::ZipWriter::new(w);
    for (name, a) in arrays {
        z.start_file(
            format!("{name}.npy"),
            member_options(compress, 128 + a.rows * a.cols * 8),
        )
        .map_err(&zip_err)?;
        write_npy(&mut z, a, path)?;
    }
    z.finish().map_err(&zip_err)?;
    Ok(())
}

/// Write `a` to the file `path` as `.npy` ([`write_npy`]), atomically.
///
/// # Errors
/// [`Error::Io`] naming `path`.
pub fn save_npy(path: &Path, a: &DenseArray) -> Result<()> {
    write_atomic(path, |w| write_npy(w, a, path))
}

/// Write named dense arrays to the file `path` as an uncompressed `.npz`
/// ([`write_npz_arrays`], as `numpy.savez`), atomically.
///
/// # Errors
/// [`Error::Io`] naming `path`.
pub fn save_npz(path: &Path, arrays: &[(&str, &DenseArray)]) -> Result<()> {
    write_atomic(path, |w| write_npz_arrays(&mut *w, arrays, false, path))
}

/// A parsed `.npy` array: its type, shape and raw little-endian bytes in C order.
struct RawNpy {
    /// The `descr` as written in the file (`<f8`, `>f4`, ...), for messages.
    descr: String,
    dtype: Dtype,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

fn bad(path: &Path, what: &str, msg: impl Into<String>) -> Error {
    Error::parse(path, Location::None, format!("{what}: {}", msg.into()))
}

/// The element type of a `descr` and whether its bytes must be swapped to little-endian.
fn parse_descr(d: &str) -> Option<(Dtype, bool)> {
    if let Some(n) = d.strip_prefix("|S") {
        return n.parse().ok().map(|n| (Dtype::Bytes(n), false));
    }
    let (order, kind) = d.split_at_checked(1)?;
    let swap = match order {
        "<" | "|" => false,
        ">" => true,
        "=" => cfg!(target_endian = "big"),
        _ => return None,
    };
    let dtype = match kind {
        "f8" => Dtype::F64,
        "f4" => Dtype::F32,
        "i8" => Dtype::I64,
        "i4" => Dtype::I32,
        _ => return None,
    };
    Some((dtype, swap))
}

/// Parse one `.npy` stream (versions 1.0, 2.0 and 3.0; C order or Fortran order, converted to
/// C order; either byte order, converted to little-endian; `f8`, `f4`, `i8`, `i4`, `|S<n>`).
fn read_raw_npy<R: Read>(r: &mut R, path: &Path, what: &str) -> Result<RawNpy> {
    let io = |e| Error::io(path, e);
    // A file that ends inside the header is malformed, not unreadable.
    let truncated = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            bad(path, what, "truncated header")
        } else {
            Error::io(path, e)
        }
    };
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic).map_err(truncated)?;
    if &magic[..6] != b"\x93NUMPY" {
        return Err(bad(path, what, "not a .npy array (no \\x93NUMPY magic)"));
    }
    let hlen = match magic[6] {
        1 => {
            let mut l = [0u8; 2];
            r.read_exact(&mut l).map_err(truncated)?;
            u16::from_le_bytes(l) as usize
        }
        2 | 3 => {
            let mut l = [0u8; 4];
            r.read_exact(&mut l).map_err(truncated)?;
            u32::from_le_bytes(l) as usize
        }
        v => return Err(bad(path, what, format!("unsupported .npy version {v}"))),
    };
    let mut h = vec![0u8; hlen];
    r.read_exact(&mut h).map_err(truncated)?;
    let h = String::from_utf8_lossy(&h).into_owned();
    let field = |key: &str| -> Option<&str> {
        let at = h.find(&format!("'{key}':"))? + key.len() + 3;
        Some(h[at..].trim_start())
    };
    let descr = field("descr")
        .and_then(|s| s.strip_prefix(['\'', '"']))
        .and_then(|s| s.split(['\'', '"']).next())
        .ok_or_else(|| bad(path, what, "header has no 'descr'"))?;
    let (dtype, swap) = parse_descr(descr).ok_or_else(|| {
        bad(
            path,
            what,
            format!(
                "dtype {descr:?} is not supported (expected float64, float32, int64, int32 or a byte string)"
            ),
        )
    })?;
    let fortran = field("fortran_order")
        .map(|s| s.starts_with("True"))
        .ok_or_else(|| bad(path, what, "header has no 'fortran_order'"))?;
    let shape_s = field("shape")
        .and_then(|s| s.strip_prefix('('))
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad(path, what, "header has no 'shape'"))?;
    let shape: Vec<usize> = shape_s
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(path, what, format!("bad shape ({shape_s})")))?;
    let count = shape
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n))
        .ok_or_else(|| bad(path, what, "array too large"))?;
    let s = dtype.size();
    let size = count
        .checked_mul(s)
        .ok_or_else(|| bad(path, what, "array too large"))?;
    let mut bytes = Vec::new();
    r.take(size as u64).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() != size {
        return Err(bad(
            path,
            what,
            format!("truncated: {} of {size} data bytes", bytes.len()),
        ));
    }
    if swap {
        bytes.chunks_exact_mut(s).for_each(<[u8]>::reverse);
    }
    if fortran && shape.len() == 2 {
        let (rows, cols) = (shape[0], shape[1]);
        let mut c = vec![0u8; size];
        for i in 0..rows {
            for j in 0..cols {
                let src = (j * rows + i) * s;
                let dst = (i * cols + j) * s;
                c[dst..dst + s].copy_from_slice(&bytes[src..src + s]);
            }
        }
        bytes = c;
    } else if fortran && shape.len() > 2 {
        return Err(bad(path, what, "Fortran-order arrays of rank > 2"));
    }
    Ok(RawNpy {
        descr: descr.to_string(),
        dtype,
        shape,
        bytes,
    })
}

impl RawNpy {
    fn ints(&self, path: &Path, what: &str) -> Result<Vec<i64>> {
        match self.dtype {
            Dtype::I32 => Ok(self
                .bytes
                .chunks_exact(4)
                .map(|b| i32::from_le_bytes(b.try_into().unwrap()) as i64)
                .collect()),
            Dtype::I64 => Ok(self
                .bytes
                .chunks_exact(8)
                .map(|b| i64::from_le_bytes(b.try_into().unwrap()))
                .collect()),
            _ => Err(bad(
                path,
                what,
                format!("expected an integer array, not dtype {:?}", self.descr),
            )),
        }
    }

    fn reals(&self, path: &Path, what: &str) -> Result<Vec<f64>> {
        match self.dtype {
            Dtype::F64 => Ok(self
                .bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect()),
            // float32 widens to float64 exactly.
            Dtype::F32 => Ok(self
                .bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()) as f64)
                .collect()),
            _ => Err(bad(
                path,
                what,
                format!(
                    "dtype {:?} is not supported here (a float64 or float32 array is needed)",
                    self.descr
                ),
            )),
        }
    }

    /// The array as a [`DenseArray`]; `real_only` refuses integer arrays.
    fn into_dense(self, path: &Path, real_only: bool) -> Result<DenseArray> {
        let (rows, cols, vector) = match self.shape[..] {
            [n] => (n, 1, true),
            [r, c] => (r, c, false),
            _ => {
                return Err(bad(
                    path,
                    "npy",
                    format!(
                        "the array has {} dimensions; a rank-1 or rank-2 array is needed",
                        self.shape.len()
                    ),
                ));
            }
        };
        let data = match self.dtype {
            Dtype::I32 | Dtype::I64 if !real_only => DenseData::Index(self.ints(path, "npy")?),
            Dtype::Bytes(_) => return Err(bad(path, "npy", "byte-string arrays are not matrices")),
            _ => DenseData::Real(self.reals(path, "npy")?),
        };
        Ok(DenseArray {
            rows,
            cols,
            vector,
            data,
        })
    }
}

fn open_npy(path: &Path) -> Result<RawNpy> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_raw_npy(&mut std::io::BufReader::new(f), path, "npy")
}

/// Read a dense `.npy` file (rank 1 or 2; float64 or float32 as [`DenseData::Real`], int64 or
/// int32 as [`DenseData::Index`]) as written by hodge or NumPy.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read, [`Error::Parse`] naming the file when it is not
/// such an array.
pub fn read_npy(path: &Path) -> Result<DenseArray> {
    open_npy(path)?.into_dense(path, false)
}

/// Read a dense real `.npy` file (rank 1 or 2, float64 or float32) as [`DenseData::Real`]: the
/// reader for numeric input such as `hodge solve --rhs`.
///
/// # Errors
/// As [`read_npy`]; also [`Error::Parse`] naming the dtype for an integer array.
pub fn read_npy_real(path: &Path) -> Result<DenseArray> {
    open_npy(path)?.into_dense(path, true)
}

/// Read a SciPy sparse `.npz` (CSC or CSR, as `scipy.sparse.save_npz` writes it, stored or
/// deflated) into a [`SparseMatrix`].
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::Parse`] naming the file and member when
/// a member is missing or malformed, the format is not `csc`/`csr`, or the index arrays are
/// inconsistent (out-of-range or unsorted indices, duplicates, a decreasing `indptr`).
pub fn read_npz(path: &Path) -> Result<SparseMatrix> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut z = zip::ZipArchive::new(std::io::BufReader::new(f))
        .map_err(|e| bad(path, "npz", format!("not a zip archive: {e}")))?;
    let mut member = |name: &str| -> Result<RawNpy> {
        let mut m = z
            .by_name(name)
            .map_err(|_| bad(path, "npz", format!("no member {name}")))?;
        read_raw_npy(&mut m, path, name)
    };
    let format = member("format.npy")?;
    let format = String::from_utf8_lossy(&format.bytes)
        .trim_end_matches('\0')
        .to_string();
    let shape = member("shape.npy")?.ints(path, "shape.npy")?;
    let indptr = member("indptr.npy")?.ints(path, "indptr.npy")?;
    let indices = member("indices.npy")?.ints(path, "indices.npy")?;
    let data = member("data.npy")?.reals(path, "data.npy")?;
    let [nrows, ncols] = shape[..] else {
        return Err(bad(path, "shape.npy", "expected two dimensions"));
    };
    if nrows < 0 || ncols < 0 {
        return Err(bad(path, "shape.npy", "negative dimension"));
    }
    let (nrows, ncols) = (nrows as usize, ncols as usize);
    let (outer, inner) = match format.as_str() {
        "csc" => (ncols, nrows),
        "csr" => (nrows, ncols),
        f => {
            return Err(bad(
                path,
                "format.npy",
                format!("sparse format {f:?} is not supported (expected csc or csr)"),
            ));
        }
    };
    let to_usize = |v: Vec<i64>, what: &str, bound: usize| -> Result<Vec<usize>> {
        v.into_iter()
            .map(|x| {
                usize::try_from(x)
                    .ok()
                    .filter(|&u| u <= bound)
                    .ok_or_else(|| bad(path, what, format!("index {x} out of range")))
            })
            .collect()
    };
    let ptr = to_usize(indptr, "indptr.npy", data.len())?;
    let idx = to_usize(indices, "indices.npy", inner)?;
    if ptr.len() != outer + 1 || ptr[0] != 0 || ptr[outer] != data.len() || idx.len() != data.len()
    {
        return Err(bad(
            path,
            "npz",
            "indptr, indices and data lengths are inconsistent",
        ));
    }
    for k in 0..outer {
        if ptr[k] > ptr[k + 1] {
            return Err(bad(path, "indptr.npy", format!("decreases at {k}")));
        }
        let s = &idx[ptr[k]..ptr[k + 1]];
        if s.iter().any(|&i| i >= inner) || s.windows(2).any(|w| w[0] >= w[1]) {
            return Err(bad(
                path,
                "indices.npy",
                format!(
                    "indices of {} {k} are out of range or not strictly increasing",
                    if outer == ncols { "column" } else { "row" }
                ),
            ));
        }
    }
    // The CSR arrays of A are the CSC arrays of Aᵀ (inner × outer in both cases).
    let m = crate::operators::csc_from_parts(inner, outer, ptr, idx, data);
    Ok(if format == "csc" {
        m
    } else {
        m.into_transpose()
            .to_col_major()
            .map_err(|_| Error::Numerical {
                operation: "npz read".into(),
                message: "out of memory transposing".into(),
            })?
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(bytes: &[u8]) -> Result<DenseArray> {
        read_raw_npy(&mut &bytes[..], Path::new("x.npy"), "npy")?
            .into_dense(Path::new("x.npy"), false)
    }

    fn parse_real(bytes: &[u8]) -> Result<DenseArray> {
        read_raw_npy(&mut &bytes[..], Path::new("x.npy"), "npy")?
            .into_dense(Path::new("x.npy"), true)
    }

    fn npy_bytes(a: &DenseArray) -> Vec<u8> {
        let mut v = Vec::new();
        write_npy(&mut v, a, Path::new("x.npy")).unwrap();
        v
    }

    /// A `.npy` with a hand-made header `dict` and the given data bytes.
    fn handmade(version: u8, dict: &str, data: &[u8]) -> Vec<u8> {
        let mut v = b"\x93NUMPY".to_vec();
        v.extend([version, 0]);
        if version == 1 {
            v.extend((dict.len() as u16).to_le_bytes());
        } else {
            v.extend((dict.len() as u32).to_le_bytes());
        }
        v.extend(dict.as_bytes());
        v.extend(data);
        v
    }

    #[test]
    fn round_trip_1d_and_2d() {
        for a in [
            DenseArray::vector(vec![1.0, -2.5, 3.25]),
            DenseArray {
                rows: 2,
                cols: 3,
                vector: false,
                data: DenseData::Real(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
            },
        ] {
            let b = npy_bytes(&a);
            assert_eq!((b.len() - 8 * a.rows * a.cols) % 64, 0);
            let r = parse(&b).unwrap();
            assert_eq!(r, a);
        }
    }

    #[test]
    fn refuses_ints_for_real_input_and_truncation() {
        let a = DenseArray::vector(vec![0.0; 4]);
        let b = npy_bytes(&a);
        assert!(parse(&b[..b.len() - 1]).is_err());
        assert!(parse(&b[..20]).is_err());
        let mut ints = b.clone();
        let at = ints.windows(3).position(|w| w == b"<f8").unwrap();
        ints[at + 1] = b'i';
        let e = parse_real(&ints).unwrap_err();
        assert!(e.to_string().contains("<i8"), "{e}");
        // The general reader takes the same bytes as indices.
        assert_eq!(parse(&ints).unwrap().data, DenseData::Index(vec![0; 4]));
    }

    #[test]
    fn reads_float32_big_endian_fortran_order_and_version_2() {
        // [[1, 2, 3], [4, 5, 6]] as float32, Fortran order: columns (1, 4), (2, 5), (3, 6).
        let f32s: Vec<u8> = [1.0f32, 4.0, 2.0, 5.0, 3.0, 6.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let b = handmade(
            1,
            "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }\n",
            &f32s,
        );
        let want = DenseData::Real(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let a = parse_real(&b).unwrap();
        assert_eq!((a.rows, a.cols, a.vector, &a.data), (2, 3, false, &want));
        // Big-endian float64, C order, header version 2.0.
        let f64s: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        let b = handmade(
            2,
            "{'descr': '>f8', 'fortran_order': False, 'shape': (2, 3), }\n",
            &f64s,
        );
        assert_eq!(parse_real(&b).unwrap().data, want);
        // Big-endian int32 vector.
        let i32s: Vec<u8> = [7i32, -8].iter().flat_map(|x| x.to_be_bytes()).collect();
        let b = handmade(
            1,
            "{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }\n",
            &i32s,
        );
        assert_eq!(parse(&b).unwrap().data, DenseData::Index(vec![7, -8]));
        // Rank 3 and complex are refused with what they are.
        let b = handmade(
            1,
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1, 1), }\n",
            &[0; 8],
        );
        assert!(parse(&b).unwrap_err().to_string().contains("3 dimensions"));
        let b = handmade(
            1,
            "{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }\n",
            &[0; 16],
        );
        assert!(parse(&b).unwrap_err().to_string().contains("<c16"));
    }

    #[test]
    fn dense_npz_members_in_order() {
        let vals = DenseArray::vector(vec![0.0, 2.0]);
        let vecs = DenseArray::from_mat(faer::Mat::<f64>::identity(3, 2).as_ref(), false);
        let mut c = std::io::Cursor::new(Vec::new());
        write_npz_arrays(
            &mut c,
            &[("eigenvalues", &vals), ("eigenvectors", &vecs)],
            false,
            Path::new("x.npz"),
        )
        .unwrap();
        let mut z = zip::ZipArchive::new(std::io::Cursor::new(c.into_inner())).unwrap();
        let names: Vec<String> = (0..z.len())
            .map(|i| z.by_index(i).unwrap().name().unwrap().to_string())
            .collect();
        assert_eq!(names, ["eigenvalues.npy", "eigenvectors.npy"]);
        for (name, a) in [("eigenvalues.npy", &vals), ("eigenvectors.npy", &vecs)] {
            let mut m = z.by_name(name).unwrap();
            assert_eq!(m.compression(), zip::CompressionMethod::Stored);
            let back = read_raw_npy(&mut m, Path::new("x.npz"), name)
                .unwrap()
                .into_dense(Path::new("x.npz"), false)
                .unwrap();
            assert_eq!(&back, a);
        }
    }
}
