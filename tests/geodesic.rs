//! Heat-method geodesic distance (`hodge::geodesic::HeatGeodesic`) against analytic distances:
//! the unit sphere (great circles, with refinement), the flat square (Euclidean), the cylinder
//! (a surface with boundary: unrolled Euclidean), several sources, relabelling, bad input.

use glam::DVec3;
use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;

fn surface(spec: &str) -> Surface {
    Surface::new(
        Builtin::parse(spec).unwrap().unwrap().mesh(),
        DegeneratePolicy::Error,
    )
    .unwrap()
}

/// (max, mean) absolute error of `d` against `exact` over the vertices.
fn errors(d: &[f64], exact: impl Fn(usize) -> f64) -> (f64, f64) {
    let e: Vec<f64> = (0..d.len()).map(|i| (d[i] - exact(i)).abs()).collect();
    (
        e.iter().fold(0.0f64, |m, x| m.max(*x)),
        e.iter().sum::<f64>() / e.len() as f64,
    )
}

fn great_circle(a: DVec3, b: DVec3) -> f64 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
}

/// Observed on the unit icosphere, source vertex 0, t = h² (h the mean edge length):
///
/// | level | h | max error | mean error | observed order (mean) |
/// |---|---|---|---|---|
/// | 2 | 0.2993 | 9.657e-2 | 4.505e-2 | |
/// | 3 | 0.1507 | 5.068e-2 | 2.307e-2 | 0.97 |
/// | 4 | 0.0755 | 2.921e-2 | 1.323e-2 | 0.80 |
/// | 5 | 0.0378 | 1.887e-2 | 8.649e-3 | 0.61 |
/// | 6 | 0.0189 | 1.381e-2 | 6.463e-3 | 0.42 |
///
/// First order at coarse levels, slowing with refinement: with t = h² the method's error is
/// dominated near the source (the point source's logarithmic singularity spans a few rings at
/// every level) and by the smoothing of √t ~ h; the paper reports the same behaviour. The test
/// asserts that both errors fall at every level and the figures of level 6.
#[test]
fn sphere_against_great_circles_converges() {
    let mut last = (f64::INFINITY, f64::INFINITY);
    for level in 2..=6 {
        let s = surface(&format!("icosphere:{level}"));
        let solver = s.heat_geodesic(1.0).unwrap();
        let d = solver.distance(&[0]).unwrap();
        let p = &s.mesh().positions;
        let (max, mean) = errors(&d, |i| great_circle(p[0], p[i]));
        eprintln!(
            "| {level} | {:.4} | {max:.4e} | {mean:.4e} |",
            solver.mean_edge_length()
        );
        assert_eq!(d[0], 0.0);
        assert!(
            max < last.0 && mean < last.1,
            "level {level}: {max:e} {mean:e} after {last:?}"
        );
        last = (max, mean);
    }
    assert!(last.0 < 0.015 && last.1 < 0.007, "{last:?}");
}

#[test]
fn flat_grid_against_euclidean_distance() {
    let mut last = f64::INFINITY;
    for n in [16, 32, 64] {
        let s = surface(&format!("grid:{n}"));
        let p = s.mesh().positions.clone();
        let centre = (0..p.len())
            .min_by(|&a, &b| {
                (p[a] - DVec3::new(0.5, 0.5, 0.0))
                    .length()
                    .total_cmp(&(p[b] - DVec3::new(0.5, 0.5, 0.0)).length())
            })
            .unwrap();
        let d = s.heat_geodesic(1.0).unwrap().distance(&[centre]).unwrap();
        let (max, mean) = errors(&d, |i| (p[i] - p[centre]).length());
        eprintln!("grid:{n}: max {max:.4e} mean {mean:.4e}");
        assert!(mean < last);
        last = mean;
        assert!(max < 0.05);
    }
    // Observed, source at the centre (max, mean): grid:16 3.69e-2, 1.28e-2; grid:32 2.63e-2,
    // 7.78e-3; grid:64 1.73e-2, 5.30e-3 (order about 0.6 in the mean). Near the boundary the
    // Neumann condition of both solves bends the level sets to meet it at right angles (the
    // paper's Neumann/Dirichlet average, not done here, would reduce that).
    assert!(last < 0.006);
}

