//! Benchmark of the Steiner-volume measurement (the expensive part of `hodge steiner`).
//!
//! spot.obj (from `../shared/meshes` or `$HODGE_MESHES`) at the default radii and sample
//! budget, which must reach a relative error of 1e-3 on every V(ε) in under 10 s on 2 cores;
//! falls back to a built-in torus of similar size when the shared meshes are absent.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use hodge::steiner::{DEFAULT_SAMPLES, default_eps, measure::measure_parallel_volumes, prepare};
use std::hint::black_box;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn mesh() -> (String, hodge::mesh::TriMesh) {
    let dir = common::shared_meshes_dir();
    let spot = dir.join("spot.obj");
    if spot.is_file() {
        let m = hodge::io::read_mesh(&spot).expect("spot.obj loads").mesh;
        ("spot.obj".into(), m)
    } else {
        eprintln!(
            "spot.obj not found under {}; benchmarking torus:64x46",
            dir.display()
        );
        (
            "torus:64x46".into(),
            hodge::mesh::builtin::Builtin::Torus { n: 64, m: 46 }.mesh(),
        )
    }
}

fn bench(c: &mut Criterion) {
    let (name, mesh) = mesh();
    let prep = prepare(&mesh).expect("closed mesh");
    let eps = default_eps(&prep.mesh);
    // Report the accuracy the timed configuration reaches.
    let m = measure_parallel_volumes(&prep.mesh, &eps, DEFAULT_SAMPLES, 1, &()).unwrap();
    let worst = (0..eps.len())
        .map(|k| m.std_error(k) / m.volumes[k])
        .fold(0.0f64, f64::max);
    eprintln!(
        "{name}: {} samples, {} distance queries, worst relative standard error {worst:.2e}",
        m.samples, m.distance_queries
    );
    let mut g = c.benchmark_group("steiner");
    g.sample_size(10);
    g.bench_function(format!("measure {name} default eps"), |b| {
        b.iter(|| {
            black_box(
                measure_parallel_volumes(&prep.mesh, black_box(&eps), DEFAULT_SAMPLES, 1, &())
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
