//! The solver half of the side-by-side comparison with `../shared/anchors/bench_anchors.py`
//! (see `benches/run_anchors.sh`): one backward-Euler step (M + tL)X = MV with three
//! right-hand sides and t = 1e-3 × area, as the peers' script does it, and the 20 smallest
//! eigenpairs of Lφ = λMφ up to 400k triangles. Reads the same mesh files as the peers from
//! `$HODGE_ANCHOR_MESHES`; single-threaded like them. Criterion groups are `anchors_<mesh>`,
//! as in `benches/anchors.rs`, so that `benches/compare_anchors.py` finds both.
mod common;
use criterion::{Criterion, criterion_group, criterion_main};
use hodge::solve::{CholeskyOptions, SpdCholesky, SymbolicAnalysis};
use hodge::spectrum::{SpectrumOptions, eigenpairs};
use std::path::PathBuf;
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

/// The peers' script skips eigsh above this many faces.
const EIGS_MAX_FACES: usize = 400_000;

fn meshes() -> Vec<PathBuf> {
    let Some(dir) = std::env::var_os("HODGE_ANCHOR_MESHES") else {
        eprintln!(
            "SKIPPED benches/anchors_solve: set HODGE_ANCHOR_MESHES (see benches/run_anchors.sh)"
        );
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == "obj"));
    v.sort_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0));
    v
}

fn bench(c: &mut Criterion) {
    // Single-threaded like the peers: the whole bench runs on a one-thread global pool.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
    faer::set_global_parallelism(faer::Par::Seq);
    let opts = CholeskyOptions {
        threads: 1,
        ..Default::default()
    };
    for path in meshes() {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mesh = hodge::io::load(path.to_str().unwrap()).unwrap().mesh;
        {
            let common::McfSystem {
                topo, w, m, a, rhs, ..
            } = common::mcf_system(&mesh);
            let mut g = c.benchmark_group(format!("anchors_{stem}"));
            g.sample_size(10);
            g.warm_up_time(Duration::from_secs(1));
            g.measurement_time(Duration::from_secs(5));
            g.bench_function("mcf_symbolic", |b| {
                b.iter(|| SymbolicAnalysis::new(&a, opts).unwrap())
            });
            let mut chol = SpdCholesky::new(&a, opts).unwrap();
            g.bench_function("mcf_numeric", |b| b.iter(|| chol.refactor(&a).unwrap()));
            g.bench_function("mcf_solve", |b| {
                b.iter(|| {
                    let mut x = rhs.clone();
                    chol.solve_in_place(x.as_mut());
                    x
                })
            });
            // Everything SciPy's spsolve does from A and B: analysis, factorisation, solve.
            g.bench_function("mcf_step", |b| {
                b.iter(|| {
                    let chol = SpdCholesky::new(&a, opts).unwrap();
                    let mut x = rhs.clone();
                    chol.solve_in_place(x.as_mut());
                    x
                })
            });
            if mesh.n_faces() <= EIGS_MAX_FACES {
                let sopts = SpectrumOptions {
                    cholesky: opts,
                    ..Default::default()
                };
                g.bench_function("eigs20", |b| {
                    b.iter(|| eigenpairs(&topo, &w, &m, 20, sopts).unwrap())
                });
            }
            g.finish();
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
