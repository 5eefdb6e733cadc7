//! Object File Format, ASCII: `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF` (and combinations).
//!
//! Layout: a header keyword (`[ST][C][N]OFF`), then `nv nf ne` (possibly on the header line),
//! then one vertex per line (`x y z`, followed by the normal, colour or texture coordinates the
//! header announces, which are ignored), then one face per line (`n i0 .. i{n-1}`, optionally
//! followed by a colour, ignored). Indices are 0-based. `#` starts a comment; blank lines are
//! skipped. Binary OFF and the 4D / n-dimensional variants are refused with a clear error.

use super::LoadedMesh;
use crate::error::{Error, Location, Result};
use glam::DVec3;
use std::path::Path;

/// Read an ASCII OFF file.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Parse`] naming the line for a bad header,
/// an unparsable number, non-UTF-8 text or a file that ends before the counts in its header
/// are met; [`Error::InvalidMesh`] naming the line and the vertex or face for a non-finite
/// coordinate, an index out of range or a face with fewer than 3 corners, and for no faces.
pub fn read_off(path: &Path) -> Result<LoadedMesh> {
    let data = super::map_file(path)?;
    parse_off(path, &data)
}

/// Parse OFF text held in memory (`path` names it in errors).
///
/// # Errors
/// As [`read_off`].
pub fn parse_off(path: &Path, data: &[u8]) -> Result<LoadedMesh> {
    super::check_utf8(path, data)?;
    let text = std::str::from_utf8(data).expect("checked above");
    let name = path.display().to_string();
    let perr = |line: usize, m: String| Error::parse(path, Location::Line(line), m);
    let invalid = |line: usize, m: String| Error::InvalidMesh {
        source_name: Some(name.clone()),
        location: Location::Line(line),
        message: m,
    };

    // Content lines: comments stripped, blank lines skipped, with 1-based line numbers.
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let l = l.split('#').next().unwrap_or("").trim();
        (!l.is_empty()).then_some((i + 1, l))
    });

    let Some((hline, header)) = lines.next() else {
        return Err(super::no_faces(&name, super::EMPTY_FILE));
    };
    let mut words = header.split_ascii_whitespace();
    let keyword = words.next().unwrap_or("");
    let Some(prefix) = keyword.strip_suffix("OFF") else {
        return Err(perr(
            hline,
            format!("expected an OFF header (OFF, COFF, NOFF, ...), found {keyword:?}"),
        ));
    };
    let mut rest = prefix;
    let mut has_texture = false;
    if let Some(r) = rest.strip_prefix("ST") {
        has_texture = true;
        rest = r;
    }
    let has_color = rest.starts_with('C');
    if has_color {
        rest = &rest[1..];
    }
    let has_normal = rest.starts_with('N');
    if has_normal {
        rest = &rest[1..];
    }
    if !rest.is_empty() {
        return Err(perr(
            hline,
            format!("unsupported OFF variant {keyword:?} (only 3D [ST][C][N]OFF is read)"),
        ));
    }
    let _ = (has_texture, has_color, has_normal); // their values follow x y z and are ignored
    let mut counts_src: Vec<(usize, &str)> = words.map(|w| (hline, w)).collect();
    if counts_src.first().map(|w| w.1) == Some("BINARY") {
        return Err(perr(hline, "binary OFF is not supported".into()));
    }
    if counts_src.is_empty() {
        let Some((l, c)) = lines.next() else {
            return Err(perr(
                hline,
                "file ends before the vertex and face counts".into(),
            ));
        };
        counts_src = c.split_ascii_whitespace().map(|w| (l, w)).collect();
    }
    if counts_src.len() < 2 {
        return Err(perr(
            counts_src.first().map_or(hline, |w| w.0),
            "expected the counts `vertices faces edges`".into(),
        ));
    }
    let count = |(l, w): (usize, &str), what: &str| -> Result<usize> {
        w.parse::<usize>()
            .map_err(|_| perr(l, format!("cannot parse the {what} count {w:?}")))
    };
    let nv = count(counts_src[0], "vertex")?;
    let nf = count(counts_src[1], "face")?;
    let count_line = counts_src[0].0;
    if nv > u32::MAX as usize {
        return Err(perr(
            count_line,
            format!("{nv} vertices are more than hodge supports"),
        ));
    }

    let parse_f = |l: usize, w: &str| -> Result<f64> {
        fast_float2::parse::<f64, _>(w)
            .map_err(|_| perr(l, format!("cannot parse coordinate {w:?}")))
    };
    let mut positions = Vec::with_capacity(nv.min(1 << 24));
    for v in 0..nv {
        let Some((l, s)) = lines.next() else {
            return Err(perr(
                text.lines().count(),
                format!("file ends after {v} of the {nv} vertices the header declares"),
            ));
        };
        let mut w = s.split_ascii_whitespace();
        let mut xyz = [0.0; 3];
        for (k, x) in xyz.iter_mut().enumerate() {
            let Some(t) = w.next() else {
                return Err(perr(
                    l,
                    format!("vertex {v} has {k} coordinates, expected 3"),
                ));
            };
            *x = parse_f(l, t)?;
        }
        let p = DVec3::from_array(xyz);
        if !p.is_finite() {
            return Err(invalid(
                l,
                format!("vertex {v}: non-finite coordinate {xyz:?}"),
            ));
        }
        positions.push(p);
    }

    let mut triangles = Vec::with_capacity(nf.min(1 << 24) * 2);
    let mut polygons_split = 0;
    let mut poly: Vec<u32> = Vec::new();
    for f in 0..nf {
        let Some((l, s)) = lines.next() else {
            return Err(perr(
                text.lines().count(),
                format!("file ends after {f} of the {nf} faces the header declares"),
            ));
        };
        let mut w = s.split_ascii_whitespace();
        let first = w.next().expect("content lines are not blank");
        let n: usize = first.parse().map_err(|_| {
            perr(
                l,
                format!("face {f}: cannot parse the corner count {first:?}"),
            )
        })?;
        if n < 3 {
            return Err(invalid(
                l,
                format!("face {f} has {n} corners, at least 3 are needed"),
            ));
        }
        poly.clear();
        for k in 0..n {
            let Some(t) = w.next() else {
                return Err(perr(
                    l,
                    format!("face {f} declares {n} corners but lists {k}"),
                ));
            };
            let i: i64 = t
                .parse()
                .map_err(|_| perr(l, format!("face {f}: cannot parse vertex index {t:?}")))?;
            if i < 0 || i as usize >= nv {
                return Err(invalid(
                    l,
                    format!("face {f}: vertex index {i} out of range (the file has {nv} vertices)"),
                ));
            }
            poly.push(i as u32);
        }
        if n > 3 {
            polygons_split += 1;
        }
        super::polygon::triangulate_polygon(&poly, &positions, &mut triangles);
    }
    if let Some((l, _)) = lines.next() {
        return Err(perr(
            l,
            format!("more data after the {nv} vertices and {nf} faces the header declares"),
        ));
    }
    super::file_mesh(name, positions, triangles, polygons_split, super::NO_FACES)
}
