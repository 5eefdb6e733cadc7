//! The Steiner-volume check: predicted coefficients, the independent measurement, the fits and
//! the convexity analysis.
mod common;

use glam::{DMat3, DVec3};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::steiner::measure::{DistanceOracle, measure_parallel_volumes};
use hodge::steiner::{
    EdgeClass, SteinerOptions, SteinerReport, VertexClass, default_eps, prepare, steiner,
};
use std::f64::consts::PI;

fn run(mesh: &TriMesh, eps: Option<Vec<f64>>, samples: u64, seed: u64) -> SteinerReport {
    steiner(mesh, &SteinerOptions { eps, samples, seed }, &()).expect("steiner check runs")
}

/// A small deterministic generator (SplitMix64) for test point sets.
struct Mix(u64);
impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn rotation() -> DMat3 {
    DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7)
}

fn convex_hull_of_random_points(n: usize, seed: u64) -> TriMesh {
    let mut g = Mix(seed);
    let pts: Vec<parry3d_f64::math::Vector> = (0..n)
        .map(|_| parry3d_f64::math::Vector::new(g.next() - 0.5, g.next() - 0.5, 0.8 * g.next()))
        .collect();
    let (v, t) = parry3d_f64::transformation::convex_hull(&pts);
    TriMesh::new(v.iter().map(|p| DVec3::new(p.x, p.y, p.z)).collect(), t).unwrap()
}

fn unit_cube_exact(e: f64) -> f64 {
    1.0 + 6.0 * e + 3.0 * PI * e * e + 4.0 * PI / 3.0 * e * e * e
}

#[test]
fn cube_predicted_polynomial_is_exact() {
    let prep = prepare(&Builtin::Cube.mesh()).unwrap();
    let c = prep.predicted;
    assert!((c.volume - 1.0).abs() < 1e-15);
    assert!((c.area - 6.0).abs() < 1e-14);
    assert!((c.total_mean_curvature - 3.0 * PI).abs() < 1e-13);
    assert!((c.total_angle_defect - 4.0 * PI).abs() < 1e-13);
    for e in [0.0, 1e-3, 0.1, 0.5, 1.0, 3.0, 10.0] {
        let (p, x) = (c.volume_at(e), unit_cube_exact(e));
        assert!(
            (p - x).abs() <= 4.0 * f64::EPSILON * x,
            "ε = {e}: {p} vs {x}"
        );
    }
    assert!(prep.convexity.convex);
    assert_eq!(prep.convexity.reflex_correction, 0.0);
    // The 6 face diagonals are flat, the 12 cube edges convex.
    let flat = prep
        .convexity
        .edges
        .iter()
        .filter(|c| **c == EdgeClass::Flat)
        .count();
    assert_eq!(flat, 6);
}

#[test]
fn cube_measured_agrees_with_exact_volume_within_error_bar() {
    let cube = Builtin::Cube.mesh();
    let r = run(&cube, None, 200_000, 7);
    assert_eq!(r.eps.len(), 7);
    for i in 0..r.eps.len() {
        let exact = unit_cube_exact(r.eps[i]);
        let (m, s) = (r.measured[i], r.measured_error[i]);
        assert!(
            s > 0.0 && s < 2e-3 * exact,
            "ε = {}: error bar {s}",
            r.eps[i]
        );
        assert!(
            (m - exact).abs() <= 3.0 * s,
            "ε = {}: {m} ± {s} vs {exact}",
            r.eps[i]
        );
        assert!(r.agree[i]);
    }
    assert_eq!(r.agree_up_to, Some(r.eps[6]));
    // The solid itself, from the same samples.
    assert!((r.measured_solid_volume - 1.0).abs() <= 3.0 * r.measured_solid_volume_error);
}

