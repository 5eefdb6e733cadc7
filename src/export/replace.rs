//! Replacing an export folder whole.
//!
//! A new export is written into a staging folder beside the destination,
//! `PARENT/.hodge-export.NAME.PID-N`, with the files of the old export that it keeps
//! (hard-linked), every file synced, then the folder synced. On Linux
//! `renameat2(RENAME_EXCHANGE)` then swaps the two folders in one step and the old one (now
//! under the staging name) is removed; elsewhere, or where the file system cannot exchange,
//! the old folder is renamed aside to `PARENT/.hodge-export-old.NAME.PID-N`, the new one into
//! place, and the old one removed. A `kill -9` at any moment leaves `NAME` holding the old
//! export or the new one, whole, with its own manifest (on the fallback, between its two
//! renames `NAME` is briefly absent; the next export puts the old one back).
//!
//! Each export starts by removing what a killed one left: staging and set-aside folders of
//! this destination (recognised by their prefix; on Linux only those whose owner has died,
//! which holds an `flock` on its staging folder for its lifetime) and, inside the folder, the
//! hidden temporary files `.FILE.XXXXXX.tmp` that hodge versions before this one left when
//! killed (only for file names an export writes). The staging folder is listed for
//! [`crate::io::atomic::remove_temporaries`], so an interrupted process removes it too.

use crate::error::{Error, Result};
use crate::io::atomic::{TemporaryPath, create_temporary, while_listed_paths_hold};
use std::path::{Path, PathBuf};

/// Prefix of a staging folder (followed by the destination's name and a dot).
pub(crate) const STAGING_PREFIX: &str = ".hodge-export.";
/// Prefix of an old export set aside during the fallback swap.
pub(crate) const ASIDE_PREFIX: &str = ".hodge-export-old.";

/// The destination folder of an export.
pub(crate) struct Target {
    /// As given (for messages).
    shown: PathBuf,
    /// Absolute: the canonical parent joined with the name.
    abs: PathBuf,
    parent: PathBuf,
    name: String,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

fn refuse(path: &Path, message: &str) -> Error {
    Error::io(path, std::io::Error::other(message.to_string()))
}

impl Target {
    /// Check `dir` before any work: it is a folder or does not exist, and it neither is nor
    /// contains the current folder (which the swap would remove from under the shell).
    pub(crate) fn new(dir: &Path) -> Result<Target> {
        let abs = match std::fs::symlink_metadata(dir) {
            Ok(m) if m.is_dir() => dir.canonicalize().map_err(io(dir))?,
            Ok(m) if m.file_type().is_symlink() && dir.is_dir() => {
                return Err(refuse(
                    dir,
                    "is a symbolic link to a folder; export into the folder itself",
                ));
            }
            Ok(_) => return Err(refuse(dir, "exists and is not a folder")),
            Err(_) => {
                let name = dir
                    .file_name()
                    .ok_or_else(|| refuse(dir, "names no folder"))?;
                let mut parent = crate::io::atomic::parent_or_dot(dir).to_path_buf();
                // The nearest existing ancestor, canonical, with the missing rest appended.
                let mut rest = Vec::new();
                while !parent.exists() {
                    match (parent.file_name(), parent.parent()) {
                        (Some(n), Some(p)) => {
                            rest.push(n.to_os_string());
                            parent = if p.as_os_str().is_empty() {
                                PathBuf::from(".")
                            } else {
                                p.to_path_buf()
                            };
                        }
                        _ => return Err(refuse(dir, "names no folder")),
                    }
                }
                let mut abs = parent.canonicalize().map_err(io(dir))?;
                abs.extend(rest.iter().rev());
                abs.join(name)
            }
        };
        let (Some(parent), Some(name)) = (abs.parent(), abs.file_name()) else {
            return Err(refuse(dir, "is the root folder"));
        };
        let cwd = std::env::current_dir().and_then(|c| c.canonicalize());
        if cwd.is_ok_and(|c| c.starts_with(&abs)) {
            return Err(refuse(
                dir,
                "is (or contains) the current folder, which an export replaces whole; export into a folder of its own",
            ));
        }
        Ok(Target {
            shown: dir.to_path_buf(),
            parent: parent.to_path_buf(),
            name: name.to_string_lossy().into_owned(),
            abs,
        })
    }

