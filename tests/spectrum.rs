//! Eigenpairs of L φ = λ M φ by shift-invert block Lanczos.
mod common;

use hodge::mesh::builtin::Builtin;
use hodge::operators::MassKind;
use hodge::spectrum::{SpectrumOptions, laplacian_spectrum};

fn sphere_spectrum(level: u32, k: usize) -> hodge::spectrum::Spectrum {
    let mesh = Builtin::Icosphere { level }.mesh();
    laplacian_spectrum(&mesh, k, MassKind::Mixed, SpectrumOptions::default()).unwrap()
}

#[test]
fn icosphere5_spherical_harmonic_eigenvalues() {
    // Unit sphere: λ = l(l+1) with multiplicity 2l+1: 0, 2 (×3), 6 (×5), 12 (×7), 20 (×9).
    let s = sphere_spectrum(5, 25);
    let ev = &s.eigenvalues;
    eprintln!("eigenvalues {ev:?}");
    assert!(ev[0].abs() < 1e-10, "λ0 = {}", ev[0]);
    let mut start = 1;
    let mut worst: f64 = 0.0;
    for l in 1..=4usize {
        let exact = (l * (l + 1)) as f64;
        let mult = 2 * l + 1;
        for e in &ev[start..start + mult] {
            worst = worst.max((e - exact).abs() / exact);
        }
        // Multiplicities exact: 2l+1 values in a cluster separated from its neighbours by
        // gaps. Inside the cluster the icosahedral symmetry splits l = 3 into 3 + 4 and
        // l = 4 into 4 + 5 equal values (spread ~1e-4 relative, below the discretisation
        // error); l = 1 and l = 2 stay exactly degenerate.
        let spread = ev[start + mult - 1] - ev[start];
        let allowed = if l <= 2 { 1e-9 } else { 1e-3 };
        assert!(spread < allowed * exact, "l = {l}: cluster spread {spread}");
        if start + mult < ev.len() {
            let gap = ev[start + mult] - ev[start + mult - 1];
            assert!(
                gap > 0.2 * exact,
                "l = {l}: no gap after the cluster ({gap})"
            );
        }
        let gap_before = ev[start] - ev[start - 1];
        assert!(
            gap_before > 0.5,
            "l = {l}: no gap before the cluster ({gap_before})"
        );
        start += mult;
    }
    eprintln!("max relative error over l = 1..4: {worst:.3e}");
    assert!(worst < 2e-3, "max relative error {worst}");
}

#[test]
fn eigenvectors_are_m_orthonormal_with_small_residuals() {
    let mesh = Builtin::Icosphere { level: 4 }.mesh();
    let topo = hodge::topology::Topology::new(&mesh);
    let meas = hodge::geometry::Measures::new(&mesh, Default::default()).unwrap();
    let m = hodge::operators::mass_diagonal(&mesh, &meas, MassKind::Mixed);
    let s = laplacian_spectrum(&mesh, 16, MassKind::Mixed, SpectrumOptions::default()).unwrap();
    let phi = &s.eigenvectors;
    let mut worst: f64 = 0.0;
    for a in 0..16 {
        for b in 0..16 {
            let g: f64 = (0..m.len()).map(|i| phi[(i, a)] * m[i] * phi[(i, b)]).sum();
            let target = if a == b { 1.0 } else { 0.0 };
            worst = worst.max((g - target).abs());
        }
    }
    assert!(worst < 1e-10, "|ΦᵀMΦ − I| = {worst}");
    // Residuals ‖Lφ − λMφ‖ against the size of λMφ.
    for (j, r) in s.residuals.iter().enumerate() {
        let scale: f64 = (0..m.len())
            .map(|i| (s.eigenvalues[j] * m[i] * phi[(i, j)]).powi(2))
            .sum::<f64>()
            .sqrt()
            .max(1e-3);
        assert!(r / scale < 1e-6, "pair {j}: residual {r} (scale {scale})");
    }
    // Independent check of the eigen-equation for one pair, with L assembled separately.
    let l = hodge::operators::laplacian(&topo, &meas);
    let j = 5;
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut r2 = 0.0;
    for c in 0..m.len() {
        let lphi: f64 = (cp[c]..cp[c + 1]).map(|p| v[p] * phi[(ri[p], j)]).sum();
        r2 += (lphi - s.eigenvalues[j] * m[c] * phi[(c, j)]).powi(2);
    }
    assert!((r2.sqrt() - s.weak_residuals[j]).abs() < 1e-12);
}