#[test]
fn standard_errors_are_honest_across_seeds() {
    // z = (measured − exact)/σ over independent seeds should have mean square ≈ 1: a too small
    // σ inflates it, a too large one deflates it.
    let cube = Builtin::Cube.mesh().map_positions(|p| rotation() * p);
    let eps = vec![0.01, 0.1, 0.5];
    let (mut sum, mut n) = (0.0, 0);
    for seed in 0..24 {
        let m = measure_parallel_volumes(&cube, &eps, 6_000, seed, &()).unwrap();
        for (k, &e) in eps.iter().enumerate() {
            let z = (m.volumes[k] - unit_cube_exact(e)) / m.std_error(k);
            sum += z * z;
            n += 1;
        }
        let z0 = (m.solid_volume - 1.0) / m.solid_std_error();
        sum += z0 * z0;
        n += 1;
    }
    let ms = sum / n as f64;
    eprintln!("mean z² over {n} estimates: {ms:.3}");
    assert!((0.5..=1.8).contains(&ms), "mean z² = {ms}");
}

#[test]
fn convex_polytopes_agree_within_three_standard_errors() {
    let hull = convex_hull_of_random_points(40, 3);
    let cube = Builtin::Cube.mesh().map_positions(|p| {
        rotation() * (DVec3::new(2.0, 0.5, 1.25) * p) + DVec3::new(3.0, -1.0, 0.5)
    });
    let meshes: Vec<(&str, TriMesh)> = vec![
        ("tetrahedron", Builtin::Tetrahedron.mesh()),
        ("octahedron", Builtin::Octahedron.mesh()),
        ("icosahedron", Builtin::Icosahedron.mesh()),
        ("icosphere:2", Builtin::Icosphere { level: 2 }.mesh()),
        ("hull of 40 random points", hull),
        ("scaled rotated cube", cube),
    ];
    for (name, mesh) in meshes {
        let r = run(&mesh, None, 120_000, 11);
        assert!(r.convex, "{name} classified non-convex");
        assert_eq!(r.reflex_edges, 0, "{name}");
        assert_eq!(r.nonconvex_vertices, 0.0, "{name}");
        assert!(
            (r.gauss_bonnet.sum_defects - 4.0 * PI).abs() < 1e-10,
            "{name}: ΣD"
        );
        assert!(
            (r.gauss_bonnet.sum_ka - 4.0 * PI).abs() < 1e-10,
            "{name}: ΣKA"
        );
        for i in 0..r.eps.len() {
            let d = r.measured[i] - r.predicted[i];
            assert!(
                d.abs() <= 3.0 * r.measured_error[i],
                "{name} ε = {}: measured {} ± {} predicted {}",
                r.eps[i],
                r.measured[i],
                r.measured_error[i],
                r.predicted[i]
            );
        }
        // The fit covers every radius, and each measured coefficient agrees.
        assert_eq!(r.fit_max_eps, r.eps.last().copied(), "{name}");
        let c = &r.coefficients;
        for (what, x) in [
            ("V", c.volume),
            ("A", c.area),
            ("M", c.total_mean_curvature),
            ("ΣD", c.total_angle_defect),
        ] {
            let (m, s) = (x.measured.unwrap(), x.measured_error.unwrap());
            assert!(
                (m - x.predicted).abs() <= 3.0 * s,
                "{name} {what}: measured {m} ± {s} predicted {}",
                x.predicted
            );
        }
    }
}

#[test]
fn mesh_far_from_the_origin() {
    let offset = DVec3::new(1e4, -2e4, 3e4);
    let ico = Builtin::Icosahedron.mesh();
    let far = ico.map_positions(|p| p + offset);
    let (a, b) = (
        prepare(&ico).unwrap().predicted,
        prepare(&far).unwrap().predicted,
    );
    assert!(
        (a.volume - b.volume).abs() < 1e-9 * a.volume,
        "{} vs {}",
        a.volume,
        b.volume
    );
    let r = run(&far, None, 100_000, 8);
    for i in 0..r.eps.len() {
        assert!(
            r.agree[i],
            "ε = {}: {} vs {}",
            r.eps[i], r.measured[i], r.predicted[i]
        );
    }
}

