//! Sparse Cholesky, screened Poisson and Poisson solvers.
mod common;

use faer::Mat;
use glam::DVec3;
use hodge::Error;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, LaplacianPattern, MassKind};
use hodge::solve::{CholeskyOptions, FactorKind, Poisson, ScreenedPoisson, SpdCholesky};
use hodge::topology::Topology;

struct Setup {
    mesh: TriMesh,
    topo: Topology,
    w: Vec<f64>,
    m: Vec<f64>,
}

fn setup(mesh: TriMesh, kind: MassKind) -> Setup {
    let topo = Topology::new(&mesh);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let w = operators::cotan_weights(&topo, &meas);
    let m = operators::mass_diagonal(&mesh, &meas, kind);
    Setup { mesh, topo, w, m }
}

fn sphere(level: u32) -> Setup {
    setup(Builtin::Icosphere { level }.mesh(), MassKind::Mixed)
}

fn column(mesh: &TriMesh, f: impl Fn(DVec3) -> f64) -> Mat<f64> {
    Mat::from_fn(mesh.n_vertices(), 1, |i, _| f(mesh.positions[i]))
}

/// Mass-weighted L2 error $\sqrt{\sum_i m_i (u_i - v_i)^2}$.
fn l2_err(m: &[f64], u: &Mat<f64>, v: &Mat<f64>) -> f64 {
    (0..m.len())
        .map(|i| m[i] * (u[(i, 0)] - v[(i, 0)]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn screened_poisson_manufactured_solution_second_order() {
    // On the unit sphere −Δ Y_l = l(l+1) Y_l, so (M + tL)u = Mf with f = Y_l has the exact
    // solution u = f / (1 + t l(l+1)) (pointwise u − tΔu = f).
    let t = 0.1;
    type Harmonic = (u32, fn(DVec3) -> f64);
    let harmonics: [Harmonic; 2] = [(1, |p| p.z), (2, |p| 3.0 * p.z * p.z - 1.0)];
    for (l, y) in harmonics {
        let mut errs = Vec::new();
        for level in 2..=5 {
            let s = sphere(level);
            let sp =
                ScreenedPoisson::new(&s.topo, &s.w, &s.m, t, CholeskyOptions::default()).unwrap();
            // Evaluate the harmonic at the radial projection (vertices are on the sphere).
            let f = column(&s.mesh, y);
            let u = sp.solve(f.as_ref()).unwrap();
            let ll = (l * (l + 1)) as f64;
            let exact = column(&s.mesh, |p| y(p) / (1.0 + t * ll));
            errs.push(l2_err(&s.m, &u, &exact));
        }
        let rates: Vec<f64> = errs.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        eprintln!("l = {l}: errors {errs:?}, rates {rates:.3?}");
        for r in &rates {
            assert!(
                *r > 1.8,
                "l = {l}: convergence rate {r} below second order: {errs:?}"
            );
        }
        assert!(errs[3] < 1e-3, "l = {l}: error at level 5 {}", errs[3]);
    }
}

#[test]
fn solves_many_right_hand_sides_at_once() {
    let s = sphere(3);
    let sp = ScreenedPoisson::new(&s.topo, &s.w, &s.m, 0.05, CholeskyOptions::default()).unwrap();
    let n = s.mesh.n_vertices();
    let f = Mat::from_fn(n, 3, |i, j| s.mesh.positions[i][j]);
    let u = sp.solve(f.as_ref()).unwrap();
    for j in 0..3 {
        let uj = sp.solve(f.col(j).as_mat()).unwrap();
        for i in 0..n {
            assert!((uj[(i, 0)] - u[(i, j)]).abs() <= 1e-14 * (1.0 + u[(i, j)].abs()));
        }
    }
    // Residual of the assembled system: (M + tL)u − Mf.
    let a = sp.matrix();
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..3 {
        let mut worst: f64 = 0.0;
        for c in 0..n {
            let mut au = 0.0;
            for p in cp[c]..cp[c + 1] {
                au += v[p] * u[(ri[p], j)];
            }
            worst = worst.max((au - s.m[c] * f[(c, j)]).abs());
        }
        assert!(worst < 1e-15, "residual {worst}");
    }
}

#[test]
fn poisson_zero_mean_solution() {
    // −Δu = z on the unit sphere: u = z/2 (z already has zero mean), u of zero mean.
    let s = sphere(5);
    let p = Poisson::new(&s.topo, &s.w, &s.m, CholeskyOptions::default()).unwrap();
    // Add a constant to f: the solver must remove its mean.
    let f = column(&s.mesh, |q| q.z + 3.0);
    let u = p.solve(f.as_ref()).unwrap();
    let exact = column(&s.mesh, |q| q.z / 2.0);
    let e = l2_err(&s.m, &u, &exact);
    assert!(e < 2e-3, "error {e}");
    let mean: f64 = (0..s.m.len()).map(|i| s.m[i] * u[(i, 0)]).sum();
    assert!(mean.abs() < 1e-13, "mass-weighted mean {mean}");
    // The discrete equation holds exactly (to rounding): L u = M (f − f̄).
    let l = operators::laplacian(
        &s.topo,
        &Measures::new(&s.mesh, DegeneratePolicy::Error).unwrap(),
    );
    let fbar: f64 =
        (0..s.m.len()).map(|i| s.m[i] * f[(i, 0)]).sum::<f64>() / s.m.iter().sum::<f64>();
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    // The pinned row carries the accumulated rounding of the other rows (its equation holds
    // because the columns of L sum to zero), so compare with the 1-norm of the right-hand side.
    let mut worst: f64 = 0.0;
    let mut b1 = 0.0;
    for c in 0..s.m.len() {
        let lu: f64 = (cp[c]..cp[c + 1]).map(|q| v[q] * u[(ri[q], 0)]).sum();
        let b = s.m[c] * (f[(c, 0)] - fbar);
        b1 += b.abs();
        worst = worst.max((lu - b).abs());
    }
    assert!(worst < 1e-13 * b1, "residual {worst} against |b|_1 = {b1}");
}

#[test]
fn poisson_zero_mean_per_component_and_unreferenced_vertices() {
    // Two disjoint spheres plus one unreferenced vertex.
    let a = Builtin::Icosphere { level: 3 }.mesh();
    let mut positions = a.positions.clone();
    let off = positions.len() as u32;
    positions.extend(
        a.positions
            .iter()
            .map(|p| *p * 2.0 + DVec3::new(5.0, 0.0, 0.0)),
    );
    let mut triangles = a.triangles.clone();
    triangles.extend(a.triangles.iter().map(|t| t.map(|v| v + off)));
    positions.push(DVec3::new(9.0, 9.0, 9.0));
    let s = setup(TriMesh::new(positions, triangles).unwrap(), MassKind::Mixed);
    let n = s.mesh.n_vertices();
    assert_eq!(s.m[n - 1], 0.0);
    let p = Poisson::new(&s.topo, &s.w, &s.m, CholeskyOptions::default()).unwrap();
    let f = column(&s.mesh, |q| q.x * q.x + q.y);
    let u = p.solve(f.as_ref()).unwrap();
    assert_eq!(u[(n - 1, 0)], 0.0);
    for range in [0..off as usize, off as usize..n - 1] {
        let mean: f64 = range.clone().map(|i| s.m[i] * u[(i, 0)]).sum();
        let scale: f64 = range.map(|i| s.m[i] * u[(i, 0)].abs()).sum();
        assert!(mean.abs() < 1e-13 * scale, "component mean {mean}");
    }
    // Screened Poisson pins the unreferenced vertex to 0 as well.
    let sp = ScreenedPoisson::new(&s.topo, &s.w, &s.m, 0.1, CholeskyOptions::default()).unwrap();
    assert_eq!(sp.pinned(), &[n - 1]);
    let u = sp.solve(f.as_ref()).unwrap();
    assert_eq!(u[(n - 1, 0)], 0.0);
    assert!(u.col(0).iter().all(|x| x.is_finite()));
}

#[test]
fn singular_laplacian_is_refused_with_a_typed_error() {
    // A closed surface and one with boundary (Neumann: L is singular there too).
    for mesh in [
        Builtin::Icosphere { level: 5 }.mesh(),
        Builtin::Grid { n: 40 }.mesh(),
    ] {
        let g = setup(mesh, MassKind::Mixed);
        let l = LaplacianPattern::new(&g.topo).assemble(&g.w);
        let r = SpdCholesky::new(&l, CholeskyOptions::default());
        assert!(matches!(r, Err(Error::NotPositiveDefinite { .. })), "{r:?}");
    }
    let s = sphere(3);
    let l = LaplacianPattern::new(&s.topo).assemble(&s.w);
    for kind in [
        FactorKind::Simplicial,
        FactorKind::Supernodal,
        FactorKind::Auto,
    ] {
        let opts = CholeskyOptions {
            kind,
            ..Default::default()
        };
        match SpdCholesky::new(&l, opts) {
            Err(Error::NotPositiveDefinite { details }) => {
                eprintln!("{kind:?}: {details}");
                assert!(details.contains("column/vertex"), "{details}");
            }
            other => panic!("L was factored ({kind:?}): {other:?}"),
        }
    }
    // The typed systems refuse t ≤ 0 and non-positive mass before factoring anything.
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = ScreenedPoisson::new(&s.topo, &s.w, &s.m, t, CholeskyOptions::default());
        assert!(
            matches!(r, Err(Error::InvalidArgument { .. })),
            "t = {t}: {r:?}"
        );
    }
    let mut m = s.m.clone();
    m[17] = 0.0;
    let r = ScreenedPoisson::new(&s.topo, &s.w, &m, 0.1, CholeskyOptions::default());
    match r {
        Err(Error::InvalidArgument { message, .. }) => assert!(message.contains("vertex 17")),
        other => panic!("{other:?}"),
    }
    let r = Poisson::new(&s.topo, &s.w, &m, CholeskyOptions::default());
    assert!(matches!(r, Err(Error::InvalidArgument { .. })));
}

#[test]
fn indefinite_matrix_reports_not_positive_definite() {
    // M − tL with t large is indefinite.
    let s = sphere(3);
    let a = LaplacianPattern::new(&s.topo).assemble_shifted(&s.m, -1.0, &s.w);
    match SpdCholesky::new(&a, CholeskyOptions::default()) {
        Err(Error::NotPositiveDefinite { details }) => {
            assert!(details.contains("non-positive pivot"), "{details}");
            assert!(details.contains("column/vertex"), "{details}");
        }
        other => panic!("{other:?}"),
    }
    // Negative cotan weights that make L indefinite, through the typed system.
    let w: Vec<f64> = s.w.iter().map(|x| -x).collect();
    let r = ScreenedPoisson::new(&s.topo, &w, &s.m, 1.0, CholeskyOptions::default());
    assert!(matches!(r, Err(Error::NotPositiveDefinite { .. })), "{r:?}");
}

#[test]
fn reused_symbolic_factorisation_equals_fresh_one() {
    let s = sphere(4);
    // A second geometry on the same connectivity.
    let moved = s
        .mesh
        .map_positions(|p| DVec3::new(p.x * 1.3, p.y, p.z * 0.7 + 0.1 * p.x * p.y));
    let s2 = setup(moved, MassKind::Mixed);
    let t = 0.02;
    let mut reused =
        ScreenedPoisson::new(&s.topo, &s.w, &s.m, t, CholeskyOptions::default()).unwrap();
    reused.update(&s2.w, &s2.m, t).unwrap();
    let fresh =
        ScreenedPoisson::new(&s2.topo, &s2.w, &s2.m, t, CholeskyOptions::default()).unwrap();
    let n = s.mesh.n_vertices();
    let f = Mat::from_fn(n, 3, |i, j| s2.mesh.positions[i][j]);
    let a = reused.solve(f.as_ref()).unwrap();
    let b = fresh.solve(f.as_ref()).unwrap();
    let mut worst: f64 = 0.0;
    for j in 0..3 {
        for i in 0..n {
            worst = worst.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    assert!(worst < 1e-14, "reused vs fresh differ by {worst}");
    // And the update really changed the system (not a no-op).
    let before = ScreenedPoisson::new(&s.topo, &s.w, &s.m, t, CholeskyOptions::default()).unwrap();
    let c = before.solve(f.as_ref()).unwrap();
    assert!((0..n).any(|i| (c[(i, 0)] - a[(i, 0)]).abs() > 1e-6));
}

#[test]
fn faer_choice_of_factorisation() {
    for (level, supernodal) in [(2, false), (5, true)] {
        let s = sphere(level);
        let sp =
            ScreenedPoisson::new(&s.topo, &s.w, &s.m, 0.1, CholeskyOptions::default()).unwrap();
        let sym = sp.cholesky().symbolic();
        eprintln!(
            "icosphere:{level}: V = {}, supernodal = {}, factor values = {}",
            sym.dim(),
            sym.is_supernodal(),
            sym.factor_len()
        );
        assert_eq!(sym.is_supernodal(), supernodal, "icosphere:{level}");
    }
    // Forced kinds give the same solution.
    let s = sphere(4);
    let f = column(&s.mesh, |p| p.x * p.y);
    let sols: Vec<Mat<f64>> = [FactorKind::Simplicial, FactorKind::Supernodal]
        .into_iter()
        .map(|kind| {
            let opts = CholeskyOptions {
                kind,
                ..Default::default()
            };
            let sp = ScreenedPoisson::new(&s.topo, &s.w, &s.m, 0.1, opts).unwrap();
            assert_eq!(
                sp.cholesky().symbolic().is_supernodal(),
                kind == FactorKind::Supernodal
            );
            sp.solve(f.as_ref()).unwrap()
        })
        .collect();
    let d = (0..s.mesh.n_vertices())
        .map(|i| (sols[0][(i, 0)] - sols[1][(i, 0)]).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-14, "{d}");
}

#[test]
fn non_positive_pivot_names_the_right_column() {
    // A diagonal matrix with one negative entry: the failing column is known exactly.
    let mut d = vec![1.0; 50];
    d[17] = -2.0;
    let a = operators::diagonal(&d);
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        for ordering in [
            hodge::solve::Ordering::Identity,
            hodge::solve::Ordering::Amd,
            hodge::solve::Ordering::NestedDissection,
        ] {
            let opts = CholeskyOptions {
                kind,
                ordering,
                ..Default::default()
            };
            match SpdCholesky::new(&a, opts) {
                Err(Error::NotPositiveDefinite { details }) => {
                    assert!(
                        details.contains("column/vertex 17 "),
                        "{kind:?} {ordering:?}: {details}"
                    );
                    assert!(details.contains("-2e0"), "{details}");
                }
                other => panic!("{other:?}"),
            }
        }
    }
}

#[test]
fn heat_diffusion_of_a_spherical_harmonic() {
    // exp(−TΔ_S) z = e^{−2T} z on the unit sphere; backward Euler gives (1 + 2T/n)^{−n} z plus
    // the spatial error, so the error against e^{−2T} falls like 1/n until the spatial error.
    let s = sphere(5);
    let total = 0.5;
    let f = column(&s.mesh, |p| p.z);
    let mut errs = Vec::new();
    for n in [5usize, 10, 20, 40] {
        let sp = ScreenedPoisson::new(
            &s.topo,
            &s.w,
            &s.m,
            total / n as f64,
            CholeskyOptions::default(),
        )
        .unwrap();
        let u = sp.heat_diffusion(f.as_ref(), n).unwrap();
        let euler = column(&s.mesh, |p| {
            p.z * (1.0 + 2.0 * total / n as f64).powi(-(n as i32))
        });
        let exact = column(&s.mesh, |p| p.z * (-2.0 * total).exp());
        assert!(
            l2_err(&s.m, &u, &euler) < 1e-4,
            "n = {n}: discrete vs backward Euler"
        );
        errs.push(l2_err(&s.m, &u, &exact));
    }
    eprintln!("heat diffusion errors against exp(-2T) z: {errs:?}");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(ratio > 1.8 && ratio < 2.2, "first order in time: {errs:?}");
    }
}
