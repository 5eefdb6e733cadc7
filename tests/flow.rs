//! Curvature flows and smoothing.
mod common;

use glam::DVec3;
use hodge::flow::{
    Boundary, DegenerateMode, Flow, FlowKind, FlowOptions, Weights, surface_centroid,
};
use hodge::geometry::{DegeneratePolicy, Measures, enclosed_volume, total_area};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;

fn mean_radius(mesh: &TriMesh) -> f64 {
    mesh.positions.iter().map(|p| p.length()).sum::<f64>() / mesh.n_vertices() as f64
}

/// Standard deviation of the vertex distances to the surface centroid, over their mean.
fn roundness(mesh: &TriMesh) -> f64 {
    let meas = Measures::new(mesh, DegeneratePolicy::Clamp(1e5)).unwrap();
    roundness_about(mesh, surface_centroid(mesh, &meas))
}

/// The same about the plain vertex average (weights every vertex equally, so dense regions
/// pull it).
fn roundness_vertex_mean(mesh: &TriMesh) -> f64 {
    let c = mesh.positions.iter().copied().sum::<DVec3>() / mesh.n_vertices() as f64;
    roundness_about(mesh, c)
}

fn roundness_about(mesh: &TriMesh, c: DVec3) -> f64 {
    let d: Vec<f64> = mesh.positions.iter().map(|p| p.distance(c)).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64;
    var.sqrt() / mean
}

/// A deterministic radial perturbation of a mesh's vertices.
fn noisy(mesh: &TriMesh, amplitude: f64) -> TriMesh {
    let mut state = 12345u64;
    let mut positions = mesh.positions.clone();
    for p in &mut positions {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        *p *= 1.0 + amplitude * u;
    }
    TriMesh::new(positions, mesh.triangles.clone()).unwrap()
}

#[test]
fn mcf_sphere_radius_follows_sqrt_1_minus_4t_and_area_decreases() {
    let mut flow = Flow::new(Builtin::Icosphere { level: 4 }.mesh(), {
        let mut o = FlowOptions::new(FlowKind::Mcf);
        o.dt = 1e-3;
        o
    })
    .unwrap();
    let mut area = total_area(flow.mesh());
    for _ in 0..100 {
        let r = flow.step().unwrap();
        assert!(
            r.area < area,
            "area rose at step {}: {} -> {}",
            r.step,
            area,
            r.area
        );
        area = r.area;
    }
    assert!((flow.time() - 0.1).abs() < 1e-12);
    let r = mean_radius(flow.mesh());
    let exact = (1.0f64 - 4.0 * 0.1).sqrt();
    eprintln!(
        "MCF icosphere:4, t = 0.1: mean radius {r:.5}, exact {exact:.5}, error {:.2e}",
        r - exact
    );
    assert!((r - exact).abs() < 2e-3, "mean radius {r} vs {exact}");
}

#[test]
fn reusing_the_symbolic_analysis_gives_the_fresh_result() {
    let mesh = noisy(&Builtin::Icosphere { level: 3 }.mesh(), 0.1);
    let run = |reuse: bool| {
        let mut o = FlowOptions::new(FlowKind::Mcf);
        o.dt = 2e-3;
        o.reuse_symbolic = reuse;
        let mut f = Flow::new(mesh.clone(), o).unwrap();
        for _ in 0..10 {
            f.step().unwrap();
        }
        f.mesh().clone()
    };
    let (a, b) = (run(true), run(false));
    let d = a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f64::max);
    eprintln!("reused vs fresh symbolic after 10 MCF steps: max difference {d:e}");
    assert!(d < 1e-13, "{d}");
    // The flow moved the mesh (the comparison is not trivial).
    assert!(
        a.positions
            .iter()
            .zip(&mesh.positions)
            .any(|(p, q)| p.distance(*q) > 1e-3)
    );
}

#[test]
fn taubin_keeps_volume_where_laplacian_smoothing_shrinks() {
    let mesh = noisy(&Builtin::Icosphere { level: 3 }.mesh(), 0.05);
    let v0 = enclosed_volume(&mesh);
    let run = |kind: FlowKind, dt: f64| {
        let mut o = FlowOptions::new(kind);
        o.dt = dt;
        let mut f = Flow::new(mesh.clone(), o).unwrap();
        for _ in 0..20 {
            f.step().unwrap();
        }
        f.mesh().clone()
    };
    let taubin = run(
        FlowKind::Taubin {
            lambda: 0.33,
            mu: -0.34,
            weights: Weights::Uniform,
        },
        1.0,
    );
    let lap = run(FlowKind::LaplacianExplicit(Weights::Uniform), 0.5);
    let lap_implicit = run(FlowKind::LaplacianImplicit(Weights::Uniform), 0.5);
    let (vt, vl, vi) = (
        enclosed_volume(&taubin),
        enclosed_volume(&lap),
        enclosed_volume(&lap_implicit),
    );
    eprintln!(
        "volume change after 20 steps: taubin {:.3}%, laplacian explicit {:.3}%, implicit {:.3}%",
        100.0 * (vt / v0 - 1.0),
        100.0 * (vl / v0 - 1.0),
        100.0 * (vi / v0 - 1.0)
    );
    assert!((vt / v0 - 1.0).abs() < 0.01, "Taubin volume {vt} vs {v0}");
    assert!(
        vl / v0 < 0.95,
        "Laplacian smoothing should shrink: {vl} vs {v0}"
    );
    assert!(
        vi / v0 < 0.95,
        "implicit Laplacian smoothing should shrink: {vi} vs {v0}"
    );
    // Both smooth: the noise (roundness error) goes down.
    assert!(roundness(&taubin) < 0.5 * roundness(&mesh));
}

