//! Identities of the DEC operators over the fixture set (every built-in and every shared mesh),
//! and hand-computed entries on single triangles and the regular tetrahedron.

mod common;
mod fixtures;

use faer::Par;
use faer::sparse::linalg::matmul::sparse_sparse_matmul;
use glam::{DQuat, DVec3};
use hodge::geometry::{DegeneratePolicy, FaceAreas, Measures};
use hodge::mesh::TriMesh;
use hodge::operators::{self, LaplacianPattern, MassKind, SparseMatrix};
use hodge::topology::Topology;
use std::collections::HashMap;

fn entries(m: &SparseMatrix) -> HashMap<(usize, usize), f64> {
    let (sym, val) = m.parts();
    let mut out = HashMap::new();
    for j in 0..m.ncols() {
        let range = sym.col_ptr()[j]..sym.col_ptr()[j + 1];
        for (&i, &v) in sym.row_idx()[range.clone()].iter().zip(&val[range]) {
            *out.entry((i, j)).or_insert(0.0) += v;
        }
    }
    out
}

fn dense(m: &SparseMatrix) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; m.ncols()]; m.nrows()];
    for ((i, j), v) in entries(m) {
        d[i][j] = v;
    }
    d
}

struct Ops {
    topo: Topology,
    measures: Measures,
    l: SparseMatrix,
}

fn ops(mesh: &TriMesh) -> Ops {
    let topo = Topology::new(mesh);
    let measures = Measures::new(mesh, DegeneratePolicy::Error).expect("no degenerate faces");
    let l = operators::laplacian(&topo, &measures);
    Ops { topo, measures, l }
}

