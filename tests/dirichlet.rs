//! Fixed values (Dirichlet conditions) and users' own operators in the Poisson solvers.

use faer::Mat;
use glam::DVec3;
use hodge::Error;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::solve::{CholeskyOptions, Poisson, ScreenedPoisson};
use hodge::topology::Topology;

struct Setup {
    mesh: TriMesh,
    topo: Topology,
    w: Vec<f64>,
    m: Vec<f64>,
    l: SparseMatrix,
}

fn setup(mesh: TriMesh) -> Setup {
    let topo = Topology::new(&mesh);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let w = operators::cotan_weights(&topo, &meas);
    let m = operators::mass_diagonal(&mesh, &meas, MassKind::Mixed);
    let l = operators::laplacian(&topo, &meas);
    Setup {
        mesh,
        topo,
        w,
        m,
        l,
    }
}

/// The unit-square grid, interior vertices moved in the plane by a deterministic jitter (a
/// fifth of the spacing) so that the test does not rest on a regular pattern.
fn jittered_grid(n: u32) -> TriMesh {
    let mut mesh = Builtin::Grid { n }.mesh();
    let topo = Topology::new(&mesh);
    let boundary = topo.boundary_vertices();
    let h = 1.0 / n as f64;
    for (i, p) in mesh.positions.iter_mut().enumerate() {
        if !boundary[i] {
            let s = (i as f64 * 12.9898).sin() * 43758.5453;
            let r = (s - s.floor()) * std::f64::consts::TAU;
            *p += DVec3::new(r.cos(), r.sin(), 0.0) * (0.2 * h);
        }
    }
    mesh
}

fn boundary_of(s: &Setup) -> Vec<usize> {
    let b = s.topo.boundary_vertices();
    (0..b.len()).filter(|&i| b[i]).collect()
}

fn column(s: &Setup, idx: &[usize], f: impl Fn(DVec3) -> f64) -> Mat<f64> {
    Mat::from_fn(idx.len(), 1, |r, _| f(s.mesh.positions[idx[r]]))
}

fn at_vertices(s: &Setup, f: impl Fn(DVec3) -> f64) -> Mat<f64> {
    let all: Vec<usize> = (0..s.mesh.n_vertices()).collect();
    column(s, &all, f)
}

fn max_err(u: &Mat<f64>, v: &Mat<f64>) -> f64 {
    let mut e = 0.0f64;
    for j in 0..u.ncols() {
        for i in 0..u.nrows() {
            e = e.max((u[(i, j)] - v[(i, j)]).abs());
        }
    }
    e
}

#[test]
fn linear_boundary_values_give_the_linear_function_to_rounding() {
    let s = setup(jittered_grid(12));
    let b = boundary_of(&s);
    let p = Poisson::with_fixed(&s.topo, &s.w, &s.m, &b, CholeskyOptions::default()).unwrap();
    // x and y at once (two columns), and through solve_fixed with f = 0.
    let vals = Mat::from_fn(b.len(), 2, |r, j| s.mesh.positions[b[r]][j]);
    let u = p.harmonic(vals.as_ref()).unwrap();
    let exact = Mat::from_fn(s.mesh.n_vertices(), 2, |i, j| s.mesh.positions[i][j]);
    let e = max_err(&u, &exact);
    assert!(e < 1e-13, "harmonic x, y: max error {e:e}");
    // The boundary values are returned exactly.
    for (r, &v) in b.iter().enumerate() {
        assert_eq!(u[(v, 0)], vals[(r, 0)]);
    }
    let zero = Mat::zeros(s.mesh.n_vertices(), 2);
    let u2 = p.solve_fixed(zero.as_ref(), vals.as_ref()).unwrap();
    assert_eq!(max_err(&u, &u2), 0.0);
}

