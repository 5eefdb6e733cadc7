//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run the `hodge` binary with `args` and wait for it.
pub fn hodge(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args(args)
        .output()
        .expect("run hodge")
}

/// The temporary files (`*.tmp`, as the atomic writers name them) left in `dir`.
pub fn temporary_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// The folder of real test meshes: `$HODGE_MESHES`, else `../shared/meshes` beside the crate.
///
/// Returns `None` (and prints that the test skipped) when the folder is absent, so that the
/// suite passes on a machine without it.
pub fn shared_meshes(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("HODGE_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "SKIPPED {test}: no shared meshes at {} (set HODGE_MESHES)",
            dir.display()
        );
        None
    }
}

/// `f` run on a fresh rayon pool of `t` threads (results must not depend on `t`).
pub fn on_threads<T: Send>(t: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .unwrap()
        .install(f)
}
