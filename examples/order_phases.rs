//! Timing driver (not a benchmark): `order_phases <mesh> [reps]` splits faer's symbolic
//! Cholesky analysis of the MCF matrix M + τL (τ = 1e-3 × area) into the AMD ordering and the
//! rest (permutation, elimination tree, column counts, supernodes: timed by handing faer the
//! AMD permutation as a custom ordering), and compares with hodge's nested dissection
//! ([`hodge::solve::Ordering::NestedDissection`]): ordering time, symbolic time, factor size,
//! numeric factorisation and a 3-column solve. One thread throughout; prints the minimum on-CPU
//! time over `reps` runs (default 3). A third argument picks one part only: `nd` (the ordering),
//! `q` (its factor size and flops), `split` (faer's own analysis after it, piece by piece).
use faer::Side;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
use hodge::solve::{CholeskyOptions, Ordering, SpdCholesky, SymbolicAnalysis};
use hodge::topology::Topology;
use std::hint::black_box;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

/// On-CPU time of this thread (ns) from /proc/thread-self/schedstat: unlike wall time it does
/// not count waiting for a core on a shared machine.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// The minimum over `reps` runs of the on-CPU time (ms), with the last result.
fn min_time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let c = cpu_ns();
        let r = black_box(f());
        best = best.min((cpu_ns() - c) as f64 * 1e-6);
        out = Some(r);
    }
    (best, out.unwrap())
}