    /// The destination's existing entries that a new export carries over (every entry but the
    /// manifest, the `replaced` files and the temporary files of killed runs).
    ///
    /// # Errors
    /// [`Error::Io`] for a sub-folder (an export folder holds files only) or an unreadable
    /// folder.
    pub(crate) fn kept_entries(
        &self,
        replaced: &dyn Fn(&str) -> bool,
        is_stale: &dyn Fn(&str) -> bool,
    ) -> Result<Vec<std::ffi::OsString>> {
        let mut out = Vec::new();
        let Ok(entries) = std::fs::read_dir(&self.abs) else {
            return Ok(out);
        };
        for e in entries {
            let e = e.map_err(io(&self.shown))?;
            let name = e.file_name();
            let s = name.to_string_lossy();
            if s == super::MANIFEST || replaced(&s) || is_stale(&s) {
                continue;
            }
            if e.file_type().map_err(io(&e.path()))?.is_dir() {
                return Err(refuse(
                    &e.path(),
                    "is a folder inside the export folder, which an export replaces whole; export into a folder of its own",
                ));
            }
            out.push(name);
        }
        Ok(out)
    }

    fn sibling_prefixes(&self) -> [String; 2] {
        [
            format!("{STAGING_PREFIX}{}.", self.name),
            format!("{ASIDE_PREFIX}{}.", self.name),
        ]
    }

