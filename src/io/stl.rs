//! STL (ASCII and binary), with identical corner positions welded into shared vertices.
//!
//! STL stores every triangle's three corner positions separately; without welding there is no
//! connectivity at all. Corners are welded when their f32 coordinates are bit-identical (with
//! −0 taken as +0), nothing looser: a tolerance would merge distinct vertices of fine meshes.
//!
//! ASCII or binary: a file is ASCII when it starts with `solid` (in any case, after an optional
//! UTF-8 byte-order mark and white space), holds no NUL byte, and its size is not exactly the
//! `84 + 50 n` bytes of a binary file of the `n` triangles its header declares (many binary
//! files start with `solid` too, but their floats hold NUL bytes, and their size matches).
//!
//! ASCII: `solid name`, then facets `facet normal nx ny nz` / `outer loop` / three
//! `vertex x y z` / `endloop` / `endfacet`, then `endsolid [name]`; keywords in any case,
//! tokens separated by any white space (line ends included: `\n`, `\r\n` or `\r`). The normal
//! is ignored (the corner order gives the orientation). One solid per file: a second `solid`
//! after `endsolid` (some exporters write one per part) is refused, as is any other data after
//! it, as OFF and PLY refuse data past what their headers declare; hodge does not guess whether
//! the parts are meant as one surface.
//!
//! Binary: an 80-byte header, a little-endian `u32` triangle count, then 50 bytes per triangle
//! (normal, three corners as f32, a 2-byte attribute). The file must be exactly as long as its
//! count says: shorter is truncated, longer holds triangles (or bytes) the count leaves out,
//! and both are errors naming the counts.
//!
//! Why not stl_io's readers (used before): its ASCII reader takes lower-case keywords only,
//! gives no line numbers and stops at the first `endsolid`; its binary reader reads the count's
//! triangles and ignores the rest of the file.

use super::{LoadedMesh, TryPush};
use crate::error::{Error, Location, Result};
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;

/// Read an STL file, ASCII or binary.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Parse`] for a binary file whose size
/// disagrees with its triangle count (naming the byte and both counts) and for bad ASCII
/// (naming the line and the facet), including data after `endsolid`; [`Error::InvalidMesh`]
/// naming the facet for a non-finite coordinate, and for no facets.
pub fn read_stl(path: &Path) -> Result<LoadedMesh> {
    let data = super::map_file(path)?;
    parse_stl(path, &*data)
}

/// Parse STL data held in memory (`path` names it in errors).
///
/// # Errors
/// As [`read_stl`].
pub fn parse_stl(path: &Path, data: impl AsRef<[u8]>) -> Result<LoadedMesh> {
    let data = data.as_ref();
    let name = path.display().to_string();
    let body = &data[super::bom_len(data)..];
    if body.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(super::no_faces(&name, super::EMPTY_FILE));
    }
    let declared = (data.len() >= 84)
        .then(|| u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64);
    let size_matches = declared.is_some_and(|n| data.len() as u64 == 84 + 50 * n);
    let nul = super::find_nul(data);
    if starts_with_solid(body) && nul.is_none() && !size_matches {
        return parse_ascii(path, data);
    }
    let mut w = Welder::new(path);
    if data.len() < 84 {
        return Err(Error::parse(
            path,
            Location::Byte(data.len() as u64),
            format!(
                "truncated binary STL: {} bytes, shorter than the 84-byte header{}",
                data.len(),
                text_hint(data, nul)
            ),
        ));
    }
    let n = declared.unwrap_or(0);
    let need = 84 + 50 * n;
    let len = data.len() as u64;
    if len != need {
        let (whole, rest) = ((len - 84) / 50, (len - 84) % 50);
        let holds = if rest == 0 {
            format!("{whole} triangles")
        } else {
            format!("{whole} whole triangles and {rest} bytes")
        };
        let (at, what) = if len < need && rest > 0 {
            (
                len,
                format!("truncated binary STL: the file ends inside triangle {whole}"),
            )
        } else if len < need {
            (
                len,
                format!(
                    "truncated binary STL: the file ends after triangle {}",
                    whole as i64 - 1
                ),
            )
        } else {
            (need, "binary STL with data past its triangles".to_string())
        };
        return Err(Error::parse(
            path,
            Location::Byte(at),
            format!(
                "{what}: the header declares {n} triangles ({need} bytes) but the file has \
                 {len} bytes, room for {holds}{}",
                text_hint(data, nul)
            ),
        ));
    }
    w.reserve(n as usize)?;
    for (f, rec) in data[84..].chunks_exact(50).enumerate() {
        let f32_at = |o: usize| f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
        let corners = [12, 24, 36].map(|o| [f32_at(o), f32_at(o + 4), f32_at(o + 8)]);
        w.facet(Location::Face(f), f, corners)?;
    }
    w.finish(name)
}

