//! Heat-method geodesic distance on spot subdivided to 375k triangles (the size of issue 17's
//! potpourri3d figures: 11.0 s to build its solver, 0.24 s for the first distance, 0.18 s per
//! further source, one thread): building the solver from the mesh (measures, L, the symbolic
//! analysis, both factorisations), one distance, and build plus first distance. One thread
//! (rayon's global pool of one thread; the Cholesky options' `threads: 0` follow it). Skips when the
//! shared meshes are absent.

mod common;
use criterion::{Criterion, criterion_group, criterion_main};
use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::mesh::subdivide::midpoint_subdivide;
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn bench(c: &mut Criterion) {
    let Some(mut mesh) = common::spot("benches/geodesic") else {
        return;
    };
    faer::set_global_parallelism(faer::Par::Seq);
    for _ in 0..3 {
        mesh = midpoint_subdivide(&mesh, None);
    }
    let nf = mesh.n_faces();
    // One thread for everything (criterion's state cannot move into a pool's install).
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
    {
        let mut g = c.benchmark_group(format!("geodesic_{nf}"));
        g.sample_size(10);
        g.warm_up_time(Duration::from_secs(1));
        g.bench_function("build", |b| {
            b.iter(|| {
                let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
                s.heat_geodesic(1.0).unwrap()
            })
        });
        let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
        let solver = s.heat_geodesic(1.0).unwrap();
        let mut k = 0usize;
        g.bench_function("distance", |b| {
            b.iter(|| {
                k = (k + 7919) % mesh.n_vertices();
                solver.distance(&[k]).unwrap()
            })
        });
        g.bench_function("build_and_first_distance", |b| {
            b.iter(|| {
                let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
                s.heat_geodesic(1.0).unwrap().distance(&[0]).unwrap()
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
