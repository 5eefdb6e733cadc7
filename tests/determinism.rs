//! Results must not depend on the number of threads: topology, L and the whole curvature job
//! are compared bit for bit on 1, 2 and 3 threads, on meshes large enough (> 4096 vertices)
//! that the parallel code paths (blocked scatter, per-thread pattern blocks, parallel edge
//! grouping) really split the work.

use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, MassKind};
use hodge::topology::Topology;

fn on_threads<T: Send>(t: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .unwrap()
        .install(f)
}

type Snapshot = (
    Vec<[u32; 2]>,
    Vec<[u32; 3]>,
    Vec<u32>,
    Vec<usize>,
    Vec<usize>,
    Vec<u64>,
    Vec<u64>,
    Vec<u64>,
);

fn snapshot(mesh: &TriMesh) -> Snapshot {
    let topo = Topology::new(mesh);
    let m = Measures::new(mesh, DegeneratePolicy::Error).unwrap();
    let l = operators::laplacian(&topo, &m);
    let c = Curvature::compute(mesh, &topo, &m, MassKind::Mixed).unwrap();
    let (sym, val) = l.parts();
    (
        topo.edges.clone(),
        topo.face_edges.clone(),
        topo.vertex_fans().to_vec(),
        sym.col_ptr().to_vec(),
        sym.row_idx().to_vec(),
        val.iter().map(|v| v.to_bits()).collect(),
        c.mean_curvature.iter().map(|v| v.to_bits()).collect(),
        c.gaussian_curvature.iter().map(|v| v.to_bits()).collect(),
    )
}

#[test]
fn topology_laplacian_and_curvature_are_thread_count_independent() {
    for spec in ["torus:96x64", "icosphere:5", "cylinder:80x60"] {
        let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
        assert!(
            mesh.n_vertices() > 4096,
            "{spec} too small to split the work"
        );
        let one = on_threads(1, || snapshot(&mesh));
        for t in [2, 3] {
            assert!(
                on_threads(t, || snapshot(&mesh)) == one,
                "{spec} differs on {t} threads"
            );
        }
    }
}

/// The curvature job applies L without storing it; its Lx must be bit for bit the product with
/// the assembled matrix.
#[test]
fn job_area_gradient_is_the_assembled_laplacian_times_positions() {
    for spec in ["torus:96x64", "cylinder:80x60", "icosphere:3"] {
        let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
        let topo = Topology::new(&mesh);
        let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
        let c = Curvature::compute(&mesh, &topo, &m, MassKind::Mixed).unwrap();
        let lx = operators::symmetric_mul_points(&operators::laplacian(&topo, &m), &mesh.positions);
        let bits = |v: &[glam::DVec3]| -> Vec<[u64; 3]> {
            v.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&c.area_gradient), bits(&lx), "{spec}");
    }
}

/// Totals (areas, volume, total mean curvature) are summed in a fixed order.
#[test]
fn totals_are_thread_count_independent() {
    let mesh = Builtin::parse("torus:200x100").unwrap().unwrap().mesh();
    let totals = || {
        let topo = Topology::new(&mesh);
        let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
        let c = Curvature::compute(&mesh, &topo, &m, MassKind::Mixed).unwrap();
        [
            hodge::geometry::total_area(&mesh),
            hodge::geometry::enclosed_volume(&mesh),
            m.total_area(),
            c.total_area,
            c.total_mean_curvature,
        ]
        .map(f64::to_bits)
    };
    let one = on_threads(1, totals);
    for t in [2, 3, 4] {
        for _ in 0..3 {
            assert_eq!(on_threads(t, totals), one, "{t} threads");
        }
    }
}
