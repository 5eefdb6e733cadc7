//! NumPy `.npy` (format 1.0) and SciPy sparse `.npz` files, written and read without a crate
//! beyond `zip`.
//!
//! The `.npy` header is written byte for byte as NumPy's `np.save` writes it (the dict with
//! sorted keys, NumPy's spare room for growing the first axis, space padding so that the data
//! starts on a 64-byte boundary, a final newline). A sparse matrix goes into a `.npz` as
//! `scipy.sparse.save_npz` writes a CSC matrix: the zip members `indices.npy`, `indptr.npy`,
//! `format.npy` (`b'csc'`), `shape.npy` (int64, length 2) and `data.npy` (float64), in that
//! order, stored (uncompressed) by default or deflated on request. Index arrays are int32 when
//! every index and the number of entries fit, int64 otherwise, as SciPy chooses.

use super::{CscParts, DenseArray, DenseData};
use crate::error::{Error, Location, Result};
use crate::operators::SparseMatrix;
use std::io::{Read, Seek, Write};
use std::path::Path;

/// Elements converted per chunk when streaming an array: 128 Ki elements (1 MiB of float64),
/// so that each chunk is at least as large as the writer's buffer and goes straight through it
/// rather than being copied once more.
const CHUNK: usize = 1 << 17;