    /// Remove what killed exports into this folder left: dead staging folders, a set-aside
    /// old export (put back when the folder itself is missing), and, inside the folder,
    /// temporary files for which `is_stale` holds.
    pub(crate) fn clean_stale(&self, is_stale: &dyn Fn(&str) -> bool) {
        let [staging, aside] = self.sibling_prefixes();
        if let Ok(entries) = std::fs::read_dir(&self.parent) {
            for e in entries.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                let is_aside = n.starts_with(&aside);
                if !(n.starts_with(&staging) || is_aside)
                    || !e.file_type().is_ok_and(|t| t.is_dir())
                {
                    continue;
                }
                let path = e.path();
                let Some(_lock) = try_lock(&path) else {
                    continue; // its export is still running
                };
                if is_aside && !self.abs.exists() && std::fs::rename(&path, &self.abs).is_ok() {
                    continue;
                }
                let _ = std::fs::remove_dir_all(&path);
            }
        }
        if let Ok(entries) = std::fs::read_dir(&self.abs) {
            for e in entries.flatten() {
                if is_stale(&e.file_name().to_string_lossy())
                    && e.file_type().is_ok_and(|t| t.is_file())
                {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }

    /// Create the staging folder (and the destination's missing parents, removed again if
    /// the export fails), locked and listed as temporary.
    pub(crate) fn stage(&self) -> Result<Staging> {
        let mut created = Vec::new();
        let mut p = self.parent.clone();
        while !p.exists() {
            created.push(p.clone());
            if !p.pop() {
                break;
            }
        }
        std::fs::create_dir_all(&self.parent).map_err(io(&self.shown))?;
        let pid = std::process::id();
        let mut n = 0u32;
        let (path, listed) = loop {
            let path = self
                .parent
                .join(format!("{STAGING_PREFIX}{}.{pid}-{n}", self.name));
            match create_temporary(|| {
                std::fs::create_dir(&path).map(|()| (path.clone(), path.clone()))
            }) {
                Ok(x) => break x,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => n += 1,
                Err(e) => {
                    remove_created(&created);
                    return Err(Error::io(&path, e));
                }
            }
        };
        let lock = try_lock(&path);
        // The new folder gets the old one's permissions (a new one keeps 0777 less the umask).
        if let Ok(m) = std::fs::metadata(&self.abs) {
            let _ = std::fs::set_permissions(&path, m.permissions());
        }
        Ok(Staging {
            path,
            _listed: listed,
            _lock: lock,
            created,
            committed: false,
            syncing: Vec::new(),
        })
    }

    /// The existing folder's entry `name`.
    pub(crate) fn existing(&self, name: &std::ffi::OsStr) -> PathBuf {
        self.abs.join(name)
    }
}

fn remove_created(created: &[PathBuf]) {
    for p in created {
        let _ = std::fs::remove_dir(p);
    }
}

/// The staging folder of one export; dropped uncommitted it is removed with everything in it.
pub(crate) struct Staging {
    path: PathBuf,
    _listed: TemporaryPath,
    _lock: Option<std::fs::File>,
    created: Vec<PathBuf>,
    committed: bool,
    /// The files written and being synced, each on its own thread ([`Staging::sync_later`]),
    /// with the path their errors name.
    syncing: Vec<(PathBuf, std::thread::JoinHandle<std::io::Result<()>>)>,
}

impl Staging {
    /// The staging folder.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Put an existing file of the old export into the new one: a hard link (a copy where the
    /// file system has none).
    pub(crate) fn keep(&self, from: &Path, name: &std::ffi::OsStr) -> Result<()> {
        let to = self.path.join(name);
        let meta = std::fs::symlink_metadata(from).map_err(io(from))?;
        if meta.file_type().is_symlink() {
            #[cfg(unix)]
            {
                let target = std::fs::read_link(from).map_err(io(from))?;
                return std::os::unix::fs::symlink(target, &to).map_err(io(from));
            }
        }
        if std::fs::hard_link(from, &to).is_err() {
            std::fs::copy(from, &to).map_err(io(from))?;
            std::fs::File::open(&to)
                .and_then(|f| f.sync_all())
                .map_err(io(from))?;
        }
        Ok(())
    }

    /// Sync `file` (written in full, flushed) to disk before [`Staging::commit`] swaps the
    /// folder in, on a thread of its own, so that the disk's wait overlaps the work that
    /// follows (the next quantity's computation and write): the export's largest file waited
    /// 88 ms in its `fsync` at 1.5M triangles. The thread only waits on the disk; where one
    /// cannot be started, the file is synced here. Errors name `shown`, and are returned by
    /// `commit`.
    pub(crate) fn sync_later(&mut self, file: std::fs::File, shown: &Path) -> Result<()> {
        let file = std::sync::Arc::new(file);
        let f = std::sync::Arc::clone(&file);
        match std::thread::Builder::new()
            .name("hodge-sync".into())
            .spawn(move || f.sync_all())
        {
            Ok(handle) => {
                self.syncing.push((shown.to_path_buf(), handle));
                Ok(())
            }
            Err(_) => file.sync_all().map_err(io(shown)),
        }
    }

    /// Wait for the files of [`Staging::sync_later`]: the first error, naming its file.
    fn wait_for_syncs(&mut self) -> Result<()> {
        let mut first = Ok(());
        for (shown, handle) in self.syncing.drain(..) {
            let r = match handle.join() {
                Ok(r) => r.map_err(io(&shown)),
                Err(_) => Err(Error::io(
                    &shown,
                    std::io::Error::other("the thread syncing it panicked"),
                )),
            };
            if first.is_ok() {
                first = r;
            }
        }
        first
    }

    /// Wait for every file to be on disk, sync the staging folder and swap it in for the
    /// destination; then remove the old export.
    pub(crate) fn commit(mut self, target: &Target) -> Result<()> {
        self.wait_for_syncs()?;
        sync_dir(&self.path).map_err(io(&target.shown))?;
        let exists = target.abs.exists();
        let swapped = while_listed_paths_hold(|| {
            if exists {
                exchange(&self.path, &target.abs)
            } else {
                std::fs::rename(&self.path, &target.abs).map(|()| true)
            }
        })
        .map_err(io(&target.shown))?;
        if !swapped {
            // No exchange here: set the old folder aside (listed, so that an interruption
            // removes it), rename the new one in, remove the old.
            let aside = target.parent.join(format!(
                "{ASIDE_PREFIX}{}.{}",
                target.name,
                std::process::id()
            ));
            let (_, listed) = create_temporary(|| {
                std::fs::rename(&target.abs, &aside)?;
                if let Err(e) = std::fs::rename(&self.path, &target.abs) {
                    let _ = std::fs::rename(&aside, &target.abs);
                    return Err(e);
                }
                Ok(((), aside.clone()))
            })
            .map_err(io(&target.shown))?;
            let _ = std::fs::remove_dir_all(&aside);
            drop(listed);
        }
        let _ = sync_dir(&target.parent);
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        // No thread is left syncing a file of a folder being removed.
        let _ = self.wait_for_syncs();
        // After an exchange this is the old export; before a commit, the unfinished new one.
        let _ = std::fs::remove_dir_all(&self.path);
        if !self.committed {
            remove_created(&self.created);
        }
    }
}

fn sync_dir(path: &Path) -> std::io::Result<()> {
    std::fs::File::open(path)?.sync_all()
}

/// Swap two folders atomically; `Ok(false)` where the system or file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes())
            .map_err(|_| std::io::Error::other("path holds a NUL byte"))
    };
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: both paths are NUL-terminated C strings that outlive the call.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL) | Some(libc::ENOSYS) | Some(libc::EOPNOTSUPP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// An exclusive `flock` on the folder `path`, or `None` when another process holds one.
#[cfg(target_os = "linux")]
fn try_lock(path: &Path) -> Option<std::fs::File> {
    use std::os::fd::AsRawFd;
    let f = std::fs::File::open(path).ok()?;
    // SAFETY: a valid open descriptor; the lock is released when the file is closed.
    let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    (r == 0).then_some(f)
}

/// Without `flock`, every staging folder found counts as left by a killed export.
#[cfg(not(target_os = "linux"))]
fn try_lock(path: &Path) -> Option<std::fs::File> {
    std::fs::File::open(path).ok()
}

/// Check, before any work, that `dir` can be replaced whole by [`replace_folder`]: it is a
/// folder or does not exist (its parent may be missing too), it is not a symbolic link to a
/// folder, and it neither is nor contains the current folder.
///
/// # Errors
/// [`Error::Io`] naming `dir` for each of those.
pub fn check_replaceable(dir: &Path) -> Result<()> {
    Target::new(dir).map(|_| ())
}

/// Replace the folder `dir` whole, as an export does (see the module documentation): `write`
/// fills a fresh staging folder beside `dir` (it is given its path), the files of the old
/// `dir` whose names `replaced` does not match are carried over (hard-linked; the old
/// `manifest.json` is never carried), everything is synced, and the staging folder is swapped
/// in for `dir` in one step. At every moment, `kill -9` included, `dir` holds the old folder
/// or the new one, whole. Staging folders that killed runs left beside `dir` are removed
/// first. Checks on existing files (`--force`) are the caller's, before any work.
///
/// # Errors
/// Those of [`check_replaceable`]; [`Error::Io`] for a sub-folder inside `dir` or a file that
/// cannot be written; any error of `write`. On error `dir` is as it was (a `dir` that did not
/// exist is not created).
pub fn replace_folder(
    dir: &Path,
    replaced: &dyn Fn(&str) -> bool,
    write: &mut dyn FnMut(&Path) -> Result<()>,
) -> Result<()> {
    let target = Target::new(dir)?;
    target.clean_stale(&|_| false);
    let carried = target.kept_entries(replaced, &|_| false)?;
    let staging = target.stage()?;
    for name in &carried {
        crate::io::atomic::while_listed_paths_hold(|| staging.keep(&target.existing(name), name))?;
    }
    write(staging.path())?;
    staging.commit(&target)
}
