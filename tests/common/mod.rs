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

/// A planar n×n grid of the unit square with its interior vertices moved by up to 0.3 of a
/// cell in a fixed pseudo-random pattern, and every quad split along the same diagonal: many
/// strongly obtuse triangles, so that cotan weights are negative and intrinsic Delaunay flips
/// (the tests that use it check both).
pub fn jittered_grid(n: usize) -> hodge::mesh::TriMesh {
    let h = 1.0 / n as f64;
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (dx, dy) = (next(), next());
            let inner = i > 0 && i < n && j > 0 && j < n;
            let s = if inner { 0.6 * h } else { 0.0 };
            positions.push(glam::DVec3::new(
                i as f64 * h + s * dx,
                j as f64 * h + s * dy,
                0.0,
            ));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    hodge::mesh::TriMesh {
        positions,
        triangles,
    }
}

/// The mesh of a file or built-in surface, with its zero-area faces dropped if it has any.
pub fn load_mesh(spec: &str) -> hodge::mesh::TriMesh {
    use hodge::{Surface, geometry::DegeneratePolicy};
    Surface::load(spec, DegeneratePolicy::Error)
        .or_else(|_| Surface::load(spec, DegeneratePolicy::Drop))
        .unwrap()
        .mesh()
        .clone()
}
