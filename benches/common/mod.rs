//! Shared setup for the benchmarks: where the real meshes are.
#![allow(dead_code)]

use std::path::PathBuf;

/// The folder of real meshes: `$HODGE_MESHES`, else `../shared/meshes` beside the crate.
pub fn shared_meshes_dir() -> PathBuf {
    std::env::var_os("HODGE_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"))
}

/// The path of `spot.obj` in [`shared_meshes_dir`], or `None` after saying that `bench` skips.
pub fn spot_path(bench: &str) -> Option<PathBuf> {
    let path = shared_meshes_dir().join("spot.obj");
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("SKIPPED {bench}: no {} (set HODGE_MESHES)", path.display());
        None
    }
}

/// `spot.obj` loaded, or `None` after saying that `bench` skips.
pub fn spot(bench: &str) -> Option<hodge::mesh::TriMesh> {
    let path = spot_path(bench)?;
    Some(hodge::io::read_mesh(&path).expect("spot.obj loads").mesh)
}
pub mod counting_alloc;
