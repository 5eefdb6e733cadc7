//! Accuracy of the curvature against the analytic curvature of the built-in surfaces (the
//! claims of the issue), Gauss–Bonnet on every mesh, invariances, degenerate and unreferenced
//! input, hand-computed values and diagnostics.
// The tests walk several per-vertex arrays side by side: an index loop reads clearest.
#![allow(clippy::needless_range_loop)]

mod common;
mod fixtures;

use glam::{DQuat, DVec3};
use hodge::Error;
use hodge::curvature::{AnalyticError, Curvature, analytic_error};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::MassKind;
use hodge::topology::Topology;
use std::f64::consts::PI;

fn curvature_with(
    mesh: &TriMesh,
    kind: MassKind,
    policy: DegeneratePolicy,
) -> hodge::Result<Curvature> {
    let topo = Topology::new(mesh);
    let measures = Measures::new(mesh, policy)?;
    Curvature::compute(mesh, &topo, &measures, kind)
}

fn curvature(mesh: &TriMesh, kind: MassKind) -> Curvature {
    curvature_with(mesh, kind, DegeneratePolicy::Error).expect("curvature")
}

fn errors(b: Builtin, kind: MassKind) -> AnalyticError {
    let mesh = b.mesh();
    analytic_error(&mesh, &curvature(&mesh, kind), &b).expect("analytic curvature")
}

fn order(coarse: f64, fine: f64) -> f64 {
    (coarse / fine).log2()
}

/// Every field finite, every excluded vertex zero.
fn assert_finite(name: &str, c: &Curvature) {
    let (hn, agn, geo, kk) = (
        c.mean_curvature_normal(),
        c.area_gradient_normals(),
        c.integrated_geodesic_curvature(),
        c.principal_curvatures(),
    );
    for i in 0..c.mass.len() {
        let vals = [
            c.mass[i],
            c.mean_curvature[i],
            c.gaussian_curvature[i],
            c.angle_defect[i],
            geo[i],
            kk[i][0],
            kk[i][1],
        ];
        assert!(
            vals.iter().all(|v| v.is_finite()),
            "{name}: vertex {i}: {vals:?}"
        );
        for v in [hn[i], c.area_gradient[i], c.normals[i], agn[i]] {
            assert!(v.is_finite(), "{name}: vertex {i}: {v:?}");
        }
    }
    assert!(c.total_mean_curvature.is_finite() && c.gauss_bonnet.residual.is_finite());
}

#[test]
fn torus_mixed_converges_at_second_order_with_the_quoted_errors() {
    let ns = [32u32, 64, 128, 256];
    let e: Vec<AnalyticError> = ns
        .iter()
        .map(|&n| errors(Builtin::Torus { n: 2 * n, m: n }, MassKind::Mixed))
        .collect();
    for i in 1..ns.len() {
        let (oh, ok) = (
            order(e[i - 1].h_max, e[i].h_max),
            order(e[i - 1].k_max, e[i].k_max),
        );
        eprintln!(
            "torus {}x{}: H_max {:.3e} (order {oh:.3}), K_max {:.3e} (order {ok:.3})",
            2 * ns[i],
            ns[i],
            e[i].h_max,
            e[i].k_max
        );
        assert!((1.8..=2.2).contains(&oh), "H order {oh} at N = {}", ns[i]);
        assert!((1.8..=2.2).contains(&ok), "K order {ok} at N = {}", ns[i]);
    }
    // 256x128: about 2.3e-4 (H) and 3.4e-4 (K) with libigl on the same construction.
    let at = &e[2];
    assert!(
        at.h_max < 3e-4 && at.h_max > 1e-4,
        "torus 256x128 H_max {}",
        at.h_max
    );
    assert!(
        at.k_max < 4.5e-4 && at.k_max > 1.5e-4,
        "torus 256x128 K_max {}",
        at.k_max
    );
}

