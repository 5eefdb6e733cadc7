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
    super::check_no_nul(path, data, "OFF")?;
    super::check_utf8(path, data)?;
    if super::has_cr_line_ends(data) {
        // Classic Mac OS line ends: read a copy with line feeds (same lines).
        let lf = super::cr_to_lf(path, data)?;
        return parse_off(path, &lf);
    }
    // A byte-order mark is skipped (it would otherwise be part of the header keyword).
    let text = std::str::from_utf8(&data[super::bom_len(data)..]).expect("checked above");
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
            format!(
                "expected an OFF header (OFF, COFF, NOFF, ...), found {:?}{}",
                super::shown(keyword),
                super::looks_like(data, "OFF")
            ),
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
            format!(
                "unsupported OFF variant {:?} (only 3D [ST][C][N]OFF is read)",
                super::shown(keyword)
            ),
        ));
    }
    // Their values follow x y z and are ignored; more values than they can account for (a
    // colour has at most 4) mean vertices run together on one line.
    let max_values =
        3 + 3 * has_normal as usize + 4 * has_color as usize + 2 * has_texture as usize;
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
        w.parse::<usize>().map_err(|_| {
            let why = if is_integer(w) {
                "too large"
            } else {
                "not a count"
            };
            perr(
                l,
                format!(
                    "cannot parse the {what} count {:?} ({why})",
                    super::shown(w)
                ),
            )
        })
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
            .map_err(|_| perr(l, format!("cannot parse coordinate {:?}", super::shown(w))))
    };
    // The counts are the header's claim: reserve no more than the file can hold (a vertex
    // line has at least 6 bytes, a face line 8), and try that.
    let mut positions = Vec::new();
    super::try_reserve(path, &mut positions, nv.min(data.len() / 6), "the vertices")?;
    // The first vertex line with more values than the header accounts for: when reading
    // fails later, it is the likely cause (vertex lines run together).
    let mut crowded: Option<(usize, usize, usize)> = None;
    let hint = |e: Error, crowded: Option<(usize, usize, usize)>| -> Error {
        let Some((l, v, n)) = crowded else { return e };
        perr(
            l,
            format!(
                "vertex {v} has {n} values where `{keyword}` vertices have {}{max_values}: \
                 vertex lines seem run together (one vertex per line); then, {}",
                if max_values > 3 { "at most " } else { "" },
                e.located_message()
            ),
        )
    };
    for v in 0..nv {
        let Some((l, s)) = lines.next() else {
            return Err(hint(
                perr(
                    text.lines().count(),
                    format!("file ends after {v} of the {nv} vertices the header declares"),
                ),
                crowded,
            ));
        };
        let values = s.split_ascii_whitespace().count();
        if values > max_values && values >= 6 && crowded.is_none() {
            crowded = Some((l, v, values));
        }
        let mut w = s.split_ascii_whitespace();
        let mut xyz = [0.0; 3];
        for (k, x) in xyz.iter_mut().enumerate() {
            let Some(t) = w.next() else {
                return Err(perr(
                    l,
                    format!("vertex {v} has {k} coordinates, expected 3"),
                ));
            };
            *x = parse_f(l, t).map_err(|e| hint(e, crowded))?;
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

    let mut triangles = Vec::new();
    super::try_reserve(
        path,
        &mut triangles,
        nf.min(data.len() / 8),
        "the triangles",
    )?;
    let mut polygons_split = 0;
    let mut poly: Vec<u32> = Vec::new();
    let faces = (|| -> Result<()> {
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
                    format!(
                        "face {f}: cannot parse the corner count {:?}",
                        super::shown(first)
                    ),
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
                let out_of_range = || {
                    invalid(
                        l,
                        format!(
                            "face {f}: vertex index {} out of range (the file has {nv} vertices)",
                            super::shown(t)
                        ),
                    )
                };
                let i: i64 = t.parse().map_err(|_| {
                    if is_integer(t) {
                        // Beyond 64 bits: out of range, quoted as written.
                        out_of_range()
                    } else {
                        perr(
                            l,
                            format!("face {f}: cannot parse vertex index {:?}", super::shown(t)),
                        )
                    }
                })?;
                if i < 0 || i as usize >= nv {
                    return Err(out_of_range());
                }
                super::TryPush::try_push(&mut poly, i as u32)
                    .map_err(|_| Error::out_of_memory(path, "a face's corners", 8 * n as u64))?;
            }
            if n > 3 {
                polygons_split += 1;
            }
            super::try_reserve(path, &mut triangles, n - 2, "the triangles")?;
            super::polygon::triangulate_polygon(&poly, &positions, &mut triangles);
        }
        Ok(())
    })();
    faces.map_err(|e| hint(e, crowded))?;
    if let Some((l, _)) = lines.next() {
        return Err(perr(
            l,
            format!("more data after the {nv} vertices and {nf} faces the header declares"),
        ));
    }
    if triangles.is_empty() {
        return Err(super::no_faces(&name, super::NO_FACES));
    }
    super::file_mesh(name, positions, triangles, polygons_split, super::NO_FACES)
}

/// Whether `w` is an optionally signed run of decimal digits (an integer too large to parse,
/// when parsing failed).
fn is_integer(w: &str) -> bool {
    let d = w.strip_prefix(['-', '+']).unwrap_or(w);
    !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())
}