/// Largest |entry| of each column (the scale rounding errors are measured against).
fn column_scale(m: &SparseMatrix) -> Vec<f64> {
    let (sym, val) = m.parts();
    (0..m.ncols())
        .map(|j| {
            (sym.col_ptr()[j]..sym.col_ptr()[j + 1])
                .map(|p| val[p].abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

/// Assert that `a` and `b` are equal up to `rel` times each column's scale in `a`.
fn assert_close(name: &str, what: &str, a: &SparseMatrix, b: &SparseMatrix, rel: f64) {
    assert_eq!(
        (a.nrows(), a.ncols()),
        (b.nrows(), b.ncols()),
        "{name}: {what}: shape"
    );
    let scale = column_scale(a);
    let (ea, eb) = (entries(a), entries(b));
    for (&(i, j), &v) in ea.iter().chain(eb.iter()) {
        let x = ea.get(&(i, j)).copied().unwrap_or(0.0);
        let y = eb.get(&(i, j)).copied().unwrap_or(0.0);
        let tol = rel * scale[j].max(f64::MIN_POSITIVE);
        assert!(
            (x - y).abs() <= tol,
            "{name}: {what}: entry ({i},{j}) {x} vs {y} (value {v}, tolerance {tol:e})"
        );
    }
}

#[test]
fn laplacian_is_symmetric_and_annihilates_constants() {
    for (name, mesh) in fixtures::all("laplacian_is_symmetric_and_annihilates_constants") {
        let o = ops(&mesh);
        let e = entries(&o.l);
        for (&(i, j), &v) in &e {
            // Exactly symmetric: both entries are −w_e of the same edge weight.
            assert_eq!(e.get(&(j, i)), Some(&v), "{name}: L[{i},{j}] != L[{j},{i}]");
        }
        let ones = vec![DVec3::ONE; mesh.n_vertices()];
        let l1 = operators::symmetric_mul_points(&o.l, &ones);
        let scale = column_scale(&o.l);
        for (i, v) in l1.iter().enumerate() {
            assert!(
                v.abs().max_element() <= 1e-13 * scale[i].max(1e-300),
                "{name}: (L·1)[{i}] = {} (column scale {})",
                v.x,
                scale[i]
            );
        }
        // Sign convention: L is positive semidefinite, so the Dirichlet energy xᵀLx of the
        // coordinates is positive on meshes whose cotan weights are positive.
        if name.starts_with("icosphere") || name == "tetrahedron" {
            let lx = operators::symmetric_mul_points(&o.l, &mesh.positions);
            let energy: f64 = lx.iter().zip(&mesh.positions).map(|(a, b)| a.dot(*b)).sum();
            assert!(energy > 0.0, "{name}: xᵀLx = {energy} should be positive");
        }
    }
}

#[test]
fn laplacian_equals_d0t_star1_d0() {
    for (name, mesh) in fixtures::all("laplacian_equals_d0t_star1_d0") {
        let o = ops(&mesh);
        let d0 = operators::d0(&o.topo);
        let star1 = operators::star1(&o.topo, &o.measures);
        let s1d0 = sparse_sparse_matmul(star1.as_ref(), d0.as_ref(), 1.0, Par::Seq).unwrap();
        let d0t = d0.as_ref().transpose().to_col_major().unwrap();
        let product = sparse_sparse_matmul(d0t.as_ref(), s1d0.as_ref(), 1.0, Par::Seq).unwrap();
        assert_close(&name, "L vs d0ᵀ⋆1d0", &o.l, &product, 1e-13);
        assert_close(&name, "d0ᵀ⋆1d0 vs L", &product, &o.l, 1e-13);
    }
}

#[test]
fn d1_d0_is_exactly_zero() {
    for (name, mesh) in fixtures::all("d1_d0_is_exactly_zero") {
        let topo = Topology::new(&mesh);
        let (d0, d1) = (operators::d0(&topo), operators::d1(&topo));
        assert_eq!(d0.nrows(), topo.n_edges());
        assert_eq!(d1.nrows(), topo.n_faces());
        let p = sparse_sparse_matmul(d1.as_ref(), d0.as_ref(), 1.0, Par::Seq).unwrap();
        for ((i, j), v) in entries(&p) {
            assert!(v == 0.0, "{name}: (d1 d0)[{i},{j}] = {v}");
        }
        // d0 has −1 at the tail (lower index) and +1 at the head of every edge.
        let e0 = entries(&d0);
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            if a != b {
                assert_eq!(e0[&(e, a as usize)], -1.0, "{name}: d0 tail");
                assert_eq!(e0[&(e, b as usize)], 1.0, "{name}: d0 head");
            }
        }
    }
}

#[test]
fn masses_sum_to_the_area() {
    for (name, mesh) in fixtures::all("masses_sum_to_the_area") {
        let o = ops(&mesh);
        let area = o.measures.total_area();
        // The issue asks for barycentric and mixed everywhere and circumcentric on closed
        // meshes; circumcentric shares sum to each triangle's area, so it holds everywhere.
        for kind in MassKind::ALL {
            let m = operators::mass_diagonal(&mesh, &o.measures, kind);
            let total: f64 = m.iter().sum();
            assert!(
                (total - area).abs() <= 1e-12 * area,
                "{name}: Σ M_ii ({kind}) = {total}, area {area}"
            );
            for (v, &x) in m.iter().enumerate() {
                assert!(x.is_finite(), "{name}: {kind} mass of vertex {v} is {x}");
                if kind != MassKind::Circumcentric && o.topo.is_referenced(v) {
                    assert!(x > 0.0, "{name}: {kind} mass of vertex {v} is {x}");
                }
            }
        }
    }
}

#[test]
fn galerkin_row_sums_are_barycentric_areas() {
    for (name, mesh) in fixtures::all("galerkin_row_sums_are_barycentric_areas") {
        let o = ops(&mesh);
        let pattern = LaplacianPattern::new(&o.topo);
        let g = operators::galerkin_mass(&o.topo, &o.measures, &pattern);
        let ones = vec![DVec3::ONE; mesh.n_vertices()];
        let rows = operators::symmetric_mul_points(&g, &ones);
        let bary = operators::mass_diagonal(&mesh, &o.measures, MassKind::Barycentric);
        for (i, (r, b)) in rows.iter().zip(&bary).enumerate() {
            assert!(
                (r.x - b).abs() <= 1e-13 * b.abs().max(1e-300),
                "{name}: Galerkin row {i} sums to {}, barycentric {b}",
                r.x
            );
        }
        let e = entries(&g);
        for (&(i, j), &v) in &e {
            assert_eq!(e.get(&(j, i)), Some(&v), "{name}: Galerkin not symmetric");
            assert!(v >= 0.0, "{name}: Galerkin entry ({i},{j}) = {v}");
        }
    }
}

/// The operators of `mesh` and of `f(mesh)` compared entry by entry.
fn compare_after(name: &str, mesh: &TriMesh, moved: &TriMesh, l_scale: f64, m_scale: f64) {
    let (a, b) = (ops(mesh), ops(moved));
    let scaled_l = {
        let (sym, val) = a.l.parts();
        let vals: Vec<f64> = val.iter().map(|v| v * l_scale).collect();
        SparseMatrix::new(sym.to_owned().unwrap(), vals)
    };
    assert_close(name, "L", &scaled_l, &b.l, 1e-10);
    for kind in MassKind::ALL {
        let ma = operators::mass_diagonal(mesh, &a.measures, kind);
        let mb = operators::mass_diagonal(moved, &b.measures, kind);
        let scale = ma.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
            assert!(
                (x * m_scale - y).abs() <= 1e-10 * scale * m_scale,
                "{name}: {kind} mass of vertex {i}: {} vs {y}",
                x * m_scale
            );
        }
    }
}

#[test]
fn rigid_motions_leave_operators_unchanged() {
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.83);
    let t = DVec3::new(3.0, -1.5, 7.25);
    for (name, mesh) in fixtures::all("rigid_motions_leave_operators_unchanged") {
        let moved = mesh.map_positions(|p| q * p + t);
        compare_after(&name, &mesh, &moved, 1.0, 1.0);
    }
}

#[test]
fn scaling_leaves_l_unchanged_and_scales_masses_by_s_squared() {
    let s = 3.7;
    for (name, mesh) in fixtures::all("scaling_leaves_l_unchanged_and_scales_masses") {
        let moved = mesh.map_positions(|p| s * p);
        compare_after(&name, &mesh, &moved, 1.0, s * s);
    }
}

#[test]
fn vertex_relabelling_permutes_operators() {
    for (name, mesh) in fixtures::all("vertex_relabelling_permutes_operators") {
        let n = mesh.n_vertices() as u64;
        // A fixed pseudo-random permutation: i -> (a i + c) mod n with gcd(a, n) = 1.
        let mut a = 7919u64 % n.max(1);
        while n > 1 && gcd(a, n) != 1 {
            a += 1;
        }
        let perm: Vec<u32> = (0..n).map(|i| ((a * i + 13) % n) as u32).collect();
        let moved = mesh.relabel_vertices(&perm);
        let (x, y) = (ops(&mesh), ops(&moved));
        let (ex, ey) = (entries(&x.l), entries(&y.l));
        assert_eq!(ex.len(), ey.len(), "{name}: L pattern size");
        let scale = column_scale(&x.l);
        for (&(i, j), &v) in &ex {
            let w = ey[&(perm[i] as usize, perm[j] as usize)];
            assert!(
                (v - w).abs() <= 1e-13 * scale[j],
                "{name}: L[{i},{j}] = {v} but relabelled {w}"
            );
        }
        for kind in MassKind::ALL {
            let mx = operators::mass_diagonal(&mesh, &x.measures, kind);
            let my = operators::mass_diagonal(&moved, &y.measures, kind);
            for i in 0..mx.len() {
                let w = my[perm[i] as usize];
                assert!(
                    (mx[i] - w).abs() <= 1e-13 * mx[i].abs().max(1e-300),
                    "{name}: {kind} mass {i}: {} vs {w}",
                    mx[i]
                );
            }
        }
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

fn assert_dense(name: &str, got: &[Vec<f64>], want: &[[f64; 3]; 3]) {
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (got[i][j] - want[i][j]).abs() < 1e-14,
                "{name}: [{i},{j}] = {} expected {}",
                got[i][j],
                want[i][j]
            );
        }
    }
}