#[test]
fn icosphere_mixed_converges_at_second_order_in_the_level() {
    let e: Vec<AnalyticError> = (3..=5)
        .map(|level| errors(Builtin::Icosphere { level }, MassKind::Mixed))
        .collect();
    // Level 4: about 8.7e-6 (H) and 1.4e-3 (K).
    assert!(
        e[1].h_max < 1.0e-5 && e[1].h_max > 7e-6,
        "level 4 H_max {}",
        e[1].h_max
    );
    assert!(
        e[1].k_max < 1.6e-3 && e[1].k_max > 1.2e-3,
        "level 4 K_max {}",
        e[1].k_max
    );
    for i in 1..e.len() {
        let (oh, ok) = (
            order(e[i - 1].h_max, e[i].h_max),
            order(e[i - 1].k_max, e[i].k_max),
        );
        assert!((1.8..=2.2).contains(&oh), "H order {oh} at level {}", i + 3);
        assert!((1.8..=2.2).contains(&ok), "K order {ok} at level {}", i + 3);
    }
    // All triangles are acute here, so mixed and circumcentric areas coincide.
    let mesh = Builtin::Icosphere { level: 4 }.mesh();
    let (m, c) = (
        curvature(&mesh, MassKind::Mixed),
        curvature(&mesh, MassKind::Circumcentric),
    );
    assert_eq!(m.diagnostics.obtuse_triangles, 0);
    for (a, b) in m.mass.iter().zip(&c.mass) {
        assert!((a - b).abs() <= 1e-15 * a, "mixed {a} vs circumcentric {b}");
    }
}

#[test]
fn icosphere_barycentric_does_not_converge_pointwise() {
    for level in 3..=5 {
        let e = errors(Builtin::Icosphere { level }, MassKind::Barycentric);
        assert!(
            (0.14..0.15).contains(&e.h_max),
            "level {level}: H_max {}",
            e.h_max
        );
        assert!(
            (0.14..0.15).contains(&e.k_max),
            "level {level}: K_max {}",
            e.k_max
        );
    }
}

#[test]
fn sphere_has_positive_mean_curvature_and_outward_normals() {
    for level in 0..=4 {
        let mesh = Builtin::Icosphere { level }.mesh();
        for kind in [
            MassKind::Mixed,
            MassKind::Barycentric,
            MassKind::Circumcentric,
        ] {
            let c = curvature(&mesh, kind);
            let (agn, kk) = (c.area_gradient_normals(), c.principal_curvatures());
            for (i, p) in mesh.positions.iter().enumerate() {
                assert!(c.mean_curvature[i] > 0.0, "level {level} {kind}: H[{i}]");
                assert!(c.normals[i].dot(*p) > 0.99, "normal {i} not outward");
                assert!(agn[i].dot(*p) > 0.99, "area-gradient normal {i}");
                assert!(c.area_gradient[i].dot(*p) > 0.0, "Lx points outward");
                let [k1, k2] = kk[i];
                assert!(k1 >= k2 && k2 > 0.0, "principal curvatures {k1} {k2}");
            }
            assert_eq!(c.diagnostics.inward_components_flipped, 0);
        }
    }
}

#[test]
fn inward_oriented_sphere_is_flipped_outward() {
    let mut mesh = Builtin::Icosphere { level: 2 }.mesh();
    for t in &mut mesh.triangles {
        t.swap(1, 2);
    }
    let c = curvature(&mesh, MassKind::Mixed);
    assert_eq!(c.diagnostics.inward_components_flipped, 1);
    for (i, p) in mesh.positions.iter().enumerate() {
        assert!(
            c.mean_curvature[i] > 0.0,
            "H[{i}] = {}",
            c.mean_curvature[i]
        );
        assert!(c.normals[i].dot(*p) > 0.0);
    }
}

#[test]
fn cylinder_has_h_one_half_and_k_zero_inside() {
    let b = Builtin::Cylinder { n: 48, m: 12 };
    let mesh = b.mesh();
    let c = curvature(&mesh, MassKind::Mixed);
    let geo = c.integrated_geodesic_curvature();
    let mut interior = 0;
    for i in 0..mesh.n_vertices() {
        if c.boundary[i] {
            assert_eq!((c.mean_curvature[i], c.gaussian_curvature[i]), (0.0, 0.0));
            // Straight boundary circles meet flat strips: π − Σθ = π − 2·(π/2) = 0.
            assert!(geo[i].abs() < 1e-12);
            continue;
        }
        interior += 1;
        assert!(
            (c.mean_curvature[i] - 0.5).abs() < 1e-10,
            "H[{i}] = {}",
            c.mean_curvature[i]
        );
        assert!(
            c.gaussian_curvature[i].abs() < 1e-10,
            "K[{i}] = {}",
            c.gaussian_curvature[i]
        );
        assert_eq!(geo[i], 0.0);
    }
    assert_eq!(interior, 48 * 11);
    assert_eq!(c.diagnostics.boundary_vertices, 2 * 48);
    // Only the axial edges bend (each by 2π/n; quads are planar and the diagonals flat), n·m of
    // them of length 1/m: Σψ|e|/2 = π, which is also ∫H dA = (1/2)·2π for the smooth cylinder.
    assert!(
        (c.total_mean_curvature - PI).abs() < 1e-12,
        "{}",
        c.total_mean_curvature
    );
}