#[test]
fn cylinder_with_boundary_against_unrolled_distance() {
    let s = surface("cylinder:96x16");
    let p = s.mesh().positions.clone();
    // A vertex on the bottom rim (z = 0): distances reach the top rim, the other boundary.
    let src = 0;
    assert_eq!(p[src].z, 0.0);
    let exact = |i: usize| {
        let a = p[i].y.atan2(p[i].x) - p[src].y.atan2(p[src].x);
        let a = a.rem_euclid(2.0 * std::f64::consts::PI);
        let a = a.min(2.0 * std::f64::consts::PI - a);
        (a * a + (p[i].z - p[src].z).powi(2)).sqrt()
    };
    let d = s.heat_geodesic(1.0).unwrap().distance(&[src]).unwrap();
    let (max, mean) = errors(&d, exact);
    eprintln!("cylinder:96x16: max {max:.4e} mean {mean:.4e}");
    // Observed: max 5.44e-2 (near the source on the rim and on the far rim), mean 1.17e-2,
    // for distances up to √(π² + 1) ≈ 3.3.
    assert!(max < 0.06 && mean < 0.013, "{max:e} {mean:e}");
    assert!(d.iter().all(|x| x.is_finite() && *x >= -1e-12));
}

#[test]
fn several_sources_give_the_distance_to_the_nearest() {
    let s = surface("icosphere:5");
    let p = s.mesh().positions.clone();
    let solver = s.heat_geodesic(1.0).unwrap();
    // Three sources far apart.
    let far = |q: DVec3| {
        (0..p.len())
            .min_by(|&a, &b| (p[a] - q).length().total_cmp(&(p[b] - q).length()))
            .unwrap()
    };
    let sources = [
        far(DVec3::Z),
        far(DVec3::X),
        far(-DVec3::new(1.0, 1.0, 0.0).normalize()),
    ];
    let d = solver.distance(&sources).unwrap();
    let nearest = |i: usize| {
        sources
            .iter()
            .map(|&s| great_circle(p[s], p[i]))
            .fold(f64::INFINITY, f64::min)
    };
    let (max, mean) = errors(&d, nearest);
    eprintln!("three sources: max {max:.4e} mean {mean:.4e}");
    // Observed: max 4.91e-2 (on the cut loci, where the min has a kink the heat smooths) and
    // mean 7.24e-3: the mean like one source at this level (1.9e-2, 8.6e-3).
    assert!(max < 0.055 && mean < 0.008, "{max:e} {mean:e}");
    let at_sources = sources.iter().map(|&s| d[s]).fold(f64::INFINITY, f64::min);
    assert_eq!(at_sources, 0.0);
    // Against the minimum of the single-source distances.
    let singles: Vec<Vec<f64>> = sources
        .iter()
        .map(|&s| solver.distance(&[s]).unwrap())
        .collect();
    let worst = (0..p.len())
        .map(|i| (d[i] - singles.iter().map(|v| v[i]).fold(f64::INFINITY, f64::min)).abs())
        .fold(0.0f64, f64::max);
    // Observed 6.23e-2, on the cut loci: the single-source distances each err by up to 2e-2
    // and the kink of their minimum is smoothed in the joint solve.
    eprintln!("against the min of single sources: {worst:.4e}");
    assert!(worst < 0.07, "{worst:e}");
}