#[test]
fn scaling_multiplies_coefficients_by_powers_of_s() {
    let base = Builtin::Icosphere { level: 1 }
        .mesh()
        .map_positions(|p| DVec3::new(1.3, 1.0, 0.7) * p);
    let s = 2.5;
    let big = base.map_positions(|p| s * p);
    let (a, b) = (
        prepare(&base).unwrap().predicted,
        prepare(&big).unwrap().predicted,
    );
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
    assert!(close(b.volume, s.powi(3) * a.volume));
    assert!(close(b.area, s * s * a.area));
    assert!(close(b.total_mean_curvature, s * a.total_mean_curvature));
    assert!(close(b.total_angle_defect, a.total_angle_defect));
    assert_eq!(a.scaled(s), a.scaled(s)); // the helper is pure
    assert!(close(a.scaled(s).volume, b.volume));
    // The measured coefficients scale too (independent measurements, within their errors).
    let eps: Vec<f64> = default_eps(&base);
    let ra = run(&base, Some(eps.clone()), 150_000, 1);
    let rb = run(&big, Some(eps.iter().map(|e| s * e).collect()), 150_000, 2);
    for (i, e) in eps.iter().enumerate() {
        let (ma, sa) = (s.powi(3) * ra.measured[i], s.powi(3) * ra.measured_error[i]);
        let (mb, sb) = (rb.measured[i], rb.measured_error[i]);
        assert!(
            (ma - mb).abs() <= 3.0 * (sa * sa + sb * sb).sqrt(),
            "ε = {e}: {ma} vs {mb}"
        );
    }
    for (pw, x, y) in [
        (2, ra.coefficients.area, rb.coefficients.area),
        (
            1,
            ra.coefficients.total_mean_curvature,
            rb.coefficients.total_mean_curvature,
        ),
        (
            0,
            ra.coefficients.total_angle_defect,
            rb.coefficients.total_angle_defect,
        ),
    ] {
        let f = s.powi(pw);
        let (xa, ea) = (f * x.measured.unwrap(), f * x.measured_error.unwrap());
        let (xb, eb) = (y.measured.unwrap(), y.measured_error.unwrap());
        assert!(
            (xa - xb).abs() <= 3.0 * (ea * ea + eb * eb).sqrt(),
            "s^{pw}: {xa} vs {xb}"
        );
    }
}

#[test]
fn torus_reflex_edges_are_on_the_inner_half() {
    let r_big = 2.0;
    let prep = prepare(&Builtin::Torus { n: 64, m: 32 }.mesh()).unwrap();
    let cv = &prep.convexity;
    assert!(!cv.convex);
    assert!(cv.reflex_edges > 0 && cv.nonconvex_edge_fraction > 0.1);
    for (e, &[a, b]) in prep.topology.edges.iter().enumerate() {
        let mid = 0.5 * (prep.mesh.positions[a as usize] + prep.mesh.positions[b as usize]);
        if cv.edges[e] == EdgeClass::Reflex {
            // Negative curvature around the axis lives where the tube faces the hole.
            assert!(
                mid.truncate().length() < r_big,
                "reflex edge {e} at ρ = {}",
                mid.truncate().length()
            );
        }
    }
    // Vertices on the outer equator are convex; on the inner equator saddles.
    for (v, p) in prep.mesh.positions.iter().enumerate() {
        let rho = p.truncate().length();
        if rho > 2.9 {
            assert_eq!(cv.vertices[v], Some(VertexClass::Convex));
        }
        if rho < 1.1 {
            assert_eq!(cv.vertices[v], Some(VertexClass::Saddle));
        }
    }
    assert!(prep.gauss_bonnet.residual.abs() < 1e-9);
    assert!(cv.reflex_correction > 0.0);
}

#[test]
fn coarse_torus_departs_below_steiner_as_the_reflex_analysis_says() {
    // On a coarse torus (turning angles near 2π/8) the reflex-edge correction C ε² is large
    // enough to measure while the offsets are still local (ε well below the hole's radius).
    let prep = prepare(&Builtin::Torus { n: 8, m: 6 }.mesh()).unwrap();
    let c = prep.predicted;
    let corr = prep.convexity.reflex_correction;
    assert!(corr > 0.1, "C = {corr}");
    let eps = vec![0.4, 0.6];
    let m = measure_parallel_volumes(&prep.mesh, &eps, 800_000, 5, &()).unwrap();
    for (k, &e) in eps.iter().enumerate() {
        let (measured, sd) = (m.volumes[k], m.std_error(k));
        let steiner = c.volume_at(e);
        let corrected = steiner - corr * e * e;
        // Significantly below the Steiner polynomial, the way the reflex analysis says...
        assert!(
            measured < steiner - 3.0 * sd,
            "ε = {e}: {measured} ± {sd} vs Steiner {steiner}"
        );
        // ... and the reflex-corrected prediction is the closer one.
        assert!(
            (measured - corrected).abs() < (measured - steiner).abs(),
            "ε = {e}: measured {measured}, Steiner {steiner}, corrected {corrected}"
        );
    }
}

