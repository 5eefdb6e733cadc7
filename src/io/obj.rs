//! Wavefront OBJ: a fast memory-mapped parallel reader ([`read_obj`], used by
//! [`super::read_mesh`]) and the tobj-based reference reader ([`read_obj_tobj`]).
//!
//! Why two readers: tobj takes about 570 ms on a 1.5 M-triangle OBJ (63 MB) on one core, no
//! faster than gpytoolbox, and it renumbers vertices in order of first use per group, dropping
//! unreferenced vertices. [`read_obj`] keeps the file's own vertex numbering (so that
//! `stanford-bunny.obj` has its 35947 vertices, 1113 of them unreferenced), parses chunks of
//! the file in parallel and is several times faster. Both give the same triangles (compared by
//! corner positions in the tests on every shared mesh).
//!
//! What [`read_obj`] reads: `v x y z [w]` (a fourth value divides, as tobj does; further
//! values such as colours are ignored), `f` with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners,
//! positive (1-based) and negative (relative: −1 is the last vertex defined so far) indices,
//! polygons (split by [`super::polygon::triangulate_polygon`]), `#` comments anywhere on a line,
//! and `\` line continuations. Everything else (`vt`, `vn`, `g`, `o`, `usemtl`, `s`, `l`, `p`,
//! `mtllib`, ...) is ignored, so groups never split the vertex array.

use super::polygon::Triangulation;
use super::{LoadedMesh, TryPush};
use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// Files smaller than this are parsed on one thread.
const CHUNK_BYTES: usize = 1 << 20;

/// Read an OBJ file with the fast parser, keeping the file's vertex numbering.
///
/// # Errors
/// As [`super::read_mesh`]: [`Error::Parse`] with the line for an unparsable number or
/// index and for non-UTF-8 text; [`Error::InvalidMesh`] with the line (and the vertex or face
/// number in the message) for a non-finite coordinate, an index that is 0 or out of range, a
/// face with fewer than 3 corners, and for a file with no faces.
pub fn read_obj(path: &Path) -> Result<LoadedMesh> {
    read_obj_with(path, Triangulation::EarClip)
}

/// [`read_obj`] with the polygon triangulation chosen ([`Triangulation::Fan`] gives exactly
/// tobj's triangles).
///
/// # Errors
/// As [`read_obj`].
pub fn read_obj_with(path: &Path, triangulation: Triangulation) -> Result<LoadedMesh> {
    let map = super::map_file(path)?;
    let data: &[u8] = &map;
    parse_obj_with(path, data, triangulation)
}

/// Parse OBJ text held in memory (`path` names it in errors).
///
/// # Errors
/// As [`read_obj`].
pub fn parse_obj(path: &Path, data: &[u8]) -> Result<LoadedMesh> {
    parse_obj_with(path, data, Triangulation::EarClip)
}