/// The npy element types hodge writes and reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// Little-endian float64, `<f8`.
    F64,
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
            Dtype::I64 => "<i8".into(),
            Dtype::I32 => "<i4".into(),
            Dtype::Bytes(n) => format!("|S{n}"),
        }
    }

    fn size(&self) -> usize {
        match self {
            Dtype::F64 | Dtype::I64 => 8,
            Dtype::I32 => 4,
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
    let mut buf = vec![0u8; CHUNK * 8];
    for chunk in values.chunks(CHUNK) {
        for (o, v) in buf.chunks_exact_mut(8).zip(chunk) {
            o.copy_from_slice(&v.to_le_bytes());
        }
        w.write_all(&buf[..chunk.len() * 8])?;
    }
    Ok(())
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
    let mut buf = vec![0u8; CHUNK * 8];
    // One loop per width, without a per-element branch, so that the conversion vectorises.
    match dtype {
        Dtype::I32 => {
            for chunk in values.chunks(CHUNK) {
                for (o, &v) in buf.chunks_exact_mut(4).zip(chunk) {
                    o.copy_from_slice(&(v.to_i64() as i32).to_le_bytes());
                }
                w.write_all(&buf[..chunk.len() * 4])?;
            }
        }
        _ => {
            for chunk in values.chunks(CHUNK) {
                for (o, &v) in buf.chunks_exact_mut(8).zip(chunk) {
                    o.copy_from_slice(&v.to_i64().to_le_bytes());
                }
                w.write_all(&buf[..chunk.len() * 8])?;
            }
        }
    }
    Ok(())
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
    let zip_err = |e: zip::result::ZipError| Error::io(path, std::io::Error::other(e));
    let io = |e| Error::io(path, e);
    let mut z = zip::ZipWriter::new(w);
    let method = if compress {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    let opts = |bytes: usize| {
        zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .large_file(bytes as u64 >= u32::MAX as u64 - 4096)
    };
    let isz = idx.size();
    z.start_file("indices.npy", opts(64 + nnz * isz))
        .map_err(zip_err)?;
    z.write_all(&npy_header(idx, &[nnz])?).map_err(io)?;
    write_index_le(&mut z, &p.row_idx, idx).map_err(io)?;
    z.start_file("indptr.npy", opts(64 + (p.ncols + 1) * isz))
        .map_err(zip_err)?;
    z.write_all(&npy_header(idx, &[p.ncols + 1])?).map_err(io)?;
    write_index_le(&mut z, &p.col_ptr, idx).map_err(io)?;
    z.start_file("format.npy", opts(128)).map_err(zip_err)?;
    z.write_all(&npy_header(Dtype::Bytes(3), &[])?)
        .map_err(io)?;
    z.write_all(b"csc").map_err(io)?;
    z.start_file("shape.npy", opts(128)).map_err(zip_err)?;
    z.write_all(&npy_header(Dtype::I64, &[2])?).map_err(io)?;
    write_index_le(&mut z, &[p.nrows, p.ncols], Dtype::I64).map_err(io)?;
    z.start_file("data.npy", opts(64 + nnz * 8))
        .map_err(zip_err)?;
    z.write_all(&npy_header(Dtype::F64, &[nnz])?).map_err(io)?;
    write_f64_le(&mut z, &p.values).map_err(io)?;
    z.finish().map_err(zip_err)?;
    Ok(())
}

/// A parsed `.npy` array: its type, shape and raw little-endian bytes in C order.
struct RawNpy {
    dtype: Dtype,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

fn bad(path: &Path, what: &str, msg: impl Into<String>) -> Error {
    Error::parse(path, Location::None, format!("{what}: {}", msg.into()))
}

/// Parse one `.npy` stream (versions 1.0, 2.0 and 3.0; C order or Fortran order, converted to
/// C order; `<f8`, `<i8`, `<i4`, `|S<n>`).
fn read_raw_npy<R: Read>(r: &mut R, path: &Path, what: &str) -> Result<RawNpy> {
    let io = |e| Error::io(path, e);
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic).map_err(io)?;
    if &magic[..6] != b"\x93NUMPY" {
        return Err(bad(path, what, "not a .npy array (no \\x93NUMPY magic)"));
    }
    let hlen = match magic[6] {
        1 => {
            let mut l = [0u8; 2];
            r.read_exact(&mut l).map_err(io)?;
            u16::from_le_bytes(l) as usize
        }
        2 | 3 => {
            let mut l = [0u8; 4];
            r.read_exact(&mut l).map_err(io)?;
            u32::from_le_bytes(l) as usize
        }
        v => return Err(bad(path, what, format!("unsupported .npy version {v}"))),
    };
    let mut h = vec![0u8; hlen];
    r.read_exact(&mut h).map_err(io)?;
    let h = String::from_utf8_lossy(&h).into_owned();
    let field = |key: &str| -> Option<&str> {
        let at = h.find(&format!("'{key}':"))? + key.len() + 3;
        Some(h[at..].trim_start())
    };
    let descr = field("descr")
        .and_then(|s| s.strip_prefix('\''))
        .and_then(|s| s.split('\'').next())
        .ok_or_else(|| bad(path, what, "header has no 'descr'"))?;
    let dtype = match descr {
        "<f8" => Dtype::F64,
        "<i8" => Dtype::I64,
        "<i4" => Dtype::I32,
        d if d.starts_with("|S") => Dtype::Bytes(
            d[2..]
                .parse()
                .map_err(|_| bad(path, what, format!("bad dtype {d:?}")))?,
        ),
        d => {
            return Err(bad(
                path,
                what,
                format!("dtype {d:?} is not supported (expected <f8, <i8, <i4)"),
            ));
        }
    };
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
    let count: usize = shape.iter().product();
    let size = count
        .checked_mul(dtype.size())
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
    if fortran && shape.len() == 2 {
        let (rows, cols, s) = (shape[0], shape[1], dtype.size());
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
            _ => Err(bad(path, what, "expected an integer array")),
        }
    }

    fn reals(&self, path: &Path, what: &str) -> Result<Vec<f64>> {
        match self.dtype {
            Dtype::F64 => Ok(self
                .bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect()),
            _ => Err(bad(path, what, "expected a float64 array")),
        }
    }
}

/// Read a dense `.npy` file (float64, int64 or int32; rank 1 or 2) as written by hodge or NumPy.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read, [`Error::Parse`] naming the file when it is not
/// such an array.
pub fn read_npy(path: &Path) -> Result<DenseArray> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let raw = read_raw_npy(&mut std::io::BufReader::new(f), path, "npy")?;
    let (rows, cols, vector) = match raw.shape[..] {
        [n] => (n, 1, true),
        [r, c] => (r, c, false),
        _ => return Err(bad(path, "npy", "expected a rank-1 or rank-2 array")),
    };
    let data = match raw.dtype {
        Dtype::F64 => DenseData::Real(raw.reals(path, "npy")?),
        Dtype::I32 | Dtype::I64 => DenseData::Index(raw.ints(path, "npy")?),
        Dtype::Bytes(_) => return Err(bad(path, "npy", "byte-string arrays are not matrices")),
    };
    Ok(DenseArray {
        rows,
        cols,
        vector,
        data,
    })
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
    let m = super::csc_checked(inner, outer, ptr, idx, data);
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