#[test]
fn fixed_boundary_does_not_move() {
    let grid = Builtin::Grid { n: 12 }.mesh();
    // Lift the interior into a bump so that the flow has something to do.
    let mesh = grid.map_positions(|p| DVec3::new(p.x, p.y, (p.x * 3.0).sin() * (p.y * 3.0).sin()));
    for kind in [
        FlowKind::Mcf,
        FlowKind::LaplacianImplicit(Weights::Cotan),
        FlowKind::LaplacianExplicit(Weights::Uniform),
    ] {
        let mut o = FlowOptions::new(kind);
        o.dt = 1e-3;
        o.boundary = Boundary::Fixed;
        let mut f = Flow::new(mesh.clone(), o).unwrap();
        for _ in 0..5 {
            f.step().unwrap();
        }
        let bnd = f.topology().boundary_vertices();
        let mut moved_interior = false;
        for (v, b) in bnd.iter().enumerate() {
            if *b {
                assert_eq!(
                    f.mesh().positions[v],
                    mesh.positions[v],
                    "{kind:?}: boundary vertex {v} moved"
                );
            } else if f.mesh().positions[v].distance(mesh.positions[v]) > 1e-6 {
                moved_interior = true;
            }
        }
        assert!(moved_interior, "{kind:?}: nothing moved");
    }
    // Free boundary: the boundary moves.
    let mut o = FlowOptions::new(FlowKind::Mcf);
    o.boundary = Boundary::Free;
    o.dt = 1e-3;
    let mut f = Flow::new(mesh.clone(), o).unwrap();
    f.step().unwrap();
    let bnd = f.topology().boundary_vertices();
    assert!((0..bnd.len()).any(|v| bnd[v] && f.mesh().positions[v] != mesh.positions[v]));
}

#[test]
fn mcf_stops_cleanly_at_degenerate_triangles() {
    // A long thin cylinder under MCF with free boundary pinches: triangles degenerate.
    let mesh = Builtin::Cylinder { n: 16, m: 16 }.mesh();
    let mut o = FlowOptions::new(FlowKind::Mcf);
    o.dt = 0.05;
    o.boundary = Boundary::Free;
    let mut f = Flow::new(mesh.clone(), o).unwrap();
    let mut stopped = None;
    for step in 1..=400 {
        let before = f.mesh().clone();
        match f.step() {
            Ok(_) => {}
            Err(hodge::Error::DegenerateFaces { faces }) => {
                assert!(!faces.is_empty());
                // The flow kept the last good state.
                assert_eq!(f.steps_done(), step - 1);
                assert_eq!(f.mesh(), &before);
                stopped = Some(step);
                break;
            }
            Err(e) => {
                // A failed factorisation as the mesh collapses is also a clean stop.
                assert_eq!(f.steps_done(), step - 1);
                eprintln!("stopped at step {step}: {e}");
                stopped = Some(step);
                break;
            }
        }
    }
    eprintln!("MCF on the open cylinder stopped at step {stopped:?}");
    assert!(stopped.is_some(), "the cylinder never degenerated");
    // With clamping the flow goes past that step.
    let mut o2 = o;
    o2.degenerate = DegenerateMode::Clamp;
    let mut g = Flow::new(mesh, o2).unwrap();
    let mut went_past = true;
    for _ in 0..stopped.unwrap() + 3 {
        if let Err(e) = g.step() {
            eprintln!("clamped flow stopped at step {}: {e}", g.steps_done() + 1);
            went_past = false;
            break;
        }
    }
    eprintln!(
        "with clamped cotangents: reached step {} (past the stop: {went_past})",
        g.steps_done()
    );
    assert!(
        g.steps_done() >= stopped.unwrap(),
        "clamping did not get past step {stopped:?}"
    );
}