/// [`parse_obj`] with the polygon triangulation chosen.
///
/// # Errors
/// As [`read_obj`].
pub fn parse_obj_with(
    path: &Path,
    data: &[u8],
    triangulation: Triangulation,
) -> Result<LoadedMesh> {
    let name = path.display().to_string();
    super::check_no_nul(path, data, "OBJ")?;
    if super::has_cr_line_ends(data) {
        // Classic Mac OS line ends: read a copy with line feeds (same lines, same offsets).
        let lf = super::cr_to_lf(path, data)?;
        return parse_obj_with(path, &lf, triangulation);
    }
    // A byte-order mark is skipped (it would otherwise make the first line unreadable).
    let ranges = split_chunks(data, super::bom_len(data));
    let parsed: Vec<std::result::Result<Chunk, ChunkError>> = if ranges.len() == 1 {
        vec![parse_chunk(data, ranges[0].0, ranges[0].1, usize::MAX)]
    } else {
        ranges
            .par_iter()
            .map(|&(s, e)| parse_chunk(data, s, e, usize::MAX))
            .collect()
    };
    let mut out = Vec::with_capacity(parsed.len());
    for p in parsed {
        match p {
            Ok(c) => out.push(c),
            Err(e) => return Err(e.into_error(path, data, &out)),
        }
    }
    let mut chunks = out;

    // Global vertex numbering: chunk bases by prefix sum.
    let mut bases = Vec::with_capacity(chunks.len());
    let mut nv = 0usize;
    for c in &chunks {
        bases.push(nv);
        nv += c.positions.len();
    }
    if nv > u32::MAX as usize {
        return Err(Error::invalid(
            Location::None,
            "more than 2^32 - 1 vertices are not supported",
        )
        .with_source(&name));
    }
    let mut face_base = 0usize;
    let mut face_bases = Vec::with_capacity(chunks.len());
    for c in &chunks {
        face_bases.push(face_base);
        face_base += c.n_faces();
    }

    let oom = |what: &str, n: usize, size: usize| {
        Error::out_of_memory(path, what, n as u64 * size as u64)
    };
    // One chunk (a small file, or one thread): its vectors are the mesh's, moved, not copied.
    let positions = if chunks.len() == 1 {
        // Past the hint's capacity (a shrink in place: no copy at this size).
        let mut p = std::mem::take(&mut chunks[0].positions);
        p.shrink_to_fit();
        p
    } else {
        let parts: Vec<&[DVec3]> = chunks.iter().map(|c| &c.positions[..]).collect();
        let p = crate::slices::try_concat_parallel(&parts)
            .map_err(|_| oom(&format!("{nv} vertices"), nv, 24))?;
        for c in &mut chunks {
            c.positions = Vec::new();
        }
        p
    };

    // Resolve relative indices, check ranges and triangulate, chunk by chunk.
    let work = |(ci, mut c): (usize, Chunk)| -> Result<(Vec<[u32; 3]>, usize)> {
        let bad = |fi: usize, msg: String| {
            // The face's line, found again by parsing the chunk up to it (errors only: no
            // offset per face is kept).
            let (s, e) = ranges[ci];
            let at = match parse_chunk(data, s, e, fi) {
                Err(ChunkError {
                    at,
                    kind: ErrorKind::Stop,
                }) => at,
                _ => s,
            };
            Error::InvalidMesh {
                source_name: Some(name.clone()),
                location: Location::Line(super::line_of(data, at)),
                message: format!("face {}: {msg}", face_bases[ci] + fi),
            }
        };
        for &(slot, local, raw) in &c.relative {
            let g = bases[ci] as i64 + local;
            if g < 0 {
                return Err(bad(
                    c.face_of_slot(slot),
                    format!(
                        "relative vertex index {raw} points before the first vertex \
                         (only {} vertices are defined before this line)",
                        bases[ci] as i64 + local - raw
                    ),
                ));
            }
            match slot.checked_sub(POLY_SLOT) {
                Some(p) => c.poly_corners[p as usize] = g as u32,
                None => c.tris[(slot / 3) as usize][(slot % 3) as usize] = g as u32,
            }
        }
        // The first face (in file order) with an index out of range.
        let first_bad_tri = c
            .tris
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= nv));
        let first_bad_poly = c
            .polys
            .iter()
            .position(|&(_, s)| c.poly(s).iter().any(|&v| v as usize >= nv));
        let bad_face = [
            first_bad_tri.map(|t| (c.face_of_tri(t), c.tris[t].to_vec())),
            first_bad_poly.map(|j| (c.polys[j].0 + j, c.poly(c.polys[j].1).to_vec())),
        ]
        .into_iter()
        .flatten()
        .min_by_key(|(f, _)| *f);
        if let Some((fi, corners)) = bad_face {
            let v = corners
                .iter()
                .find(|&&v| v as usize >= nv)
                .expect("an index out of range");
            return Err(bad(
                fi,
                format!(
                    "vertex index {} out of range (the file has {nv} vertices)",
                    *v as u64 + 1
                ),
            ));
        }
        if c.polys.is_empty() {
            c.tris.shrink_to_fit();
            return Ok((c.tris, 0));
        }
        // Exactly the triangles the faces split into (n - 2 for n corners), in file order.
        let n_tris = c.tris.len() + c.poly_corners.len() - 2 * c.polys.len();
        let mut tris = Vec::new();
        super::try_reserve(path, &mut tris, n_tris, "the triangles")?;
        let mut from = 0;
        for &(before, s) in &c.polys {
            tris.extend_from_slice(&c.tris[from..before]);
            from = before;
            super::polygon::triangulate_polygon_with(
                c.poly(s),
                &positions,
                triangulation,
                &mut tris,
            );
        }
        tris.extend_from_slice(&c.tris[from..]);
        Ok((tris, c.polys.len()))
    };
    let results: Vec<Result<(Vec<[u32; 3]>, usize)>> = if chunks.len() == 1 {
        vec![work((0, chunks.pop().expect("one chunk")))]
    } else {
        chunks.into_par_iter().enumerate().map(work).collect()
    };
    let mut per_chunk = Vec::with_capacity(results.len());
    for r in results {
        per_chunk.push(r?);
    }
    let polygons_split = per_chunk.iter().map(|r| r.1).sum();
    let triangles = if per_chunk.len() == 1 {
        per_chunk.pop().expect("one chunk").0
    } else {
        let parts: Vec<&[[u32; 3]]> = per_chunk.iter().map(|r| &r.0[..]).collect();
        let nt: usize = parts.iter().map(|p| p.len()).sum();
        crate::slices::try_concat_parallel(&parts)
            .map_err(|_| oom(&format!("{nt} triangles"), nt, 12))?
    };
    drop(per_chunk);
    if triangles.is_empty() {
        let body = &data[super::bom_len(data)..];
        if body.iter().all(|b| b.is_ascii_whitespace()) {
            return Err(super::no_faces(&name, super::EMPTY_FILE));
        }
        let hint = super::looks_like(data, "OBJ");
        return Err(super::no_faces(
            &name,
            &format!("{}{hint}", super::NO_FACES),
        ));
    }
    // The invariants of `TriMesh::new` hold by construction: every index was range-checked
    // above, every coordinate when it was parsed, and there is a face. (Checking them again
    // would cost a pass over 1.5 M triangles for nothing.)
    let mesh = TriMesh {
        positions,
        triangles,
    };
    debug_assert!(mesh.validate().is_ok());
    Ok(LoadedMesh {
        mesh,
        polygons_split,
        source: name,
        builtin: None,
    })
}