#[test]
fn grid_is_flat_inside_and_its_boundary_turns_once() {
    let mesh = Builtin::Grid { n: 8 }.mesh();
    let c = curvature(&mesh, MassKind::Mixed);
    let hn = c.mean_curvature_normal();
    for i in 0..mesh.n_vertices() {
        assert!(c.mean_curvature[i].abs() < 1e-12 && c.gaussian_curvature[i].abs() < 1e-12);
        assert!(hn[i].z.abs() < 1e-12);
    }
    assert!(c.gauss_bonnet.total_angle_defect.abs() < 1e-12);
    assert!((c.gauss_bonnet.total_geodesic_curvature - 2.0 * PI).abs() < 1e-12);
    assert_eq!(c.gauss_bonnet.euler_characteristic, 1);
    assert_eq!(c.total_mean_curvature, 0.0);
}

#[test]
fn gauss_bonnet_holds_to_rounding_on_every_mesh() {
    for (name, mesh) in fixtures::all("gauss_bonnet_holds_to_rounding_on_every_mesh") {
        let topo = Topology::new(&mesh);
        for kind in MassKind::ALL {
            let c = curvature(&mesh, kind);
            let r = c.gauss_bonnet.residual;
            assert!(
                r.abs() < 1e-9 * mesh.n_vertices() as f64,
                "{name} ({kind}): Gauss–Bonnet residual {r}"
            );
            // Far tighter than the bound once π's representation error is compensated.
            assert!(
                r.abs() < 1e-11,
                "{name} ({kind}): Gauss–Bonnet residual {r}"
            );
            assert_eq!(
                c.gauss_bonnet.euler_characteristic,
                topo.euler_characteristic()
            );
            if topo.is_closed() {
                assert_eq!(c.gauss_bonnet.total_geodesic_curvature, 0.0, "{name}");
            }
            assert_finite(&name, &c);
        }
    }
}

#[test]
fn curvature_is_invariant_under_rigid_motion_and_relabelling() {
    let mut meshes = vec![
        (
            "icosphere:3".to_string(),
            Builtin::Icosphere { level: 3 }.mesh(),
        ),
        (
            "torus:24x12".to_string(),
            Builtin::Torus { n: 24, m: 12 }.mesh(),
        ),
        (
            "cylinder:12x4".to_string(),
            Builtin::Cylinder { n: 12, m: 4 }.mesh(),
        ),
    ];
    meshes.extend(
        fixtures::shared("curvature_is_invariant_under_rigid_motion_and_relabelling")
            .into_iter()
            .filter(|(n, _)| n == "spot.obj" || n == "suzanne.obj"),
    );
    let q = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.2).normalize(), 2.1);
    let t = DVec3::new(-4.0, 0.5, 10.0);
    for (name, mesh) in meshes {
        let c = curvature(&mesh, MassKind::Mixed);
        let scale_h = c.mean_curvature.iter().fold(0.0f64, |m, h| m.max(h.abs()));
        let scale_k = c
            .gaussian_curvature
            .iter()
            .fold(0.0f64, |m, k| m.max(k.abs()));
        let close = |what: &str, a: &[f64], b: &[f64], perm: &dyn Fn(usize) -> usize, s: f64| {
            for i in 0..a.len() {
                let (x, y) = (a[i], b[perm(i)]);
                assert!(
                    (x - y).abs() <= 1e-9 * s.max(1.0),
                    "{name}: {what}[{i}] {x} vs {y}"
                );
            }
        };
        let moved = mesh.map_positions(|p| q * p + t);
        let m = curvature(&moved, MassKind::Mixed);
        close("H", &c.mean_curvature, &m.mean_curvature, &|i| i, scale_h);
        close(
            "K",
            &c.gaussian_curvature,
            &m.gaussian_curvature,
            &|i| i,
            scale_k,
        );
        for i in 0..mesh.n_vertices() {
            assert!(
                (q * c.normals[i] - m.normals[i]).length() < 1e-9,
                "{name}: normal {i}"
            );
        }
        assert!(
            (c.total_mean_curvature - m.total_mean_curvature).abs()
                < 1e-9 * c.total_mean_curvature.abs().max(1.0),
            "{name}: total mean curvature {} vs {}",
            c.total_mean_curvature,
            m.total_mean_curvature
        );

        let n = mesh.n_vertices();
        let perm: Vec<u32> = (0..n as u32).rev().collect();
        let r = curvature(&mesh.relabel_vertices(&perm), MassKind::Mixed);
        let p = |i: usize| perm[i] as usize;
        close(
            "H (relabelled)",
            &c.mean_curvature,
            &r.mean_curvature,
            &p,
            scale_h,
        );
        close(
            "K (relabelled)",
            &c.gaussian_curvature,
            &r.gaussian_curvature,
            &p,
            scale_k,
        );
        assert_eq!(
            c.boundary.iter().filter(|&&b| b).count(),
            r.boundary.iter().filter(|&&b| b).count()
        );
    }
}