#[test]
fn cmcf_rounds_spot() {
    let Some(dir) = common::shared_meshes("cmcf_rounds_spot") else {
        return;
    };
    let mesh = hodge::io::load(dir.join("spot.obj").to_str().unwrap())
        .unwrap()
        .mesh;
    let a0 = total_area(&mesh);
    let mut o = FlowOptions::new(FlowKind::Cmcf);
    o.dt = 1.0;
    let mut f = Flow::new(mesh.clone(), o).unwrap();
    eprintln!(
        "cMCF on spot, τ = 1, mixed mass: initial roundness {:.4}",
        roundness(&mesh)
    );
    let (mut at60, mut at60_vertex) = (f64::NAN, f64::NAN);
    let mut history = Vec::new();
    for step in 1..=150 {
        match f.step() {
            Ok(r) => {
                assert!(
                    (r.area - a0).abs() < 1e-9 * a0,
                    "area not restored: {}",
                    r.area
                );
            }
            Err(e) => {
                eprintln!("cMCF stopped at step {step}: {e}");
                assert!(step > 60, "stopped before 60 steps");
                break;
            }
        }
        let q = roundness(f.mesh());
        history.push((step, q, roundness_vertex_mean(f.mesh())));
        if step == 60 {
            at60 = q;
            at60_vertex = history.last().unwrap().2;
        }
    }
    for (s, q, qv) in history
        .iter()
        .filter(|(s, _, _)| [10, 20, 30, 40, 60, 80, 100, 120, 150].contains(s))
    {
        eprintln!(
            "  step {s:>3}: std/mean of distances to the area centroid {:.3}%, to the vertex mean {:.3}%",
            100.0 * q,
            100.0 * qv
        );
    }
    let best = history.iter().cloned().fold(
        (0, f64::INFINITY, 0.0),
        |a, b| if b.1 < a.1 { b } else { a },
    );
    eprintln!("  best {:.3}% at step {}", 100.0 * best.1, best.0);
    // The measure (distances to the vertex average) below 2% after 60 steps; it drifts
    // up afterwards as the vertex distribution concentrates, while the shape itself stays
    // round about its area centroid.
    assert!(
        at60_vertex < 0.02,
        "roundness (vertex mean) after 60 steps {at60_vertex}"
    );
    assert!(
        at60 < 0.01,
        "roundness (area centroid) after 60 steps {at60}"
    );
}

/// The flow's implicit step as it was before it was built on `ScreenedPoisson`: the whole
/// matrix D + τL with the fixed rows and columns replaced by the identity on the same
/// pattern and their coupling moved to the right-hand side.
fn old_mcf_step(mesh: &TriMesh, fixed: &[bool], dt: f64) -> TriMesh {
    use hodge::geometry::{DegeneratePolicy, Measures};
    use hodge::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
    use hodge::solve::{CholeskyOptions, SpdCholesky};
    let topo = hodge::topology::Topology::new(mesh);
    let meas = Measures::new(mesh, DegeneratePolicy::Error).unwrap();
    let w = cotan_weights(&topo, &meas);
    let d = mass_diagonal(mesh, &meas, MassKind::Mixed);
    let pattern = LaplacianPattern::new(&topo);
    let mut a = pattern.assemble_shifted(&d, dt, &w);
    let n = mesh.n_vertices();
    let x = hodge::flow::positions_mat(&mesh.positions);
    let mut rhs = faer::Mat::from_fn(n, 3, |i, j| d[i] * x[(i, j)]);
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    let vals = a.val_mut();
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            let i = ri[p];
            if fixed[j] && !fixed[i] {
                for c in 0..3 {
                    rhs[(i, c)] -= vals[p] * x[(j, c)];
                }
            }
            if fixed[i] || fixed[j] {
                vals[p] = if i == j { 1.0 } else { 0.0 };
            }
        }
    }
    for j in 0..n {
        if fixed[j] {
            for c in 0..3 {
                rhs[(j, c)] = x[(j, c)];
            }
        }
    }
    let chol = SpdCholesky::new(&a, CholeskyOptions::default()).unwrap();
    chol.solve_in_place(rhs.as_mut());
    TriMesh {
        positions: hodge::flow::mat_positions(&rhs),
        triangles: mesh.triangles.clone(),
    }
}

fn max_distance(a: &TriMesh, b: &TriMesh) -> f64 {
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f64::max)
}