/// What one chunk of lines holds.
#[derive(Default)]
struct Chunk {
    positions: Vec<DVec3>,
    /// The triangle faces, in file order: absolute 0-based vertex indices (placeholders for
    /// relative ones).
    tris: Vec<[u32; 3]>,
    /// The faces of more than three corners, in file order: (the triangle faces before it in
    /// the chunk, its first corner in `poly_corners`).
    polys: Vec<(usize, usize)>,
    /// The polygons' corners, one after the other (as `tris`).
    poly_corners: Vec<u32>,
    /// Relative corners: (slot, chunk-local 0-based index, index as written); the slot is
    /// `3t + k` for corner `k` of triangle `t`, `POLY_SLOT + i` for `poly_corners[i]`.
    relative: Vec<(u64, i64, i64)>,
}

/// Where the slots of [`Chunk::relative`] in `poly_corners` start.
const POLY_SLOT: u64 = 1 << 62;

impl Chunk {
    /// Faces (triangles and polygons) in the chunk.
    fn n_faces(&self) -> usize {
        self.tris.len() + self.polys.len()
    }

    /// The corners of the polygon whose first corner is `start`.
    fn poly(&self, start: usize) -> &[u32] {
        let j = self.polys.partition_point(|&(_, s)| s <= start);
        let end = self.polys.get(j).map_or(self.poly_corners.len(), |p| p.1);
        &self.poly_corners[start..end]
    }

    /// The chunk-local face number of triangle `t`.
    fn face_of_tri(&self, t: usize) -> usize {
        t + self.polys.partition_point(|&(before, _)| before <= t)
    }

    /// The chunk-local face number of the face holding a slot of [`Chunk::relative`].
    fn face_of_slot(&self, slot: u64) -> usize {
        match slot.checked_sub(POLY_SLOT) {
            Some(i) => {
                let j = self.polys.partition_point(|&(_, s)| s <= i as usize) - 1;
                self.polys[j].0 + j
            }
            None => self.face_of_tri((slot / 3) as usize),
        }
    }
}