fn single(p: [DVec3; 3]) -> TriMesh {
    TriMesh::new(p.to_vec(), vec![[0, 1, 2]]).unwrap()
}

#[test]
fn right_triangle_by_hand() {
    // Right angle at corner 0, π/4 at corners 1 and 2: cot = 0, 1, 1.
    let mesh = single([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let o = ops(&mesh);
    assert_eq!(o.measures.cotangents[0], [0.0, 1.0, 1.0]);
    // Boundary edges carry one cotangent: w01 = cot θ2/2 = 1/2, w02 = 1/2, w12 = cot θ0/2 = 0.
    assert_dense(
        "right triangle L",
        &dense(&o.l),
        &[[1.0, -0.5, -0.5], [-0.5, 0.5, 0.0], [-0.5, 0.0, 0.5]],
    );
    let m = |k| operators::mass_diagonal(&mesh, &o.measures, k);
    let third = 0.5 / 3.0;
    assert_eq!(m(MassKind::Barycentric), vec![third; 3]);
    // Circumcentre at the hypotenuse's midpoint: 1/4 to the right-angle corner, 1/8 to the others.
    assert_eq!(m(MassKind::Circumcentric), vec![0.25, 0.125, 0.125]);
    assert_eq!(m(MassKind::Mixed), vec![0.25, 0.125, 0.125]);
    let g = operators::galerkin_mass(&o.topo, &o.measures, &LaplacianPattern::new(&o.topo));
    let a = 0.5 / 12.0;
    assert_dense(
        "right triangle Galerkin",
        &dense(&g),
        &[[2.0 * a, a, a], [a, 2.0 * a, a], [a, a, 2.0 * a]],
    );
}

#[test]
fn obtuse_triangle_by_hand() {
    // p0 = (0,0), p1 = (2,0), p2 = (1, 1/2): obtuse at corner 2. 2A = 1.
    // cot θ0 = cot θ1 = 2, cot θ2 = −3/4.
    let mesh = single([
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(1.0, 0.5, 0.0),
    ]);
    let o = ops(&mesh);
    assert_eq!(o.measures.cotangents[0], [2.0, 2.0, -0.75]);
    // w01 = −3/8 (negative: the edge opposite the obtuse angle), w02 = w12 = 1.
    assert_dense(
        "obtuse triangle L",
        &dense(&o.l),
        &[
            [0.625, 0.375, -1.0],
            [0.375, 0.625, -1.0],
            [-1.0, -1.0, 2.0],
        ],
    );
    let weights = operators::cotan_weights(&o.topo, &o.measures);
    assert_eq!(weights.iter().filter(|&&w| w < 0.0).count(), 1);
    let m = |k| operators::mass_diagonal(&mesh, &o.measures, k);
    // Circumcentric: (1/8)(|e|² cot) with |e0|² = |e1|² = 5/4, |e2|² = 4: −1/16, −1/16, 5/8.
    assert_eq!(m(MassKind::Circumcentric), vec![-0.0625, -0.0625, 0.625]);
    // Mixed: A/4, A/4 and A/2 at the obtuse corner.
    assert_eq!(m(MassKind::Mixed), vec![0.125, 0.125, 0.25]);
    let third = 0.5 / 3.0;
    assert_eq!(m(MassKind::Barycentric), vec![third; 3]);
}

#[test]
fn regular_tetrahedron_by_hand() {
    let mesh = hodge::mesh::builtin::Builtin::Tetrahedron.mesh();
    let o = ops(&mesh);
    // Equilateral faces: every cotangent is 1/√3; each edge has two faces, w = 1/√3.
    let w = 1.0 / 3f64.sqrt();
    let d = dense(&o.l);
    for (i, row) in d.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let want = if i == j { 3.0 * w } else { -w };
            assert!(
                (v - want).abs() < 1e-14,
                "tetrahedron L[{i},{j}] = {v}, want {want}"
            );
        }
    }
    // Edge 2√2, face area 2√3, each vertex in three faces: every mass kind gives 2√3.
    for kind in MassKind::ALL {
        for (i, &m) in operators::mass_diagonal(&mesh, &o.measures, kind)
            .iter()
            .enumerate()
        {
            assert!(
                (m - 2.0 * 3f64.sqrt()).abs() < 1e-14,
                "tetrahedron {kind} mass {i} = {m}"
            );
        }
    }
    // ⋆2 = 1/A_f.
    for &s in &operators::star2_diagonal(&o.measures).unwrap() {
        assert!((s - 1.0 / (2.0 * 3f64.sqrt())).abs() < 1e-15);
    }
}