#[test]
fn flow_on_screened_poisson_follows_the_old_trajectory() {
    // Torus (closed: nothing fixed) and open cylinder (boundary fixed, plus pins).
    let torus = noisy(&Builtin::Torus { n: 32, m: 16 }.mesh(), 0.05);
    let cylinder = noisy(&Builtin::Cylinder { n: 24, m: 8 }.mesh(), 0.02);
    for (name, mesh, pins) in [
        ("torus", torus, vec![]),
        ("cylinder", cylinder, vec![40usize, 100, 7]),
    ] {
        let mut o = FlowOptions::new(FlowKind::Mcf);
        o.dt = 2e-3;
        let mut flow = Flow::with_pins(mesh.clone(), o, &pins).unwrap();
        let topo = hodge::topology::Topology::new(&mesh);
        let mut fixed = topo.boundary_vertices();
        for &p in &pins {
            fixed[p] = true;
        }
        let mut old = mesh.clone();
        let mut worst = 0.0f64;
        for _ in 0..5 {
            flow.step().unwrap();
            old = old_mcf_step(&old, &fixed, o.dt);
            worst = worst.max(max_distance(flow.mesh(), &old));
        }
        eprintln!("{name}: old vs new MCF after 5 steps: max difference {worst:e}");
        assert!(worst < 1e-13, "{name}: {worst:e}");
        assert!(
            max_distance(flow.mesh(), &mesh) > 1e-3,
            "{name}: the flow moved"
        );
        for &p in &pins {
            assert_eq!(flow.mesh().positions[p], mesh.positions[p]);
        }
    }
}

#[test]
fn pinned_vertices_do_not_move_in_any_flow() {
    let mesh = noisy(&Builtin::Icosphere { level: 2 }.mesh(), 0.1);
    let pins = [0usize, 5, 77, 120];
    for kind in [
        FlowKind::Mcf,
        FlowKind::Cmcf,
        FlowKind::LaplacianImplicit(Weights::Uniform),
        FlowKind::LaplacianExplicit(Weights::Cotan),
        FlowKind::Taubin {
            lambda: 0.33,
            mu: -0.34,
            weights: Weights::Uniform,
        },
    ] {
        let mut o = FlowOptions::new(kind);
        o.dt = 1e-3;
        let mut f = Flow::with_pins(mesh.clone(), o, &pins).unwrap();
        for _ in 0..3 {
            f.step().unwrap();
        }
        for &p in &pins {
            assert_eq!(f.mesh().positions[p], mesh.positions[p], "{}", kind.name());
        }
        assert!(max_distance(f.mesh(), &mesh) > 1e-4, "{}", kind.name());
    }
    let o = FlowOptions::new(FlowKind::Mcf);
    let n = mesh.n_vertices();
    for bad in [vec![n], vec![3, 3]] {
        assert!(matches!(
            Flow::with_pins(mesh.clone(), o, &bad),
            Err(hodge::Error::InvalidArgument { .. })
        ));
    }
}

#[test]
fn cmcf_displacement_does_not_count_the_recentring() {
    // Far from the origin, the first cMCF step re-centres by about 100: the displacement
    // reported is the shape's change, as for the same mesh at the origin.
    let mesh = noisy(&Builtin::Icosphere { level: 2 }.mesh(), 0.1);
    let mut far = mesh.clone();
    for p in &mut far.positions {
        *p += DVec3::new(100.0, -50.0, 30.0);
    }
    let mut o = FlowOptions::new(FlowKind::Cmcf);
    o.dt = 1e-2;
    let near = Flow::new(mesh, o).unwrap().step().unwrap().max_displacement;
    let far = Flow::new(far, o).unwrap().step().unwrap().max_displacement;
    eprintln!("cMCF first-step displacement: {near:e} at the origin, {far:e} far from it");
    assert!(near > 1e-3 && near < 0.5, "{near}");
    assert!((far - near).abs() < 1e-9 * 100.0, "{near} vs {far}");
}

#[test]
fn drop_mode_goes_past_degenerate_triangles() {
    // A grid with one triangle made collinear (a corner moved to the midpoint of the opposite
    // edge). Stop refuses it; drop starts without it (zero area and cotangents) and the step
    // runs (smoothing then moves the corner off the line).
    let mut mesh = Builtin::Grid { n: 4 }.mesh();
    let t = mesh.triangles[10];
    let [a, b, c] = t.map(|i| i as usize);
    mesh.positions[c] = (mesh.positions[a] + mesh.positions[b]) * 0.5;
    let mut o = FlowOptions::new(FlowKind::LaplacianImplicit(Weights::Cotan));
    o.dt = 1e-3;
    assert!(matches!(
        Flow::new(mesh.clone(), o),
        Err(hodge::Error::DegenerateFaces { .. })
    ));
    o.degenerate = DegenerateMode::Drop;
    match Flow::new(mesh, o) {
        Ok(mut f) => match f.step() {
            Ok(r) => assert!(r.max_displacement > 0.0 && r.area > 0.9, "{r:?}"),
            // A vertex whose triangles are all dropped has no mass: refused, named.
            Err(e) => assert!(e.to_string().contains("mass"), "{e}"),
        },
        Err(e) => panic!("drop mode refused the mesh: {e}"),
    }
}