enum ErrorKind {
    Parse(String),
    /// A vertex (chunk-local index) is unusable.
    Vertex(usize, String),
    /// A face (chunk-local index) is unusable.
    Face(usize, String),
    /// Memory for this (e.g. "the vertices") could not be had.
    Memory(&'static str, u64),
    /// Not an error: the face asked for was reached (`at` is its line's start).
    Stop,
}

struct ChunkError {
    /// Byte offset in the file.
    at: usize,
    kind: ErrorKind,
}

impl ChunkError {
    /// The error in file terms; `before` are the chunks before this one (for numbering).
    fn into_error(self, path: &Path, data: &[u8], before: &[Chunk]) -> Error {
        let line = Location::Line(super::line_of(data, self.at));
        let name = path.display().to_string();
        match self.kind {
            ErrorKind::Parse(m) => {
                // A number that fails to parse because of a non-UTF-8 byte: say so.
                let ls = data[..self.at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let le = data[self.at..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(data.len(), |i| self.at + i);
                match std::str::from_utf8(&data[ls..le]) {
                    Ok(_) => Error::parse(path, line, m),
                    Err(_) => match utf8_error(data, ls).kind {
                        ErrorKind::Parse(u) => Error::parse(path, line, u),
                        _ => unreachable!(),
                    },
                }
            }
            ErrorKind::Vertex(v, m) => {
                let base: usize = before.iter().map(|c| c.positions.len()).sum();
                Error::InvalidMesh {
                    source_name: Some(name),
                    location: line,
                    message: format!("vertex {}: {m}", base + v),
                }
            }
            ErrorKind::Face(f, m) => {
                let base: usize = before.iter().map(Chunk::n_faces).sum();
                Error::InvalidMesh {
                    source_name: Some(name),
                    location: line,
                    message: format!("face {}: {m}", base + f),
                }
            }
            ErrorKind::Memory(what, bytes) => Error::out_of_memory(path, what, bytes),
            ErrorKind::Stop => unreachable!("a stop is not an error"),
        }
    }
}

/// The error for the first non-UTF-8 byte at or after `from`.
fn utf8_error(data: &[u8], from: usize) -> ChunkError {
    let valid = match std::str::from_utf8(&data[from..]) {
        Ok(_) => data.len() - from,
        Err(e) => e.valid_up_to(),
    };
    let at = (from + valid).min(data.len().saturating_sub(1));
    ChunkError {
        at,
        kind: ErrorKind::Parse(format!(
            "not UTF-8 text (byte 0x{:02x} at offset {at})",
            data[at]
        )),
    }
}

/// Split `data[from..]` into chunks at line ends that do not continue (`\` before the
/// newline): one chunk for a small file or on one thread (whose vectors then become the mesh's
/// without a copy).
fn split_chunks(data: &[u8], from: usize) -> Vec<(usize, usize)> {
    if data.len() < 2 * CHUNK_BYTES || rayon::current_num_threads() == 1 {
        return vec![(from, data.len())];
    }
    let mut out = Vec::new();
    let mut start = from;
    while start < data.len() {
        let mut end = (start + CHUNK_BYTES).min(data.len());
        while end < data.len() {
            if data[end - 1] == b'\n' && !continues(data, end - 1) {
                break;
            }
            end += 1;
        }
        out.push((start, end));
        start = end;
    }
    out
}

/// Whether the newline at `nl` is escaped by a `\` (optionally followed by `\r`).
#[inline]
fn continues(data: &[u8], nl: usize) -> bool {
    let mut i = nl;
    if i > 0 && data[i - 1] == b'\r' {
        i -= 1;
    }
    i > 0 && data[i - 1] == b'\\'
}

/// Powers of ten exactly representable in f64 (10^22 < 2^53 · 2^22 is the last).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The common OBJ coordinate, `[+-]digits[.digits]` without an exponent, with at most 19
/// digits whose integer value m is at most 2^53 and at most 22 after the point: (value, bytes
/// read). Then m and 10^k are exact doubles and `m / 10^k` is the correctly rounded value
/// (Clinger's fast path), the same bits as any correct parser. `None` for anything else
/// (exponents, more digits, `inf`, ...), which the full parser then reads.
#[inline]
fn short_decimal(s: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let neg = match s.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    // Decimal digits from `s[i..]` appended to `m`: how many.
    let run = |m: &mut u64, i: &mut usize| {
        let from = *i;
        while let Some(d) = s.get(*i).map(|b| b.wrapping_sub(b'0')).filter(|&d| d <= 9) {
            *m = m.wrapping_mul(10).wrapping_add(d as u64);
            *i += 1;
        }
        *i - from
    };
    let mut m: u64 = 0;
    let digits = run(&mut m, &mut i);
    let mut frac = 0usize;
    if s.get(i) == Some(&b'.') {
        i += 1;
        frac = run(&mut m, &mut i);
    }
    let total = digits + frac;
    if total == 0 || total > 19 || frac > 22 || m > 1 << 53 || matches!(s.get(i), Some(b'e' | b'E'))
    {
        return None;
    }
    let v = m as f64 / POW10[frac];
    Some((if neg { -v } else { v }, i))
}

/// The end of a line at `d[j..end]`: the start of the next line after `\n` or `\r\n`.
#[inline]
fn line_end(d: &[u8], j: usize, end: usize) -> Option<usize> {
    match d.get(j..end.min(j + 2))? {
        [b'\n', ..] => Some(j + 1),
        [b'\r', b'\n'] => Some(j + 2),
        _ => None,
    }
}

/// A line `v x y z` at `d[i..end]` (single spaces, [`short_decimal`] coordinates, a line
/// end right after): the position and the start of the next line.
#[inline]
fn short_vertex(d: &[u8], i: usize, end: usize) -> Option<(DVec3, usize)> {
    let mut j = i + 1;
    let mut xyz = [0.0; 3];
    for x in &mut xyz {
        if j >= end || d[j] != b' ' {
            return None;
        }
        let (v, n) = short_decimal(&d[j + 1..end])?;
        *x = v;
        j += 1 + n;
    }
    Some((DVec3::from_array(xyz), line_end(d, j, end)?))
}

/// A line `f a b c` at `d[i..end]` (single spaces, decimal indices 1 ..= 2^32 − 1 of at most
/// 10 digits, a line end right after): the 0-based triangle and the start of the next line.
#[inline]
fn short_triangle(d: &[u8], i: usize, end: usize) -> Option<([u32; 3], usize)> {
    let mut j = i + 1;
    let mut t = [0u32; 3];
    for x in &mut t {
        if j >= end || d[j] != b' ' {
            return None;
        }
        j += 1;
        let from = j;
        let mut v: u64 = 0;
        while j < end && j - from < 10 {
            let digit = d[j].wrapping_sub(b'0');
            if digit > 9 {
                break;
            }
            v = 10 * v + digit as u64;
            j += 1;
        }
        if v == 0 || v > u32::MAX as u64 {
            return None;
        }
        *x = (v - 1) as u32;
    }
    Some((t, line_end(d, j, end)?))
}

/// Byte cursor over one chunk.
struct Cursor<'a> {
    d: &'a [u8],
    /// Current position (absolute in the file).
    i: usize,
    /// End of the chunk (absolute).
    end: usize,
}

impl Cursor<'_> {
    /// Skip spaces, tabs, `\r` and escaped newlines.
    #[inline]
    fn skip_blanks(&mut self) {
        while self.i < self.end {
            match self.d[self.i] {
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => self.i += 1,
                b'\\' => {
                    let mut j = self.i + 1;
                    if j < self.end && self.d[j] == b'\r' {
                        j += 1;
                    }
                    if j < self.end && self.d[j] == b'\n' {
                        self.i = j + 1;
                    } else {
                        return;
                    }
                }
                _ => return,
            }
        }
    }

