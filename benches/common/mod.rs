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

/// The system of one backward-Euler step of mean curvature flow, as the peers' script builds
/// it: $A = M + \tau L$ (mixed mass, $\tau = 10^{-3}\times$ area) and $B = MX$, three columns.
pub struct McfSystem {
    pub topo: hodge::topology::Topology,
    /// Cotan weights per edge.
    pub w: Vec<f64>,
    /// Mixed mass per vertex.
    pub m: Vec<f64>,
    pub tau: f64,
    pub pattern: hodge::operators::LaplacianPattern,
    pub a: hodge::operators::SparseMatrix,
    pub rhs: faer::Mat<f64>,
}

/// [`McfSystem`] of `mesh` (which must have no degenerate face).
pub fn mcf_system(mesh: &hodge::mesh::TriMesh) -> McfSystem {
    use hodge::geometry::{DegeneratePolicy, Measures};
    use hodge::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
    let topo = hodge::topology::Topology::new(mesh);
    let meas = Measures::new(mesh, DegeneratePolicy::Error).expect("no degenerate faces");
    let w = cotan_weights(&topo, &meas);
    let m = mass_diagonal(mesh, &meas, MassKind::Mixed);
    let tau = 1e-3 * meas.total_area();
    let pattern = LaplacianPattern::new(&topo);
    let a = pattern.assemble_shifted(&m, tau, &w);
    let rhs = faer::Mat::from_fn(mesh.n_vertices(), 3, |i, j| m[i] * mesh.positions[i][j]);
    McfSystem {
        topo,
        w,
        m,
        tau,
        pattern,
        a,
        rhs,
    }
}
