//! Reading and writing meshes: one file per format, chosen by extension.
//!
//! [`load`] is the entry point used by the CLI: it accepts a built-in surface specification
//! (see [`crate::mesh::builtin`]) or a path to an `.obj`, `.off`, `.ply` or `.stl` file.
//! [`read_mesh`] reads a file ([`obj`], [`off`], [`ply`], [`stl`]); polygons are split by
//! [`polygon::triangulate_polygon`] and counted in [`LoadedMesh::polygons_split`].
//! [`write_mesh`] writes `.obj`, `.off` or `.ply` (binary little-endian; [`ply::write_ply`]
//! adds per-vertex scalar properties), always atomically ([`atomic::write_atomic`]).
//!
//! Bad input is an error naming the file and the line (text), byte (binary), face or vertex:
//! [`Error::Io`] (missing, unreadable, a directory), [`Error::UnknownFormat`], [`Error::Parse`]
//! (syntax, numbers, non-UTF-8 text, truncation, headers whose counts disagree with the data)
//! and [`Error::InvalidMesh`] (non-finite coordinates, indices out of range, faces with fewer
//! than three corners, no faces).

pub mod atomic;
pub mod obj;
pub mod off;
pub mod ply;
pub mod polygon;
pub mod stl;
mod write;

pub use write::{writable_format, write_mesh, write_obj, write_off};

use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use crate::mesh::builtin::Builtin;
use std::path::Path;

/// A mesh as read, with what reading it involved.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The triangle mesh.
    pub mesh: TriMesh,
    /// Polygons with more than three corners that were split into triangles.
    pub polygons_split: usize,
    /// Where it came from: the path as given, or the canonical built-in specification.
    pub source: String,
    /// The built-in surface, when it is one (it carries the analytic curvature).
    pub builtin: Option<Builtin>,
}

/// Mesh file formats hodge reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format (ASCII).
    Off,
    /// Stanford PLY (ASCII or binary).
    Ply,
    /// STL (ASCII or binary).
    Stl,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive).
    ///
    /// # Errors
    /// [`Error::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = extension_lowercase(path);
        match ext.as_str() {
            "obj" => Ok(Format::Obj),
            "off" => Ok(Format::Off),
            "ply" => Ok(Format::Ply),
            "stl" => Ok(Format::Stl),
            _ => Err(Error::UnknownFormat {
                path: path.to_path_buf(),
                extension: ext,
            }),
        }
    }
}

/// `path`'s extension in lower case, empty when it has none (or it is not UTF-8): what
/// hodge's commands choose a file format by.
pub fn extension_lowercase(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Load a built-in surface (`torus`, `icosphere:4`, ...) or a mesh file.
///
/// A string that parses as a built-in specification is one (write `./torus` for a file named
/// `torus`). The mesh is validated ([`TriMesh::validate`]).
///
/// # Errors
/// [`Error::BadBuiltin`] for a built-in name with bad parameters; otherwise as [`read_mesh`].
pub fn load(spec: &str) -> Result<LoadedMesh> {
    if let Some(b) = Builtin::parse(spec)? {
        return Ok(LoadedMesh {
            mesh: b.mesh(),
            polygons_split: 0,
            source: b.spec(),
            builtin: Some(b),
        });
    }
    read_mesh(Path::new(spec))
}

/// Read a mesh file, the format chosen by its extension.
///
/// # Errors
/// [`Error::UnknownFormat`], [`Error::Io`] (missing, unreadable, a directory),
/// [`Error::Parse`] (naming the line or byte) and [`Error::InvalidMesh`] (naming the face or
/// vertex, e.g. an index out of range or a non-finite coordinate; or no faces at all).
pub fn read_mesh(path: &Path) -> Result<LoadedMesh> {
    match Format::from_path(path)? {
        Format::Obj => obj::read_obj(path),
        Format::Off => off::read_off(path),
        Format::Ply => ply::read_ply(path),
        Format::Stl => stl::read_stl(path),
    }
}

/// The bytes of a file: memory-mapped, or owned when mapping is not possible (empty files).
pub(crate) enum FileBytes {
    Map(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Map(m) => m,
            FileBytes::Owned(v) => v,
        }
    }
}

/// Open `path` for reading: a regular file (or a link to one). Directories, FIFOs, devices
/// and sockets are refused with a clear error before they are opened, so that a FIFO without
/// a writer does not hang and `/dev/zero` is not read for ever.
fn open_file(path: &Path) -> Result<std::fs::File> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if let Some(what) = not_regular(&meta.file_type()) {
        let kind = if meta.is_dir() {
            std::io::ErrorKind::IsADirectory
        } else {
            std::io::ErrorKind::InvalidInput
        };
        let what = if meta.is_dir() {
            format!("{what}, not a mesh file")
        } else {
            what.to_string()
        };
        return Err(Error::io(path, std::io::Error::new(kind, what)));
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// What a file that is not a regular file is ("is a directory", "is a FIFO (named pipe)", ...).
fn not_regular(t: &std::fs::FileType) -> Option<&'static str> {
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("is a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("is a FIFO (named pipe), not a regular file");
        }
        if t.is_char_device() {
            return Some("is a character device, not a regular file");
        }
        if t.is_block_device() {
            return Some("is a block device, not a regular file");
        }
        if t.is_socket() {
            return Some("is a socket, not a regular file");
        }
    }
    Some("is not a regular file")
}