    /// At the end of the logical line (newline, comment or end of chunk).
    #[inline]
    fn at_eol(&self) -> bool {
        self.i >= self.end || matches!(self.d[self.i], b'\n' | b'#')
    }

    /// Move past the end of the current logical line; `false` if the skipped bytes are not
    /// UTF-8 (comments and ignored statements are the only text not parsed as numbers).
    #[inline]
    fn skip_line(&mut self) -> bool {
        let from = self.i;
        let mut high = 0u8;
        while self.i < self.end {
            let b = self.d[self.i];
            high |= b;
            if b == b'\n' && !continues(self.d, self.i) {
                self.i += 1;
                break;
            }
            self.i += 1;
        }
        high < 0x80 || std::str::from_utf8(&self.d[from..self.i]).is_ok()
    }

    /// Whether the byte at the cursor ends a token.
    #[inline]
    fn at_token_end(&self) -> bool {
        self.i >= self.end
            || matches!(
                self.d[self.i],
                b' ' | b'\t' | b'\r' | b'\n' | b'#' | b'\\' | 0x0b | 0x0c
            )
    }

    /// The text from `from` to the cursor, as written (for messages).
    fn written(&self, from: usize) -> String {
        super::shown(&String::from_utf8_lossy(&self.d[from..self.i]))
    }

    fn token_text(&self) -> String {
        let mut j = self.i;
        while j < self.end && !self.d[j].is_ascii_whitespace() {
            j += 1;
        }
        super::shown(&String::from_utf8_lossy(
            &self.d[self.i..j.min(self.i + 160)],
        ))
    }

    #[inline]
    fn float(&mut self) -> Option<f64> {
        if let Some((v, n)) = short_decimal(&self.d[self.i..self.end]) {
            let save = self.i;
            self.i += n;
            if self.at_token_end() {
                return Some(v);
            }
            self.i = save;
        }
        match fast_float2::parse_partial::<f64, _>(&self.d[self.i..self.end]) {
            Ok((v, n)) if n > 0 => {
                let save = self.i;
                self.i += n;
                if self.at_token_end() {
                    Some(v)
                } else {
                    self.i = save;
                    None
                }
            }
            _ => None,
        }
    }

