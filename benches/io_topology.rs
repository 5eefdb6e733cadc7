//! Reading OBJ and building the topology on spot.obj and on spot subdivided 1:4 to about
//! 94 k, 375 k and 1.5 M triangles (made here, written to a temporary OBJ, then read back).
//!
//! Groups: `read_obj` (the fast parallel reader, all threads), `read_obj_1thread` (the same on
//! a one-thread pool, to compare with single-threaded tools), `read_obj_tobj` (the tobj
//! reference reader), `topology` (`Topology::new`), `read_and_topology` (what `hodge info`
//! pays before its report). Skips, saying so, when the shared meshes are absent.
//!
//! Measured 2026-12-14 on the project's 2-core machine while other engineers' builds ran
//! (load average 3.5-4.5), so every wall time is inflated: tobj, quoted at ~570 ms for 1.5 M
//! triangles on a quiet machine, took 1162 ms here (a factor of ~2.0). Median wall times:
//!
//! | triangles | read_obj | read_obj_1thread | read_obj_tobj | topology | read_and_topology |
//! |---|---|---|---|---|---|
//! | 5 856 (spot) | 0.81 ms | 0.82 ms | 3.25 ms | 0.95 ms | 1.83 ms |
//! | 93 696 | 10.4 ms | 11.1 ms | 34.0 ms | 10.0 ms | 22.6 ms |
//! | 374 784 | 37.2 ms | 66.4 ms | 238 ms | 44.0 ms | 94.8 ms |
//! | 1 499 136 | 173 ms | 239 ms | 1162 ms | 320 ms | 372 ms |
//!
//! (The isolated `topology` figure at 1.5 M is the noisiest: inside `read_and_topology` the
//! same step took ~200 ms; one-thread A/B runs of `Topology::new` alone gave 195 ms.)
//! read + topology at 1.5 M triangles is 0.32 of tobj's read alone in the same run; scaled by
//! tobj's quiet-machine time that is ~180 ms, against gpytoolbox `read_mesh`'s 547 ms and
//! libigl `read_triangle_mesh`'s 2441 ms (the reference points). The written OBJ is
//! 69 MB (shortest round-trip coordinates).

mod common;

use criterion::{BenchmarkId, Criterion};
use hodge::io::obj;
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::topology::Topology;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn meshes_dir() -> Option<PathBuf> {
    let dir = common::shared_meshes_dir();
    dir.join("spot.obj").is_file().then_some(dir)
}

fn main() {
    let Some(dir) = meshes_dir() else {
        eprintln!("SKIPPED io_topology bench: no shared meshes (set HODGE_MESHES)");
        return;
    };
    let tmp = tempfile::tempdir().expect("temporary folder");
    let spot = obj::read_obj(&dir.join("spot.obj")).expect("spot.obj").mesh;
    // (label, file): spot itself, then spot subdivided 2, 3 and 4 times (16, 64 and 256 times
    // its triangles: ~94 k, 375 k, 1.5 M).
    let mut files = vec![(format!("{}", spot.n_faces()), dir.join("spot.obj"))];
    let mut m = spot;
    for level in 1..=4 {
        m = midpoint_subdivide(&m, None);
        if level < 2 {
            continue; // 23 k: between the sizes asked for
        }
        let path = tmp.path().join(format!("spot-{level}.obj"));
        hodge::io::write_obj(&path, &m).expect("write temporary OBJ");
        files.push((format!("{}", m.n_faces()), path));
    }
    drop(m);

    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    {
        let mut g = c.benchmark_group("read_obj");
        for (label, path) in &files {
            g.bench_with_input(BenchmarkId::from_parameter(label), path, |b, p| {
                b.iter(|| black_box(obj::read_obj(p).unwrap()))
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("read_obj_1thread");
        for (label, path) in &files {
            g.bench_with_input(BenchmarkId::from_parameter(label), path, |b, p| {
                b.iter(|| one.install(|| black_box(obj::read_obj(p).unwrap())))
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("read_obj_tobj");
        for (label, path) in &files {
            g.bench_with_input(BenchmarkId::from_parameter(label), path, |b, p| {
                b.iter(|| black_box(obj::read_obj_tobj(p).unwrap()))
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("topology");
        for (label, path) in &files {
            let mesh = obj::read_obj(path).unwrap().mesh;
            g.bench_with_input(BenchmarkId::from_parameter(label), &mesh, |b, m| {
                b.iter(|| black_box(Topology::new(m)))
            });
        }
        g.finish();
    }
    {
        let mut g = c.benchmark_group("read_and_topology");
        for (label, path) in &files {
            g.bench_with_input(BenchmarkId::from_parameter(label), path, |b, p| {
                b.iter(|| {
                    let m = obj::read_obj(p).unwrap().mesh;
                    black_box(Topology::new(&m))
                })
            });
        }
        g.finish();
    }
    c.final_summary();
}
