//! Issue 13, "Silently wrong results": the numerical cases, each replayed as a test that failed
//! before its fix. (The byte-order-mark and STL cases live with the readers' tests.)
//!
//! 1. The total mean curvature follows the components that `curvature` flips outward.
//! 2. One rule for dropped degenerate faces in every quantity: Σ D = 2πχ of the faces that
//!    remain on every path, and ⋆2 / ⋆2⁻¹ defined (0, the pseudo-inverse) on them.
//! 3. Coordinates of 1e-120 … 1e150 give H and K scaled as the scaling predicts; beyond f64's
//!    range a clear error, never inf or NaN.
//! 4. A clamped collinear cap that makes L indefinite: the flow's error names the face.

mod common;

use glam::DVec3;
use hodge::Error;
use hodge::curvature::{Curvature, angle_defects};
use hodge::flow::{DegenerateMode, Flow, FlowKind, FlowOptions};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, LaplacianPattern, MassKind};
use hodge::topology::Topology;
use std::f64::consts::PI;
use std::path::PathBuf;

fn builtin(spec: &str) -> TriMesh {
    Builtin::parse(spec).unwrap().unwrap().mesh()
}

fn reversed(mesh: &TriMesh) -> TriMesh {
    TriMesh {
        positions: mesh.positions.clone(),
        triangles: mesh.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
    }
}

/// `a` and `b` side by side as one mesh (`b` shifted by `shift`).
fn union(a: &TriMesh, b: &TriMesh, shift: DVec3) -> TriMesh {
    let n = a.positions.len() as u32;
    let mut positions = a.positions.clone();
    positions.extend(b.positions.iter().map(|&p| p + shift));
    let mut triangles = a.triangles.clone();
    triangles.extend(b.triangles.iter().map(|t| t.map(|i| i + n)));
    TriMesh {
        positions,
        triangles,
    }
}

