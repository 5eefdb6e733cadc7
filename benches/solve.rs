//! One backward-Euler step (M + τL)X = MX with three right-hand sides on spot subdivided to
//! 375k and 1.5M triangles (symbolic analysis, numeric factorisation, solve), and k = 20
//! eigenpairs at 375k. One thread, to compare with the single-threaded CHOLMOD numbers of
//! issue 6. Skips when the shared meshes are absent.

mod common;
use criterion::{Criterion, criterion_group, criterion_main};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::operators::{MassKind, cotan_weights, mass_diagonal};
use hodge::solve::{CholeskyOptions, SpdCholesky, SymbolicAnalysis};
use hodge::spectrum::{SpectrumOptions, eigenpairs};
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn bench(c: &mut Criterion) {
    let Some(mut mesh) = common::spot("benches/solve") else {
        return;
    };
    // Dense kernels (the Lanczos orthogonalisation) on one thread too.
    faer::set_global_parallelism(faer::Par::Seq);
    let opts = CholeskyOptions {
        threads: 1,
        ..Default::default()
    };
    for level in 1..=4 {
        mesh = midpoint_subdivide(&mesh, None);
        if level < 3 {
            continue;
        }
        let nf = mesh.n_faces();
        // As the peers' script: t = 1e-3 × total area.
        let common::McfSystem {
            topo,
            w,
            m,
            tau,
            pattern,
            a,
            rhs,
        } = common::mcf_system(&mesh);
        let sym = SymbolicAnalysis::new(&a, opts).unwrap();
        eprintln!(
            "spot {nf} triangles: V = {}, nnz(A) = {}, supernodal = {}, factor values = {}",
            mesh.n_vertices(),
            a.val().len(),
            sym.is_supernodal(),
            sym.factor_len()
        );
        let mut g = c.benchmark_group(format!("backward_euler_{nf}"));
        g.sample_size(10);
        g.warm_up_time(Duration::from_secs(1));
        g.bench_function("symbolic", |b| {
            b.iter(|| SymbolicAnalysis::new(&a, opts).unwrap())
        });
        let mut chol = SpdCholesky::with_symbolic(sym.clone(), &a).unwrap();
        g.bench_function("numeric", |b| b.iter(|| chol.refactor(&a).unwrap()));
        g.bench_function("solve_3rhs", |b| {
            b.iter(|| {
                let mut x = rhs.clone();
                chol.solve_in_place(x.as_mut());
                x
            })
        });
        // A whole MCF step from positions: measures, weights, mass, refill, refactor, solve.
        let mut mat = a.clone();
        g.bench_function("mcf_step_total", |b| {
            b.iter(|| {
                let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                let w = cotan_weights(&topo, &meas);
                let m = mass_diagonal(&mesh, &meas, MassKind::Mixed);
                pattern.refill_shifted(&m, tau, &w, &mut mat);
                chol.refactor(&mat).unwrap();
                let mut x =
                    faer::Mat::from_fn(mesh.n_vertices(), 3, |i, j| m[i] * mesh.positions[i][j]);
                chol.solve_in_place(x.as_mut());
                x
            })
        });
        g.finish();
        if level == 3 {
            let mut g = c.benchmark_group(format!("eigenpairs_{nf}"));
            g.sample_size(10);
            g.warm_up_time(Duration::from_secs(1));
            let sopts = SpectrumOptions {
                cholesky: opts,
                ..Default::default()
            };
            g.bench_function("k20", |b| {
                b.iter(|| eigenpairs(&topo, &w, &m, 20, sopts).unwrap())
            });
            g.finish();
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