#[test]
fn torus_agrees_below_the_hole_and_departs_beyond() {
    let torus = Builtin::Torus { n: 64, m: 32 }.mesh();
    let r = run(
        &torus,
        Some(vec![0.05, 0.2, 0.5, 0.8, 2.0, 4.0]),
        200_000,
        3,
    );
    assert!(!r.convex);
    // Below ε = R − r = 1 the offsets stay local and the correction is below the error bar.
    for i in 0..4 {
        assert!(
            r.agree[i],
            "ε = {}: rel. diff {}",
            r.eps[i], r.relative_difference[i]
        );
    }
    // Once the hole fills the solid's offset turns into a ball: its χ is no longer the
    // torus's 0 and the volume exceeds the (ε³-free) Steiner polynomial.
    for i in 4..6 {
        assert!(
            !r.agree[i] && r.measured[i] > r.predicted[i],
            "ε = {}",
            r.eps[i]
        );
    }
    assert_eq!(r.agree_up_to, Some(0.8));
}

#[test]
fn spot_nonconvex_parts_and_departure_direction() {
    let Some(dir) = common::shared_meshes("spot_nonconvex_parts_and_departure_direction") else {
        return;
    };
    let path = dir.join("spot.obj");
    if !path.is_file() {
        eprintln!(
            "SKIPPED spot_nonconvex_parts_and_departure_direction: no {}",
            path.display()
        );
        return;
    }
    let mesh = hodge::io::read_mesh(&path).unwrap().mesh;
    let r = run(&mesh, None, 300_000, 0);
    assert!(!r.convex);
    assert!(r.reflex_edges > 0 && r.nonconvex_edges > 0.05 && r.nonconvex_vertices > 0.05);
    assert!((r.gauss_bonnet.sum_ka - 4.0 * PI).abs() < 1e-9);
    // Local at the smallest radius: agreement. Where they disagree, measured is smaller, as the
    // overlap of offsets at reflex edges (and, later, of distant parts) says.
    assert!(r.agree[0]);
    let mut departed = 0;
    for i in 0..r.eps.len() {
        if !r.agree[i] {
            departed += 1;
            assert!(r.measured[i] < r.predicted[i], "ε = {}", r.eps[i]);
        }
    }
    assert!(
        departed >= 2,
        "spot should depart from Steiner at the larger radii"
    );
    // The measured volume of the solid is right regardless of convexity.
    let v = r.coefficients.volume;
    assert!((v.measured.unwrap() - v.predicted).abs() <= 3.0 * v.measured_error.unwrap());
}