fn curvature(mesh: &TriMesh, policy: DegeneratePolicy) -> hodge::Result<Curvature> {
    let topo = Topology::new(mesh);
    let measures = Measures::new(mesh, policy)?;
    Curvature::compute(mesh, &topo, &measures, MassKind::Mixed)
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile_numerics");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

// ---------------------------------------------------------------------------------------------
// 1. Total mean curvature and the outward flip.

/// The unit cube with every face reversed: flipped outward, +3π (it gave −3π).
#[test]
fn reversed_cube_has_positive_total_mean_curvature() {
    let cube = builtin("cube");
    let out = curvature(&cube, DegeneratePolicy::Error).unwrap();
    let inv = curvature(&reversed(&cube), DegeneratePolicy::Error).unwrap();
    assert_eq!(out.diagnostics.inward_components_flipped, 0);
    assert_eq!(inv.diagnostics.inward_components_flipped, 1);
    assert!((out.total_mean_curvature - 3.0 * PI).abs() < 1e-12);
    assert_eq!(
        inv.total_mean_curvature.to_bits(),
        out.total_mean_curvature.to_bits(),
        "reversed cube: {} (outward {})",
        inv.total_mean_curvature,
        out.total_mean_curvature
    );
    // Consistent with the flipped normals: H > 0 at every vertex, Σ H·A > 0.
    let hs: f64 = (0..cube.n_vertices())
        .map(|i| inv.mean_curvature[i] * inv.mass[i])
        .sum();
    assert!(hs > 0.0);
}

/// Two tetrahedra of opposite orientation: the sum of both (≈ 13.99), not ≈ 0.
#[test]
fn opposite_tetrahedra_add_their_total_mean_curvatures() {
    let tet = builtin("tetrahedron");
    let one = curvature(&tet, DegeneratePolicy::Error).unwrap();
    let both = union(&tet, &reversed(&tet), DVec3::new(5.0, 0.0, 0.0));
    let c = curvature(&both, DegeneratePolicy::Error).unwrap();
    assert_eq!(c.diagnostics.inward_components_flipped, 1);
    let want = 2.0 * one.total_mean_curvature;
    assert!(
        (c.total_mean_curvature - want).abs() < 1e-12 * want,
        "{} vs {want}",
        c.total_mean_curvature
    );
    // And the order of the components does not matter.
    let other = union(&reversed(&tet), &tet, DVec3::new(5.0, 0.0, 0.0));
    let c2 = curvature(&other, DegeneratePolicy::Error).unwrap();
    assert!((c2.total_mean_curvature - want).abs() < 1e-12 * want);
}

/// The CLI reports it: `hodge curvature --json` on the reversed cube.
#[test]
fn cli_curvature_reports_the_flipped_total_mean_curvature() {
    let path = tmp("reversed_cube.obj");
    hodge::io::write_obj(&path, &reversed(&builtin("cube"))).unwrap();
    let out = common::hodge(&["curvature", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["inward_components_flipped"], 1);
    let t = v["total_mean_curvature"].as_f64().unwrap();
    assert!((t - 3.0 * PI).abs() < 1e-12, "{t}");
}

// ---------------------------------------------------------------------------------------------
// 2. Dropped degenerate faces: one rule.

/// A closed icosphere plus zero-area triangles of every kind: an isolated needle (three new
/// collinear vertices), a needle hanging from a sphere vertex (two new points on a line through
/// it), and a collinear triangle glued along a sphere edge (its third corner the edge's
/// midpoint, so that the edge has three faces). Returns the mesh and the number of sphere faces.
fn sphere_with_needles() -> (TriMesh, usize) {
    let sphere = builtin("icosphere:2");
    let nf = sphere.n_faces();
    let mut positions = sphere.positions.clone();
    let mut triangles = sphere.triangles.clone();
    let add = |p: DVec3, positions: &mut Vec<DVec3>| {
        positions.push(p);
        (positions.len() - 1) as u32
    };
    // Isolated needle.
    let a = add(DVec3::new(3.0, 0.0, 0.0), &mut positions);
    let b = add(DVec3::new(4.0, 0.0, 0.0), &mut positions);
    let c = add(DVec3::new(5.0, 0.0, 0.0), &mut positions);
    triangles.push([a, b, c]);
    // A needle at sphere vertex 0, pointing outward.
    let p0 = sphere.positions[0];
    let d = add(p0 * 2.0, &mut positions);
    let e = add(p0 * 3.0, &mut positions);
    triangles.push([0, d, e]);
    // A collinear triangle glued along the edge of sphere face 5 from corner 0 to corner 1.
    let [u, v, _] = sphere.triangles[5];
    let m = add(
        0.5 * (sphere.positions[u as usize] + sphere.positions[v as usize]),
        &mut positions,
    );
    triangles.push([v, u, m]);
    // Two isolated needles sharing a vertex.
    let f = add(DVec3::new(0.0, 6.0, 0.0), &mut positions);
    let g = add(DVec3::new(0.0, 7.0, 0.0), &mut positions);
    let h = add(DVec3::new(0.0, 8.0, 0.0), &mut positions);
    let k = add(DVec3::new(0.0, 6.0, 1.0), &mut positions);
    let l = add(DVec3::new(0.0, 6.0, 2.0), &mut positions);
    triangles.push([f, g, h]);
    triangles.push([f, k, l]);
    (
        TriMesh {
            positions,
            triangles,
        },
        nf,
    )
}

/// Σ D = 2πχ under drop on every path: `angle_defects` (export's `angle_defect`), `Curvature`
/// (the `curvature` command), with χ that of the faces that remain (the sphere's 2).
#[test]
fn dropped_needles_keep_gauss_bonnet_on_every_path() {
    let (mesh, nf) = sphere_with_needles();
    let topo = Topology::new(&mesh);
    let measures = Measures::new(&mesh, DegeneratePolicy::Drop).unwrap();
    assert_eq!(
        measures.degenerate_faces,
        (nf as u32..mesh.n_faces() as u32).collect::<Vec<_>>()
    );
    // The full connectivity has another χ: dropping must not use it.
    assert_ne!(topo.euler_characteristic(), 2);

    let c = Curvature::compute(&mesh, &topo, &measures, MassKind::Mixed).unwrap();
    assert_eq!(c.gauss_bonnet.euler_characteristic, 2);
    assert!(
        c.gauss_bonnet.residual.abs() < 1e-12,
        "{:?}",
        c.gauss_bonnet
    );

    let d = angle_defects(&mesh, &topo, &measures);
    let sum: f64 = d.iter().sum();
    assert!(
        (sum - 4.0 * PI).abs() < 1e-11,
        "Σ D = {sum} = 2π·{}",
        sum / (2.0 * PI)
    );
    // The same defects as the curvature job's, and 0 at vertices that only dropped faces use.
    for (i, (&x, &y)) in d.iter().zip(&c.angle_defect).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "vertex {i}");
    }
    let sphere_vertices = builtin("icosphere:2").n_vertices();
    for (i, &x) in d.iter().enumerate().skip(sphere_vertices) {
        assert_eq!(x, 0.0, "needle vertex {i}");
        assert!(!c.referenced[i]);
    }
}