    /// An optionally signed decimal integer; `None` if there is no digit. Values beyond
    /// ±(2^63 − 1) saturate: callers compare them with bounds far below and quote the token as
    /// written ([`Cursor::written`]).
    #[inline]
    fn int(&mut self) -> Option<i64> {
        let mut j = self.i;
        let neg = j < self.end && self.d[j] == b'-';
        if j < self.end && (self.d[j] == b'-' || self.d[j] == b'+') {
            j += 1;
        }
        let digits = j;
        let mut v: i64 = 0;
        while j < self.end && self.d[j].is_ascii_digit() {
            v = v
                .saturating_mul(10)
                .saturating_add((self.d[j] - b'0') as i64);
            j += 1;
        }
        if j == digits {
            return None;
        }
        self.i = j;
        Some(if neg { -v } else { v })
    }
}

/// Parse the lines of `data[start..end]`. With `stop` a face number (chunk-local), return
/// `Err` of kind [`ErrorKind::Stop`] at the start of that face's line instead (how an error
/// found after the parse names its line); `usize::MAX` parses the whole chunk.
fn parse_chunk(
    data: &[u8],
    start: usize,
    end: usize,
    stop: usize,
) -> std::result::Result<Chunk, ChunkError> {
    // Reserve for typical line lengths (a `v` line is rarely under 20 bytes, an `f` line under
    // 8): untouched capacity costs address space only, and regrowth copies are avoided.
    // Hints only, tried (a chunk is about a megabyte, but one without line ends can be the
    // whole file); growth past them is tried too (`grow`).
    let len = end - start;
    let mut c = Chunk {
        positions: super::vec_hint(len / 40),
        tris: super::vec_hint(len / 24),
        ..Default::default()
    };
    // The current face's corners (a triangle's, or a polygon's first ones).
    let mut face: Vec<u32> = Vec::with_capacity(8);
    let mut face_relative: Vec<(usize, i64, i64)> = Vec::new();
    let grow = |what: &'static str, at: usize, len: usize, size: usize| ChunkError {
        at,
        kind: ErrorKind::Memory(what, (2 * len.max(64) * size) as u64),
    };
    let mut cur = Cursor {
        d: data,
        i: start,
        end,
    };
    let perr = |at: usize, m: String| ChunkError {
        at,
        kind: ErrorKind::Parse(m),
    };
    while cur.i < end {
        cur.skip_blanks();
        if cur.i >= end {
            break;
        }
        let line_start = cur.i;
        let b = cur.d[cur.i];
        let next_is_blank = cur.i + 1 >= end
            || matches!(
                cur.d[cur.i + 1],
                b' ' | b'\t' | b'\r' | b'\n' | b'\\' | 0x0b | 0x0c
            );
        // The common lines, `v x y z` and `f a b c` with single spaces, short decimals and
        // positive indices, read at once; anything else (or a face to stop at) by the general
        // path below, which reads these lines to the same values.
        let short = match b {
            b'v' => short_vertex(data, cur.i, end).map(|(p, next)| {
                let n = c.positions.len();
                let r = c.positions.try_push(p);
                (r.map_err(|_| grow("the vertices", line_start, n, 24)), next)
            }),
            b'f' if c.n_faces() != stop => short_triangle(data, cur.i, end).map(|(t, next)| {
                let n = c.tris.len();
                let r = c.tris.try_push(t);
                (r.map_err(|_| grow("the faces", line_start, n, 12)), next)
            }),
            _ => None,
        };
        if let Some((pushed, next)) = short {
            pushed?;
            cur.i = next;
            continue;
        }
        if b == b'v' && next_is_blank {
            cur.i += 1;
            let mut xyz = [0.0f64; 3];
            for (k, x) in xyz.iter_mut().enumerate() {
                cur.skip_blanks();
                if cur.at_eol() {
                    return Err(perr(
                        cur.i,
                        format!("vertex has {k} coordinates, expected 3"),
                    ));
                }
                *x = match cur.float() {
                    Some(v) => v,
                    None => {
                        return Err(perr(
                            cur.i,
                            format!("cannot parse vertex coordinate {:?}", cur.token_text()),
                        ));
                    }
                };
            }
            let mut extra = 0;
            let mut w = 1.0;
            loop {
                cur.skip_blanks();
                if cur.at_eol() {
                    break;
                }
                match cur.float() {
                    Some(v) => {
                        if extra == 0 {
                            w = v;
                        }
                        extra += 1;
                    }
                    None => {
                        return Err(perr(
                            cur.i,
                            format!("cannot parse vertex value {:?}", cur.token_text()),
                        ));
                    }
                }
            }
            let mut p = DVec3::from_array(xyz);
            if extra == 1 {
                // `v x y z w`: homogeneous coordinates, as tobj reads them.
                if w == 0.0 {
                    return Err(ChunkError {
                        at: line_start,
                        kind: ErrorKind::Vertex(c.positions.len(), "weight w = 0".into()),
                    });
                }
                p /= w;
            }
            if !p.is_finite() {
                return Err(ChunkError {
                    at: line_start,
                    kind: ErrorKind::Vertex(
                        c.positions.len(),
                        format!("non-finite coordinate {:?}", p.to_array()),
                    ),
                });
            }
            let n = c.positions.len();
            c.positions
                .try_push(p)
                .map_err(|_| grow("the vertices", line_start, n, 24))?;
        } else if b == b'f' && next_is_blank {
            cur.i += 1;
            let fi = c.n_faces();
            if fi == stop {
                return Err(ChunkError {
                    at: line_start,
                    kind: ErrorKind::Stop,
                });
            }
            let fail = |m: String| ChunkError {
                at: line_start,
                kind: ErrorKind::Face(fi, m),
            };
            face.clear();
            face_relative.clear();
            loop {
                cur.skip_blanks();
                if cur.at_eol() {
                    break;
                }
                let tok = cur.i;
                let Some(v) = cur.int() else {
                    return Err(perr(
                        tok,
                        format!("cannot parse face index {:?}", cur.token_text()),
                    ));
                };
                // Texture and normal indices: optional integers after slashes.
                for _ in 0..2 {
                    if cur.i < end && cur.d[cur.i] == b'/' {
                        cur.i += 1;
                        if cur.i < end && cur.d[cur.i] != b'/' && !cur.at_token_end() {
                            let _ = cur.int();
                        }
                    }
                }
                if !cur.at_token_end() {
                    cur.i = tok;
                    return Err(perr(
                        tok,
                        format!("cannot parse face index {:?}", cur.token_text()),
                    ));
                }
                if v == 0 {
                    return Err(fail("vertex index 0 (OBJ indices start at 1)".into()));
                }
                if v.unsigned_abs() > u32::MAX as u64 {
                    // Quoted as written: the parsed value saturates at 2^63 - 1.
                    let end_of_index = {
                        let mut j = tok + 1;
                        while j < end && cur.d[j].is_ascii_digit() {
                            j += 1;
                        }
                        j
                    };
                    cur.i = end_of_index;
                    let written = cur.written(tok);
                    return Err(fail(format!(
                        "vertex index {written} out of range (at most 2^32 - 1 vertices are \
                         supported)"
                    )));
                }
                let n = face.len();
                if v > 0 {
                    face.try_push((v - 1) as u32)
                        .map_err(|_| grow("the face corners", line_start, n, 4))?;
                } else {
                    let local = c.positions.len() as i64 + v;
                    face_relative
                        .try_push((n, local, v))
                        .map_err(|_| grow("the relative indices", line_start, n, 24))?;
                    face.try_push(u32::MAX)
                        .map_err(|_| grow("the face corners", line_start, n, 4))?;
                }
            }
            let n = face.len();
            if n < 3 {
                return Err(fail(format!(
                    "face has {n} vertex index(es), at least 3 are needed"
                )));
            }
            // Where the face's corners go: the slot of its first corner (see `relative`).
            let first_slot = if n == 3 {
                let t = c.tris.len();
                c.tris
                    .try_push([face[0], face[1], face[2]])
                    .map_err(|_| grow("the faces", line_start, t, 12))?;
                3 * t as u64
            } else {
                let (p, s) = (c.polys.len(), c.poly_corners.len());
                c.polys
                    .try_push((c.tris.len(), s))
                    .map_err(|_| grow("the faces", line_start, p, 16))?;
                c.poly_corners
                    .try_reserve(n)
                    .map_err(|_| grow("the face corners", line_start, s, 4))?;
                c.poly_corners.extend_from_slice(&face);
                POLY_SLOT + s as u64
            };
            for &(k, local, raw) in &face_relative {
                let r = c.relative.len();
                c.relative
                    .try_push((first_slot + k as u64, local, raw))
                    .map_err(|_| grow("the relative indices", line_start, r, 24))?;
            }
        } else {
            // Comments, empty lines and every other statement (vt, vn, g, o, usemtl, s, l,
            // p, mtllib, ...) are skipped.
            if !cur.skip_line() {
                return Err(utf8_error(data, line_start));
            }
            continue;
        }
        // After a v or f statement: only a comment may follow.
        cur.skip_blanks();
        if cur.i < end && cur.d[cur.i] != b'#' && cur.d[cur.i] != b'\n' {
            return Err(perr(cur.i, format!("unexpected {:?}", cur.token_text())));
        }
        if !cur.skip_line() {
            return Err(utf8_error(data, line_start));
        }
    }
    Ok(c)
}

