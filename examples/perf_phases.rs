//! Profiling driver (not a benchmark): `perf_phases <mesh> <threads> <phase> <reps>` runs one
//! phase of the curvature job `reps` times on an explicit rayon pool and prints the minimum and
//! median wall time. Phases: `none` (load only, for subtracting instruction counts), `load`,
//! `load_topology`, `topology`, `measures` (areas and the cotangent table), `areas` (the faces'
//! areas alone, as a `Surface` builds them), `laplacian` (Measures + `operators::laplacian`,
//! topology given), `cotan_laplacian` (`operators::cotan_laplacian`, the same matrix from
//! positions, topology given), `check` (asserts that the two give the same matrix, bit for
//! bit), `pattern`, `weights`, `fill` (values on a given pattern), `hinge`, `mass`, `defect`,
//! `curv` (`Curvature::compute`, topology and measures given) and `job` (areas, topology and
//! `curv`, as `Surface::curvature` runs them).
//!
//! `HODGE_RELABEL=morton` or `=random` relabels the mesh first (to measure what the vertex
//! order costs): vertices in Morton (Z-curve) order of their positions, or in a fixed random
//! order, and faces sorted by their lowest new vertex id.
use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, FaceAreas, Measures};
use hodge::operators::{self, LaplacianPattern, MassKind};
use hodge::topology::Topology;
use std::hint::black_box;
use std::time::Instant;

#[path = "../benches/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{Counting, peak_since, reset_peak};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Total on-CPU time of all threads of this process (ns), from /proc/self/task/*/schedstat:
/// unlike wall time it does not count time spent waiting for a core on a shared machine.
fn cpu_ns() -> u64 {
    std::fs::read_dir("/proc/self/task")
        .map(|d| {
            d.filter_map(|t| {
                let s = std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok()?;
                s.split_whitespace().next()?.parse::<u64>().ok()
            })
            .sum()
        })
        .unwrap_or(0)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut mesh = hodge::io::load(&a[1]).expect("mesh").mesh;
    if let Some(order) = std::env::var("HODGE_RELABEL")
        .ok()
        .filter(|o| !o.is_empty())
    {
        mesh = relabel(&mesh, &order);
    }
    let threads: usize = a[2].parse().unwrap();
    let phase = a[3].as_str();
    let reps: usize = a[4].parse().unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let topo = Topology::new(&mesh);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let pattern = LaplacianPattern::new(&topo);
    let weights = operators::cotan_weights(&topo, &meas);
    let mut times = Vec::new();
    let base = reset_peak();
    let cpu0 = cpu_ns();
    pool.install(|| {
        for _ in 0..reps {
            let t = Instant::now();
            match phase {
                "none" => {}
                "load" => {
                    black_box(hodge::io::load(&a[1]).unwrap());
                }
                "load_topology" => {
                    black_box(Topology::new(&hodge::io::load(&a[1]).unwrap().mesh));
                }
                "topology" => {
                    black_box(Topology::new(&mesh));
                }
                "measures" => {
                    black_box(Measures::new(&mesh, DegeneratePolicy::Error).unwrap());
                }
                "areas" => {
                    black_box(FaceAreas::new(&mesh, DegeneratePolicy::Error).unwrap());
                }
                "laplacian" => {
                    let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                    black_box(operators::laplacian(&topo, &m));
                }
                "cotan_laplacian" => {
                    black_box(operators::cotan_laplacian(&mesh, DegeneratePolicy::Error).unwrap());
                }
                "check" => {
                    let want = operators::laplacian(&topo, &meas);
                    let got = operators::cotan_laplacian(&mesh, DegeneratePolicy::Error).unwrap();
                    assert_eq!(want.col_ptr(), got.col_ptr());
                    assert_eq!(want.row_idx(), got.row_idx());
                    assert!(
                        want.val()
                            .iter()
                            .zip(got.val())
                            .all(|(a, b)| a.to_bits() == b.to_bits())
                    );
                }
                "pattern" => {
                    black_box(LaplacianPattern::new(&topo));
                }
                "hinge" => {
                    black_box(hodge::curvature::hinge_mean_curvature(&mesh, &topo));
                }
                "fill" => {
                    black_box(pattern.assemble(&weights));
                }
                "weights" => {
                    black_box(operators::cotan_weights(&topo, &meas));
                }
                "mass" => {
                    let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                    black_box(operators::mass_diagonal(&mesh, &m, MassKind::Mixed));
                }
                "defect" => {
                    let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
                    black_box(hodge::curvature::angle_defects(&mesh, &topo, &m));
                }
                "curv" => {
                    black_box(Curvature::compute(&mesh, &topo, &meas, MassKind::Mixed).unwrap());
                }
                "job" => {
                    // As `Surface::curvature` runs it: the faces' areas, no cotangent table.
                    let a = FaceAreas::new(&mesh, DegeneratePolicy::Error).unwrap();
                    let t = Topology::new(&mesh);
                    black_box(Curvature::compute(&mesh, &t, &a, MassKind::Mixed).unwrap());
                }
                p => panic!("unknown phase {p}"),
            }
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    });
    let cpu = (cpu_ns() - cpu0) as f64 / 1e6 / reps as f64;
    let peak = peak_since(base) as f64 / 1e6;
    times.sort_by(f64::total_cmp);
    println!(
        "{phase} {threads}thr F={} min {:.2} ms median {:.2} ms cpu/rep {:.2} ms extra peak heap {:.1} MB",
        mesh.n_faces(),
        times[0],
        times[times.len() / 2],
        cpu,
        peak
    );
}

/// The mesh with its vertices renumbered in `order` (`morton` or `random`) and its faces sorted
/// by their lowest new vertex id (the same surface, other ids).
fn relabel(mesh: &hodge::mesh::TriMesh, order: &str) -> hodge::mesh::TriMesh {
    let pos = &mesh.positions;
    let nv = pos.len();
    let mut old: Vec<u32> = (0..nv as u32).collect();
    match order {
        "morton" => {
            let lo = pos.iter().fold(glam::DVec3::MAX, |a, &b| a.min(b));
            let hi = pos.iter().fold(glam::DVec3::MIN, |a, &b| a.max(b));
            let ext = (hi - lo).max_element().max(f64::MIN_POSITIVE);
            // 21 bits per axis, interleaved.
            let spread = |x: f64| {
                let q = ((x / ext) * 2_097_151.0) as u64;
                (0..21).fold(0u64, |acc, i| acc | ((q >> i) & 1) << (3 * i))
            };
            let code = |p: glam::DVec3| {
                let d = p - lo;
                spread(d.x) | spread(d.y) << 1 | spread(d.z) << 2
            };
            old.sort_by_key(|&v| code(pos[v as usize]));
        }
        "random" => {
            use rand::SeedableRng;
            use rand::seq::SliceRandom;
            old.shuffle(&mut rand::rngs::ChaCha8Rng::seed_from_u64(7));
        }
        o => panic!("HODGE_RELABEL: unknown order {o} (morton or random)"),
    }
    let mut new = vec![0u32; nv];
    for (n, &v) in old.iter().enumerate() {
        new[v as usize] = n as u32;
    }
    let mut relabelled = mesh.relabel_vertices(&new);
    relabelled
        .triangles
        .sort_by_key(|t| t.iter().copied().min());
    relabelled
}
