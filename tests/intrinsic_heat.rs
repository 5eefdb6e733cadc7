//! The maximum principle of one implicit heat step, $(M + tL)u = Mu_0$ (issue 18): with the
//! cotan L of a mesh with strongly obtuse triangles a nonnegative start gives a negative value;
//! with the intrinsic Delaunay (and robust) L it cannot, since every off-diagonal entry of
//! $M + tL$ is then $\le 0$ and the matrix is diagonally dominant (an M-matrix, whose inverse is
//! entrywise nonnegative).
mod common;

use hodge::Surface;
use hodge::operators::{MassKind, SparseMatrix};
use hodge::solve::ScreenedPoisson;

/// The most negative off-diagonal weight $w_{ij} = -L_{ij}$ and its (row, column).
fn most_negative_weight(l: &SparseMatrix) -> (f64, usize, usize) {
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut best = (f64::INFINITY, 0, 0);
    for j in 0..l.ncols() {
        for q in cp[j]..cp[j + 1] {
            if ri[q] != j && -v[q] < best.0 {
                best = (-v[q], ri[q], j);
            }
        }
    }
    best
}

/// u after one step from the start `u0`, and its minimum relative to its maximum.
fn heat_step(l: &SparseMatrix, mass: &[f64], t: f64, u0: &[f64]) -> (Vec<f64>, f64) {
    let s = ScreenedPoisson::from_matrix(l, mass, t, &[], Default::default()).unwrap();
    let f = faer::Mat::from_fn(u0.len(), 1, |i, _| u0[i]);
    let u = s.solve(f.as_ref()).unwrap();
    let u: Vec<f64> = (0..u0.len()).map(|i| u[(i, 0)]).collect();
    let max = u.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = u.iter().cloned().fold(f64::INFINITY, f64::min);
    (u, min / max)
}

fn delta(n: usize, i: usize) -> Vec<f64> {
    let mut u = vec![0.0; n];
    u[i] = 1.0;
    u
}

/// Surfaces with obtuse triangles: the jittered grid (always), spot and fandisk (when the
/// shared meshes are there).
fn meshes() -> Vec<(String, Surface)> {
    let mut v = vec![(
        "jittered grid 16".to_string(),
        Surface::new(common::jittered_grid(16), Default::default()).unwrap(),
    )];
    if let Some(dir) = common::shared_meshes("intrinsic_heat") {
        for name in ["spot.obj", "fandisk.obj"] {
            let p = dir.join(name);
            v.push((
                name.to_string(),
                Surface::load(p.to_str().unwrap(), Default::default()).unwrap(),
            ));
        }
    }
    v
}

#[test]
fn cotan_heat_step_goes_negative_intrinsic_delaunay_does_not() {
    for (name, s) in meshes() {
        let n = s.mesh().n_vertices();
        let idt = s.intrinsic_delaunay().unwrap();
        assert!(
            idt.n_flips > 0,
            "{name}: no flip, the test would prove nothing"
        );
        // The cotan L has a negative weight; start the heat at one end of the worst edge.
        let (w, i, j) = most_negative_weight(s.laplacian());
        assert!(w < 0.0, "{name}: no negative cotan weight");
        // t small against the edge's scale, so that the first-order term -t w/m_j dominates.
        let area: f64 = s.mass_diagonal(MassKind::Barycentric).iter().sum();
        let t = 1e-4 * area / n as f64;
        for mass_kind in [MassKind::Mixed, MassKind::Barycentric] {
            let m = s.mass_diagonal(mass_kind);
            for start in [i, j] {
                let (_, rel) = heat_step(s.laplacian(), m, t, &delta(n, start));
                eprintln!("{name} ({mass_kind}): cotan heat from {start}: min/max = {rel:e}");
                assert!(
                    rel < -1e-6,
                    "{name} ({mass_kind} mass): cotan heat from vertex {start} stays ≥ {rel:e}·max"
                );
            }
        }
        // The intrinsic Delaunay L: every weight ≥ -tolerance·scale, and no negative value
        // beyond rounding, from the same starts, at this t and at large ones, and from a
        // nonnegative random-ish start.
        let (wmin, _, _) = most_negative_weight(&idt.laplacian);
        assert!(
            wmin >= -hodge::intrinsic::DELAUNAY_TOLERANCE,
            "{name}: intrinsic weight {wmin}"
        );
        let bumpy: Vec<f64> = (0..n).map(|k| ((k * 7919) % 101) as f64 / 100.0).collect();
        for tt in [t, 1e2 * t, 1e4 * t] {
            for u0 in [delta(n, i), delta(n, j), bumpy.clone()] {
                let (u, rel) = heat_step(&idt.laplacian, &idt.mass, tt, &u0);
                eprintln!("{name}: intrinsic Delaunay t = {tt:e}: min/max = {rel:e}");
                assert!(
                    rel > -1e-12,
                    "{name}: intrinsic Delaunay heat step went to {rel:e}·max at t = {tt:e}"
                );
                // Heat is conserved: Σ M u = Σ M u0 (L1 = 0).
                let total: f64 = u.iter().zip(&idt.mass).map(|(a, b)| a * b).sum();
                let total0: f64 = u0.iter().zip(&idt.mass).map(|(a, b)| a * b).sum();
                assert!((total - total0).abs() <= 1e-10 * total0, "{name}");
            }
        }
        // The robust Laplacian (tufted cover, mollified) keeps the principle too.
        let r = s.robust_laplacian().unwrap();
        for u0 in [delta(n, i), delta(n, j)] {
            let (_, rel) = heat_step(&r.laplacian, &r.mass, t, &u0);
            assert!(rel > -1e-12, "{name}: robust heat step went to {rel:e}·max");
        }
    }
}