/// For a binary-looking file that holds no NUL byte (so is likely text): what it looks like.
fn text_hint(data: &[u8], nul: Option<usize>) -> String {
    if nul.is_some() {
        return String::new();
    }
    match super::sniff(data) {
        Some(s) if s != "ASCII STL" => super::looks_like(data, "STL"),
        _ => "; the file holds no NUL byte, so it is likely text, but ASCII STL starts with \
              `solid`"
            .to_string(),
    }
}

/// Whether the first word of `body` is `solid`, in any case.
fn starts_with_solid(body: &[u8]) -> bool {
    let Some(s) = body.iter().position(|b| !b.is_ascii_whitespace()) else {
        return false;
    };
    let w = &body[s..];
    w.len() >= 5
        && w[..5].eq_ignore_ascii_case(b"solid")
        && w.get(5).is_none_or(|b| b.is_ascii_whitespace())
}

/// Corners welded into shared vertices as facets come.
struct Welder<'p> {
    path: &'p Path,
    index: HashMap<[u32; 3], u32>,
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

impl<'p> Welder<'p> {
    fn new(path: &'p Path) -> Self {
        Welder {
            path,
            index: HashMap::new(),
            positions: Vec::new(),
            triangles: Vec::new(),
        }
    }

    fn oom(&self, what: &str, bytes: usize) -> Error {
        Error::out_of_memory(self.path, what, bytes as u64)
    }

    /// Room for `n` triangles (a count the file's size has confirmed).
    fn reserve(&mut self, n: usize) -> Result<()> {
        super::try_reserve(self.path, &mut self.triangles, n, "the triangles")
    }

    /// Add facet `f` (at `loc`, for errors).
    fn facet(&mut self, loc: Location, f: usize, corners: [[f32; 3]; 3]) -> Result<()> {
        let mut tri = [0u32; 3];
        for (k, c) in corners.iter().enumerate() {
            if c.iter().any(|x| !x.is_finite()) {
                return Err(Error::InvalidMesh {
                    source_name: Some(self.path.display().to_string()),
                    location: loc,
                    message: format!("facet {f}: corner {k} has a non-finite coordinate {c:?}"),
                });
            }
            let key = c.map(|x| (x + 0.0).to_bits());
            if self.index.len() == self.index.capacity() {
                let more = self.index.len().max(64);
                self.index
                    .try_reserve(more)
                    .map_err(|_| self.oom("the vertex index", 2 * more * 16))?;
            }
            let next = self.positions.len() as u32;
            let id = *self.index.entry(key).or_insert(next);
            if id == next {
                let n = self.positions.len();
                self.positions
                    .try_push(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
                    .map_err(|_| self.oom("the vertices", 2 * n.max(64) * 24))?;
            }
            tri[k] = id;
        }
        let n = self.triangles.len();
        self.triangles
            .try_push(tri)
            .map_err(|_| self.oom("the triangles", 2 * n.max(64) * 12))
    }

    fn finish(self, name: String) -> Result<LoadedMesh> {
        super::file_mesh(
            name,
            self.positions,
            self.triangles,
            0,
            "the file has no facets",
        )
    }
}

/// White-space separated tokens with their 1-based line numbers (`\n`, `\r\n` and a bare
/// `\r` end a line).
struct Tokens<'a> {
    d: &'a [u8],
    i: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// The next token and its line, or `None` at the end.
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        while self.i < self.d.len() && self.d[self.i].is_ascii_whitespace() {
            self.newline_at(self.i);
            self.i += 1;
        }
        if self.i >= self.d.len() {
            return None;
        }
        let s = self.i;
        while self.i < self.d.len() && !self.d[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
        Some((&self.d[s..self.i], self.line))
    }

    fn newline_at(&mut self, i: usize) {
        match self.d[i] {
            b'\n' => self.line += 1,
            b'\r' if self.d.get(i + 1) != Some(&b'\n') => self.line += 1,
            _ => {}
        }
    }

    /// Skip the rest of the current line (a solid's name).
    fn skip_line(&mut self) {
        while self.i < self.d.len() && !matches!(self.d[self.i], b'\n' | b'\r') {
            self.i += 1;
        }
    }
}

