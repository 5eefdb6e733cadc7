//! Curvature benchmarks on spot.obj subdivided 1:4 (midpoint) to about 94k, 375k and 1.5M
//! triangles, on 1 and 2 threads (explicit rayon pools):
//! - `laplacian`: cotangents (Measures) and L assembly from a given topology;
//! - `mass`: cotangents and the mixed mass diagonal;
//! - `atan2`: the angle kernel alone, libm against hodge's (no mesh needed);
//! - `job`: the whole curvature job from a loaded mesh as `Surface::curvature` runs it (the
//!   faces' areas, topology, L's weights, M, Lx, H, K, normals, hinge curvature, diagnostics).
//!
//! Before timing each size, the extra peak heap memory of one whole job is printed (measured
//! with a counting global allocator). Skips, saying so, when the shared meshes are absent.

mod common;

use common::counting_alloc::{Counting, peak_since, reset_peak};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, FaceAreas, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::operators::{self, MassKind};
use hodge::topology::Topology;
use std::hint::black_box;
use std::time::Duration;

#[global_allocator]
static GLOBAL: Counting = Counting;

/// What `Surface::curvature` (and so `hodge curvature`) computes from a loaded mesh: the faces'
/// areas (no cotangent table: the job makes its own), the topology, the curvature.
fn whole_job(mesh: &TriMesh) -> Curvature {
    let areas = FaceAreas::new(mesh, DegeneratePolicy::Error).expect("no degenerate faces");
    let topo = Topology::new(mesh);
    Curvature::compute(mesh, &topo, &areas, MassKind::Mixed).expect("curvature")
}

fn bench(c: &mut Criterion) {
    let Some(mut mesh) = common::spot("curvature benchmarks") else {
        return;
    };
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .expect("thread pool");
            (t, pool)
        })
        .collect();
    let mut group = c.benchmark_group("curvature");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for _level in 2..=4 {
        if mesh.n_faces() < 90_000 {
            mesh = midpoint_subdivide(&midpoint_subdivide(&mesh, None), None);
        } else {
            mesh = midpoint_subdivide(&mesh, None);
        }
        let nf = mesh.n_faces();
        let topo = Topology::new(&mesh);
        for (t, pool) in &pools {
            pool.install(|| {
                let before = reset_peak();
                let curv = whole_job(&mesh);
                let peak = peak_since(before);
                drop(curv);
                eprintln!(
                    "{nf} triangles, {t} thread(s): whole job extra peak heap {:.1} MB",
                    peak as f64 / 1e6
                );
            });
            let id = format!("{nf}tri/{t}thr");
            group.bench_function(BenchmarkId::new("laplacian", &id), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                        black_box(operators::laplacian(&topo, &m))
                    })
                })
            });
            group.bench_function(BenchmarkId::new("mass", &id), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                        black_box(operators::mass_diagonal(&mesh, &m, MassKind::Mixed))
                    })
                })
            });
            group.bench_function(BenchmarkId::new("job", &id), |b| {
                b.iter(|| pool.install(|| black_box(whole_job(&mesh))))
            });
        }
    }
    group.finish();
}

/// The angle kernel alone: libm's `atan2` against [`hodge::geometry::angle::atan2`] on a
/// million corner-angle-like inputs (y > 0, x of either sign), summed.
fn bench_atan2(c: &mut Criterion) {
    let inputs: Vec<(f64, f64)> = (0..1_000_000u64)
        .map(|i| {
            let a = (i as f64 * 0.618_033_988_749_894_8).fract() * std::f64::consts::PI;
            (a.sin() * 0.7, a.cos() * 0.7)
        })
        .collect();
    let mut group = c.benchmark_group("atan2");
    group.sample_size(20);
    group.bench_function("libm", |b| {
        b.iter(|| {
            black_box(&inputs)
                .iter()
                .map(|&(y, x)| y.atan2(x))
                .sum::<f64>()
        })
    });
    group.bench_function("hodge", |b| {
        b.iter(|| {
            black_box(&inputs)
                .iter()
                .map(|&(y, x)| hodge::geometry::angle::atan2(y, x))
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_atan2, bench);
criterion_main!(benches);