/// Read an OBJ file with tobj (`triangulate` off so that polygons can be counted, then split
/// as the same fan from the first corner that tobj's `triangulate` makes; `ignore_points`,
/// `ignore_lines`, `single_index: false`), re-joining the models tobj splits at `g`/`o`/`usemtl`.
///
/// This is the reference reader the fast [`read_obj`] is tested against. tobj numbers each
/// model's vertices in order of first use and copies shared vertices into every model that uses
/// them: the models are re-joined by welding vertices of later models onto bit-identical
/// positions of earlier models. Unreferenced vertices are dropped (tobj never sees them), so the
/// vertex count and numbering can differ from the file's; the triangles' corner positions do not.
///
/// # Errors
/// [`Error::Parse`] for anything tobj rejects (without a line number: tobj gives none);
/// [`Error::InvalidMesh`] for a mesh with no faces.
pub fn read_obj_tobj(path: &Path) -> Result<LoadedMesh> {
    if std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .is_dir()
    {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
        ));
    }
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &opts)
        .map_err(|e| Error::parse(path, Location::None, format!("OBJ (tobj): {e}")))?;
    let name = path.display().to_string();
    let mut positions: Vec<DVec3> = Vec::new();
    let mut first_at: HashMap<[u64; 3], u32> = HashMap::new();
    let mut triangles = Vec::new();
    let mut polygons_split = 0;
    for (mi, m) in models.iter().enumerate() {
        let mesh = &m.mesh;
        // Model-local vertex -> global vertex.
        let mut local = Vec::with_capacity(mesh.positions.len() / 3);
        let mut this_model: Vec<([u64; 3], u32)> = Vec::new();
        for c in mesh.positions.chunks_exact(3) {
            let p = DVec3::new(c[0], c[1], c[2]);
            let key = p.to_array().map(|x| (x + 0.0).to_bits());
            let g = match first_at.get(&key) {
                Some(&g) if mi > 0 => g,
                _ => {
                    positions.push(p);
                    let g = (positions.len() - 1) as u32;
                    this_model.push((key, g));
                    g
                }
            };
            local.push(g);
        }
        for (k, g) in this_model {
            first_at.entry(k).or_insert(g);
        }
        let arities: Vec<u32> = if mesh.face_arities.is_empty() {
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.clone()
        };
        let mut at = 0usize;
        for n in arities {
            let n = n as usize;
            let poly: Vec<u32> = mesh.indices[at..at + n]
                .iter()
                .map(|&i| local[i as usize])
                .collect();
            at += n;
            if n > 3 {
                polygons_split += 1;
            }
            for i in 1..n.saturating_sub(1) {
                triangles.push([poly[0], poly[i], poly[i + 1]]);
            }
        }
    }
    super::file_mesh(name, positions, triangles, polygons_split, super::NO_FACES)
}