#[test]
fn relabelling_the_vertices_permutes_the_distance() {
    let mesh = Builtin::parse("torus:32x16").unwrap().unwrap().mesh();
    let n = mesh.n_vertices();
    // A fixed pseudo-random permutation.
    let mut perm: Vec<u32> = (0..n as u32).collect();
    let mut x = 12345u64;
    for i in (1..n).rev() {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        perm.swap(i, (x >> 33) as usize % (i + 1));
    }
    let relabelled = mesh.relabel_vertices(&perm);
    let a = Surface::new(mesh, DegeneratePolicy::Error).unwrap();
    let b = Surface::new(relabelled, DegeneratePolicy::Error).unwrap();
    let da = a.heat_geodesic(1.0).unwrap().distance(&[5, 300]).unwrap();
    let db = b
        .heat_geodesic(1.0)
        .unwrap()
        .distance(&[perm[5] as usize, perm[300] as usize])
        .unwrap();
    let worst = (0..n)
        .map(|i| (da[i] - db[perm[i] as usize]).abs())
        .fold(0.0f64, f64::max);
    // Another ordering of the same sums: rounding only (distances up to ~6).
    assert!(worst < 1e-10, "{worst:e}");
}

#[test]
fn the_time_scales_with_the_factor() {
    let s = surface("icosphere:3");
    let one = s.heat_geodesic(1.0).unwrap();
    let four = s.heat_geodesic(4.0).unwrap();
    let h = one.mean_edge_length();
    assert!((one.t() - h * h).abs() < 1e-15);
    assert!((four.t() - 4.0 * h * h).abs() < 1e-15);
    // A longer time smooths more: a different (here, worse) distance, still at 0 on the source.
    let (d1, d4) = (one.distance(&[0]).unwrap(), four.distance(&[0]).unwrap());
    assert_eq!(d4[0], 0.0);
    assert!(d1.iter().zip(&d4).any(|(a, b)| (a - b).abs() > 1e-3));
}

#[test]
fn bad_sources_and_times_are_refused_naming_them() {
    let s = surface("icosphere:2");
    let solver = s.heat_geodesic(1.0).unwrap();
    let n = s.mesh().n_vertices();
    let msg = |r: hodge::Result<Vec<f64>>| r.unwrap_err().to_string();
    assert!(msg(solver.distance(&[])).contains("no source"));
    let e = msg(solver.distance(&[1, n]));
    assert!(
        e.contains(&format!("vertex {n}")) && e.contains("out of range"),
        "{e}"
    );
    let e = msg(solver.distance(&[3, 7, 3]));
    assert!(e.contains("vertex 3 is repeated"), "{e}");
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = s.heat_geodesic(t).unwrap_err().to_string();
        assert!(e.contains("t_factor"), "{e}");
    }
    // An unreferenced vertex cannot be a source; its distance is +∞.
    let mut mesh = Builtin::parse("icosphere:2").unwrap().unwrap().mesh();
    mesh.positions.push(DVec3::new(5.0, 0.0, 0.0));
    let s = Surface::new(mesh, DegeneratePolicy::Error).unwrap();
    let solver = s.heat_geodesic(1.0).unwrap();
    let e = msg(solver.distance(&[n]));
    assert!(e.contains("no face references"), "{e}");
    let d = solver.distance(&[0]).unwrap();
    assert_eq!(d[n], f64::INFINITY);
    assert!(d[..n].iter().all(|x| x.is_finite()));
}

#[test]
fn a_component_without_a_source_is_unreachable() {
    // Two spheres apart: sources on the first only, then on both.
    let a = Builtin::parse("icosphere:3").unwrap().unwrap().mesh();
    let n = a.n_vertices() as u32;
    let mut both = TriMesh {
        positions: a.positions.clone(),
        triangles: a.triangles.clone(),
    };
    both.positions
        .extend(a.positions.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
    both.triangles
        .extend(a.triangles.iter().map(|t| t.map(|v| v + n)));
    let s = Surface::new(both, DegeneratePolicy::Error).unwrap();
    let solver = s.heat_geodesic(1.0).unwrap();
    let d = solver.distance(&[0]).unwrap();
    let n = n as usize;
    assert!(d[..n].iter().all(|x| x.is_finite()));
    assert!(d[n..].iter().all(|x| *x == f64::INFINITY));
    // With a source on each, each sphere has its own distance, equal to the one-sphere result.
    let d2 = solver.distance(&[0, n]).unwrap();
    let one = surface("icosphere:3")
        .heat_geodesic(1.0)
        .unwrap()
        .distance(&[0])
        .unwrap();
    let worst = (0..n)
        .map(|i| (d2[i] - one[i]).abs().max((d2[n + i] - one[i]).abs()))
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "{worst:e}");
}

