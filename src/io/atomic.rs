//! Atomic file output: write to a temporary file in the destination folder, then rename; the
//! rule every writing command applies to its output paths before it starts; and the
//! process-wide list of temporary paths that an interrupted process removes on its way out.
//!
//! A reader never sees a half-written file, and an error part-way leaves the old file (if any)
//! untouched and no temporary file behind.
//!
//! # Temporary paths and interruption
//! Every temporary file made here (and the staging folders of [`crate::export`]) is created and
//! listed under one process-wide lock, and removed from the list once renamed or deleted.
//! [`remove_temporaries`] deletes whatever is listed and keeps the lock, so that nothing new is
//! created or renamed afterwards: a signal handler calls it and then ends the process, and no
//! temporary file or half-renamed set is left behind.

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// What an existing output is refused with, after the path: the same line for every command.
pub const EXISTS: &str = "already exists; pass --force to replace";

struct Registry {
    next: u64,
    entries: Vec<(u64, PathBuf)>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    next: 0,
    entries: Vec::new(),
});

fn registry() -> MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// A temporary file or folder on the process-wide list that [`remove_temporaries`] deletes;
/// dropping it takes the path off the list (it does not delete the path).
#[derive(Debug)]
pub struct TemporaryPath {
    id: u64,
    path: PathBuf,
}

impl TemporaryPath {
    /// The listed path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TemporaryPath {
    fn drop(&mut self) {
        registry().entries.retain(|e| e.0 != self.id);
    }
}

/// Run `create` under the list's lock and list the path it returns, so that an interruption
/// cannot fall between the creation of a temporary file or folder and its listing.
///
/// # Errors
/// Whatever `create` returns.
pub fn create_temporary<T>(
    create: impl FnOnce() -> std::io::Result<(T, PathBuf)>,
) -> std::io::Result<(T, TemporaryPath)> {
    let mut reg = registry();
    let (value, path) = create()?;
    let id = reg.next;
    reg.next += 1;
    reg.entries.push((id, path.clone()));
    Ok((value, TemporaryPath { id, path }))
}

/// Run `f` (a rename that puts temporary paths in place) under the list's lock, so that
/// [`remove_temporaries`] sees the paths either all before or all after it.
pub fn while_listed_paths_hold<T>(f: impl FnOnce() -> T) -> T {
    let _reg = registry();
    f()
}

/// Delete every listed temporary file and folder (a signal handler's last act before the
/// process ends). The list stays locked afterwards: any thread that then tries to create,
/// rename or unlist a temporary path waits for ever, so call this only on the way out.
pub fn remove_temporaries() {
    let reg = registry();
    for (_, p) in &reg.entries {
        match std::fs::symlink_metadata(p) {
            Ok(m) if m.is_dir() => {
                let _ = std::fs::remove_dir_all(p);
            }
            Ok(_) => {
                let _ = std::fs::remove_file(p);
            }
            Err(_) => {}
        }
    }
    std::mem::forget(reg);
}

/// Write `path` atomically: `write` fills a buffered writer on a temporary file in the same
/// folder, which is flushed, synced and renamed over `path` only if `write` succeeds.
///
/// # Errors
/// [`Error::Io`] naming `path` when the folder cannot be written, or whatever `write` returns.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
{
    write_temporary(path, write)?.persist(path, true)
}

/// A synced temporary file beside its destination, listed for [`remove_temporaries`];
/// dropping it deletes it.
pub(crate) struct Temporary {
    file: tempfile::NamedTempFile,
    listed: TemporaryPath,
}

impl Temporary {
    /// Rename it to `path`; with `replace` false an existing `path` is an error and is kept.
    pub(crate) fn persist(self, path: &Path, replace: bool) -> Result<()> {
        let Temporary { file, listed } = self;
        let r = while_listed_paths_hold(|| {
            if replace {
                file.persist(path).map(|_| ())
            } else {
                file.persist_noclobber(path).map(|_| ())
            }
        });
        drop(listed);
        r.map_err(|e| Error::io(path, e.error))
    }
}