#[test]
fn regular_tetrahedron_by_hand() {
    let mesh = Builtin::Tetrahedron.mesh();
    let c = curvature(&mesh, MassKind::Mixed);
    let (hn, agn) = (c.mean_curvature_normal(), c.area_gradient_normals());
    let s3 = 3f64.sqrt();
    for (i, p) in mesh.positions.iter().enumerate() {
        // Lx_i = (1/√3)(4 x_i − Σ x) = (4/√3) x_i, A_i = 2√3: HN = x_i/3, |x_i| = √3.
        assert!((hn[i] - *p / 3.0).length() < 1e-14);
        assert!((c.mean_curvature[i] - 1.0 / s3).abs() < 1e-14);
        // Three angles of π/3: D = π, K = π/(2√3).
        assert!((c.angle_defect[i] - PI).abs() < 1e-14);
        assert!((c.gaussian_curvature[i] - PI / (2.0 * s3)).abs() < 1e-14);
        // H² = 1/3 < K ≈ 0.907: the principal curvatures are both H.
        assert_eq!(c.principal_curvatures()[i], [c.mean_curvature[i]; 2]);
        assert!((agn[i] - *p / s3).length() < 1e-14);
        assert!((c.normals[i] - *p / s3).length() < 1e-14);
    }
    assert_eq!(c.diagnostics.vertices_h2_below_k, 4);
    // Six edges of length 2√2 turning by ψ = π − arccos(1/3).
    let psi = PI - (1.0f64 / 3.0).acos();
    let hinge = hodge::curvature::hinge_mean_curvature(&mesh, &Topology::new(&mesh));
    assert_eq!(hinge.len(), 6);
    for &h in &hinge {
        assert!((h - psi * 2f64.sqrt()).abs() < 1e-14);
    }
    assert!((c.total_mean_curvature - 6.0 * 2f64.sqrt() * psi).abs() < 1e-13);
    assert!((c.gauss_bonnet.total_angle_defect - 4.0 * PI).abs() < 1e-14);
}

#[test]
fn unreferenced_vertices_are_excluded() {
    let base = Builtin::Icosphere { level: 2 }.mesh();
    let mut positions = base.positions.clone();
    // Two stray vertices, one far away, one at a vertex's position.
    positions.push(DVec3::new(100.0, 0.0, 0.0));
    positions.push(base.positions[0]);
    let mesh = TriMesh::new(positions, base.triangles.clone()).unwrap();
    let (a, b) = (
        curvature(&base, MassKind::Mixed),
        curvature(&mesh, MassKind::Mixed),
    );
    assert_eq!(b.diagnostics.unreferenced_vertices, 2);
    let (hn, bk) = (b.mean_curvature_normal(), b.principal_curvatures());
    for i in base.n_vertices()..mesh.n_vertices() {
        assert!(!b.referenced[i]);
        assert_eq!(b.mass[i], 0.0);
        assert_eq!((b.mean_curvature[i], b.gaussian_curvature[i]), (0.0, 0.0));
        assert_eq!(bk[i], [0.0; 2]);
        assert_eq!(hn[i], DVec3::ZERO);
    }
    assert_eq!(
        &b.mean_curvature[..base.n_vertices()],
        &a.mean_curvature[..]
    );
    assert_eq!(
        &b.gaussian_curvature[..base.n_vertices()],
        &a.gaussian_curvature[..]
    );
    assert!(b.gauss_bonnet.residual.abs() < 1e-12);
    assert_finite("icosphere with stray vertices", &b);
}

/// grid:3 plus a sliver face on the y = 0 boundary whose third corner lies on the line through
/// the other two: zero area.
fn grid_with_degenerate_face() -> (TriMesh, usize) {
    let g = Builtin::Grid { n: 3 }.mesh();
    let mut positions = g.positions.clone();
    positions.push(DVec3::new(-1.0 / 3.0, 0.0, 0.0));
    let new = (positions.len() - 1) as u32;
    let mut triangles = g.triangles.clone();
    triangles.push([1, 0, new]);
    let f = triangles.len() - 1;
    (TriMesh::new(positions, triangles).unwrap(), f)
}