/// Parse ASCII STL (`data` starts with `solid`, after an optional byte-order mark).
fn parse_ascii(path: &Path, data: &[u8]) -> Result<LoadedMesh> {
    super::check_utf8(path, data)?;
    let mut t = Tokens {
        d: data,
        i: super::bom_len(data),
        line: 1,
    };
    let perr = |line: usize, m: String| Error::parse(path, Location::Line(line), m);
    t.next().expect("starts with solid");
    t.skip_line();
    let mut w = Welder::new(path);
    // Facets cannot be more than the file has room for (at least 60 bytes each).
    w.reserve(data.len() / 60)?;
    let mut f = 0usize;
    let end_line = loop {
        let Some((word, line)) = t.next() else {
            return Err(perr(
                t.line,
                format!("the file ends after {f} facets, before `endsolid`"),
            ));
        };
        if word.eq_ignore_ascii_case(b"endsolid") {
            t.skip_line();
            break line;
        }
        if !word.eq_ignore_ascii_case(b"facet") {
            return Err(perr(
                line,
                format!(
                    "facet {f}: expected `facet` or `endsolid`, found {:?}",
                    quoted(word)
                ),
            ));
        }
        let at = |what: &str| format!("facet {f}: {what}");
        t.keyword(path, "normal", &at)?;
        for _ in 0..3 {
            t.number(path, "a normal coordinate", &at)?;
        }
        t.keyword(path, "outer", &at)?;
        t.keyword(path, "loop", &at)?;
        let mut corners = [[0f32; 3]; 3];
        for (k, c) in corners.iter_mut().enumerate() {
            t.keyword(path, "vertex", &at)?;
            for x in c.iter_mut() {
                *x = t.number(path, &format!("a coordinate of corner {k}"), &at)?;
            }
        }
        match t.next() {
            Some((w, _)) if w.eq_ignore_ascii_case(b"endloop") => {}
            Some((w, l)) if w.eq_ignore_ascii_case(b"vertex") => {
                return Err(perr(
                    l,
                    format!("facet {f} has more than 3 vertices (STL facets are triangles)"),
                ));
            }
            Some((w, l)) => {
                return Err(perr(
                    l,
                    at(&format!("expected `endloop`, found {:?}", quoted(w))),
                ));
            }
            None => {
                return Err(perr(
                    t.line,
                    at("the file ends where `endloop` is expected"),
                ));
            }
        }
        t.keyword(path, "endfacet", &at)?;
        w.facet(Location::Line(line), f, corners)?;
        f += 1;
    };
    if let Some((word, line)) = t.next() {
        let msg = if word.eq_ignore_ascii_case(b"solid") {
            format!(
                "a second solid after the `endsolid` of line {end_line}: hodge reads one \
                 solid per STL file (split the file, or merge the solids into one)"
            )
        } else {
            format!(
                "data after the `endsolid` of line {end_line}: {:?}",
                quoted(word)
            )
        };
        return Err(perr(line, msg));
    }
    w.finish(path.display().to_string())
}

/// A token of the file, for messages (cut to 40 characters).
fn quoted(w: &[u8]) -> String {
    super::shown(&String::from_utf8_lossy(w))
}

impl Tokens<'_> {
    /// The keyword `k` (in any case), or an error saying what is there; `at` prefixes the
    /// message with the facet.
    fn keyword(&mut self, path: &Path, k: &str, at: &dyn Fn(&str) -> String) -> Result<()> {
        match self.next() {
            Some((w, _)) if w.eq_ignore_ascii_case(k.as_bytes()) => Ok(()),
            Some((w, l)) => Err(Error::parse(
                path,
                Location::Line(l),
                at(&format!("expected `{k}`, found {:?}", quoted(w))),
            )),
            None => Err(Error::parse(
                path,
                Location::Line(self.line),
                at(&format!("the file ends where `{k}` is expected")),
            )),
        }
    }

    /// A number (`what`, for messages).
    fn number(&mut self, path: &Path, what: &str, at: &dyn Fn(&str) -> String) -> Result<f32> {
        match self.next() {
            Some((w, l)) => fast_float2::parse::<f32, _>(w).map_err(|_| {
                Error::parse(
                    path,
                    Location::Line(l),
                    at(&format!("cannot parse {what} {:?}", quoted(w))),
                )
            }),
            None => Err(Error::parse(
                path,
                Location::Line(self.line),
                at(&format!("the file ends where {what} is expected")),
            )),
        }
    }
}
