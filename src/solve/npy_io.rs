//! A minimal NumPy `.npy` reader and writer (float64, 1-D or 2-D) and an uncompressed `.npz`
//! writer, for `hodge solve` and `hodge spectrum`.
//!
//! Interim: to be unified with the export module's npy/npz code when both are merged.

use crate::error::{Error, Location, Result};
use crate::io::atomic::{io_err, write_atomic};
use faer::Mat;
use std::io::Write;
use std::path::Path;

/// A dense float64 array read from or written to `.npy`: `shape` is `[n]` or `[n, k]`; `data`
/// is in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// The shape (one or two dimensions).
    pub shape: Vec<usize>,
    /// The values in C order.
    pub data: Vec<f64>,
}

impl NpyArray {
    /// The array as an n×k matrix (a 1-D array is one column).
    pub fn to_mat(&self) -> Mat<f64> {
        let (n, k) = match self.shape.as_slice() {
            [n] => (*n, 1),
            [n, k] => (*n, *k),
            _ => unreachable!("NpyArray has one or two dimensions"),
        };
        Mat::from_fn(n, k, |i, j| self.data[i * k + j])
    }

    /// An n×k matrix as a 2-D array, or as a 1-D array if `flatten_single` and k = 1.
    pub fn from_mat(m: faer::MatRef<'_, f64>, flatten_single: bool) -> NpyArray {
        let (n, k) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(n * k);
        for i in 0..n {
            for j in 0..k {
                data.push(m[(i, j)]);
            }
        }
        let shape = if flatten_single && k == 1 {
            vec![n]
        } else {
            vec![n, k]
        };
        NpyArray { shape, data }
    }
}

fn parse_err(path: &Path, msg: impl Into<String>) -> Error {
    Error::parse(path, Location::None, msg)
}

/// Extract the value text of `'key':` from a Python dict literal.
fn header_field<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!("'{key}':");
    let start = header.find(&pat)? + pat.len();
    Some(header[start..].trim_start())
}

/// Read a `.npy` file holding a 1-D or 2-D array of float64 (`<f8`, `>f8`) or float32, in C
/// or Fortran order.
///
/// # Errors
/// [`Error::Io`]; [`Error::Parse`] for a bad magic, header, dtype, shape or truncated data.
pub fn read_npy(path: &Path) -> Result<NpyArray> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_npy(path, &bytes)
}

fn parse_npy(path: &Path, bytes: &[u8]) -> Result<NpyArray> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(parse_err(path, "not a .npy file (bad magic)"));
    }
    let major = bytes[6];
    let (hlen, hstart) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(parse_err(path, "truncated .npy header"));
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => return Err(parse_err(path, format!("unsupported .npy version {v}"))),
    };
    let hend = hstart + hlen;
    if bytes.len() < hend {
        return Err(parse_err(path, "truncated .npy header"));
    }
    let header = std::str::from_utf8(&bytes[hstart..hend])
        .map_err(|_| parse_err(path, "the .npy header is not text"))?;
    let descr = header_field(header, "descr").ok_or_else(|| parse_err(path, "no descr"))?;
    let descr = descr
        .trim_start_matches(['\'', '"'])
        .split(['\'', '"'])
        .next()
        .unwrap_or("");
    let (big, width) = match descr {
        "<f8" | "=f8" | "|f8" => (false, 8),
        ">f8" => (true, 8),
        "<f4" | "=f4" | "|f4" => (false, 4),
        ">f4" => (true, 4),
        d => {
            return Err(parse_err(
                path,
                format!("dtype {d:?} is not supported (need float64 or float32)"),
            ));
        }
    };
    let fortran = header_field(header, "fortran_order")
        .ok_or_else(|| parse_err(path, "no fortran_order"))?
        .starts_with("True");
    let shape_txt = header_field(header, "shape").ok_or_else(|| parse_err(path, "no shape"))?;
    let open = shape_txt
        .strip_prefix('(')
        .ok_or_else(|| parse_err(path, "bad shape"))?;
    let close = open.find(')').ok_or_else(|| parse_err(path, "bad shape"))?;
    let shape: Vec<usize> = open[..close]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| parse_err(path, format!("bad shape ({})", &open[..close])))?;
    if shape.is_empty() || shape.len() > 2 {
        return Err(parse_err(
            path,
            format!(
                "the array has {} dimensions; a 1-D (V) or 2-D (V×k) array is needed",
                shape.len()
            ),
        ));
    }
    let count: usize = shape.iter().product();
    let body = &bytes[hend..];
    if body.len() < count * width {
        return Err(parse_err(
            path,
            format!(
                "truncated data: {} bytes for {count} values of {width} bytes",
                body.len()
            ),
        ));
    }
    let raw: Vec<f64> = body[..count * width]
        .chunks_exact(width)
        .map(|c| match (width, big) {
            (8, false) => f64::from_le_bytes(c.try_into().unwrap()),
            (8, true) => f64::from_be_bytes(c.try_into().unwrap()),
            (4, false) => f32::from_le_bytes(c.try_into().unwrap()) as f64,
            _ => f32::from_be_bytes(c.try_into().unwrap()) as f64,
        })
        .collect();
    let data = if fortran && shape.len() == 2 {
        let (n, k) = (shape[0], shape[1]);
        let mut d = vec![0.0; count];
        for j in 0..k {
            for i in 0..n {
                d[i * k + j] = raw[j * n + i];
            }
        }
        d
    } else {
        raw
    };
    Ok(NpyArray { shape, data })
}