mod common;

#[test]
fn cli_writes_npy_csv_and_ply_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("d.npy");
    let csv = dir.path().join("d.csv");
    let ply = dir.path().join("d.ply");
    let lib = surface("icosphere:3")
        .heat_geodesic(2.0)
        .unwrap()
        .distance(&[0, 17])
        .unwrap();
    for out in [&npy, &csv, &ply] {
        let o = common::hodge(&[
            "geodesic",
            "icosphere:3",
            "--source",
            "0,17",
            "--t-factor",
            "2",
            "-o",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["sources"], serde_json::json!([0, 17]));
        assert_eq!(j["vertices"], 642);
        assert_eq!(j["unreachable_vertices"], 0);
        let max = lib.iter().cloned().fold(0.0, f64::max);
        assert_eq!(j["max_distance"].as_f64().unwrap(), max);
        // A second run refuses to replace the file, --force replaces it.
        let o = common::hodge(&[
            "geodesic",
            "icosphere:3",
            "--source",
            "1",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(out.to_str().unwrap()) && err.lines().count() == 1,
            "{err}"
        );
    }
    let d = hodge::export::read_npy_real(&npy)
        .unwrap()
        .to_mat()
        .unwrap();
    assert!((0..lib.len()).all(|i| d[(i, 0)] == lib[i]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z,distance"));
    let col: Vec<f64> = lines
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(col, lib);
    let loaded = hodge::io::load(ply.to_str().unwrap()).unwrap();
    assert_eq!(loaded.mesh.n_vertices(), 642);
    let o = common::hodge(&[
        "geodesic",
        "icosphere:3",
        "--source",
        "1",
        "-o",
        npy.to_str().unwrap(),
        "--force",
    ]);
    assert!(o.status.success());
    assert!(common::temporary_files(dir.path()).is_empty());
}

#[test]
fn cli_errors_are_one_line_naming_the_mesh_and_the_index() {
    for (args, expect) in [
        (
            vec!["--source", "0,700"],
            "icosphere:3: source 1 is vertex 700, out of range",
        ),
        (
            vec!["--source", "3,5,3"],
            "icosphere:3: vertex 3 is repeated",
        ),
        (
            vec!["--source", "0,x"],
            "entry 1 (\"x\") is not a vertex index",
        ),
        (vec!["--source", ""], "no source vertex given"),
        (vec!["--source", "0", "--t-factor", "0"], "t_factor"),
        (
            vec!["--source", "0", "-o", "d.txt"],
            "unknown output format",
        ),
    ] {
        let mut a = vec!["geodesic", "icosphere:3"];
        a.extend(args);
        let o = common::hodge(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(expect) && err.lines().count() == 1,
            "{a:?}: {err}"
        );
    }
    // A degenerate face: refused by default, accepted with --degenerate drop.
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("deg.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nf 1 2 3\nf 2 4 3\nf 2 5 4\nf 1 2 5\n",
    )
    .unwrap();
    let o = common::hodge(&["geodesic", obj.to_str().unwrap(), "--source", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let o = common::hodge(&[
        "geodesic",
        obj.to_str().unwrap(),
        "--source",
        "0",
        "--degenerate",
        "drop",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["degenerate_policy"], "drop");
    // A vertex whose only face is dropped cannot be reached: an error naming it.
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n",
    )
    .unwrap();
    let o = common::hodge(&[
        "geodesic",
        obj.to_str().unwrap(),
        "--source",
        "0",
        "--degenerate",
        "drop",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("vertex 3") && err.contains("dropped") && err.lines().count() == 1,
        "{err}"
    );
}

/// The same bits on 1, 2 and 4 threads and in repeated runs: every sum behind t = T·h² and the
/// distance is taken in a fixed order (rayon's `sum` of the edge lengths once made two runs
/// differ in the last bits).
#[test]
fn distance_is_bit_for_bit_the_same_on_any_number_of_threads() {
    let run = || {
        let s = Surface::load("icosphere:4", DegeneratePolicy::Error).unwrap();
        s.heat_geodesic(1.0).unwrap().distance(&[0, 900]).unwrap()
    };
    let reference = run();
    for threads in [1, 2, 4, 4] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let d = pool.install(run);
        let same = d
            .iter()
            .zip(&reference)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{threads} threads: not the same bits");
    }
}

/// The per-face hat gradients ([`hodge::operators::hat_gradients`]) are G's entries: G u from
/// them equals the sparse G (3F×V) times u to rounding, zero on dropped faces included.
#[test]
fn hat_gradients_apply_the_sparse_gradient() {
    use hodge::operators::{face_gradient, hat_gradients};
    let mut flat = Builtin::Grid { n: 6 }.mesh();
    // Two vertices on top of each other: their faces are degenerate and dropped.
    flat.positions[8] = flat.positions[1];
    for s in [
        surface("icosphere:3"),
        surface("torus:24x12"),
        Surface::new(flat, DegeneratePolicy::Drop).unwrap(),
    ] {
        let m = s.mesh();
        let hats = hat_gradients(m, s.measures());
        let u: Vec<f64> = m
            .positions
            .iter()
            .map(|p| (3.0 * p.x).sin() + p.y * p.z)
            .collect();
        let gu = s.gradient() * faer::Mat::from_fn(u.len(), 1, |i, _| u[i]);
        let mut worst = 0.0f64;
        for f in 0..m.n_faces() {
            let g = face_gradient(&hats, &m.triangles, &u, f);
            for c in 0..3 {
                let e = (g[c] - gu[(3 * f + c, 0)]).abs();
                worst = worst.max(e / gu.norm_max());
            }
        }
        assert!(worst < 1e-14, "relative difference {worst:e}");
    }
}

/// The distance equals the heat method written out with the library's sparse operators
/// (G and Gᵀ as matrices, the screened Poisson and Poisson solvers): the per-face kernel and
/// the hand-written supernodal solves change nothing beyond rounding.
#[test]
fn distance_equals_the_method_written_with_sparse_operators() {
    use hodge::operators::MassKind;
    for (spec, sources) in [("icosphere:4", vec![0usize, 900]), ("torus:60x30", vec![7])] {
        let s = surface(spec);
        let solver = s.heat_geodesic(1.0).unwrap();
        let d = solver.distance(&sources).unwrap();
        let n = s.mesh().n_vertices();
        let mut delta = faer::Mat::<f64>::zeros(n, 1);
        for &v in &sources {
            delta[(v, 0)] = 1.0;
        }
        let heat = s
            .screened_poisson(solver.t(), MassKind::Barycentric)
            .unwrap();
        let u = heat.solve_weak(delta.as_ref()).unwrap();
        let mut x = s.gradient() * &u;
        let areas = s.face_areas();
        for (f, &a) in areas.iter().enumerate() {
            let g = DVec3::new(x[(3 * f, 0)], x[(3 * f + 1, 0)], x[(3 * f + 2, 0)]);
            for c in 0..3 {
                x[(3 * f + c, 0)] = -a * g[c] / g.length();
            }
        }
        let b = s.gradient().transpose() * &x;
        let mass = s.mass_diagonal(MassKind::Barycentric);
        let f = faer::Mat::from_fn(n, 1, |i, _| b[(i, 0)] / mass[i]);
        let phi = s
            .poisson(MassKind::Barycentric)
            .unwrap()
            .solve(f.as_ref())
            .unwrap();
        let shift = sources
            .iter()
            .map(|&v| phi[(v, 0)])
            .fold(f64::INFINITY, f64::min);
        let worst = (0..n)
            .map(|i| (d[i] - (phi[(i, 0)] - shift)).abs())
            .fold(0.0f64, f64::max);
        let max = d.iter().cloned().fold(0.0f64, f64::max);
        assert!(
            worst < 1e-10 * max,
            "{spec}: differs by {worst:e} (max distance {max:e})"
        );
    }
}

/// Crane et al.'s §3.2 boundary treatment on the flat square: the heat as the average of the
/// Neumann and Dirichlet solutions, against the Euclidean distance. Error max / mean near the
/// boundary (vertices within 0.1 of it) and over all vertices, observed:
///
/// | t/h² | grid | source | near, Neumann | near, averaged | all, Neumann | all, averaged |
/// |---|---|---|---|---|---|---|
/// | 1 | 32 | (0.5, 0.5) | 2.63e-2 / 1.12e-2 | 3.37e-2 / 8.86e-3 | 2.63e-2 / 7.78e-3 | 3.37e-2 / 6.83e-3 |
/// | 1 | 32 | (0.3, 0.6) | 3.23e-2 / 1.01e-2 | 3.19e-2 / 9.43e-3 | 3.23e-2 / 7.21e-3 | 3.19e-2 / 8.42e-3 |
/// | 1 | 32 | (0.1, 0.5) | 3.11e-2 / 1.10e-2 | 3.31e-2 / 1.07e-2 | 3.11e-2 / 8.32e-3 | 3.31e-2 / 9.97e-3 |
/// | 1 | 64 | (0.5, 0.5) | 1.73e-2 / 7.45e-3 | 2.28e-2 / 7.26e-3 | 1.73e-2 / 5.30e-3 | 2.28e-2 / 5.38e-3 |
/// | 1 | 64 | (0.3, 0.6) | 1.95e-2 / 6.70e-3 | 2.20e-2 / 7.65e-3 | 1.95e-2 / 5.27e-3 | 2.20e-2 / 6.81e-3 |
/// | 1 | 64 | (0.1, 0.5) | 1.71e-2 / 6.21e-3 | 2.41e-2 / 8.80e-3 | 1.71e-2 / 4.69e-3 | 2.41e-2 / 8.30e-3 |
/// | 10 | 32 | (0.5, 0.5) | 4.48e-2 / 2.01e-2 | 2.39e-2 / 4.56e-3 | 4.48e-2 / 1.25e-2 | 2.39e-2 / 4.15e-3 |
/// | 10 | 32 | (0.3, 0.6) | 7.78e-2 / 2.17e-2 | 2.19e-2 / 4.43e-3 | 7.78e-2 / 1.80e-2 | 2.19e-2 / 4.02e-3 |
/// | 10 | 32 | (0.1, 0.5) | 7.79e-2 / 3.52e-2 | 3.60e-2 / 9.19e-3 | 7.79e-2 / 3.59e-2 | 3.60e-2 / 7.45e-3 |
/// | 10 | 64 | (0.5, 0.5) | 3.57e-2 / 1.29e-2 | 1.19e-2 / 2.43e-3 | 3.57e-2 / 7.38e-3 | 1.19e-2 / 2.18e-3 |
/// | 10 | 64 | (0.3, 0.6) | 5.05e-2 / 1.26e-2 | 1.04e-2 / 2.51e-3 | 5.05e-2 / 9.31e-3 | 1.04e-2 / 2.37e-3 |
/// | 10 | 64 | (0.1, 0.5) | 5.31e-2 / 2.10e-2 | 1.50e-2 / 1.96e-3 | 5.31e-2 / 2.07e-2 | 1.50e-2 / 1.35e-3 |
///
/// At t = h² the boundary hardly matters and the average is no better (slightly worse away
/// from the centre); at t = 10h² (and 100h²: near-boundary means 2.7e-2 → 5.5e-3 at the
/// centre of grid:32) the Neumann distance is bent by the boundary and the average is 4–10×
/// better near it, and better than either at t = h². The test asserts the t = 10h² gain.
#[test]
fn averaged_boundary_condition_is_better_near_the_boundary() {
    use hodge::geodesic::{HeatBoundary, HeatGeodesic};
    for tf in [1.0, 10.0] {
        for n in [32, 64] {
            let s = surface(&format!("grid:{n}"));
            let p = s.mesh().positions.clone();
            let nearest = |q: DVec3| {
                (0..p.len())
                    .min_by(|&a, &b| (p[a] - q).length().total_cmp(&(p[b] - q).length()))
                    .unwrap()
            };
            let near_boundary: Vec<usize> = (0..p.len())
                .filter(|&i| p[i].x.min(p[i].y).min(1.0 - p[i].x).min(1.0 - p[i].y) < 0.1)
                .collect();
            let all: Vec<usize> = (0..p.len()).collect();
            let neumann = HeatGeodesic::with_boundary(&s, tf, HeatBoundary::Neumann).unwrap();
            let averaged = HeatGeodesic::with_boundary(&s, tf, HeatBoundary::Averaged).unwrap();
            for q in [
                DVec3::new(0.5, 0.5, 0.0),
                DVec3::new(0.3, 0.6, 0.0),
                DVec3::new(0.1, 0.5, 0.0),
            ] {
                let src = nearest(q);
                let exact = |i: usize| (p[i] - p[src]).length();
                let err = |d: &[f64], set: &[usize]| {
                    let e: Vec<f64> = set.iter().map(|&i| (d[i] - exact(i)).abs()).collect();
                    (
                        e.iter().cloned().fold(0.0f64, f64::max),
                        e.iter().sum::<f64>() / e.len() as f64,
                    )
                };
                let dn = neumann.distance(&[src]).unwrap();
                let da = averaged.distance(&[src]).unwrap();
                let (nb, ab) = (err(&dn, &near_boundary), err(&da, &near_boundary));
                let (na, aa) = (err(&dn, &all), err(&da, &all));
                eprintln!(
                    "| {tf} | {n} | ({:.1}, {:.1}) | {:.2e} / {:.2e} | {:.2e} / {:.2e} | {:.2e} / {:.2e} | {:.2e} / {:.2e} |",
                    q.x, q.y, nb.0, nb.1, ab.0, ab.1, na.0, na.1, aa.0, aa.1
                );
                assert_eq!(da[src], 0.0);
                assert!(da.iter().all(|x| x.is_finite() && *x >= -1e-12));
                if tf == 10.0 {
                    assert!(
                        ab.1 < 0.5 * nb.1 && ab.0 < nb.0 && aa.1 < na.1,
                        "t = {tf}h², grid:{n}, source {q}: averaged {ab:?} {aa:?}, Neumann {nb:?} {na:?}"
                    );
                }
            }
        }
    }
    // A closed surface has no boundary: the option changes nothing.
    let s = surface("icosphere:3");
    let a = HeatGeodesic::with_boundary(&s, 1.0, HeatBoundary::Averaged).unwrap();
    assert_eq!(
        a.distance(&[5]).unwrap(),
        s.heat_geodesic(1.0).unwrap().distance(&[5]).unwrap()
    );
}

/// `hodge geodesic --boundary averaged` gives the library's averaged distance and says so in
/// its JSON; `neumann` is the default; another word is refused.
#[test]
fn cli_boundary_option() {
    use hodge::geodesic::{HeatBoundary, HeatGeodesic};
    let s = surface("grid:16");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "geodesic",
            "grid:16",
            "--source",
            "140",
            "--t-factor",
            "10",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = common::hodge(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    for (extra, condition, name) in [
        (&[][..], HeatBoundary::Neumann, "neumann"),
        (
            &["--boundary", "averaged"][..],
            HeatBoundary::Averaged,
            "averaged",
        ),
    ] {
        let j = run(extra);
        assert_eq!(j["boundary"], name);
        let d = HeatGeodesic::with_boundary(&s, 10.0, condition)
            .unwrap()
            .distance(&[140])
            .unwrap();
        // serde_json's default float parser may be off by one unit in the last place.
        let max = d.iter().cloned().fold(0.0, f64::max);
        assert!((j["max_distance"].as_f64().unwrap() - max).abs() <= 4.0 * f64::EPSILON * max);
    }
    // The two differ (the option reaches the solver).
    assert_ne!(
        run(&[])["max_distance"],
        run(&["--boundary", "averaged"])["max_distance"]
    );
    let o = common::hodge(&[
        "geodesic",
        "grid:16",
        "--source",
        "1",
        "--boundary",
        "dirichlet",
    ]);
    assert_eq!(o.status.code(), Some(2));
}