/// Under drop the needles change nothing: H, K, the total mean curvature and the area are the
/// sphere's own (the glued needle's edge has two remaining faces and keeps its turning angle).
#[test]
fn dropped_needles_change_no_quantity() {
    let (mesh, _) = sphere_with_needles();
    let sphere = builtin("icosphere:2");
    let c = curvature(&mesh, DegeneratePolicy::Drop).unwrap();
    let s = curvature(&sphere, DegeneratePolicy::Error).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1.0);
    assert!(
        close(c.total_mean_curvature, s.total_mean_curvature),
        "{} vs {}",
        c.total_mean_curvature,
        s.total_mean_curvature
    );
    assert!(close(c.total_area, s.total_area));
    for i in 0..sphere.n_vertices() {
        assert!(close(c.mean_curvature[i], s.mean_curvature[i]), "H at {i}");
        assert!(
            close(c.gaussian_curvature[i], s.gaussian_curvature[i]),
            "K at {i}"
        );
        assert!(
            !c.boundary[i],
            "vertex {i} is not on a boundary of the remaining faces"
        );
    }
}

/// ⋆2 and ⋆2⁻¹ under drop and clamp: 0 on the degenerate faces (the pseudo-inverse), 1/A_f and
/// A_f elsewhere; before, ⋆2 failed ("needs a face of non-zero area").
#[test]
fn star2_is_the_pseudo_inverse_on_degenerate_faces() {
    let (mesh, nf) = sphere_with_needles();
    for policy in [
        DegeneratePolicy::Drop,
        DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
    ] {
        let m = Measures::new(&mesh, policy).unwrap();
        let s2 = operators::star2_diagonal(&m).unwrap();
        assert_eq!(operators::star2(&m).unwrap().val(), &s2[..]);
        let inv = operators::try_invert_diagonal(&s2, "face", |f| m.is_degenerate(f)).unwrap();
        for f in 0..mesh.n_faces() {
            if f < nf {
                assert_eq!(s2[f], 2.0 / m.double_areas[f]);
                assert!((inv[f] - 0.5 * m.double_areas[f]).abs() < 1e-15 * inv[f]);
            } else {
                assert_eq!((s2[f], inv[f]), (0.0, 0.0), "face {f}, {policy:?}");
            }
        }
        assert!(s2.iter().chain(&inv).all(|x| x.is_finite()));
    }
}

/// The mesh written as OBJ for the CLI cases.
fn needles_file() -> PathBuf {
    let path = tmp("needles.obj");
    hodge::io::write_obj(&path, &sphere_with_needles().0).unwrap();
    path
}