#[test]
fn harmonic_quadratic_converges_at_second_order() {
    let mut errs = Vec::new();
    for n in [8, 16, 32] {
        let s = setup(Builtin::Grid { n }.mesh());
        let b = boundary_of(&s);
        let f = |p: DVec3| p.x * p.x - p.y * p.y;
        // On the regular grid (diagonals all one way) the cotan stencil is exact for x² − y².
        let p = Poisson::with_fixed(&s.topo, &s.w, &s.m, &b, CholeskyOptions::default()).unwrap();
        let u = p.harmonic(column(&s, &b, f).as_ref()).unwrap();
        assert!(max_err(&u, &at_vertices(&s, f)) < 1e-13);
        let s = setup(jittered_grid(n));
        let b = boundary_of(&s);
        let p = Poisson::with_fixed(&s.topo, &s.w, &s.m, &b, CholeskyOptions::default()).unwrap();
        let u = p.harmonic(column(&s, &b, f).as_ref()).unwrap();
        errs.push(max_err(&u, &at_vertices(&s, f)));
        eprintln!(
            "harmonic x²−y², jittered grid {n}: max error {:e}",
            errs[errs.len() - 1]
        );
    }
    // Jittered interior: measured 1.0e-3, 3.3e-4, 1.1e-4 at n = 8, 16, 32 (order about 1.6).
    for k in 1..errs.len() {
        assert!(errs[k - 1] / errs[k] > 2.5, "errors {errs:?}");
    }
}

#[test]
fn poisson_with_fixed_values_has_no_mean_condition() {
    // u = x² + y²: −Δu = −4. Boundary fixed to u; the error falls at second order.
    let mut errs = Vec::new();
    for n in [8, 16, 32] {
        let s = setup(jittered_grid(n));
        let b = boundary_of(&s);
        let u_exact = |p: DVec3| p.x * p.x + p.y * p.y;
        let p = Poisson::with_fixed(&s.topo, &s.w, &s.m, &b, CholeskyOptions::default()).unwrap();
        let f = Mat::from_fn(s.mesh.n_vertices(), 1, |_, _| -4.0);
        let u = p
            .solve_fixed(f.as_ref(), column(&s, &b, u_exact).as_ref())
            .unwrap();
        errs.push(max_err(&u, &at_vertices(&s, u_exact)));
        eprintln!(
            "Poisson x²+y², jittered grid {n}: max error {:e}",
            errs[errs.len() - 1]
        );
    }
    assert!(errs[2] < 2e-3, "errors {errs:?}");
    assert!(
        errs[0] / errs[2] > 8.0,
        "errors {errs:?} (expected about 16)"
    );
}

#[test]
fn screened_with_fixed_values_solves_the_reduced_system() {
    let s = setup(Builtin::Grid { n: 10 }.mesh());
    let b = boundary_of(&s);
    let n = s.mesh.n_vertices();
    let t = 0.05;
    let f = at_vertices(&s, |p| (3.0 * p.x).sin() + p.y);
    let vals = column(&s, &b, |p| p.x * p.y - 1.0);
    let sp = ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, t, &b, CholeskyOptions::default())
        .unwrap();
    let u = sp.solve_fixed(f.as_ref(), vals.as_ref()).unwrap();
    // Residual of the full system (M + tL)u − Mf on the free rows, with L applied to the whole u.
    let lu = operators::symmetric_mul_points(
        &s.l,
        &(0..n)
            .map(|i| DVec3::new(u[(i, 0)], 0.0, 0.0))
            .collect::<Vec<_>>(),
    );
    let fixed: std::collections::HashSet<usize> = b.iter().copied().collect();
    let mut worst = 0.0f64;
    for i in 0..n {
        if fixed.contains(&i) {
            continue;
        }
        let r = s.m[i] * u[(i, 0)] + t * lu[i].x - s.m[i] * f[(i, 0)];
        worst = worst.max(r.abs());
    }
    assert!(worst < 1e-14, "residual {worst:e}");
    for (r, &v) in b.iter().enumerate() {
        assert_eq!(u[(v, 0)], vals[(r, 0)]);
    }
    // plain solve refuses a system with fixed vertices
    assert!(matches!(
        sp.solve(f.as_ref()),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn screened_tends_to_the_data_as_t_goes_to_zero() {
    let s = setup(Builtin::Grid { n: 10 }.mesh());
    let b = boundary_of(&s);
    let f = at_vertices(&s, |p| (3.0 * p.x).cos() * p.y);
    let vals = column(&s, &b, |p| (3.0 * p.x).cos() * p.y);
    let mut prev = f64::INFINITY;
    for t in [1e-2, 1e-4, 1e-6] {
        let sp =
            ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, t, &b, CholeskyOptions::default())
                .unwrap();
        let u = sp.solve_fixed(f.as_ref(), vals.as_ref()).unwrap();
        let e = max_err(&u, &f);
        // u − f = O(t): a hundredfold smaller t, about a hundredfold smaller distance.
        assert!(e < prev / 50.0, "t = {t}: {e:e} after {prev:e}");
        prev = e;
    }
    assert!(prev < 1e-5);
}

#[test]
fn own_operator_gives_the_same_bits_as_the_cotan_path() {
    let s = setup(Builtin::Torus { n: 24, m: 12 }.mesh());
    let n = s.mesh.n_vertices();
    let opts = CholeskyOptions::default();
    let f = Mat::from_fn(n, 2, |i, j| s.mesh.positions[i][j] + (i % 7) as f64 * 0.1);
    // Screened, no fixed values.
    let a = ScreenedPoisson::new(&s.topo, &s.w, &s.m, 0.3, opts).unwrap();
    let b = ScreenedPoisson::from_matrix(&s.l, &s.m, 0.3, &[], opts).unwrap();
    assert_eq!(a.matrix().val(), b.matrix().val());
    assert_eq!(
        a.solve(f.as_ref()).unwrap(),
        b.solve(f.as_ref()).unwrap(),
        "screened"
    );
    // Poisson, no fixed values (pins and means).
    let a = Poisson::new(&s.topo, &s.w, &s.m, opts).unwrap();
    let b = Poisson::from_matrix(&s.l, &s.m, &[], opts).unwrap();
    assert_eq!(a.pinned(), b.pinned());
    assert_eq!(a.solve(f.as_ref()).unwrap(), b.solve(f.as_ref()).unwrap());
    // With fixed values.
    let fixed = [5, 0, 77, 200];
    let vals = Mat::from_fn(4, 2, |r, j| (r + j) as f64);
    let a = Poisson::with_fixed(&s.topo, &s.w, &s.m, &fixed, opts).unwrap();
    let b = Poisson::from_matrix(&s.l, &s.m, &fixed, opts).unwrap();
    assert_eq!(
        a.solve_fixed(f.as_ref(), vals.as_ref()).unwrap(),
        b.solve_fixed(f.as_ref(), vals.as_ref()).unwrap()
    );
    let a = ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, 0.3, &fixed, opts).unwrap();
    let b = ScreenedPoisson::from_matrix(&s.l, &s.m, 0.3, &fixed, opts).unwrap();
    assert_eq!(
        a.solve_fixed(f.as_ref(), vals.as_ref()).unwrap(),
        b.solve_fixed(f.as_ref(), vals.as_ref()).unwrap()
    );
}