#[test]
fn degenerate_faces_are_refused_by_default() {
    let (mesh, f) = grid_with_degenerate_face();
    match curvature_with(&mesh, MassKind::Mixed, DegeneratePolicy::Error) {
        Err(Error::DegenerateFaces { faces }) => assert_eq!(faces, vec![f]),
        other => panic!("expected DegenerateFaces, got {other:?}"),
    }
}

#[test]
fn degenerate_faces_can_be_dropped() {
    let (mesh, _) = grid_with_degenerate_face();
    let clean = curvature(&Builtin::Grid { n: 3 }.mesh(), MassKind::Mixed);
    for kind in MassKind::ALL {
        let c = curvature_with(&mesh, kind, DegeneratePolicy::Drop).unwrap();
        assert_finite("dropped", &c);
        assert_eq!(c.diagnostics.degenerate_faces, 1);
        assert_eq!(c.diagnostics.degenerate_policy, "drop");
        // The sliver's own vertex is no longer used; the rest is the plain grid.
        let extra = mesh.n_vertices() - 1;
        assert!(!c.referenced[extra]);
        assert_eq!(c.diagnostics.unreferenced_vertices, 1);
        assert_eq!(c.gauss_bonnet.euler_characteristic, 1);
        assert!(
            c.gauss_bonnet.residual.abs() < 1e-12,
            "{}",
            c.gauss_bonnet.residual
        );
        if kind == MassKind::Mixed {
            assert_eq!(&c.mass[..extra], &clean.mass[..]);
            assert_eq!(
                &c.gaussian_curvature[..extra],
                &clean.gaussian_curvature[..]
            );
        }
    }
}

#[test]
fn degenerate_faces_can_be_clamped() {
    let (mesh, _) = grid_with_degenerate_face();
    for kind in MassKind::ALL {
        let c = curvature_with(&mesh, kind, DegeneratePolicy::Clamp(1e5)).unwrap();
        assert_finite("clamped", &c);
        assert_eq!(c.diagnostics.degenerate_policy, "clamp(1e5)");
        assert_eq!(c.diagnostics.degenerate_faces, 1);
        // The sliver's third corner touches only the zero-area face: zero mass, excluded.
        assert_eq!(c.diagnostics.zero_mass_vertices, 1);
        // Its angles (0, 0, π) still sum to π, so Gauss–Bonnet holds with the face counted.
        assert_eq!(c.gauss_bonnet.euler_characteristic, 1);
        assert!(
            c.gauss_bonnet.residual.abs() < 1e-12,
            "{}",
            c.gauss_bonnet.residual
        );
    }
}

#[test]
fn diagnostics_count_obtuse_and_non_delaunay_elements() {
    // Two obtuse triangles sharing the edge (0,0)–(1,0): the angles opposite it sum to more
    // than π, so that edge is not Delaunay.
    let p = vec![
        DVec3::ZERO,
        DVec3::X,
        DVec3::new(0.5, 0.1, 0.0),
        DVec3::new(0.5, -0.1, 0.0),
    ];
    let mesh = TriMesh::new(p, vec![[0, 1, 2], [1, 0, 3]]).unwrap();
    let c = curvature(&mesh, MassKind::Mixed);
    let d = &c.diagnostics;
    assert_eq!(d.obtuse_triangles, 2);
    assert_eq!(d.non_delaunay_edges, 1);
    assert_eq!(d.negative_cotan_weights, 1);
    // The two far corners (0 and 1) have negative circumcentric cells.
    assert_eq!(d.negative_circumcentric_areas, 2);
    assert_eq!(d.boundary_vertices, 4);
    assert!(c.mass.iter().all(|&m| m > 0.0), "mixed areas are positive");

    // A single obtuse triangle: its long edge has a negative weight but is a boundary edge.
    let one = TriMesh::new(
        vec![
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 0.5, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let c = curvature(&one, MassKind::Circumcentric);
    assert_eq!(c.diagnostics.negative_cotan_weights, 1);
    assert_eq!(c.diagnostics.non_delaunay_edges, 0);
    assert_eq!(c.diagnostics.negative_circumcentric_areas, 2);
    assert_eq!(c.mass, vec![-0.0625, -0.0625, 0.625]);
}
