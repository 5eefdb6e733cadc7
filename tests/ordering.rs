//! The nested-dissection ordering: a valid, deterministic permutation on any pattern, the same
//! solutions as AMD, and no more fill than AMD on a mid-sized sphere (icosphere:5).
use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, LaplacianPattern, MassKind, SparseMatrix};
use hodge::solve::{CholeskyOptions, Ordering, SpdCholesky, SymbolicAnalysis, nested_dissection};
use hodge::topology::Topology;

/// The symmetric pattern (both triangles and the diagonal) of a graph with `n` vertices.
fn graph(n: usize, edges: &[(usize, usize)]) -> SparseMatrix {
    let mut t: Vec<Triplet<usize, usize, f64>> = (0..n).map(|i| Triplet::new(i, i, 1.0)).collect();
    for &(i, j) in edges {
        t.push(Triplet::new(i, j, 1.0));
        t.push(Triplet::new(j, i, 1.0));
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

/// Edges of an `a`×`b` grid graph with vertex numbers from `base`.
fn grid_edges(a: usize, b: usize, base: usize) -> Vec<(usize, usize)> {
    let mut e = Vec::new();
    for i in 0..a {
        for j in 0..b {
            let v = base + i * b + j;
            if i + 1 < a {
                e.push((v, v + b));
            }
            if j + 1 < b {
                e.push((v, v + 1));
            }
            if i + 1 < a && j + 1 < b {
                e.push((v, v + b + 1));
            }
        }
    }
    e
}

fn assert_permutation(p: &[usize], n: usize) {
    assert_eq!(p.len(), n);
    let mut seen = vec![false; n];
    for &i in p {
        assert!(i < n && !seen[i], "{i} repeated or out of range");
        seen[i] = true;
    }
}

fn mcf_matrix(mesh: &TriMesh) -> (SparseMatrix, Vec<f64>) {
    let topo = Topology::new(mesh);
    let meas = Measures::new(mesh, DegeneratePolicy::Error).unwrap();
    let w = operators::cotan_weights(&topo, &meas);
    let m = operators::mass_diagonal(mesh, &meas, MassKind::Mixed);
    let tau = 1e-3 * meas.total_area();
    (
        LaplacianPattern::new(&topo).assemble_shifted(&m, tau, &w),
        m,
    )
}

fn opts(ordering: Ordering) -> CholeskyOptions {
    CholeskyOptions {
        ordering,
        ..Default::default()
    }
}

#[test]
fn valid_permutation_on_awkward_graphs() {
    // Tiny graphs.
    for n in 0..3 {
        assert_permutation(&nested_dissection(graph(n, &[]).symbolic()), n);
    }
    assert_permutation(&nested_dissection(graph(2, &[(0, 1)]).symbolic()), 2);
    // Several components (three grids of different sizes, two above the leaf size) and
    // isolated vertices between them.
    let mut e = grid_edges(30, 40, 0);
    e.extend(grid_edges(3, 3, 1200));
    e.extend(grid_edges(25, 25, 1215));
    let n = 1215 + 625 + 7;
    assert_permutation(&nested_dissection(graph(n, &e).symbolic()), n);
    // A path, a star and a clique (the last two have no useful level structure).
    let path: Vec<_> = (0..499).map(|i| (i, i + 1)).collect();
    assert_permutation(&nested_dissection(graph(500, &path).symbolic()), 500);
    let star: Vec<_> = (1..300).map(|i| (0, i)).collect();
    assert_permutation(&nested_dissection(graph(300, &star).symbolic()), 300);
    let clique: Vec<_> = (0..100)
        .flat_map(|i| (i + 1..100).map(move |j| (i, j)))
        .collect();
    assert_permutation(&nested_dissection(graph(100, &clique).symbolic()), 100);
    // A mesh with two components (two spheres) and an unreferenced vertex.
    let a = Builtin::Icosphere { level: 4 }.mesh();
    let mut positions = a.positions.clone();
    positions.extend(
        a.positions
            .iter()
            .map(|p| *p + glam::DVec3::new(5.0, 0.0, 0.0)),
    );
    let nv = a.positions.len() as u32;
    let mut triangles = a.triangles.clone();
    triangles.extend(a.triangles.iter().map(|t| t.map(|i| i + nv)));
    positions.push(glam::DVec3::new(0.0, 9.0, 0.0));
    let topo = Topology::new(&TriMesh::new(positions, triangles).unwrap());
    let pattern = LaplacianPattern::new(&topo).assemble(&vec![1.0; topo.n_edges()]);
    let n = pattern.nrows();
    assert_eq!(n, 2 * nv as usize + 1);
    assert_permutation(&nested_dissection(pattern.symbolic()), n);
}

#[test]
fn deterministic() {
    let (a, _) = mcf_matrix(&Builtin::Icosphere { level: 5 }.mesh());
    assert_eq!(
        nested_dissection(a.symbolic()),
        nested_dissection(a.symbolic())
    );
    let s1 = SymbolicAnalysis::new(&a, opts(Ordering::NestedDissection)).unwrap();
    let s2 = SymbolicAnalysis::new(&a, opts(Ordering::NestedDissection)).unwrap();
    assert_eq!(s1.factor_len(), s2.factor_len());
}

#[test]
fn same_solution_as_amd() {
    for mesh in [
        Builtin::Icosphere { level: 4 }.mesh(),
        Builtin::Torus { n: 60, m: 30 }.mesh(),
    ] {
        let (a, m) = mcf_matrix(&mesh);
        let rhs = Mat::from_fn(mesh.n_vertices(), 3, |i, j| m[i] * mesh.positions[i][j]);
        let solve = |o| {
            let c = SpdCholesky::new(&a, opts(o)).unwrap();
            let mut x = rhs.clone();
            c.solve_in_place(x.as_mut());
            x
        };
        let (x_nd, x_amd) = (solve(Ordering::NestedDissection), solve(Ordering::Amd));
        let rel = (&x_nd - &x_amd).norm_l2() / x_amd.norm_l2();
        assert!(rel < 1e-10, "{rel:e}");
    }
}

#[test]
fn fill_close_to_amd_on_icosphere_5() {
    let (a, _) = mcf_matrix(&Builtin::Icosphere { level: 5 }.mesh());
    let len = |o| SymbolicAnalysis::new(&a, opts(o)).unwrap().factor_len();
    let (nd, amd) = (len(Ordering::NestedDissection), len(Ordering::Amd));
    eprintln!(
        "icosphere:5 factor values: ND {nd}, AMD {amd}, ratio {:.3}",
        nd as f64 / amd as f64
    );
    // Measured 548,175 vs 590,620 (0.93); deterministic, so a small margin suffices.
    assert!((nd as f64) < 1.0 * amd as f64, "ND {nd} vs AMD {amd}");
}
