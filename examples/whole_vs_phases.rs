//! Where a whole `hodge curvature` / `hodge export` process spends its time that the phase
//! benchmarks do not see (issue 20): `whole_vs_phases <mesh> [rounds]` runs the CLI's sequence
//! in this one process `rounds` times (default 3) and prints, per round, the time of each step:
//! read, surface (topology + measures), curvature (L, M, HN, H, K, κ, normals, diagnostics),
//! summary, L and M for export, and the teardown (dropping everything). Round 1 is what a fresh
//! process pays (memory written for the first time); later rounds are what criterion's repeated
//! samples see (the allocator hands the same memory out again). Run it as
//! `RAYON_NUM_THREADS=1 /usr/bin/time -f '%e s %M KB' target/release/examples/whole_vs_phases
//! spot_s4.obj 1` beside `hodge curvature spot_s4.obj --json` to see the start-up and exit
//! share as well (the process's wall time minus the sum printed here).
use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::operators::MassKind;
use std::hint::black_box;
use std::time::Instant;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = a.get(1).expect("usage: whole_vs_phases <mesh> [rounds]");
    let rounds: usize = a.get(2).map_or(3, |r| r.parse().expect("rounds"));
    println!("round  read  surface  curvature  summary  L+M(export)  teardown  total  (ms)");
    for round in 1..=rounds {
        let all = Instant::now();
        let t = Instant::now();
        let loaded = hodge::io::load(path).expect("mesh");
        let read = ms(t);
        let t = Instant::now();
        let surface = Surface::from_loaded(loaded, DegeneratePolicy::Error).expect("surface");
        let build = ms(t);
        let t = Instant::now();
        black_box(surface.curvature(MassKind::Mixed).expect("curvature"));
        let curv = ms(t);
        let t = Instant::now();
        black_box(surface.curvature_summary(MassKind::Mixed).expect("summary"));
        let summary = ms(t);
        let t = Instant::now();
        black_box(surface.laplacian());
        black_box(surface.star0(MassKind::Mixed));
        let export = ms(t);
        let t = Instant::now();
        drop(surface);
        let teardown = ms(t);
        println!(
            "{round:>5} {read:>5.0} {build:>8.0} {curv:>10.0} {summary:>8.0} {export:>12.0} \
             {teardown:>9.0} {:>6.0}",
            ms(all)
        );
    }
}