#[test]
fn set_t_refactors_on_the_same_analysis() {
    let s = setup(Builtin::Icosphere { level: 3 }.mesh());
    let opts = CholeskyOptions::default();
    let fixed = [3, 9, 100];
    let f = at_vertices(&s, |p| p.z);
    let vals = Mat::from_fn(3, 1, |r, _| r as f64);
    let mut a = ScreenedPoisson::from_matrix(&s.l, &s.m, 0.5, &fixed, opts).unwrap();
    let before = a.cholesky().symbolic().factor_len();
    a.set_t(0.01).unwrap();
    assert_eq!(a.cholesky().symbolic().factor_len(), before);
    let fresh = ScreenedPoisson::from_matrix(&s.l, &s.m, 0.01, &fixed, opts).unwrap();
    assert_eq!(
        a.solve_fixed(f.as_ref(), vals.as_ref()).unwrap(),
        fresh.solve_fixed(f.as_ref(), vals.as_ref()).unwrap()
    );
    // The cotan path updates through the weights instead.
    let mut c = ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, 0.5, &fixed, opts).unwrap();
    assert!(c.set_t(0.1).is_err());
    c.update(&s.w, &s.m, 0.01).unwrap();
    assert_eq!(
        c.solve_fixed(f.as_ref(), vals.as_ref()).unwrap(),
        fresh.solve_fixed(f.as_ref(), vals.as_ref()).unwrap()
    );
}

fn message(e: Error) -> String {
    match e {
        Error::InvalidArgument { .. } => e.to_string(),
        other => panic!("expected InvalidArgument, got {other:?}"),
    }
}