#[cfg(test)]
mod tests {
    use super::short_decimal;
    use proptest::prelude::*;

    /// `short_decimal` reads what fast-float reads, to the bit, or declines.
    fn agrees(s: &str) {
        let b = s.as_bytes();
        if let Some((v, n)) = short_decimal(b) {
            let (w, m) = fast_float2::parse_partial::<f64, _>(b).expect("fast-float reads it");
            assert_eq!((v.to_bits(), n), (w.to_bits(), m), "{s:?}");
        }
    }

    #[test]
    fn short_decimals_are_fast_floats_bits() {
        for s in [
            "0",
            "-0",
            "+0",
            "1",
            "-1.5",
            ".5",
            "-.25",
            "1.",
            "0.1",
            "0.3",
            "123.456",
            "-0.000001",
            "9007199254740992",
            "9007199254740993",
            "0.1234567890123456789",
            "1e5",
            "1.5E-3",
            "-",
            ".",
            "",
            "inf",
            "nan",
            "12345678901234567890",
            "0.0000000000000000000001",
        ] {
            agrees(s);
        }
        // What the path must decline: exponents, too many digits, m above 2^53.
        assert!(short_decimal(b"1e5").is_none());
        assert!(short_decimal(b"9007199254740993").is_none());
        assert!(short_decimal(b"12345678901234567890").is_none());
        assert!(short_decimal(b"-").is_none());
        assert!(short_decimal(b"0.5").is_some());
    }

    proptest! {
        #[test]
        fn random_short_decimals_are_fast_floats_bits(
            sign in prop::sample::select(vec!["", "-", "+"]),
            int in "[0-9]{0,12}",
            frac in prop::option::of("[0-9]{0,12}"),
            tail in prop::sample::select(vec!["", " ", "\n", "e3", "x"]),
        ) {
            let s = match frac {
                Some(f) => format!("{sign}{int}.{f}{tail}"),
                None => format!("{sign}{int}{tail}"),
            };
            agrees(&s);
        }
    }
}
