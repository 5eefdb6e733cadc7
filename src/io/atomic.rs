//! Atomic file output: write to a temporary file in the destination folder, then rename.
//!
//! A reader never sees a half-written file, and an error part-way leaves the old file (if any)
//! untouched and no temporary file behind.

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Write `path` atomically: `write` fills a buffered writer on a temporary file in the same
/// folder, which is flushed, synced and renamed over `path` only if `write` succeeds.
///
/// # Errors
/// [`Error::Io`] naming `path` when the folder cannot be written, or whatever `write` returns.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
{
    let tmp = write_temporary(path, write)?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// The first half of an atomic write: a temporary file `.NAME.XXXXXX.tmp` beside `path`,
/// filled by `write` through a buffered writer, flushed and synced, not yet renamed. Dropping
/// it deletes it; [`tempfile::NamedTempFile::persist`] puts it in place ([`write_atomic`], and
/// the export module's all-or-nothing sets of files).
///
/// # Errors
/// [`Error::Io`] naming `path` when the folder cannot be written, or whatever `write` returns.
pub(crate) fn write_temporary<F>(path: &Path, write: F) -> Result<tempfile::NamedTempFile>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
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
    let mut tmp = builder.tempfile_in(dir).map_err(|e| Error::io(path, e))?;
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(path, e))?;
    }
    tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
    Ok(tmp)
}

/// Map an `std::io::Error` from writing `path` into hodge's error.
pub fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}
