//! Intrinsic Laplacian benchmarks on spot.obj subdivided 1:4 (midpoint) to about 94k, 375k and
//! 1.5M triangles, on one thread (the comparison: robust_laplacian.mesh_laplacian takes
//! 8.4 s at 1.5M triangles on one thread):
//! - `robust`: the whole robust Laplacian from a mesh (topology, mollification, tufted cover,
//!   flips, L and M), what `mesh_laplacian(V, F)` does;
//! - `idt`: the intrinsic Delaunay Laplacian from a mesh (topology included).
//!
//! Before timing each size, the extra peak heap memory of one robust job is printed. Skips,
//! saying so, when the shared meshes are absent.

mod common;

use common::counting_alloc::{Counting, peak_since, reset_peak};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hodge::intrinsic::{DEFAULT_MOLLIFY_FACTOR, intrinsic_delaunay, robust_laplacian};
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::topology::Topology;
use std::hint::black_box;
use std::time::Duration;

#[global_allocator]
static GLOBAL: Counting = Counting;

fn bench(c: &mut Criterion) {
    let Some(mut mesh) = common::spot("intrinsic benchmarks") else {
        return;
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    let mut group = c.benchmark_group("intrinsic");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for _level in 2..=4 {
        if mesh.n_faces() < 90_000 {
            mesh = midpoint_subdivide(&midpoint_subdivide(&mesh, None), None);
        } else {
            mesh = midpoint_subdivide(&mesh, None);
        }
        let nf = mesh.n_faces();
        let base = reset_peak();
        let r = pool.install(|| {
            robust_laplacian(&mesh, &Topology::new(&mesh), DEFAULT_MOLLIFY_FACTOR)
                .expect("robust Laplacian")
        });
        eprintln!(
            "intrinsic/robust/{nf}: {} flips, extra peak heap {:.1} MB",
            r.n_flips,
            peak_since(base) as f64 / 1e6
        );
        drop(r);
        group.bench_with_input(BenchmarkId::new("robust/1t", nf), &mesh, |b, m| {
            b.iter(|| {
                pool.install(|| {
                    let topo = Topology::new(m);
                    black_box(robust_laplacian(m, &topo, DEFAULT_MOLLIFY_FACTOR).unwrap())
                })
            })
        });
        group.bench_with_input(BenchmarkId::new("idt/1t", nf), &mesh, |b, m| {
            b.iter(|| {
                pool.install(|| {
                    let topo = Topology::new(m);
                    black_box(intrinsic_delaunay(m, &topo).unwrap())
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