#[test]
fn bad_fixed_sets_and_values_are_named() {
    let s = setup(Builtin::Grid { n: 4 }.mesh());
    let n = s.mesh.n_vertices();
    let o = CholeskyOptions::default();
    let e = Poisson::with_fixed(&s.topo, &s.w, &s.m, &[0, n], o).unwrap_err();
    assert!(message(e).contains(&format!("vertex {n}, out of range")));
    let e = ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, 1.0, &[4, 2, 4], o).unwrap_err();
    assert!(message(e).contains("vertex 4 is repeated (at positions 0 and 2)"));
    let all: Vec<usize> = (0..n).collect();
    let e = Poisson::with_fixed(&s.topo, &s.w, &s.m, &all, o).unwrap_err();
    assert!(message(e).contains("all 25 vertices are fixed"));
    let p = Poisson::with_fixed(&s.topo, &s.w, &s.m, &[0, 1], o).unwrap();
    let e = p.harmonic(Mat::zeros(3, 1).as_ref()).unwrap_err();
    assert!(message(e).contains("is 3×1, expected 2×1"));
    let mut v = Mat::zeros(2, 1);
    v[(1, 0)] = f64::NAN;
    let e = p.harmonic(v.as_ref()).unwrap_err();
    assert!(message(e).contains("entry (1, 0) (vertex 1) is NaN"));
    let e = Poisson::new(&s.topo, &s.w, &s.m, o)
        .unwrap()
        .harmonic(Mat::zeros(0, 1).as_ref())
        .unwrap_err();
    assert!(message(e).contains("needs fixed vertices"));
}

#[test]
fn a_component_without_a_fixed_vertex_is_refused() {
    // Two disjoint grids: fixing vertices of the first leaves the second singular.
    let g = Builtin::Grid { n: 3 }.mesh();
    let k = g.n_vertices() as u32;
    let mut mesh = g.clone();
    mesh.positions
        .extend(g.positions.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
    mesh.triangles
        .extend(g.triangles.iter().map(|t| [t[0] + k, t[1] + k, t[2] + k]));
    let s = setup(mesh);
    let o = CholeskyOptions::default();
    let e = Poisson::with_fixed(&s.topo, &s.w, &s.m, &[0, 1], o).unwrap_err();
    assert!(message(e).contains(&format!("component of vertex {k} has no fixed vertex")));
    let e = Poisson::from_matrix(&s.l, &s.m, &[0, 1], o).unwrap_err();
    assert!(message(e).contains(&format!("component of vertex {k} has no fixed vertex")));
    // Screened needs no fixed vertex per component.
    assert!(ScreenedPoisson::with_fixed(&s.topo, &s.w, &s.m, 0.1, &[0], o).is_ok());
}

#[test]
fn bad_own_operators_are_named() {
    let s = setup(Builtin::Grid { n: 4 }.mesh());
    let n = s.mesh.n_vertices();
    let o = CholeskyOptions::default();
    // Not symmetric: change one off-diagonal entry.
    let mut l = s.l.clone();
    let (j, p) = (0..n)
        .flat_map(|j| {
            let r = l.symbolic().col_range(j);
            r.map(move |p| (j, p))
        })
        .find(|&(j, p)| s.l.symbolic().row_idx()[p] != j)
        .unwrap();
    let i = l.symbolic().row_idx()[p];
    l.val_mut()[p] *= 1.5;
    let e = ScreenedPoisson::from_matrix(&l, &s.m, 1.0, &[], o).unwrap_err();
    let msg = message(e);
    assert!(msg.contains("not symmetric"), "{msg}");
    assert!(
        msg.contains(&format!("({i}, {j})")) || msg.contains(&format!("({j}, {i})")),
        "{msg}"
    );
    // Non-finite entry.
    let mut l = s.l.clone();
    l.val_mut()[p] = f64::INFINITY;
    let e = Poisson::from_matrix(&l, &s.m, &[], o).unwrap_err();
    assert!(message(e).contains(&format!("entry ({i}, {j}) is inf")));
    // Wrong mass length, bad mass.
    let e = ScreenedPoisson::from_matrix(&s.l, &s.m[1..], 1.0, &[], o).unwrap_err();
    assert!(message(e).contains("has length 24, the Laplacian is 25×25"));
    let mut m = s.m.clone();
    m[7] = -1.0;
    let e = ScreenedPoisson::from_matrix(&s.l, &m, 1.0, &[], o).unwrap_err();
    assert!(message(e).contains("vertex 7 has mass -1"));
    m[7] = 0.0;
    let e = ScreenedPoisson::from_matrix(&s.l, &m, 1.0, &[], o).unwrap_err();
    assert!(message(e).contains("vertex 7 has mass 0"));
    // Not square.
    let rect = SparseMatrix::try_new_from_triplets(3, 2, &[]).unwrap();
    let e = Poisson::from_matrix(&rect, &[1.0; 3], &[], o).unwrap_err();
    assert!(message(e).contains("must be square, got 3×2"));
}
