//! Differential forms, one thread: the Hodge decomposition of a random 1-form at 375k
//! triangles in the Whitney inner product (the default; the whole decomposer included: M1,
//! the tree–cotree, the factorisation of L with one pinned vertex, ordering included, and for
//! genus > 0 the harmonic basis and its Gram matrix; β by a sweep down the cotree),
//! and the harmonic basis of fertility.off (genus 4: tree–cotree, 8 cocycles, one L
//! factorisation and 8 solves).
//!
//! Meshes: spot.obj subdivided three times 1:4 (375k triangles, /tmp/am/spot_s3.obj, genus 0, obtuse triangles: 269
//! negative cotan weights and more after subdivision, which the Whitney product does not
//! mind), and the staggered torus of 750 × 250 cells (375k triangles, genus 1: two harmonic
//! forms, so the projection is timed too). The diagonal ⋆1 product (L and the F×F face-side
//! system d1 ⋆1⁻¹ d1ᵀ factored) is timed on the torus, whose cotan weights are all positive.
//! The Surface (mesh, measures, d0, d1, weights) is built outside the timed loop.

mod common;
#[path = "../tests/forms_support/mod.rs"]
mod forms_support;
use criterion::{Criterion, criterion_group, criterion_main};
use hodge::Surface;
use hodge::forms::OneFormProduct;
use hodge::geometry::DegeneratePolicy;
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::solve::CholeskyOptions;
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let opts = CholeskyOptions {
        threads: 1,
        ..Default::default()
    };
    let mut g = c.benchmark_group("forms");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    let omega = |ne: usize| -> Vec<f64> {
        (0..ne)
            .map(|e| ((e * 7919) % 1000) as f64 / 500.0 - 1.0)
            .collect()
    };
    let mut meshes = Vec::new();
    if let Some(spot) = common::spot("forms decompose_spot") {
        let mut s3 = spot;
        for _ in 0..3 {
            s3 = midpoint_subdivide(&s3, None);
        }
        meshes.push(("spot", Surface::new(s3, DegeneratePolicy::Error).unwrap()));
    }
    let torus = forms_support::staggered_torus(750, 250);
    meshes.push((
        "torus",
        Surface::new(torus, DegeneratePolicy::Error).unwrap(),
    ));
    for (name, s) in &meshes {
        let om = omega(s.topology().n_edges());
        let kf = s.topology().n_faces() / 1000;
        let mut products = vec![OneFormProduct::Whitney];
        if s.weight_signs().is_positive() {
            products.push(OneFormProduct::Diagonal);
        }
        for p in products {
            g.bench_function(
                format!("decompose_{}_{name}_{kf}k_triangles", p.name()),
                |b| {
                    b.iter(|| {
                        let d = s.hodge_decomposer_with(p, opts).unwrap();
                        d.decompose(&om).unwrap()
                    })
                },
            );
        }
    }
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