/// Map `path` into memory (read-only).
pub(crate) fn map_file(path: &Path) -> Result<FileBytes> {
    let file = open_file(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len == 0 {
        return Ok(FileBytes::Owned(Vec::new()));
    }
    // SAFETY: the map is read-only and private to this call; hodge does not modify its input
    // files. Another process truncating the file while it is read is outside our control
    // (as with any memory-mapped reader); the parse only reads through bounds-checked slices.
    match unsafe { memmap2::Mmap::map(&file) } {
        Ok(m) => Ok(FileBytes::Map(m)),
        // A regular file that cannot be mapped (some network file systems): read it, its
        // length (from the file system, not the data) tried before it is allocated.
        Err(_) => {
            let mut v = Vec::new();
            try_reserve(path, &mut v, len as usize, "the file's contents")?;
            std::io::Read::read_to_end(&mut std::io::Read::take(&file, len), &mut v)
                .map_err(|e| Error::io(path, e))?;
            Ok(FileBytes::Owned(v))
        }
    }
}

/// `v.try_reserve(additional)`, failing with an error that names `path`, the element
/// (`what`) and the bytes asked for: every allocation whose size comes from an input file goes
/// through this (or [`TryPush::try_push`]), so that a hostile size is an error, not an abort.
pub(crate) fn try_reserve<T>(
    path: &Path,
    v: &mut Vec<T>,
    additional: usize,
    what: &str,
) -> Result<()> {
    v.try_reserve(additional).map_err(|_| {
        Error::out_of_memory(
            path,
            what,
            (additional as u128 * std::mem::size_of::<T>() as u128).min(u64::MAX as u128) as u64,
        )
    })
}

/// `Vec::push` that grows by `try_reserve` (doubling), so that running out of memory while a
/// file is read is an error instead of an abort.
pub(crate) trait TryPush<T> {
    /// Push `x`, or give back the error of growing.
    fn try_push(&mut self, x: T) -> std::result::Result<(), std::collections::TryReserveError>;
}

impl<T> TryPush<T> for Vec<T> {
    #[inline]
    fn try_push(&mut self, x: T) -> std::result::Result<(), std::collections::TryReserveError> {
        if self.len() == self.capacity() {
            self.try_reserve(self.capacity().max(64))?;
        }
        self.push(x);
        Ok(())
    }
}

/// A `Vec` with room for `n` elements if memory allows, else an empty one: for capacity
/// hints (guesses from the file's length), where running short only costs regrowth.
pub(crate) fn vec_hint<T>(n: usize) -> Vec<T> {
    let mut v = Vec::new();
    let _ = v.try_reserve(n);
    v
}

/// The UTF-8 byte-order mark some editors put at the start of text files.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// The length of a UTF-8 byte-order mark at the start of `data` (3 or 0): text readers skip
/// it (it is not part of the first line's content).
pub(crate) fn bom_len(data: &[u8]) -> usize {
    if data.starts_with(BOM) { BOM.len() } else { 0 }
}

/// The offset of the first NUL byte in `data`, at memchr speed (std's `contains` on bytes).
pub(crate) fn find_nul(data: &[u8]) -> Option<usize> {
    const BLOCK: usize = 4096;
    let (k, block) = data
        .chunks(BLOCK)
        .enumerate()
        .find(|(_, c)| c.contains(&0))?;
    Some(k * BLOCK + block.iter().position(|&b| b == 0).expect("contains a NUL"))
}

/// Refuse a text file (`format`: "OBJ", "OFF", ...) that holds a NUL byte: no text format
/// has one, and binary data (or a sparse file of zeros) read as text would otherwise be
/// scanned as one endless line. The error names the line and the offset.
pub(crate) fn check_no_nul(path: &Path, data: &[u8], format: &str) -> Result<()> {
    if let Some(at) = find_nul(data) {
        let hint = looks_like(data, format);
        return Err(Error::parse(
            path,
            Location::Line(line_of(data, at)),
            format!("NUL byte at offset {at}: binary data, not {format} text{hint}"),
        ));
    }
    Ok(())
}

/// Whether `data`'s lines end in a bare carriage return (classic Mac OS line endings): its
/// first line end is a `\r` not followed by `\n`.
pub(crate) fn has_cr_line_ends(data: &[u8]) -> bool {
    let first = data.iter().position(|&b| b == b'\n' || b == b'\r');
    match first {
        Some(i) => data[i] == b'\r' && data.get(i + 1) != Some(&b'\n'),
        None => false,
    }
}

/// `data` with every bare `\r` turned into `\n` (`\r\n` is left alone), so that a file with
/// classic Mac OS line endings is read line by line with the same line numbers and offsets.
pub(crate) fn cr_to_lf(path: &Path, data: &[u8]) -> Result<Vec<u8>> {
    let mut v = Vec::new();
    try_reserve(path, &mut v, data.len(), "a copy with line feeds")?;
    v.extend(data.iter().enumerate().map(|(i, &b)| {
        if b == b'\r' && data.get(i + 1) != Some(&b'\n') {
            b'\n'
        } else {
            b
        }
    }));
    Ok(v)
}

/// What `data` looks like, judged by its first word: "OFF text", "PLY", "ASCII STL" or
/// "OBJ text"; `None` when it is none of these. For error messages about a file whose
/// extension names another format.
pub(crate) fn sniff(data: &[u8]) -> Option<&'static str> {
    // The first word is near the start, if the file is text at all.
    let data = &data[bom_len(data)..data.len().min(4096)];
    let start = data.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &data[start..];
    let word_end = rest
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(rest.len());
    let word = &rest[..word_end.min(16)];
    let upper: Vec<u8> = word.to_ascii_uppercase();
    if upper.ends_with(b"OFF")
        && upper[..upper.len() - 3]
            .iter()
            .all(|b| b"STCN4".contains(b))
    {
        return Some("OFF text");
    }
    if word == b"ply" {
        return Some("PLY");
    }
    if upper == b"SOLID" {
        return Some("ASCII STL");
    }
    if matches!(
        word,
        b"v" | b"f" | b"vn" | b"vt" | b"o" | b"g" | b"mtllib" | b"usemtl"
    ) {
        return Some("OBJ text");
    }
    None
}

