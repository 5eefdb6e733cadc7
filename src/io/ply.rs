//! Stanford PLY via ply-rs-bw: ASCII, binary little- and big-endian.
//!
//! Read: the `vertex` element's `x`, `y`, `z` (any scalar type; further properties such as
//! normals, colours or curvature are ignored), the `face` element's `vertex_indices` (or
//! `vertex_index`) list with any integer count and index types, and the `tristrips` element
//! some scanners write (strips separated by −1). Other elements are read and skipped.
//! Written: binary little-endian with double coordinates and optional extra per-vertex double
//! properties ([`write_ply`]).

use super::LoadedMesh;
use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use glam::DVec3;
use ply_rs_bw::parser::{ParseError, Parser, Reader};
use ply_rs_bw::ply::{
    Addable, ElementDef, Encoding, Header, Property, PropertyAccess, PropertyAccessResult,
    PropertyDef, PropertyType, ScalarType,
};
use std::io::{Cursor, Write};
use std::path::Path;

#[derive(Default)]
struct Vertex {
    p: [f64; 3],
}

fn scalar_f64(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

fn int_list(p: Property) -> Option<Vec<i64>> {
    fn conv<T: Into<i64>>(v: Vec<T>) -> Vec<i64> {
        v.into_iter().map(Into::into).collect()
    }
    Some(match p {
        Property::ListChar(v) => conv(v),
        Property::ListUChar(v) => conv(v),
        Property::ListShort(v) => conv(v),
        Property::ListUShort(v) => conv(v),
        Property::ListInt(v) => conv(v),
        Property::ListUInt(v) => conv(v),
        _ => return None,
    })
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }
    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        let k = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        match scalar_f64(&p) {
            Some(v) => {
                self.p[k] = v;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// A `face` or `tristrips` element: its index list.
#[derive(Default)]
struct IndexList {
    idx: Vec<i64>,
}

impl PropertyAccess for IndexList {
    fn new() -> Self {
        IndexList::default()
    }
    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        match int_list(p) {
            Some(v) => {
                self.idx = v;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// Any other element: everything ignored.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

fn is_int(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

fn scalar_size(t: &ScalarType) -> u64 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// Read a PLY file (ASCII or binary).
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Parse`] for a bad header (with its line),
/// bad ASCII data (with its line), a truncated binary payload (with the byte offset and, for
/// the vertex element, the vertex), a header whose counts disagree with the data, or a missing
/// `x`/`y`/`z` or index list; [`Error::InvalidMesh`] naming the face (or vertex) for an index
/// out of range, a face with fewer than 3 corners or a non-finite coordinate, and for no faces.
pub fn read_ply(path: &Path) -> Result<LoadedMesh> {
    let data = super::map_file(path)?;
    parse_ply(path, &data)
}

/// Parse PLY data held in memory (`path` names it in errors).
///
/// # Errors
/// As [`read_ply`].
pub fn parse_ply(path: &Path, data: &[u8]) -> Result<LoadedMesh> {
    let name = path.display().to_string();
    // A byte-order mark is skipped; byte offsets in errors still count from the file's start.
    let bom = super::bom_len(data);
    let body = &data[bom..];
    if body.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(super::no_faces(&name, super::EMPTY_FILE));
    }
    if !body.starts_with(b"ply") {
        return Err(Error::parse(
            path,
            Location::Line(1),
            format!(
                "not a PLY file (the first line is not `ply`){}",
                super::looks_like(data, "PLY")
            ),
        ));
    }
    // The header is text, up to `end_header` before any NUL byte: check it, so that a
    // non-UTF-8 or NUL byte is reported with its line.
    let nul = super::find_nul(body).unwrap_or(body.len());
    let Some(header_end) = find(&body[..nul], b"end_header").map(|i| i + b"end_header".len())
    else {
        if nul < body.len() {
            super::check_no_nul(path, data, "PLY header")?;
        }
        super::check_utf8(path, data)?;
        return Err(Error::parse(
            path,
            Location::Line(super::line_of(body, body.len())),
            "the header has no `end_header` line",
        ));
    };
    super::check_utf8(path, &data[..bom + header_end])?;
    if super::has_cr_line_ends(body) {
        // Classic Mac OS line ends: a copy with line feeds, of the header only when the
        // payload is binary (whose bytes are not line ends).
        let header = &body[..header_end];
        let ascii = header
            .split(|&b| b == b'\r' || b == b'\n')
            .any(|l| l.starts_with(b"format ascii"));
        let cut = if ascii {
            body.len()
        } else {
            (header_end + 1).min(body.len())
        };
        let mut lf = super::cr_to_lf(path, &body[..cut])?;
        super::try_reserve(path, &mut lf, body.len() - cut, "a copy with line feeds")?;
        lf.extend_from_slice(&body[cut..]);
        return parse_body(path, &lf).map_err(|e| shift_bytes(e, bom as u64));
    }
    parse_body(path, body).map_err(|e| shift_bytes(e, bom as u64))
}

/// `e` with a byte offset moved on by `by` (the byte-order mark skipped before parsing).
fn shift_bytes(e: Error, by: u64) -> Error {
    match e {
        Error::Parse {
            path,
            location: Location::Byte(b),
            message,
        } => Error::parse(path, Location::Byte(b + by), message),
        e => e,
    }
}

/// [`parse_ply`] after the byte-order mark: `data` starts with `ply` and has an `end_header`.
fn parse_body(path: &Path, data: &[u8]) -> Result<LoadedMesh> {
    let name = path.display().to_string();

    let mut reader = Reader::new(Cursor::new(data));
    let ply_err = |e: ParseError, reader: &Reader<Cursor<&[u8]>>, binary: bool| {
        let loc = match e.line() {
            Some(l) if !binary => Location::Line(l),
            _ if binary => Location::Byte(reader.get_ref().position()),
            _ => Location::None,
        };
        Error::parse(path, loc, format!("PLY: {}", one_line(&e)))
    };
    let header = Parser::<Skip>::new()
        .read_header(&mut reader)
        .map_err(|e| ply_err(e, &reader, false))?;
    let binary = header.encoding != Encoding::Ascii;
    if !binary {
        super::check_no_nul(path, data, "ASCII PLY")?;
        super::check_utf8(path, data)?;
    }

    let mut positions: Vec<DVec3> = Vec::new();
    let mut faces: Vec<IndexList> = Vec::new();
    let mut strips: Vec<IndexList> = Vec::new();
    let mut saw_vertex = false;
    for (ename, def) in &header.elements {
        let start = reader.get_ref().position();
        // A truncated binary element: say which element, and for fixed-size ones which one.
        let truncated = |reader: &Reader<Cursor<&[u8]>>, e: ParseError| -> Error {
            if binary && e.kind() == std::io::ErrorKind::UnexpectedEof {
                let fixed: Option<u64> = def
                    .properties
                    .values()
                    .map(|p| match &p.data_type {
                        PropertyType::Scalar(t) => Some(scalar_size(t)),
                        PropertyType::List(..) => None,
                    })
                    .sum();
                let which = match fixed {
                    Some(s) if s > 0 => {
                        let done = (data.len() as u64 - start) / s;
                        format!(" (the file holds {done} complete {ename} elements)")
                    }
                    _ => String::new(),
                };
                Error::parse(
                    path,
                    Location::Byte(data.len() as u64),
                    format!(
                        "truncated: the file ends inside element `{ename}`, of which the header \
                         declares {}{which}",
                        def.count
                    ),
                )
            } else {
                ply_err(e, reader, binary)
            }
        };
        match ename.as_str() {
            "vertex" => {
                saw_vertex = true;
                for c in ["x", "y", "z"] {
                    match def.properties.get(c).map(|p| &p.data_type) {
                        Some(PropertyType::Scalar(_)) => {}
                        _ => {
                            return Err(Error::parse(
                                path,
                                Location::None,
                                format!("the vertex element has no scalar property `{c}`"),
                            ));
                        }
                    }
                }
                let vs = Parser::<Vertex>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| truncated(&reader, e))?;
                positions = vs.into_iter().map(|v| DVec3::from_array(v.p)).collect();
            }
            "face" | "tristrips" => {
                let list = ["vertex_indices", "vertex_index"]
                    .iter()
                    .find_map(|n| def.properties.get(*n));
                match list.map(|p| &p.data_type) {
                    Some(PropertyType::List(c, i)) if is_int(c) && is_int(i) => {}
                    Some(_) => {
                        return Err(Error::parse(
                            path,
                            Location::None,
                            format!("the {ename} element's index list must have integer types"),
                        ));
                    }
                    None => {
                        return Err(Error::parse(
                            path,
                            Location::None,
                            format!("the {ename} element has no `vertex_indices` list"),
                        ));
                    }
                }
                let ls = Parser::<IndexList>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| truncated(&reader, e))?;
                if ename == "face" {
                    faces = ls;
                } else {
                    strips = ls;
                }
            }
            _ => {
                Parser::<Skip>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| truncated(&reader, e))?;
            }
        }
    }
    if !saw_vertex {
        return Err(Error::parse(path, Location::None, "no vertex element"));
    }
    // A header that undercounts its elements leaves data behind.
    let pos = reader.get_ref().position() as usize;
    let rest = &data[pos.min(data.len())..];
    if binary && !rest.is_empty() {
        return Err(Error::parse(
            path,
            Location::Byte(pos as u64),
            format!(
                "{} bytes after the elements the header declares (do its counts match the data?)",
                rest.len()
            ),
        ));
    }
    if !binary && !rest.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(Error::parse(
            path,
            Location::Line(super::line_of(data, pos)),
            "more data after the elements the header declares (do its counts match the data?)",
        ));
    }

    let nv = positions.len();
    let invalid = |loc: Location, m: String| Error::InvalidMesh {
        source_name: Some(name.clone()),
        location: loc,
        message: m,
    };
    let mut triangles = Vec::with_capacity(faces.len());
    let mut polygons_split = 0;
    let mut poly = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        let n = face.idx.len();
        if n < 3 {
            return Err(invalid(
                Location::Face(f),
                format!("{n} corners, at least 3 are needed"),
            ));
        }
        poly.clear();
        for &i in &face.idx {
            if i < 0 || i as usize >= nv {
                return Err(invalid(
                    Location::Face(f),
                    format!("vertex index {i} out of range (the file has {nv} vertices)"),
                ));
            }
            poly.push(i as u32);
        }
        if n > 3 {
            polygons_split += 1;
        }
        super::polygon::triangulate_polygon(&poly, &positions, &mut triangles);
    }
    for (s, strip) in strips.iter().enumerate() {
        for run in strip.idx.split(|&i| i == -1) {
            if let Some(&i) = run.iter().find(|&&i| i < 0 || i as usize >= nv) {
                return Err(invalid(
                    Location::None,
                    format!(
                        "tristrips element {s}: vertex index {i} out of range (the file has {nv} vertices)"
                    ),
                ));
            }
            for k in 0..run.len().saturating_sub(2) {
                let (a, b, c) = (run[k] as u32, run[k + 1] as u32, run[k + 2] as u32);
                // Alternate triangles of a strip are traversed the other way round.
                let t = if k % 2 == 0 { [a, b, c] } else { [b, a, c] };
                // Repeated indices only stitch strips together: they are not faces.
                if a != b && b != c && a != c {
                    triangles.push(t);
                }
            }
        }
    }
    super::file_mesh(name, positions, triangles, polygons_split, super::NO_FACES)
}

/// ply-rs-bw's messages span several lines, repeat the line number and end in Rust debug
/// dumps (`ParseError { location: LineCol { .. } }`, `ParseIntError { kind: PosOverflow }`):
/// make them one line a user can act on, quoting the offending line and value.
fn one_line(e: &ParseError) -> String {
    let text = e.to_string();
    let text = match (e.line(), text.split_once(": ")) {
        (Some(_), Some((head, rest))) if head.starts_with("Line ") => rest.to_string(),
        _ => text,
    };
    // Its nested form is "What.\n\tString: 'line'\n\tError: ... Error: cause".
    let parts: Vec<&str> = text
        .split(['\n', '\t'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    let field = |key: &str| {
        parts
            .iter()
            .find_map(|p| p.strip_prefix(key))
            .map(|v| v.trim().trim_end_matches(',').trim().trim_matches('\''))
    };
    let line = field("String:").map(|l| l.trim_end_matches(['\r', '\n']));
    let value = field("Value:");
    let cause = parts.iter().rev().find_map(|p| p.strip_prefix("Error:"));
    let what = parts.first().map_or("", |w| w.trim_end_matches('.'));
    let what = what
        .replacen("Couldn't", "cannot", 1)
        .replacen("Expected", "expected", 1)
        .replacen("Unexpected", "unexpected", 1);
    match (line, cause) {
        (Some(line), Some(cause)) => {
            let cause = readable_cause(cause.trim().trim_end_matches(','), line, value);
            format!("{what} '{}': {cause}", super::shown(line))
        }
        _ => super::shown_n(&parts.join("; "), 200),
    }
}

/// A ply-rs-bw (or peg, or std) error cause in words; `line` is the text it was read from.
fn readable_cause(cause: &str, line: &str, value: Option<&str>) -> String {
    // "Couldn't parse element at index 2: ParseIntError { .. }": an entry of a list.
    if let Some(rest) = cause.strip_prefix("Couldn't parse element at index ") {
        if let Some((i, inner)) = rest.split_once(": ") {
            return format!("list entry {i}: {}", readable_cause(inner, line, value));
        }
    }
    let column = |s: &str| -> Option<String> {
        let at = s.find("column: ")? + "column: ".len();
        let digits: String = s[at..].chars().take_while(char::is_ascii_digit).collect();
        Some(digits)
    };
    if cause.starts_with("ParseError {") {
        // peg's debug dump of a header line it cannot parse: keep the column and what it
        // expected there.
        let expected: Vec<String> = cause
            .rsplit_once("expected: {")
            .and_then(|(_, set)| set.split_once('}'))
            .map(|(set, _)| {
                set.replace("\\\"", "")
                    .replace('"', "")
                    .split(", ")
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty() && !s.starts_with('['))
                    .collect()
            })
            .unwrap_or_default();
        let col = column(cause).map_or(String::new(), |c| format!(" at column {c}"));
        return if expected.is_empty() {
            format!("not a PLY header line (unexpected text{col})")
        } else {
            format!(
                "not a PLY header line (unexpected text{col}; expected {})",
                expected.join(", ")
            )
        };
    }
    if let Some(rest) = cause.strip_prefix("error at ") {
        // peg's display: "error at 1:7: expected one of ...".
        let col = rest
            .split(':')
            .nth(1)
            .map_or(String::new(), |c| format!(" at column {c}"));
        return format!("not a number{col}");
    }
    let token = |pick: &dyn Fn(&str) -> bool| {
        value.map(str::to_string).or_else(|| {
            line.split_ascii_whitespace()
                .filter(|t| pick(t))
                .max_by_key(|t| t.trim_start_matches(['-', '+']).len())
                .map(str::to_string)
        })
    };
    let integer = |t: &str| {
        let d = t.strip_prefix(['-', '+']).unwrap_or(t);
        !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())
    };
    let quoted = |t: Option<String>| t.map_or(String::new(), |t| format!("{} ", super::shown(&t)));
    if cause.contains("PosOverflow") || cause.contains("NegOverflow") {
        return format!(
            "the number {}does not fit its declared type",
            quoted(token(&integer))
        );
    }
    if cause.contains("InvalidDigit") {
        return format!("{}is not an integer", quoted(token(&|t: &str| !integer(t))));
    }
    if cause.contains("ParseFloatError") {
        return format!("{}is not a number", quoted(value.map(str::to_string)));
    }
    if cause.contains("kind: Empty") {
        return "an empty value".to_string();
    }
    if cause.contains("but found nothing") {
        return "the line has fewer values than the header's properties".to_string();
    }
    super::shown_n(cause, 200)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Write `mesh` as binary little-endian PLY, atomically, with double `x`, `y`, `z` and one
/// double property per entry of `vertex_props` (name, one value per vertex; e.g. curvature),
/// and faces as `list uchar uint vertex_indices`.
///
/// # Errors
/// [`Error::InvalidArgument`] if a property has the wrong length, a name that is empty, has
/// whitespace, repeats or is `x`, `y` or `z`; [`Error::Io`] if the file cannot be written.
pub fn write_ply(path: &Path, mesh: &TriMesh, vertex_props: &[(&str, &[f64])]) -> Result<()> {
    let nv = mesh.n_vertices();
    for (k, (pname, values)) in vertex_props.iter().enumerate() {
        if values.len() != nv {
            return Err(Error::arg(
                "vertex_props",
                format!(
                    "property `{pname}` has {} values for {nv} vertices",
                    values.len()
                ),
            ));
        }
        if pname.is_empty()
            || pname.chars().any(|c| c.is_whitespace() || !c.is_ascii())
            || ["x", "y", "z"].contains(pname)
            || vertex_props[..k].iter().any(|(n, _)| n == pname)
        {
            return Err(Error::arg(
                "vertex_props",
                format!(
                    "bad PLY property name {pname:?} (empty, not ASCII, whitespace, repeated or x/y/z)"
                ),
            ));
        }
    }
    let mut header = Header::new();
    header.encoding = Encoding::BinaryLittleEndian;
    let mut vdef = ElementDef::new("vertex".to_string());
    vdef.count = nv;
    for c in ["x", "y", "z"]
        .into_iter()
        .chain(vertex_props.iter().map(|p| p.0))
    {
        vdef.properties.add(PropertyDef::new(
            c.to_string(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    header.elements.add(vdef);
    let mut fdef = ElementDef::new("face".to_string());
    fdef.count = mesh.n_faces();
    fdef.properties.add(PropertyDef::new(
        "vertex_indices".to_string(),
        PropertyType::List(ScalarType::UChar, ScalarType::UInt),
    ));
    header.elements.add(fdef);

    let io = super::atomic::io_err(path);
    super::atomic::write_atomic(path, |w| {
        ply_rs_bw::writer::Writer::<Skip>::new()
            .write_header(w, &header)
            .map_err(|e| Error::io(path, e))?;
        for (v, p) in mesh.positions.iter().enumerate() {
            for x in p.to_array() {
                w.write_all(&x.to_le_bytes()).map_err(&io)?;
            }
            for (_, values) in vertex_props {
                w.write_all(&values[v].to_le_bytes()).map_err(&io)?;
            }
        }
        for t in &mesh.triangles {
            let mut rec = [0u8; 13];
            rec[0] = 3;
            for k in 0..3 {
                rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&t[k].to_le_bytes());
            }
            w.write_all(&rec).map_err(&io)?;
        }
        Ok(())
    })
}