/// Every requested pair meets the per-pair relative tolerance, the last ones as well as the
/// first (they were compared with the largest θ before, and left up to 10³ times less
/// converged), and the residual reported is ρ_j = ‖(L − σM)⁻¹(Lφ_j − λ_j Mφ_j)‖_M,
/// recomputed here with an independent factorisation.
#[test]
fn every_pair_meets_its_own_tolerance() {
    for mesh in [
        Builtin::Torus { n: 64, m: 32 }.mesh(),
        Builtin::Icosphere { level: 5 }.mesh(),
    ] {
        let opts = SpectrumOptions::default();
        let s = laplacian_spectrum(&mesh, 20, MassKind::Mixed, opts).unwrap();
        eprintln!("ρ = {:?}", s.residuals);
        eprintln!("weak = {:?}", s.weak_residuals);
        for (j, r) in s.residuals.iter().enumerate() {
            assert!(*r <= opts.tolerance, "pair {j}: ρ = {r:e}");
        }
        let topo = hodge::topology::Topology::new(&mesh);
        let meas = hodge::geometry::Measures::new(&mesh, Default::default()).unwrap();
        let m = hodge::operators::mass_diagonal(&mesh, &meas, MassKind::Mixed);
        let l = hodge::operators::laplacian(&topo, &meas);
        let n = m.len();
        // K = L − σM, dense solve of K x = r for the last pair.
        let mut k = faer::Mat::<f64>::zeros(n, n);
        let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
        for c in 0..n {
            for p in cp[c]..cp[c + 1] {
                k[(ri[p], c)] += v[p];
            }
            k[(c, c)] -= s.shift * m[c];
        }
        let j = 19;
        let phi = s.eigenvectors.col(j);
        let rj = faer::Mat::from_fn(n, 1, |c, _| {
            let lphi: f64 = (cp[c]..cp[c + 1]).map(|p| v[p] * phi[ri[p]]).sum();
            lphi - s.eigenvalues[j] * m[c] * phi[c]
        });
        if n <= 3000 {
            let x = faer::prelude::Solve::solve(&k.llt(faer::Side::Lower).unwrap(), &rj);
            let rho: f64 = (0..n).map(|i| m[i] * x[(i, 0)].powi(2)).sum::<f64>().sqrt();
            assert!(
                (rho - s.residuals[j]).abs() <= 1e-3 * s.residuals[j] + 1e-15,
                "ρ recomputed {rho:e}, reported {:e}",
                s.residuals[j]
            );
        }
    }
}

#[test]
fn small_meshes_use_the_dense_path_and_agree() {
    // icosphere:2 (162 vertices) is solved densely, icosphere:3 by Lanczos; l = 1 agrees.
    let a = sphere_spectrum(2, 4);
    assert!(a.eigenvalues[0].abs() < 1e-10);
    for j in 1..4 {
        assert!((a.eigenvalues[j] - 2.0).abs() < 1e-4, "{:?}", a.eigenvalues);
    }
    let b = sphere_spectrum(3, 10);
    for j in 1..4 {
        assert!((b.eigenvalues[j] - 2.0).abs() < 1e-5, "{:?}", b.eigenvalues);
    }
    assert!((b.eigenvalues[4] - 6.0).abs() < 0.05);
}

#[test]
fn bad_arguments_are_refused() {
    let mesh = Builtin::Icosphere { level: 2 }.mesh();
    for k in [0, 10_000] {
        let r = laplacian_spectrum(&mesh, k, MassKind::Mixed, SpectrumOptions::default());
        assert!(
            matches!(r, Err(hodge::Error::InvalidArgument { .. })),
            "k = {k}"
        );
    }
    let opts = SpectrumOptions {
        shift: Some(0.5),
        ..Default::default()
    };
    let r = laplacian_spectrum(&mesh, 3, MassKind::Mixed, opts);
    assert!(matches!(r, Err(hodge::Error::InvalidArgument { .. })));
}

#[test]
fn spot_spectrum_if_available() {
    let Some(dir) = common::shared_meshes("spot_spectrum_if_available") else {
        return;
    };
    let mesh = hodge::io::load(dir.join("spot.obj").to_str().unwrap())
        .unwrap()
        .mesh;
    let s = laplacian_spectrum(&mesh, 20, MassKind::Mixed, SpectrumOptions::default()).unwrap();
    // Closed and connected: one zero eigenvalue, then positive ones, ascending.
    assert!(s.eigenvalues[0].abs() < 1e-9, "{:?}", s.eigenvalues);
    assert!(s.eigenvalues[1] > 1e-3);
    assert!(s.eigenvalues.windows(2).all(|w| w[0] <= w[1]));
}