/// The bytes of a `.npy` (version 1.0, little-endian float64, C order) file.
pub fn npy_bytes(a: &NpyArray) -> Vec<u8> {
    let shape = match a.shape.as_slice() {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    // Pad so that the data starts on a 64-byte boundary, header ends with '\n'.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * a.data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in &a.data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Write `a` as a `.npy` file, atomically.
///
/// # Errors
/// [`Error::Io`].
pub fn write_npy(path: &Path, a: &NpyArray) -> Result<()> {
    let bytes = npy_bytes(a);
    write_atomic(path, |w| w.write_all(&bytes).map_err(io_err(path)))
}

/// Write named arrays as an uncompressed `.npz` (a zip of `NAME.npy` files, as `numpy.savez`
/// writes), atomically.
///
/// # Errors
/// [`Error::Io`].
pub fn write_npz(path: &Path, arrays: &[(&str, &NpyArray)]) -> Result<()> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut buf);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(true);
        for (name, a) in arrays {
            zip.start_file(format!("{name}.npy"), opts)
                .map_err(|e| Error::io(path, std::io::Error::other(e)))?;
            zip.write_all(&npy_bytes(a)).map_err(io_err(path))?;
        }
        zip.finish()
            .map_err(|e| Error::io(path, std::io::Error::other(e)))?;
    }
    let bytes = buf.into_inner();
    write_atomic(path, |w| w.write_all(&bytes).map_err(io_err(path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_1d_and_2d() {
        for a in [
            NpyArray {
                shape: vec![3],
                data: vec![1.0, -2.5, 3.25],
            },
            NpyArray {
                shape: vec![2, 3],
                data: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            },
        ] {
            let b = npy_bytes(&a);
            assert_eq!((b.len() - 8 * a.data.len()) % 64, 0);
            let r = parse_npy(Path::new("x.npy"), &b).unwrap();
            assert_eq!(r, a);
        }
    }

    #[test]
    fn refuses_ints_and_truncation() {
        let a = NpyArray {
            shape: vec![4],
            data: vec![0.0; 4],
        };
        let b = npy_bytes(&a);
        assert!(parse_npy(Path::new("x.npy"), &b[..b.len() - 1]).is_err());
        let mut ints = b.clone();
        let at = ints.windows(3).position(|w| w == b"<f8").unwrap();
        ints[at + 1] = b'i';
        let e = parse_npy(Path::new("x.npy"), &ints).unwrap_err();
        assert!(e.to_string().contains("<i8"), "{e}");
    }
}
