//! Side-by-side anchors against the Python peers (`../shared/anchors/bench_anchors.py`): the
//! same mesh files (`spot_s2.obj`, `spot_s3.obj`, `spot_s4.obj` made by
//! `../shared/anchors/make_meshes.py`) read from the folder in `$HODGE_ANCHOR_MESHES`, timed on
//! an explicit one-thread rayon pool (the peers are single-threaded).
//!
//! Criterion group `anchors_<file stem>`, function ids (read by `benches/compare_anchors.py`
//! from `target/criterion/anchors_<mesh>/<id>/new/estimates.json`):
//! - `load`: `hodge::io::load` of the file;
//! - `load_topology`: load + `Topology::new`;
//! - `cotan_L_from_VF`: L from positions alone (`operators::cotan_laplacian`: no topology,
//!   cotangents, pattern and values, nothing reused between iterations);
//! - `cotan_L_topology_given`: L from positions with the topology given (`Measures::new` +
//!   `operators::laplacian`: pattern and values; the same matrix bit for bit);
//! - `mass_barycentric`, `mass_mixed`: Measures + `mass_diagonal`;
//! - `angle_defect`: the faces' areas + angle defects, topology given;
//! - `meancurv_pipeline`: the faces' areas + Topology + `Curvature::compute` (mixed mass) from
//!   the loaded mesh, as `Surface::curvature` (so `hodge curvature`) runs it;
//! - `load_2t`, `load_topology_2t`, `cotan_L_topology_given_2t`, `meancurv_pipeline_2t`: the
//!   same on an explicit two-thread pool (the issues' parallel targets: the parallel read path
//!   of issue 2 and the 2-thread speed-up of issue 3).
//!
//! (Room is left for the solver's `mcf_*` and `eigs20` ids: add them to the group of each mesh.)
//! Skips, saying so, when `$HODGE_ANCHOR_MESHES` is unset or holds none of the files.

use criterion::Criterion;
use hodge::curvature::{Curvature, angle_defects};
use hodge::geometry::{DegeneratePolicy, FaceAreas, Measures};
use hodge::operators::{self, MassKind};
use hodge::topology::Topology;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

const MESHES: [&str; 3] = ["spot_s2", "spot_s3", "spot_s4"];

/// The faces' areas alone, as a [`hodge::Surface`] builds them (the curvature job and the angle
/// defects need no cotangent table).
fn areas(mesh: &hodge::mesh::TriMesh) -> FaceAreas {
    FaceAreas::new(mesh, DegeneratePolicy::Error).expect("no degenerate faces")
}

fn measures(mesh: &hodge::mesh::TriMesh) -> Measures {
    Measures::new(mesh, DegeneratePolicy::Error).expect("no degenerate faces")
}

fn cotan_laplacian(mesh: &hodge::mesh::TriMesh) -> operators::SparseMatrix {
    operators::cotan_laplacian(mesh, DegeneratePolicy::Error).expect("no degenerate faces")
}

fn main() {
    let Some(dir) = std::env::var_os("HODGE_ANCHOR_MESHES").map(PathBuf::from) else {
        eprintln!("SKIPPED anchors bench: set HODGE_ANCHOR_MESHES to the folder of spot_s*.obj");
        return;
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("two-thread pool");
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    let mut found = 0;
    for stem in MESHES {
        let path = dir.join(format!("{stem}.obj"));
        if !path.is_file() {
            eprintln!("SKIPPED anchors_{stem}: no {}", path.display());
            continue;
        }
        found += 1;
        let spec = path.to_str().expect("UTF-8 path").to_owned();
        let mesh = hodge::io::load(&spec).expect("anchor mesh loads").mesh;
        let topo = Topology::new(&mesh);
        let mut g = c.benchmark_group(format!("anchors_{stem}"));
        for (suffix, pool) in [("", &one), ("_2t", &two)] {
            g.bench_function(format!("load{suffix}"), |b| {
                b.iter(|| pool.install(|| black_box(hodge::io::load(&spec).unwrap())))
            });
            g.bench_function(format!("load_topology{suffix}"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let m = hodge::io::load(&spec).unwrap().mesh;
                        black_box(Topology::new(&m))
                    })
                })
            });
            g.bench_function(format!("cotan_L_topology_given{suffix}"), |b| {
                b.iter(|| pool.install(|| black_box(operators::laplacian(&topo, &measures(&mesh)))))
            });
            g.bench_function(format!("meancurv_pipeline{suffix}"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let a = areas(&mesh);
                        let t = Topology::new(&mesh);
                        black_box(Curvature::compute(&mesh, &t, &a, MassKind::Mixed).unwrap())
                    })
                })
            });
        }
        g.bench_function("cotan_L_from_VF", |b| {
            b.iter(|| one.install(|| black_box(cotan_laplacian(&mesh))))
        });
        for (id, kind) in [
            ("mass_barycentric", MassKind::Barycentric),
            ("mass_mixed", MassKind::Mixed),
        ] {
            g.bench_function(id, |b| {
                b.iter(|| {
                    one.install(|| {
                        black_box(operators::mass_diagonal(&mesh, &measures(&mesh), kind))
                    })
                })
            });
        }
        g.bench_function("angle_defect", |b| {
            b.iter(|| one.install(|| black_box(angle_defects(&mesh, &topo, &areas(&mesh)))))
        });
        g.finish();
    }
    if found == 0 {
        eprintln!(
            "SKIPPED anchors bench: none of {MESHES:?} in {}",
            dir.display()
        );
    }
    c.final_summary();
}