/// `export --ops all --degenerate drop|clamp` writes every file, ⋆2 and ⋆2⁻¹ included (it
/// failed on ⋆2), and `curvature --degenerate drop` reports χ = 2.
#[test]
fn cli_export_all_under_drop_and_clamp() {
    let mesh = needles_file();
    for policy in ["drop", "clamp"] {
        let out_dir = tmp(&format!("export_{policy}"));
        let out = common::hodge(&[
            "export",
            mesh.to_str().unwrap(),
            "--ops",
            "all",
            "--format",
            "mtx",
            "--degenerate",
            policy,
            "-o",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{policy}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        for f in ["star2.mtx", "star2_inv.mtx", "angle_defect.mtx"] {
            assert!(out_dir.join(f).exists(), "{policy}: {f} missing");
        }
    }
    let out = common::hodge(&[
        "curvature",
        mesh.to_str().unwrap(),
        "--degenerate",
        "drop",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["euler_characteristic"], 2);
}

// ---------------------------------------------------------------------------------------------
// 3. Scale: overflow and underflow.

/// Every per-vertex field of a curvature result is finite.
fn assert_finite(c: &Curvature, what: &str) {
    let scalars = [
        c.total_area,
        c.total_mean_curvature,
        c.gauss_bonnet.residual,
    ];
    assert!(scalars.iter().all(|x| x.is_finite()), "{what}: {scalars:?}");
    for (i, [k1, k2]) in c.principal_curvatures().into_iter().enumerate() {
        let v = [
            c.mass[i],
            c.mean_curvature[i],
            c.gaussian_curvature[i],
            c.angle_defect[i],
            k1,
            k2,
        ];
        assert!(v.iter().all(|x| x.is_finite()), "{what}, vertex {i}: {v:?}");
        assert!(c.area_gradient[i].is_finite() && c.normals[i].is_finite());
    }
}

/// A mesh scaled by s: H scales by 1/s, K by 1/s², areas by s², Σψ|e|/2 by s, nothing is
/// degenerate and nothing is infinite; the Gauss–Bonnet residual stays at rounding level. For
/// a power of two the scaling is exact, bit for bit.
#[test]
fn curvature_scales_exactly_from_1e_minus_120_to_1e150() {
    let unit = builtin("icosphere:3");
    let base = curvature(&unit, DegeneratePolicy::Error).unwrap();
    let torus = builtin("torus:24x12");
    let tbase = curvature(&torus, DegeneratePolicy::Error).unwrap();
    let scales = [
        (1e-120, false),
        (1e-100, false),
        (1e77, false),
        (1e150, false),
        (2f64.powi(-400), true),
        (2f64.powi(-332), true),
        (2f64.powi(256), true),
        (2f64.powi(500), true),
    ];
    for (mesh, base) in [(&unit, &base), (&torus, &tbase)] {
        for &(s, exact) in &scales {
            let scaled = mesh.map_positions(|p| p * s);
            let what = format!("scale {s:e}");
            let m = Measures::new(&scaled, DegeneratePolicy::Error)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(m.degenerate_faces.is_empty(), "{what}");
            let c = Curvature::compute(&scaled, &Topology::new(&scaled), &m, MassKind::Mixed)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_finite(&c, &what);
            assert!(
                c.gauss_bonnet.residual.abs() < 1e-12,
                "{what}: {:?}",
                c.gauss_bonnet
            );
            // Off a power of two the coordinates round differently: compare to 1e-12 of the
            // field's largest value (K is at rounding level, of either sign, on the torus'
            // top and bottom circles).
            let check = |got: f64, want: f64, size: f64, name: &str| {
                if exact {
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "{what}: {name} {got} vs {want}"
                    );
                } else {
                    assert!(
                        (got - want).abs() <= 1e-12 * size,
                        "{what}: {name} {got:e} vs {want:e}"
                    );
                }
            };
            let max = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let (h_max, k_max, m_max) = (
                max(&base.mean_curvature) / s,
                max(&base.gaussian_curvature) / s / s,
                max(&base.mass) * s * s,
            );
            let area = base.total_area * s * s;
            check(c.total_area, area, area, "area");
            let t = base.total_mean_curvature * s;
            check(c.total_mean_curvature, t, t, "Σψ|e|/2");
            for i in 0..mesh.n_vertices() {
                // Divide in two steps where 1/s² is not representable.
                check(c.mean_curvature[i], base.mean_curvature[i] / s, h_max, "H");
                check(
                    c.gaussian_curvature[i],
                    base.gaussian_curvature[i] / s / s,
                    k_max,
                    "K",
                );
                check(c.mass[i], base.mass[i] * s * s, m_max, "mass");
            }
        }
    }
}

/// Inward orientation is recognised at every scale (the volume's sign is taken at unit scale).
#[test]
fn inward_components_are_found_at_extreme_scales() {
    let tet = builtin("icosphere:1");
    for s in [1e-120, 1e150] {
        let m = reversed(&tet).map_positions(|p| p * s);
        let c = curvature(&m, DegeneratePolicy::Error).unwrap();
        assert_eq!(c.diagnostics.inward_components_flipped, 1, "scale {s:e}");
        assert!(c.total_mean_curvature > 0.0);
        assert!(c.mean_curvature.iter().all(|&h| h > 0.0), "scale {s:e}");
    }
}

/// The operators that `export` writes are finite and scale as they should: L is scale-free,
/// M_galerkin scales by s² (it was all inf at 1e77), ⋆2 by 1/s².
#[test]
fn operators_scale_at_1e77_and_1e150() {
    let unit = builtin("icosphere:2");
    let topo = Topology::new(&unit);
    let pattern = LaplacianPattern::new(&topo);
    let m1 = Measures::new(&unit, DegeneratePolicy::Error).unwrap();
    let g1 = operators::galerkin_mass(&topo, &m1, &pattern);
    let l1 = operators::laplacian(&topo, &m1);
    let s1 = operators::star2_diagonal(&m1).unwrap();
    for s in [2f64.powi(256), 2f64.powi(500), 2f64.powi(-400)] {
        let mesh = unit.map_positions(|p| p * s);
        let m = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
        let g = operators::galerkin_mass(&topo, &m, &pattern);
        for (a, b) in g.val().iter().zip(g1.val()) {
            assert_eq!(*a, b * s * s, "M_galerkin at {s:e}");
        }
        let l = operators::cotan_laplacian(&mesh, DegeneratePolicy::Error).unwrap();
        assert_eq!(l.val(), l1.val(), "L at {s:e}");
        let s2 = operators::star2_diagonal(&m).unwrap();
        for (a, b) in s2.iter().zip(&s1) {
            assert_eq!(*a, b / s / s, "⋆2 at {s:e}");
        }
    }
}

/// Shapes are classified the same at every scale: a needle is degenerate at 1e-120 as at 1,
/// and a valid triangle is not degenerate at 1e-120 (it was, below about 1e-100).
#[test]
fn degenerate_test_is_scale_invariant() {
    let valid = [DVec3::ZERO, DVec3::X, DVec3::new(0.3, 1e-6, 0.0)];
    let needle = [DVec3::ZERO, DVec3::X, DVec3::new(0.3, 1e-16, 0.0)];
    for s in [1.0, 1e-150, 1e-120, 1e-100, 1e77, 1e150] {
        for (tri, degenerate) in [(valid, false), (needle, true)] {
            let mesh = TriMesh::new(tri.map(|p| p * s).to_vec(), vec![[0, 1, 2]]).unwrap();
            let m = Measures::new(&mesh, DegeneratePolicy::Drop).unwrap();
            assert_eq!(!m.degenerate_faces.is_empty(), degenerate, "scale {s:e}");
            if !degenerate {
                let a = 0.5 * m.double_areas[0];
                assert!(
                    (a / (s * s) - 0.5e-6).abs() < 1e-15,
                    "scale {s:e}: area {a:e}"
                );
                assert!(m.cotangents[0].iter().all(|c| c.is_finite()));
            }
        }
    }
}

/// Beyond f64's range: a clear error naming the face, never inf, NaN or a silent zero.
#[test]
fn unrepresentable_areas_are_refused_with_the_face() {
    let unit = builtin("icosphere:1");
    for (s, word) in [(1e160, "overflows"), (1e-160, "below")] {
        let mesh = unit.map_positions(|p| p * s);
        for policy in [
            DegeneratePolicy::Error,
            DegeneratePolicy::Drop,
            DegeneratePolicy::Clamp(1e5),
        ] {
            let e = Measures::new(&mesh, policy).unwrap_err();
            let text = e.to_string();
            assert!(
                matches!(e, Error::InvalidMesh { .. })
                    && text.contains("face 0")
                    && text.contains(word),
                "scale {s:e}: {text}"
            );
            let e2 = operators::cotan_laplacian(&mesh, policy).unwrap_err();
            assert_eq!(e2.to_string(), text);
        }
    }
}

/// The CLI: `curvature --json` at 1e150 prints finite numbers only (the area was `null`, the
/// Gauss–Bonnet residual −1.57); at 1e160 it fails with one line naming the face.
#[test]
fn cli_curvature_at_extreme_scales() {
    let unit = builtin("icosphere:2");
    let path = tmp("sphere_1e150.obj");
    hodge::io::write_obj(&path, &unit.map_positions(|p| p * 1e150)).unwrap();
    let out = common::hodge(&["curvature", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let area = v["area"].as_f64().expect("area is a number");
    let want = curvature(&unit, DegeneratePolicy::Error)
        .unwrap()
        .total_area
        * 1e300;
    assert!((area - want).abs() < 1e-12 * want, "{area:e} vs {want:e}");
    let t = v["total_mean_curvature"].as_f64().unwrap();
    assert!(t > 0.0 && t.is_finite());
    assert!(v["gauss_bonnet_residual"].as_f64().unwrap().abs() < 1e-12);

    let path = tmp("sphere_1e160.obj");
    hodge::io::write_obj(&path, &unit.map_positions(|p| p * 1e160)).unwrap();
    let out = common::hodge(&["curvature", path.to_str().unwrap(), "--json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("face") && err.contains("overflows"), "{err}");
    assert!(out.stdout.is_empty());
}

// ---------------------------------------------------------------------------------------------
// 4. Clamped collinear caps make L indefinite: the error says which faces.

/// An icosphere with one collinear cap: the edge (u, v) of a face is split at its midpoint m on
/// one side, and the zero-area triangle (u, v, m) closes the gap, so the mesh stays closed,
/// manifold and oriented. Returns the mesh and the cap's index.
fn sphere_with_collinear_cap() -> (TriMesh, usize) {
    let sphere = builtin("icosphere:3");
    let mut positions = sphere.positions.clone();
    let mut triangles = sphere.triangles.clone();
    let [u, v, w] = triangles[7];
    let m = positions.len() as u32;
    positions.push(0.5 * (positions[u as usize] + positions[v as usize]));
    // Face (u, v, w) becomes (u, m, w) and (m, v, w); the cap (u, v, m) traverses each of its
    // edges against the face on the other side.
    triangles[7] = [u, m, w];
    triangles.push([m, v, w]);
    triangles.push([u, v, m]);
    let cap = triangles.len() - 1;
    (
        TriMesh {
            positions,
            triangles,
        },
        cap,
    )
}

#[test]
fn clamped_cap_failure_names_the_faces() {
    let (mesh, cap) = sphere_with_collinear_cap();
    let topo = Topology::new(&mesh);
    assert!(topo.is_closed() && topo.is_manifold() && topo.is_oriented());
    let mut opts = FlowOptions::new(FlowKind::Mcf);
    opts.degenerate = DegenerateMode::Clamp;
    opts.dt = 1e-2;
    let mut flow = Flow::new(mesh, opts).unwrap();
    let e = flow.step().unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, Error::NotPositiveDefinite { .. }), "{text}");
    assert!(
        text.contains(&format!("face(s) {cap}")) && text.contains("remove these faces"),
        "{text}"
    );
    assert_eq!(flow.steps_done(), 0);
}

/// The CLI: `info --json` at 1e150 gives a finite area (the areas are scale-invariant), at 1e160
/// (a total area past f64's range) one line saying so, and no JSON with `null` or `inf`.
#[test]
fn cli_info_at_extreme_scales() {
    let unit = builtin("icosphere:2");
    let path = tmp("info_sphere_1e150.obj");
    hodge::io::write_obj(&path, &unit.map_positions(|p| p * 1e150)).unwrap();
    let out = common::hodge(&["info", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let area = v["area"].as_f64().expect("area is a number");
    let want = hodge::geometry::total_area(&unit) * 1e300;
    assert!((area - want).abs() < 1e-12 * want, "{area:e} vs {want:e}");

    let path = tmp("info_sphere_1e160.obj");
    hodge::io::write_obj(&path, &unit.map_positions(|p| p * 1e160)).unwrap();
    let out = common::hodge(&["info", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("info_sphere_1e160.obj") && err.contains("overflows"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}