/// `s` cut to at most 40 characters (with `...` when cut), for quoting file content in
/// error messages without echoing a huge token.
pub(crate) fn shown(s: &str) -> String {
    shown_n(s, 40)
}

/// [`shown`] with the length chosen.
pub(crate) fn shown_n(s: &str, n: usize) -> String {
    match s.char_indices().nth(n) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

/// Error for a text file that is not UTF-8, naming the line.
pub(crate) fn check_utf8(path: &Path, data: &[u8]) -> Result<()> {
    if let Err(e) = std::str::from_utf8(data) {
        let at = e.valid_up_to();
        let line = line_of(data, at);
        return Err(Error::parse(
            path,
            Location::Line(line),
            format!("not UTF-8 text (byte 0x{:02x} at offset {at})", data[at]),
        ));
    }
    Ok(())
}

/// 1-based line number of byte offset `at` in `data` (the line after the last one for an offset
/// past the end).
pub(crate) fn line_of(data: &[u8], at: usize) -> usize {
    1 + data[..at.min(data.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// The message for a file with nothing in it but white space.
pub(crate) const EMPTY_FILE: &str = "the file is empty (no faces)";

/// The message for a file with content but no face.
pub(crate) const NO_FACES: &str = "the file has no faces";

/// [`Error::InvalidMesh`] for a file `name` without faces, `message` saying how.
pub(crate) fn no_faces(name: &str, message: &str) -> Error {
    Error::invalid(Location::None, message).with_source(name)
}

/// `"; it looks like OFF text, not OBJ: is its extension right?"` when `data` looks like
/// another format than `format` (see [`sniff`]), else empty: appended to the errors of a file
/// that its extension misnames.
pub(crate) fn looks_like(data: &[u8], format: &str) -> String {
    let Some(s) = sniff(data) else {
        return String::new();
    };
    let key = ["OFF", "PLY", "STL", "OBJ"]
        .into_iter()
        .find(|k| s.contains(k))
        .expect("sniff names one of the formats");
    if format.contains(key) {
        String::new()
    } else {
        format!("; it looks like {s}, not {format}: is its extension right?")
    }
}

/// The end of every file reader: refuse a file without faces (with `none`, e.g. [`NO_FACES`]),
/// validate the mesh ([`TriMesh::new`]) and name `name` as its source.
pub(crate) fn file_mesh(
    name: String,
    positions: Vec<glam::DVec3>,
    triangles: Vec<[u32; 3]>,
    polygons_split: usize,
    none: &str,
) -> Result<LoadedMesh> {
    if triangles.is_empty() {
        return Err(no_faces(&name, none));
    }
    let mesh = TriMesh::new(positions, triangles).map_err(|e| e.with_source(&name))?;
    Ok(LoadedMesh {
        mesh,
        polygons_split,
        source: name,
        builtin: None,
    })
}