#[test]
fn open_nonmanifold_and_misoriented_meshes_are_refused() {
    for b in [Builtin::Grid { n: 4 }, Builtin::Cylinder { n: 8, m: 2 }] {
        let e = prepare(&b.mesh()).unwrap_err();
        assert!(matches!(e, hodge::Error::Unsupported { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("closed, oriented, manifold") && text.contains("boundary"),
            "{text}"
        );
    }
    // A cube with one face flipped: not consistently oriented.
    let mut m = Builtin::Cube.mesh();
    m.triangles[0].swap(1, 2);
    let e = prepare(&m).unwrap_err().to_string();
    assert!(e.contains("oriented"), "{e}");
    // Two tetrahedra sharing an edge... make a non-manifold edge: three faces on one edge.
    let mut t = Builtin::Tetrahedron.mesh();
    let extra = t.positions.len() as u32;
    t.positions.push(DVec3::new(3.0, 3.0, 3.0));
    let [a, b, _] = t.triangles[0];
    t.triangles.push([a, b, extra]);
    let e = prepare(&t).unwrap_err().to_string();
    assert!(e.contains("closed, oriented, manifold"), "{e}");
}

#[test]
fn inward_oriented_mesh_is_flipped_with_a_note() {
    let out = Builtin::Icosahedron.mesh();
    let inward = TriMesh {
        positions: out.positions.clone(),
        triangles: out.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
    };
    let (a, b) = (prepare(&out).unwrap(), prepare(&inward).unwrap());
    assert!(!a.orientation_flipped && b.orientation_flipped);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
    assert!(close(a.predicted.volume, b.predicted.volume) && b.predicted.volume > 0.0);
    assert!(close(
        a.predicted.total_mean_curvature,
        b.predicted.total_mean_curvature
    ));
    assert!(b.convexity.convex);
}

#[test]
fn measurement_is_deterministic_for_a_seed_and_thread_count_independent() {
    let mesh = Builtin::Torus { n: 16, m: 8 }.mesh();
    let eps = vec![0.05, 0.5];
    let a = measure_parallel_volumes(&mesh, &eps, 40_000, 9, &()).unwrap();
    let b = common::on_threads(1, || {
        measure_parallel_volumes(&mesh, &eps, 40_000, 9, &()).unwrap()
    });
    assert_eq!(a.volumes, b.volumes);
    assert_eq!(a.solid_volume, b.solid_volume);
    assert_eq!(a.covariance, b.covariance);
    let c = measure_parallel_volumes(&mesh, &eps, 40_000, 10, &()).unwrap();
    assert_ne!(a.volumes, c.volumes);
}

#[test]
fn bad_measurement_arguments_are_errors() {
    let m = Builtin::Cube.mesh();
    assert!(measure_parallel_volumes(&m, &[], 1000, 0, &()).is_err());
    assert!(measure_parallel_volumes(&m, &[0.1, -1.0], 1000, 0, &()).is_err());
    assert!(measure_parallel_volumes(&m, &[f64::NAN], 1000, 0, &()).is_err());
    assert!(measure_parallel_volumes(&m, &[0.1], 3, 0, &()).is_err());
}

/// Generalised winding number by brute force (Van Oosterom–Strackee solid angles).
fn winding_number(mesh: &TriMesh, p: DVec3) -> f64 {
    let mut w = 0.0;
    for f in 0..mesh.n_faces() {
        let [a, b, c] = mesh.corners(f).map(|q| q - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        w += 2.0 * num.atan2(den);
    }
    w / (4.0 * PI)
}

fn check_inside_test(mesh: &TriMesh, n: usize, seed: u64) {
    let oracle = DistanceOracle::new(mesh).unwrap();
    let (lo, hi) = mesh.bounding_box();
    let mut g = Mix(seed);
    let mut checked = 0;
    for i in 0..n {
        // Half uniform in the (grown) box, half just off the surface at random faces.
        let p = if i % 2 == 0 {
            let t = DVec3::new(g.next(), g.next(), g.next());
            lo - 0.1 * (hi - lo) + t * 1.2 * (hi - lo)
        } else {
            let f = (g.next() * mesh.n_faces() as f64) as usize % mesh.n_faces();
            let [a, b, c] = mesh.corners(f);
            let (mut u, mut v) = (g.next(), g.next());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let on = a + u * (b - a) + v * (c - a);
            let jitter = DVec3::new(g.next() - 0.5, g.next() - 0.5, g.next() - 0.5);
            on + 1e-3 * (hi - lo).length() * jitter
        };
        let (u, inside) = oracle.query(p);
        let w = winding_number(mesh, p);
        if u < 1e-9 {
            continue; // on the surface either answer is right
        }
        assert!((w - w.round()).abs() < 1e-6, "winding number {w} at {p}");
        assert_eq!(
            inside,
            w.round() == 1.0,
            "point {p}: parry inside {inside}, winding {w}, distance {u}"
        );
        checked += 1;
    }
    assert!(checked > n / 2);
}

#[test]
fn inside_test_matches_winding_number() {
    check_inside_test(&Builtin::Torus { n: 24, m: 12 }.mesh(), 3000, 1);
    check_inside_test(&Builtin::Cube.mesh(), 2000, 2);
    if let Some(dir) = common::shared_meshes("inside_test_matches_winding_number")
        && dir.join("spot.obj").is_file()
    {
        let spot = hodge::io::read_mesh(&dir.join("spot.obj")).unwrap().mesh;
        check_inside_test(&spot, 2000, 3);
    }
}