/// Multiply-adds of the factorisation: the sum over columns of (column count)^2.
fn flops(sym: &faer::sparse::linalg::cholesky::SymbolicCholesky<usize>) -> f64 {
    use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
    match sym.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => (0..s.n_supernodes())
            .map(|k| {
                let w = s.supernode_end()[k] - s.supernode_begin()[k];
                let m = w + s.supernode(k).pattern().len();
                (0..w).map(|i| ((m - i) as f64).powi(2)).sum::<f64>()
            })
            .sum(),
        SymbolicCholeskyRaw::Simplicial(s) => {
            let cp = s.col_ptr();
            (0..s.nrows())
                .map(|j| ((cp[j + 1] - cp[j]) as f64).powi(2))
                .sum()
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: order_phases <mesh> [reps]");
    let reps: usize = args.get(2).map_or(3, |s| s.parse().unwrap());
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
    faer::set_global_parallelism(faer::Par::Seq);

    let mesh = hodge::io::load(path).expect("mesh").mesh;
    let topo = Topology::new(&mesh);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let w = cotan_weights(&topo, &meas);
    let m = mass_diagonal(&mesh, &meas, MassKind::Mixed);
    let tau = 1e-3 * meas.total_area();
    let a = LaplacianPattern::new(&topo).assemble_shifted(&m, tau, &w);
    let n = a.nrows();
    let nnz = a.symbolic().row_idx().len();
    println!("{path}: n = {n}, nnz = {nnz}, faces = {}", mesh.n_faces());

    if args.get(3).is_some_and(|s| s == "nd") {
        // Only the nested-dissection ordering (for profiling it).
        let (t_nd, _) = min_time(reps, || hodge::solve::nested_dissection(a.symbolic()));
        println!("nested dissection order {t_nd:.1} ms");
        return;
    }
    if args.get(3).is_some_and(|s| s == "split") {
        // faer's own symbolic work after the nested-dissection ordering, piece by piece (what
        // hodge's 32-bit analysis replaces, except the supernodal structure), and whole with
        // 32- and 64-bit indices.
        use faer::sparse::linalg::cholesky::{simplicial, supernodal};
        use faer::sparse::utils::permute_self_adjoint_to_unsorted;
        use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
        let nd = hodge::solve::nested_dissection(a.symbolic());
        let mut inv = vec![0usize; n];
        for (k, &i) in nd.iter().enumerate() {
            inv[i] = k;
        }
        let p = PermRef::new_checked(&nd, &inv, n);
        let mut cp = vec![0usize; n + 1];
        let mut ri = vec![0usize; nnz];
        let mut vals = vec![0.0f64; nnz];
        let (t_perm, _) = min_time(reps, || {
            let src: SparseColMatRef<'_, usize, f64> = a.as_ref();
            permute_self_adjoint_to_unsorted(
                &mut vals,
                &mut cp,
                &mut ri,
                src,
                p,
                Side::Lower,
                Side::Upper,
                MemStack::new(&mut MemBuffer::new(
                    faer::dyn_stack::StackReq::new::<usize>(n),
                )),
            );
        });
        let up = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &cp, None, &ri[..cp[n]]);
        let mut etree = vec![0isize; n];
        let mut cc = vec![0usize; n];
        let (t_pre, _) = min_time(reps, || {
            let mut buf = MemBuffer::new(faer::dyn_stack::StackReq::new::<usize>(n));
            simplicial::prefactorize_symbolic_cholesky(
                &mut etree,
                &mut cc,
                up,
                MemStack::new(&mut buf),
            );
        });
        let (t_both, s) = min_time(reps, || {
            let mut buf = MemBuffer::new(faer::dyn_stack::StackReq::new::<usize>(n));
            let et = simplicial::prefactorize_symbolic_cholesky(
                &mut etree,
                &mut cc,
                up,
                MemStack::new(&mut buf),
            );
            let mut buf = MemBuffer::new(
                supernodal::factorize_supernodal_symbolic_cholesky_scratch::<usize>(n),
            );
            supernodal::factorize_supernodal_symbolic_cholesky(
                up,
                et,
                &cc,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .unwrap()
        });
        let t_sup = t_both - t_pre;
        {
            let cp32: Vec<u32> = a.symbolic().col_ptr().iter().map(|&x| x as u32).collect();
            let ri32: Vec<u32> = a.symbolic().row_idx().iter().map(|&x| x as u32).collect();
            let a32 = SymbolicSparseColMatRef::new_checked(n, n, &cp32, None, &ri32);
            let f32_: Vec<u32> = nd.iter().map(|&x| x as u32).collect();
            let i32_: Vec<u32> = inv.iter().map(|&x| x as u32).collect();
            let p32 = PermRef::new_checked(&f32_, &i32_, n);
            let (t32, _) = min_time(reps, || {
                factorize_symbolic_cholesky(
                    a32,
                    Side::Lower,
                    SymmetricOrdering::Custom(p32),
                    CholeskySymbolicParams::default(),
                )
                .unwrap()
            });
            let (t64, _) = min_time(reps, || {
                factorize_symbolic_cholesky(
                    a.symbolic(),
                    Side::Lower,
                    SymmetricOrdering::Custom(p),
                    CholeskySymbolicParams::default(),
                )
                .unwrap()
            });
            println!("faer rest after ND: u32 {t32:.1} ms, usize {t64:.1} ms");
        }
        println!(
            "after ND: permute {t_perm:.1} ms, etree+colcounts {t_pre:.1} ms, supernodal {t_sup:.1} ms, L nnz {}, supernodes {}",
            cc.iter().sum::<usize>(),
            s.n_supernodes()
        );
        return;
    }
    if args.get(3).is_some_and(|s| s == "q") {
        // Only the quality of the nested-dissection ordering: factor size and flops.
        let (t_nd, nd) = min_time(reps, || hodge::solve::nested_dissection(a.symbolic()));
        let mut inv = vec![0usize; n];
        for (k, &i) in nd.iter().enumerate() {
            inv[i] = k;
        }
        let p = PermRef::new_checked(&nd, &inv, n);
        let sym = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(p),
            CholeskySymbolicParams::default(),
        )
        .unwrap();
        println!(
            "ND order {t_nd:.1} ms, factor_len {}, flops {:.3e}",
            sym.len_val(),
            flops(&sym)
        );
        return;
    }
    // AMD ordering alone, as faer's factorize_symbolic_cholesky calls it.
    let (t_amd, (fwd, inv)) = min_time(reps, || {
        let mut fwd = vec![0usize; n];
        let mut inv = vec![0usize; n];
        let mut buf = MemBuffer::new(amd::order_maybe_unsorted_scratch::<usize>(n, nnz));
        amd::order_maybe_unsorted(
            &mut fwd,
            &mut inv,
            a.symbolic(),
            amd::Control::default(),
            MemStack::new(&mut buf),
        )
        .unwrap();
        (fwd, inv)
    });
    let params = CholeskySymbolicParams::default();
    let (t_sym_amd, _) = min_time(reps, || {
        factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
            .unwrap()
    });
    // faer's symbolic analysis after a given permutation (what remains once it is ordered).
    let with_perm = |fwd: &[usize], inv: &[usize]| {
        let p = PermRef::new_checked(fwd, inv, n);
        factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(p),
            params,
        )
        .unwrap()
    };
    let (t_rest_amd, sym_amd) = min_time(reps, || with_perm(&fwd, &inv));
    println!(
        "faer symbolic (AMD) {t_sym_amd:.1} ms = AMD order {t_amd:.1} ms + rest {t_rest_amd:.1} ms (rest timed with Custom(AMD perm))"
    );

    let (t_nd, nd) = min_time(reps, || hodge::solve::nested_dissection(a.symbolic()));
    let mut nd_inv = vec![0usize; n];
    for (k, &i) in nd.iter().enumerate() {
        nd_inv[i] = k;
    }
    let (t_rest_nd, sym_nd) = min_time(reps, || with_perm(&nd, &nd_inv));
    println!("nested dissection order {t_nd:.1} ms + rest {t_rest_nd:.1} ms");
    println!(
        "factorisation flops (sum of squared column counts): AMD {:.3e}, ND {:.3e}",
        flops(&sym_amd),
        flops(&sym_nd)
    );

    let rhs = faer::Mat::from_fn(n, 3, |i, j| m[i] * mesh.positions[i][j]);
    let mut results = Vec::new();
    for ordering in [Ordering::Amd, Ordering::NestedDissection] {
        let opts = CholeskyOptions {
            ordering,
            threads: 1,
            ..Default::default()
        };
        let (t_sym, sym) = min_time(reps, || SymbolicAnalysis::new(&a, opts).unwrap());
        let mut chol = SpdCholesky::with_symbolic(sym.clone(), &a).unwrap();
        let (t_num, _) = min_time(reps, || chol.refactor(&a).unwrap());
        let (t_solve, x) = min_time(reps, || {
            let mut x = rhs.clone();
            chol.solve_in_place(x.as_mut());
            x
        });
        let (t_step, _) = min_time(reps, || {
            let c = SpdCholesky::new(&a, opts).unwrap();
            let mut x = rhs.clone();
            c.solve_in_place(x.as_mut());
            x
        });
        println!(
            "{ordering:?}: symbolic {t_sym:.1} ms, numeric {t_num:.1} ms, solve {t_solve:.1} ms, step {t_step:.1} ms, factor_len {}, supernodal {}",
            sym.factor_len(),
            sym.is_supernodal()
        );
        results.push(x);
    }
    let diff = (&results[0] - &results[1]).norm_l2() / results[0].norm_l2();
    println!("relative difference of the solutions: {diff:.2e}");
}
