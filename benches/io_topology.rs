//! Reading OBJ and building the topology on spot.obj and on spot subdivided 1:4 to about
//! 94 k, 375 k and 1.5 M triangles (made here, written to a temporary OBJ, then read back).
//!
//! Groups: `read_obj` (the fast parallel reader, all threads), `read_obj_1thread` (the same on
//! a one-thread pool, to compare with single-threaded tools), `read_obj_tobj` (the tobj
//! reference reader), `topology` (`Topology::new`), `read_and_topology` (what `hodge info`
//! pays before its report). Skips, saying so, when the shared meshes are absent.
//!
//! Measured 2026-12-14 on the project's 2-core machine while ~6 other builds ran (load 5-7),
//! so every wall time is inflated: tobj, quoted at ~570 ms for 1.5 M triangles on a quiet
//! machine, took 1294 ms here. Median wall times:
//!
//! | triangles | read_obj | read_obj_1thread | read_obj_tobj | topology | read_and_topology |
//! |---|---|---|---|---|---|
//! | 5 856 (spot) | 1.19 ms | 1.21 ms | 3.57 ms | 1.38 ms | 2.57 ms |
//! | 93 696 | 15.5 ms | 16.2 ms | 45.7 ms | 16.4 ms | 34.2 ms |
//! | 374 784 | 65.2 ms | 77.2 ms | 272 ms | 79.9 ms | 155 ms |
//! | 1 499 136 | 313 ms | 241 ms | 1294 ms | 462 ms | 788 ms |
//!
//! Process CPU time on one thread at 1.5 M triangles (less sensitive to the load): read_obj
//! 165 ms, Topology::new 220 ms, tobj 800 ms; read + topology is 0.48 of tobj alone, i.e.
//! about 275 ms at tobj's quiet-machine 570 ms, before either phase's parallelism (on two free
//! cores the reader and the fan count run in parallel). The written OBJ is 69 MB (shortest
//! round-trip coordinates).

use criterion::{BenchmarkId, Criterion};
use hodge::io::obj;
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::topology::Topology;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn meshes_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("HODGE_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    dir.join("spot.obj").is_file().then_some(dir)
}

fn main() {
    let Some(dir) = meshes_dir() else {
        eprintln!("SKIPPED io_topology bench: no shared meshes (set HODGE_MESHES)");
        return;
    };
    let tmp = tempfile::tempdir().expect("temporary folder");
    let spot = obj::read_obj(&dir.join("spot.obj")).expect("spot.obj").mesh;
    // (label, file): spot itself, then 4, 16 and 64 times its triangles... up to 256x.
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
