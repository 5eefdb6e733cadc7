//! The library's error type.
//!
//! Every variant names what went wrong and where: the file, the line (1-based) or byte offset,
//! the face or vertex (0-based indices), so that a user can find the offending element.

use std::fmt;
use std::path::PathBuf;

/// Where in an input an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// No finer location than the file.
    None,
    /// A 1-based line number in a text file.
    Line(usize),
    /// A byte offset in a binary file.
    Byte(u64),
    /// A 0-based face (polygon or triangle) index.
    Face(usize),
    /// A 0-based vertex index.
    Vertex(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::None => Ok(()),
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::Face(i) => write!(f, "face {i}"),
            Location::Vertex(i) => write!(f, "vertex {i}"),
        }
    }
}

fn at(path: &std::path::Path, loc: &Location) -> String {
    match loc {
        Location::None => format!("{}", path.display()),
        l => format!("{}: {l}", path.display()),
    }
}

/// Everything that can go wrong in hodge.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The operating system refused to open, read or write a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file's extension names no format hodge reads or writes.
    #[error("{}: unknown mesh format {extension:?} (expected .obj, .off, .ply or .stl, or a built-in surface such as `torus`)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extension that was not recognised (empty when there is none).
        extension: String,
    },
    /// The file's contents do not follow its format.
    #[error("{}: {message}", at(path, location))]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in the file.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// A built-in surface specification could not be understood.
    #[error("built-in surface {spec:?}: {message}")]
    BadBuiltin {
        /// The specification as given.
        spec: String,
        /// What is wrong with it.
        message: String,
    },
    /// The mesh is structurally unusable (no faces, indices out of range, non-finite positions).
    #[error("{}", invalid_mesh_text(source_name, location, message))]
    InvalidMesh {
        /// Where the mesh came from (a file name or a built-in name), if known.
        source_name: Option<String>,
        /// The offending element.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// Triangles of zero area make cotangents infinite; the operation refuses to produce inf/NaN.
    #[error("{} degenerate (zero-area) triangle(s), first: {}; pass a degenerate-face policy (drop or clamp) to proceed", faces.len(), list_first(faces))]
    DegenerateFaces {
        /// Indices of the degenerate faces.
        faces: Vec<usize>,
    },
    /// An operation needs a property of the mesh that it does not have (closed, manifold, ...).
    #[error("{operation} needs {requirement}: {details}")]
    Unsupported {
        /// The operation that was asked for.
        operation: String,
        /// What the operation needs.
        requirement: String,
        /// What the mesh has instead.
        details: String,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("matrix is not positive definite: {details}")]
    NotPositiveDefinite {
        /// Which pivot or column failed, as far as the factorisation tells.
        details: String,
    },
    /// An argument is out of its domain.
    #[error("invalid argument {name}: {message}")]
    InvalidArgument {
        /// The argument.
        name: String,
        /// What is wrong with it.
        message: String,
    },
    /// A numerical routine failed (no convergence, a non-finite value).
    #[error("numerical failure in {operation}: {message}")]
    Numerical {
        /// The routine.
        operation: String,
        /// What happened.
        message: String,
    },
}

fn invalid_mesh_text(source: &Option<String>, loc: &Location, msg: &str) -> String {
    match (source, loc) {
        (Some(s), Location::None) => format!("{s}: {msg}"),
        (Some(s), l) => format!("{s}: {l}: {msg}"),
        (None, Location::None) => msg.to_string(),
        (None, l) => format!("{l}: {msg}"),
    }
}

fn list_first(faces: &[usize]) -> String {
    let shown: Vec<String> = faces.iter().take(8).map(|f| f.to_string()).collect();
    let mut s = shown.join(", ");
    if faces.len() > 8 {
        s.push_str(", ...");
    }
    s
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A parse error in `path` at `location`.
    pub fn parse(path: impl Into<PathBuf>, location: Location, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            location,
            message: message.into(),
        }
    }

    /// An invalid-mesh error at `location`, with no source name yet (see [`Error::with_source`]).
    pub fn invalid(location: Location, message: impl Into<String>) -> Self {
        Error::InvalidMesh {
            source_name: None,
            location,
            message: message.into(),
        }
    }

    /// Attach a source name (file or built-in) to an [`Error::InvalidMesh`] that lacks one.
    pub fn with_source(self, name: &str) -> Self {
        match self {
            Error::InvalidMesh {
                source_name: None,
                location,
                message,
            } => Error::InvalidMesh {
                source_name: Some(name.to_string()),
                location,
                message,
            },
            e => e,
        }
    }

    /// Memory for `what` (`bytes` of it) could not be had while reading `path`: an
    /// [`Error::Io`] of kind [`std::io::ErrorKind::OutOfMemory`], e.g.
    /// `big.obj: cannot allocate 3221225472 bytes for the vertices (out of memory)`.
    pub fn out_of_memory(path: impl Into<PathBuf>, what: &str, bytes: u64) -> Self {
        Error::Io {
            path: path.into(),
            source: std::io::Error::new(
                std::io::ErrorKind::OutOfMemory,
                format!("cannot allocate {bytes} bytes for {what} (out of memory)"),
            ),
        }
    }

    /// The message without the file's name: `line 9: file ends ...` for a parse or
    /// invalid-mesh error, the whole text for the others. For an error quoted inside another
    /// about the same file.
    pub fn located_message(&self) -> String {
        match self {
            Error::Parse {
                location, message, ..
            }
            | Error::InvalidMesh {
                location, message, ..
            } => match location {
                Location::None => message.clone(),
                l => format!("{l}: {message}"),
            },
            e => e.to_string(),
        }
    }

    /// An invalid-argument error.
    pub fn arg(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name: name.into(),
            message: message.into(),
        }
    }
}

/// `Result` with hodge's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