#[test]
fn pattern_refill_matches_fresh_assembly() {
    let mesh = hodge::mesh::builtin::Builtin::Torus { n: 10, m: 6 }.mesh();
    let topo = Topology::new(&mesh);
    let pattern = LaplacianPattern::new(&topo);
    let w0 = operators::cotan_weights(
        &topo,
        &Measures::new(&mesh, DegeneratePolicy::Error).unwrap(),
    );
    let mut l = pattern.assemble(&w0);
    let moved = mesh.map_positions(|p| DVec3::new(p.x * 1.3, p.y, p.z * 0.7 + 0.1 * p.x));
    let m1 = Measures::new(&moved, DegeneratePolicy::Error).unwrap();
    pattern.refill(&operators::cotan_weights(&topo, &m1), &mut l);
    let fresh = operators::laplacian(&topo, &m1);
    assert_eq!(entries(&l), entries(&fresh));
    // M + tL on the same pattern.
    let mass = operators::mass_diagonal(&moved, &m1, MassKind::Mixed);
    let shifted = pattern.assemble_shifted(&mass, 0.25, &operators::cotan_weights(&topo, &m1));
    let (es, el) = (entries(&shifted), entries(&fresh));
    for (&(i, j), &v) in &es {
        let want = 0.25 * el[&(i, j)] + if i == j { mass[i] } else { 0.0 };
        assert!(
            (v - want).abs() < 1e-14 * (1.0 + want.abs()),
            "M + tL at ({i},{j})"
        );
    }
}

