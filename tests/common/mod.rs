//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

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