/// The first half of an atomic write: a temporary file `.NAME.XXXXXX.tmp` beside `path`,
/// filled by `write` through a buffered writer, flushed and synced, not yet renamed. Dropping
/// it deletes it; [`Temporary::persist`] puts it in place.
///
/// # Errors
/// [`Error::Io`] naming `path` when the folder cannot be written, or whatever `write` returns.
pub(crate) fn write_temporary<F>(path: &Path, write: F) -> Result<Temporary>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
{
    let dir = parent_or_dot(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // tempfile creates 0600 files; an output file should get the usual permissions, 0666 less
    // the umask (0644 with the common umask 022), as if created directly.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let (file, listed) = create_temporary(|| {
        let f = builder.tempfile_in(dir)?;
        let p = f.path().to_path_buf();
        Ok((f, p))
    })
    .map_err(|e| Error::io(path, e))?;
    let mut tmp = Temporary { file, listed };
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.file.as_file_mut());
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(path, e))?;
    }
    tmp.file
        .as_file()
        .sync_all()
        .map_err(|e| Error::io(path, e))?;
    Ok(tmp)
}

/// The folder `path` is in (`.` for a bare file name).
pub(crate) fn parent_or_dot(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Map an `std::io::Error` from writing `path` into hodge's error.
pub fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

/// Whether `a` and `b` name the same existing file (the same device and inode on Unix, the
/// same canonical path elsewhere); `false` when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

fn refuse(path: &Path, kind: std::io::ErrorKind, message: String) -> Error {
    Error::io(path, std::io::Error::new(kind, message))
}

/// The rule for an output file, checked before any work: its folder exists, it is not one of
/// the `inputs` (never, even with `force`), it is not a folder, and it does not exist unless
/// `force`. An output that does not exist yet passes.
///
/// # Errors
/// [`Error::Io`] naming `path`: the folder is missing, it is an input, a folder, or it exists
/// (the line ends with [`EXISTS`]).
pub fn check_output(path: &Path, force: bool, inputs: &[&Path]) -> Result<()> {
    let dir = parent_or_dot(path);
    if !dir.is_dir() {
        return Err(refuse(
            path,
            std::io::ErrorKind::NotFound,
            format!("the folder {} does not exist", dir.display()),
        ));
    }
    if let Some(input) = inputs.iter().find(|i| same_file(path, i)) {
        return Err(refuse(
            path,
            std::io::ErrorKind::AlreadyExists,
            format!(
                "is the input {}; hodge never writes over its input, even with --force",
                input.display()
            ),
        ));
    }
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => Err(refuse(
            path,
            std::io::ErrorKind::AlreadyExists,
            "is a folder".into(),
        )),
        Ok(_) if !force => Err(refuse(
            path,
            std::io::ErrorKind::AlreadyExists,
            EXISTS.into(),
        )),
        _ => Ok(()),
    }
}

/// [`check_output`] for each of `paths`, which must also differ from one another.
///
/// # Errors
/// As [`check_output`], and [`Error::InvalidArgument`] when two outputs are the same path.
pub fn check_outputs(paths: &[&Path], force: bool, inputs: &[&Path]) -> Result<()> {
    for (i, p) in paths.iter().enumerate() {
        check_output(p, force, inputs)?;
        let canon = |p: &Path| -> PathBuf {
            std::fs::canonicalize(parent_or_dot(p))
                .unwrap_or_else(|_| parent_or_dot(p).to_path_buf())
                .join(p.file_name().unwrap_or_default())
        };
        if let Some(q) = paths[..i].iter().find(|q| canon(q) == canon(p)) {
            return Err(Error::arg(
                "output",
                format!(
                    "{} and {} are the same file: give each output its own name",
                    q.display(),
                    p.display()
                ),
            ));
        }
    }
    Ok(())
}
