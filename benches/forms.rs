//! Differential forms, one thread: the Hodge decomposition of a random 1-form at 375k
//! triangles (both factorisations included: L with one pinned vertex, and the F×F face-side
//! system d1 ⋆1⁻¹ d1ᵀ), and the harmonic basis of fertility.off (genus 4: tree–cotree, 8
//! cocycles, one L factorisation and 8 solves).
//!
//! The 375k-triangle mesh is a torus (R = 2, r = 1) of 750 × 250 cells with staggered rows,
//! whose triangles are acute: every cotan weight is positive, which the face-side Cholesky
//! needs. spot.obj subdivided is not used: it has 269 negative cotan weights (obtuse
//! triangles, kept by midpoint subdivision), and the face-side system is then indefinite.

mod common;
use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::mesh::TriMesh;
use hodge::solve::CholeskyOptions;
use std::time::Duration;

fn staggered_torus(n: u32, m: u32) -> TriMesh {
    let id = |i: u32, j: u32| (i % n) + n * (j % m);
    let mut pos = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let u = std::f64::consts::TAU * (i as f64 + 0.5 * (j % 2) as f64) / n as f64;
            let v = std::f64::consts::TAU * j as f64 / m as f64;
            let rho = 2.0 + v.cos();
            pos.push(DVec3::new(rho * u.cos(), rho * u.sin(), v.sin()));
        }
    }
    let mut tri = Vec::new();
    for j in 0..m {
        for i in 0..n {
            if j % 2 == 0 {
                tri.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                tri.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            }
        }
    }
    TriMesh::new(pos, tri).unwrap()
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let opts = CholeskyOptions {
        threads: 1,
        ..Default::default()
    };
    let mut g = c.benchmark_group("forms");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    let s = Surface::new(staggered_torus(750, 250), DegeneratePolicy::Error).unwrap();
    assert!(s.weight_signs().is_positive());
    let ne = s.topology().n_edges();
    let omega: Vec<f64> = (0..ne)
        .map(|e| ((e * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    g.bench_function(
        format!(
            "decompose_torus_{}k_triangles",
            s.topology().n_faces() / 1000
        ),
        |b| {
            b.iter(|| {
                let d = s.hodge_decomposer(opts).unwrap();
                d.decompose(&omega).unwrap()
            })
        },
    );
    let dir = common::shared_meshes_dir();
    if dir.join("fertility.off").is_file() {
        let f = Surface::load(
            dir.join("fertility.off").to_str().unwrap(),
            DegeneratePolicy::Error,
        )
        .unwrap();
        g.bench_function("harmonic_basis_fertility", |b| {
            b.iter(|| f.harmonic_basis(opts).unwrap())
        });
    } else {
        eprintln!("SKIPPED harmonic_basis_fertility: no shared meshes");
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