/// `cotan_laplacian` (and `cotan_laplacian_of` on int64 triangles, with u32 indices) is
/// `laplacian` of `Measures::new` bit for bit (pattern and value bits), or the same
/// degenerate-face error, on 1, 2 and 3 threads. And `FaceAreas` is `Measures::new` without
/// the table: the same areas and degenerate faces, and `FaceAreas::cotangents` recomputes
/// each row of the table bit for bit (what the surface's L, masses, weights and curvature
/// use instead of the table).
fn assert_cotan_laplacian_is_laplacian(name: &str, mesh: &TriMesh, policy: DegeneratePolicy) {
    let topo = Topology::new(mesh);
    let want = Measures::new(mesh, policy).map(|m| operators::laplacian(&topo, &m));
    match (Measures::new(mesh, policy), FaceAreas::new(mesh, policy)) {
        (Ok(m), Ok(a)) => {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&m.double_areas),
                bits(&a.double_areas),
                "{name}: areas"
            );
            assert_eq!(m.degenerate_faces, a.degenerate_faces, "{name}: degenerate");
            let table = a.cotangent_table(mesh);
            assert_eq!(table.len(), mesh.n_faces());
            for (f, row) in table.iter().enumerate() {
                assert_eq!(
                    bits(&m.cotangents[f]),
                    bits(&a.cotangents(mesh, f)),
                    "{name}, {policy:?}: face {f}'s cotangents recomputed"
                );
                assert_eq!(
                    bits(&m.cotangents[f]),
                    bits(row),
                    "{name}, {policy:?}: face {f}'s row of the recomputed table"
                );
            }
        }
        (Err(e), Err(g)) => assert_eq!(e.to_string(), g.to_string(), "{name}: the same error"),
        (m, a) => panic!(
            "{name}: Measures {:?}, FaceAreas {:?}",
            m.is_ok(),
            a.is_ok()
        ),
    }
    // The borrowed-array form too, with the indices as a caller's int64 arrays hold them.
    let wide: Vec<[i64; 3]> = mesh.triangles.iter().map(|t| t.map(i64::from)).collect();
    for (t, borrowed) in [(1, false), (2, false), (3, false), (1, true), (2, true)] {
        let got = common::on_threads(t, || {
            if borrowed {
                // With 32-bit indices, widened back: the same pattern and values.
                operators::cotan_laplacian_of::<_, u32>(&mesh.positions, &wide, policy).map(|l| {
                    let (sym, val) = l.into_parts();
                    let (n, m, cp, _, ri) = sym.into_parts();
                    let widen = |v: Vec<u32>| v.into_iter().map(|x| x as usize).collect();
                    SparseMatrix::new(
                        faer::sparse::SymbolicSparseColMat::new_checked(
                            n,
                            m,
                            widen(cp),
                            None,
                            widen(ri),
                        ),
                        val,
                    )
                })
            } else {
                operators::cotan_laplacian(mesh, policy)
            }
        });
        let what = format!("{name}, {policy:?}, {t} threads, borrowed {borrowed}");
        match (&want, got) {
            (Ok(w), Ok(g)) => {
                assert_eq!(w.col_ptr(), g.col_ptr(), "{what}: column pointers");
                assert_eq!(w.row_idx(), g.row_idx(), "{what}: rows");
                let bits =
                    |m: &SparseMatrix| m.val().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert!(bits(w) == bits(&g), "{what}: values differ");
                assert!(g.val().iter().all(|v| v.is_finite()), "{what}: non-finite");
            }
            (
                Err(hodge::error::Error::DegenerateFaces { faces: a }),
                Err(hodge::error::Error::DegenerateFaces { faces: b }),
            ) => assert_eq!(a, &b, "{what}: degenerate faces"),
            // An area that is not representable: the same face named the same way.
            (Err(w), Err(g)) if matches!(w, hodge::error::Error::InvalidMesh { .. }) => {
                assert_eq!(w.to_string(), g.to_string(), "{what}: the same error")
            }
            (w, g) => panic!(
                "{what}: {:?} vs {:?}",
                w.as_ref().map(|_| ()),
                g.map(|_| ())
            ),
        }
    }
}

