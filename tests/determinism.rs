//! Results must not depend on the number of threads: topology, L and the whole curvature job
//! are compared bit for bit on 1, 2 and 3 threads, on meshes large enough (> 4096 vertices)
//! that the parallel code paths (blocked scatter, per-thread pattern blocks, parallel edge
//! grouping) really split the work.

mod common;
use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, MassKind};
use hodge::topology::Topology;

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
        topo.face_edges().to_vec(),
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
        let one = common::on_threads(1, || snapshot(&mesh));
        for t in [2, 3] {
            assert!(
                common::on_threads(t, || snapshot(&mesh)) == one,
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
    let one = common::on_threads(1, totals);
    for t in [2, 3, 4] {
        for _ in 0..3 {
            assert_eq!(common::on_threads(t, totals), one, "{t} threads");
        }
    }
}

/// Every part of the topology (edges, incidences, fans, components, problems, boundary loops)
/// is the same on any number of threads, also on soups with every kind of problem: the
/// construction splits the vertices into one block per thread.
#[test]
fn whole_topology_is_thread_count_independent() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
    let nv = 9000u32;
    let positions = (0..nv)
        .map(|i| glam::DVec3::new(i as f64, (i % 7) as f64, (i % 13) as f64))
        .collect();
    // Local random faces (so that edges repeat: non-manifold, inconsistent, duplicate faces),
    // with some repeated indices.
    let mut tris: Vec<[u32; 3]> = (0..30000)
        .map(|_| {
            let a = rng.random_range(0..nv - 8);
            [a, a + rng.random_range(0..8), a + rng.random_range(1..8)]
        })
        .collect();
    tris.extend_from_within(..100);
    let soup = TriMesh::new(positions, tris).unwrap();
    let clean: Vec<[u32; 3]> = soup
        .triangles
        .iter()
        .copied()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    let soup_clean = TriMesh::new(soup.positions.clone(), clean).unwrap();
    let meshes = [
        soup,
        soup_clean,
        Builtin::parse("cylinder:80x60").unwrap().unwrap().mesh(),
        Builtin::parse("grid:70").unwrap().unwrap().mesh(),
    ];
    for (i, mesh) in meshes.iter().enumerate() {
        let one = common::on_threads(1, || format!("{:?}", Topology::new(mesh)));
        for t in [2, 3] {
            let other = common::on_threads(t, || format!("{:?}", Topology::new(mesh)));
            assert!(other == one, "mesh {i} differs on {t} threads");
        }
    }
}