/// A soup with every problem: non-manifold and inconsistent edges, duplicate faces, repeated
/// indices (degenerate faces), collinear (degenerate) faces, boundary, unreferenced vertices.
fn problem_soup(nf: usize) -> TriMesh {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
    let nv = (nf / 3) as u32 + 16;
    let positions = (0..nv)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect();
    let mut tris: Vec<[u32; 3]> = (0..nf)
        .map(|_| {
            let a = rng.random_range(0..nv - 16);
            [a, a + rng.random_range(0..8), a + rng.random_range(1..8)]
        })
        .collect();
    tris.extend_from_within(..nf / 8);
    let mut mesh = TriMesh::new(positions, tris).unwrap();
    // A few faces made collinear: vertex c moved to the midpoint of a and b.
    for f in [3, 17, nf / 2] {
        let [a, b, c] = mesh.triangles[f];
        if a != b && b != c && a != c {
            mesh.positions[c as usize] =
                0.5 * (mesh.positions[a as usize] + mesh.positions[b as usize]);
        }
    }
    mesh
}

#[test]
fn cotan_laplacian_is_laplacian_bit_for_bit() {
    let mut meshes = fixtures::all("cotan_laplacian_is_laplacian_bit_for_bit");
    // Large enough for several face blocks and per-thread column ranges; the grid has right
    // angles (cotangents of −0.0) and a boundary, the cylinder two boundary loops.
    for spec in ["torus:96x64", "icosphere:5", "cylinder:80x60", "grid:70"] {
        meshes.push((
            spec.into(),
            hodge::mesh::builtin::Builtin::parse(spec)
                .unwrap()
                .unwrap()
                .mesh(),
        ));
    }
    for (name, mesh) in &meshes {
        assert_cotan_laplacian_is_laplacian(name, mesh, DegeneratePolicy::Error);
    }
    // Scaled so that twice the areas straddle 2^±499, where the recomputed table stops
    // dividing the corner dots by the stored 2A and takes the full (scaled) path, and beyond
    // (areas that are not representable: the same error from both).
    let base = problem_soup(400);
    for e in [
        -160, -152, -151, -150, -76, -75, -74, 74, 75, 76, 150, 151, 152,
    ] {
        let s = 10f64.powi(e);
        let scaled = TriMesh::new(
            base.positions.iter().map(|p| *p * s).collect(),
            base.triangles.clone(),
        )
        .unwrap();
        for policy in [
            DegeneratePolicy::Error,
            DegeneratePolicy::Drop,
            DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
        ] {
            assert_cotan_laplacian_is_laplacian(&format!("soup × 1e{e}"), &scaled, policy);
        }
    }
    for nf in [40, 30000] {
        let soup = problem_soup(nf);
        let topo = Topology::new(&soup);
        assert!(!topo.problems().non_manifold_edges.is_empty());
        for policy in [
            DegeneratePolicy::Error,
            DegeneratePolicy::Drop,
            DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
        ] {
            assert_cotan_laplacian_is_laplacian(&format!("soup {nf}"), &soup, policy);
        }
        // Without the repeated indices and the non-manifold edges: the degree shortcut.
        let mut seen = HashMap::new();
        for t in &soup.triangles {
            for k in 0..3 {
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                *seen.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let manifold: Vec<[u32; 3]> = soup
            .triangles
            .iter()
            .copied()
            .filter(|t| {
                t[0] != t[1]
                    && t[1] != t[2]
                    && t[0] != t[2]
                    && (0..3).all(|k| {
                        let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                        seen[&(a.min(b), a.max(b))] <= 2
                    })
            })
            .collect();
        let clean = TriMesh::new(soup.positions.clone(), manifold).unwrap();
        let topo = Topology::new(&clean);
        assert!(topo.problems().non_manifold_edges.is_empty());
        assert!(topo.problems().repeated_index_faces.is_empty());
        assert!(!topo.boundary_loops().is_empty());
        assert_cotan_laplacian_is_laplacian(
            &format!("clean soup {nf}"),
            &clean,
            DegeneratePolicy::Drop,
        );
    }
}

/// The new path keeps the sign convention (L positive semidefinite, libigl's `cotmatrix` is −L)
/// and refuses a degenerate face by default, naming it; dropped or clamped, nothing infinite.
#[test]
fn cotan_laplacian_sign_and_degenerate_faces() {
    let mesh = single([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let l = operators::cotan_laplacian(&mesh, DegeneratePolicy::Error).unwrap();
    assert_dense(
        "right triangle L",
        &dense(&l),
        &[[1.0, -0.5, -0.5], [-0.5, 0.5, 0.0], [-0.5, 0.0, 0.5]],
    );
    let sphere = hodge::mesh::builtin::Builtin::parse("icosphere:3")
        .unwrap()
        .unwrap()
        .mesh();
    let l = operators::cotan_laplacian(&sphere, DegeneratePolicy::Error).unwrap();
    for (&(i, j), &v) in &entries(&l) {
        assert!(if i == j { v > 0.0 } else { v < 0.0 }, "L[{i},{j}] = {v}");
    }
    // Two faces; the second is collinear (zero area).
    let flat = TriMesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(2.0, 0.0, 0.0)],
        vec![[0, 1, 2], [0, 1, 3]],
    )
    .unwrap();
    match operators::cotan_laplacian(&flat, DegeneratePolicy::Error) {
        Err(hodge::error::Error::DegenerateFaces { faces }) => assert_eq!(faces, vec![1]),
        other => panic!(
            "expected the degenerate face 1, got {:?}",
            other.map(|_| ())
        ),
    }
    let dropped = operators::cotan_laplacian(&flat, DegeneratePolicy::Drop).unwrap();
    let alone = single([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let want = dense(&operators::cotan_laplacian(&alone, DegeneratePolicy::Error).unwrap());
    let got = dense(&dropped);
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(got[i][j], want[i][j], "dropped face changed L[{i},{j}]");
        }
    }
    assert!(
        got[3].iter().all(|&v| v == 0.0),
        "vertex 3 only has the dropped face"
    );
    let clamped = operators::cotan_laplacian(&flat, DegeneratePolicy::Clamp(1e5)).unwrap();
    assert!(
        clamped
            .val()
            .iter()
            .all(|v| v.is_finite() && v.abs() <= 1e5 + 2.0)
    );
}

/// `cotan_laplacian_of` checks what it borrows as `TriMesh::new` does, naming the element,
/// for every index type: no faces, a non-finite position, a negative or too large index.
#[test]
fn cotan_laplacian_of_refuses_bad_arrays() {
    use hodge::error::{Error, Location};
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    let policy = DegeneratePolicy::Error;
    let located = |r: hodge::Result<SparseMatrix>| match r {
        Err(Error::InvalidMesh {
            location, message, ..
        }) => (location, message),
        other => panic!("expected InvalidMesh, got {:?}", other.map(|_| ())),
    };
    let ok =
        operators::cotan_laplacian_of::<_, usize>(&p, &[[0i64, 1, 2], [0, 2, 3]], policy).unwrap();
    let mesh = TriMesh::new(p.clone(), vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    assert_eq!(
        entries(&ok),
        entries(&operators::cotan_laplacian(&mesh, policy).unwrap())
    );
    let (l, m) = located(operators::cotan_laplacian_of(
        &p,
        &[[0i64, 1, 2], [0, -1, 3]],
        policy,
    ));
    assert!(matches!(l, Location::Face(1)) && m.contains("-1"), "{m}");
    let (l, m) = located(operators::cotan_laplacian_of(
        &p,
        &[[0i32, 1, 2], [4, 2, 3]],
        policy,
    ));
    assert!(
        matches!(l, Location::Face(1)) && m.contains("4 out of range"),
        "{m}"
    );
    let (l, m) = located(operators::cotan_laplacian_of::<_, usize>(
        &p,
        &[[0u32, 1, 7]],
        policy,
    ));
    assert!(matches!(l, Location::Face(0)) && m.contains('7'), "{m}");
    // An index that would wrap to a valid one as u32 is refused, not wrapped.
    let (l, _) = located(operators::cotan_laplacian_of(
        &p,
        &[[0i64, 1, (1i64 << 32) + 2]],
        policy,
    ));
    assert!(matches!(l, Location::Face(0)));
    let mut q = p.clone();
    q[2].y = f64::NAN;
    let (l, _) = located(operators::cotan_laplacian_of::<_, usize>(
        &q,
        &[[0i64, 1, 2]],
        policy,
    ));
    assert!(matches!(l, Location::Vertex(2)));
    let none: [[i64; 3]; 0] = [];
    let (l, m) = located(operators::cotan_laplacian_of::<_, usize>(&p, &none, policy));
    assert!(matches!(l, Location::None) && m.contains("no faces"), "{m}");
    // The same checks as TriMesh::new, message for message.
    let e = TriMesh::new(p.clone(), vec![[0, 1, 9]])
        .unwrap_err()
        .to_string();
    let f = operators::cotan_laplacian_of::<_, usize>(&p, &[[0u32, 1, 9]], policy)
        .unwrap_err()
        .to_string();
    assert_eq!(e, f);
}
