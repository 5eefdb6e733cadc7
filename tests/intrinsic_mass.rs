//! The masses of every kind on intrinsic triangulations (issue 18, "mixed where it applies"):
//! equal to the mesh's own masses where no edge flips, the Voronoi identity
//! circumcentric = ¼ Σⱼ wᵢⱼ ℓᵢⱼ² and its sign after flips, positivity of the mixed mass, the
//! area, robust-laplacian's rule at isolated vertices, and the wiring into `Surface` and `Flow`.

mod common;

use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::intrinsic::{
    DEFAULT_MOLLIFY_FACTOR, DELAUNAY_TOLERANCE, ISOLATED_MASS_FACTOR, IntrinsicLaplacian,
    IntrinsicTriangulation, LaplacianKind, intrinsic_delaunay, robust_laplacian,
};
use hodge::mesh::TriMesh;
use hodge::operators::MassKind;
use hodge::topology::Topology;

const OTHER: [MassKind; 2] = [MassKind::Mixed, MassKind::Circumcentric];

use common::load_mesh as load;

fn area(mesh: &TriMesh) -> f64 {
    (0..mesh.n_faces())
        .map(|f| hodge::geometry::triangle::area(&mesh.corners(f)))
        .sum()
}

/// Whether each vertex is a corner of an intrinsic face.
fn faced(t: &IntrinsicTriangulation) -> Vec<bool> {
    let mut seen = vec![false; t.n_vertices()];
    for c in t.faces() {
        for &v in c {
            seen[v as usize] = true;
        }
    }
    seen
}

/// Per vertex: `scale` × ¼ Σ over its intrinsic edges of w ℓ² (each edge once: a glued pair of
/// sides with its two-cotangent weight, an unglued side with its one; an edge from a vertex to
/// itself counts at both its ends), ¼ Σ ℓ² over the same edges, and whether an unglued side
/// touches the vertex. Built from the triangulation's lengths and edge weights, not from the
/// mass code.
fn voronoi(t: &IntrinsicTriangulation, scale: f64) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let n = t.n_vertices();
    let (mut cell, mut l2sum, mut open) = (vec![0.0; n], vec![0.0; n], vec![false; n]);
    for s in 0..3 * t.n_faces() {
        let twin = t.twin(s);
        if twin.is_some_and(|o| o < s) {
            continue;
        }
        let l2 = t.lengths()[s] * t.lengths()[s];
        let w = t.edge_weight(s);
        for v in [t.tail(s), t.head(s)] {
            cell[v as usize] += scale * 0.25 * w * l2;
            l2sum[v as usize] += scale * 0.25 * l2;
            open[v as usize] |= twin.is_none();
        }
    }
    (cell, l2sum, open)
}

/// The mass identities of an intrinsic Laplacian `r` (built with `scale`): every kind sums to
/// `area` over the vertices in a face; mixed is positive there; circumcentric is ¼ Σ w ℓ² at
/// every vertex and ≥ −tolerance · ¼ Σ ℓ² where every edge is glued (flippable, so Delaunay);
/// a vertex in no face has, for every kind, 0 when the barycentric mass has 0 there, else
/// ISOLATED_MASS_FACTOR × the kind's smallest positive mass. Returns the smallest
/// circumcentric mass relative to the barycentric one.
fn check_masses(name: &str, r: &IntrinsicLaplacian, scale: f64, area: f64) -> f64 {
    let t = &r.triangulation;
    let faced = faced(t);
    let n = t.n_vertices();
    for kind in MassKind::ALL {
        let m = r.mass_of(kind);
        assert_eq!(m.len(), n);
        let total: f64 = (0..n).filter(|&i| faced[i]).map(|i| m[i]).sum();
        assert!(
            (total - area).abs() <= 1e-12 * area,
            "{name} {kind}: sum M = {total}, area {area}"
        );
        let min_pos = (0..n)
            .filter(|&i| faced[i] && m[i] > 0.0)
            .map(|i| m[i])
            .fold(f64::INFINITY, f64::min);
        for i in (0..n).filter(|&i| !faced[i]) {
            let want = if r.mass[i] == 0.0 {
                0.0
            } else {
                ISOLATED_MASS_FACTOR * min_pos
            };
            assert_eq!(m[i], want, "{name} {kind}: isolated vertex {i}");
        }
        // The matrix is the same diagonal.
        let mm = r.mass_matrix_of(kind);
        assert_eq!(mm.nrows(), n);
        assert_eq!(mm.val(), m, "{name} {kind}: matrix and vector differ");
    }
    let mixed = r.mass_of(MassKind::Mixed);
    for i in (0..n).filter(|&i| faced[i]) {
        assert!(mixed[i] > 0.0, "{name}: mixed mass {} at {i}", mixed[i]);
    }
    let circ = r.mass_of(MassKind::Circumcentric);
    let (cell, l2sum, open) = voronoi(t, scale);
    let mut worst = f64::INFINITY;
    for i in (0..n).filter(|&i| faced[i]) {
        assert!(
            (circ[i] - cell[i]).abs() <= 1e-12 * l2sum[i],
            "{name}: circumcentric mass {} at {i}, 1/4 sum w l^2 = {}",
            circ[i],
            cell[i]
        );
        if !open[i] {
            assert!(
                circ[i] >= -DELAUNAY_TOLERANCE * l2sum[i],
                "{name}: circumcentric mass {} at interior vertex {i} (1/4 sum l^2 {})",
                circ[i],
                l2sum[i]
            );
            worst = worst.min(circ[i] / r.mass[i]);
        }
    }
    worst
}

/// A strip of obtuse isosceles triangles (apex angle 2 atan(2.5) ≈ 136°) along a line: every
/// obtuse angle is opposite a boundary edge and every interior edge is Delaunay, so no edge
/// flips while the mixed and circumcentric masses differ.
fn obtuse_strip(n: usize) -> TriMesh {
    let h = 0.2;
    let mut positions = Vec::new();
    for i in 0..=n {
        positions.push(glam::DVec3::new(i as f64, 0.0, 0.0));
        positions.push(glam::DVec3::new(i as f64 + 0.5, h, 0.0));
    }
    let (b, t) = (|i: usize| 2 * i as u32, |i: usize| 2 * i as u32 + 1);
    let mut triangles = Vec::new();
    for i in 0..n {
        triangles.push([b(i), b(i + 1), t(i)]);
        if i + 1 < n {
            triangles.push([b(i + 1), t(i + 1), t(i)]);
        }
    }
    TriMesh::new(positions, triangles).unwrap()
}

/// Where no edge flips, the intrinsic masses of every kind are the mesh's own (from positions:
/// `operators::mass_diagonal`) to 1e-13 relative, for intrinsic Delaunay and for the robust
/// Laplacian without mollification (on a closed oriented mesh its cover is two copies).
#[test]
fn without_flips_the_intrinsic_masses_are_the_cotan_masses() {
    let strip = obtuse_strip(12);
    for (name, mesh) in [
        ("icosphere:3", load("icosphere:3")),
        ("icosphere:1", load("icosphere:1")),
        ("obtuse strip", strip),
    ] {
        let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
        let topo = s.topology();
        let closed = name.starts_with("icosphere");
        let mut laplacians = vec![(
            "intrinsic Delaunay",
            intrinsic_delaunay(&mesh, topo).unwrap(),
        )];
        if closed {
            laplacians.push(("robust", robust_laplacian(&mesh, topo, 0.0).unwrap()));
        }
        for (which, r) in &laplacians {
            assert_eq!(r.n_flips, 0, "{name} {which}");
            for kind in MassKind::ALL {
                let (got, want) = (r.mass_of(kind), s.mass_diagonal(kind));
                let scale = want.iter().map(|x| x.abs()).fold(0.0, f64::max);
                for i in 0..want.len() {
                    assert!(
                        (got[i] - want[i]).abs() <= 1e-13 * scale,
                        "{name} {which} {kind} vertex {i}: {} vs {}",
                        got[i],
                        want[i]
                    );
                }
            }
            check_masses(&format!("{name} {which}"), r, r.scale, area(&mesh));
        }
        if !closed {
            // The strip exercises the obtuse branch: mixed differs from circumcentric, and the
            // circumcentric mass is negative at the apices (their boundary edges' one cotangent
            // is negative), which the identity with ¼ Σ w ℓ² still covers.
            let r = &laplacians[0].1;
            let (m, c) = (
                r.mass_of(MassKind::Mixed),
                r.mass_of(MassKind::Circumcentric),
            );
            assert!(c.iter().any(|&x| x < 0.0), "{c:?}");
            assert!(m.iter().zip(c).any(|(a, b)| (a - b).abs() > 1e-3 * a));
        }
    }
}

/// After flips: spot, the jittered grid (boundary), the default torus (co-circular quads with
/// weights of −1e-12), the bunny (boundary, 1113 isolated vertices) and the rest of the shared
/// meshes, for intrinsic Delaunay and the robust Laplacian.
#[test]
fn after_flips_mixed_is_positive_and_circumcentric_is_the_voronoi_area() {
    let mut meshes: Vec<(String, TriMesh)> = vec![
        ("jittered grid".into(), common::jittered_grid(16)),
        ("torus".into(), load("torus")),
    ];
    if let Some(dir) = common::shared_meshes("intrinsic_masses_after_flips") {
        for f in [
            "spot.obj",
            "stanford-bunny.obj",
            "fandisk.obj",
            "camelhead.off",
        ] {
            meshes.push((f.into(), load(dir.join(f).to_str().unwrap())));
        }
    }
    for (name, mesh) in &meshes {
        let topo = Topology::new(mesh);
        let r = intrinsic_delaunay(mesh, &topo).unwrap();
        if name != "torus" {
            assert!(r.n_flips > 0, "{name} must flip");
        }
        let worst = check_masses(name, &r, 1.0, area(mesh));
        eprintln!(
            "{name}: {} flips, smallest interior circumcentric/barycentric {worst:e}",
            r.n_flips
        );
        let rb = robust_laplacian(mesh, &topo, DEFAULT_MOLLIFY_FACTOR).unwrap();
        // Mollification lengthens every edge: compare with the cover's own area.
        let cover_area: f64 = (0..rb.triangulation.n_faces())
            .map(|f| rb.triangulation.double_area(f) / 2.0 * rb.scale)
            .sum();
        let worst = check_masses(&format!("{name} robust"), &rb, rb.scale, cover_area);
        eprintln!(
            "{name} robust: {} flips, smallest circumcentric/barycentric {worst:e}",
            rb.n_flips
        );
        if name == "stanford-bunny.obj" {
            let isolated = faced(&rb.triangulation).iter().filter(|&&f| !f).count();
            assert_eq!(isolated, 1113);
        }
    }
}

/// The robust Laplacian on non-manifold meshes: a fan of three triangles on one edge (without
/// mollification, so the area is the mesh's own), suzanne (a non-manifold edge), beast (two)
/// and teapot (non-manifold vertices). On the cover every edge is glued, so the circumcentric
/// mass is nonnegative everywhere.
#[test]
fn robust_masses_on_non_manifold_meshes() {
    let fan = TriMesh::new(
        vec![
            glam::DVec3::new(0.0, 0.0, 0.0),
            glam::DVec3::new(1.0, 0.0, 0.0),
            glam::DVec3::new(0.5, 1.0, 0.0),
            glam::DVec3::new(0.5, -1.0, 0.0),
            glam::DVec3::new(0.5, 0.0, 0.05),
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    let topo = Topology::new(&fan);
    assert!(!topo.problems().non_manifold_edges.is_empty());
    let r = robust_laplacian(&fan, &topo, 0.0).unwrap();
    assert!(r.n_flips > 0);
    let worst = check_masses("fan", &r, r.scale, area(&fan));
    assert!(worst >= 0.0, "{worst}");
    let Some(dir) = common::shared_meshes("robust_masses_on_non_manifold_meshes") else {
        return;
    };
    for f in ["suzanne.obj", "beast.obj", "teapot.obj"] {
        let mesh = load(dir.join(f).to_str().unwrap());
        let topo = Topology::new(&mesh);
        let p = topo.problems();
        assert!(
            !p.non_manifold_edges.is_empty() || !p.non_manifold_vertices.is_empty(),
            "{f} is non-manifold"
        );
        let r = robust_laplacian(&mesh, &topo, DEFAULT_MOLLIFY_FACTOR).unwrap();
        let cover_area: f64 = (0..r.triangulation.n_faces())
            .map(|f| r.triangulation.double_area(f) / 2.0 * r.scale)
            .sum();
        // Mollification changes the area by about eps / mean length relative.
        assert!((cover_area - area(&mesh)).abs() <= 1e-3 * area(&mesh));
        let worst = check_masses(f, &r, r.scale, cover_area);
        eprintln!("{f} robust: {} flips, worst {worst:e}", r.n_flips);
    }
}

/// The masses do not depend on the number of threads (each vertex sums in face order).
#[test]
fn intrinsic_masses_are_the_same_on_any_number_of_threads() {
    let mesh = common::jittered_grid(90);
    let topo = Topology::new(&mesh);
    let one = common::on_threads(1, || intrinsic_delaunay(&mesh, &topo).unwrap());
    let four = common::on_threads(4, || intrinsic_delaunay(&mesh, &topo).unwrap());
    for kind in OTHER {
        let a = common::on_threads(1, || one.mass_of(kind).to_vec());
        let b = common::on_threads(4, || four.mass_of(kind).to_vec());
        assert_eq!(a, b, "{kind}");
    }
}

/// `Surface::laplacian_of` hands out the intrinsic masses of every kind (kept: the same slice
/// on a second call), and a flow with an intrinsic Laplacian and the mixed mass takes the step
/// (M + τL) X' = M X with that mass.
#[test]
fn surface_and_flow_take_every_mass_kind() {
    let mesh = common::jittered_grid(10);
    let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
    for lk in [LaplacianKind::IntrinsicDelaunay, LaplacianKind::Robust] {
        let r = match lk {
            LaplacianKind::Robust => s.robust_laplacian().unwrap(),
            _ => s.intrinsic_delaunay().unwrap(),
        };
        for kind in MassKind::ALL {
            let (l, m) = s.laplacian_of(lk, kind).unwrap();
            assert!(std::ptr::eq(l, &r.laplacian));
            assert_eq!(m, r.mass_of(kind));
            let (_, again) = s.laplacian_of(lk, kind).unwrap();
            assert!(std::ptr::eq(m, again), "{lk} {kind} computed twice");
        }
    }
    // One implicit Laplacian step, boundary free: (M + τL) X' = M X.
    let mut o = hodge::flow::FlowOptions::new(hodge::flow::FlowKind::LaplacianImplicit(
        hodge::flow::Weights::Cotan,
    ));
    o.laplacian = LaplacianKind::IntrinsicDelaunay;
    o.mass = MassKind::Mixed;
    o.boundary = hodge::flow::Boundary::Free;
    o.dt = 1e-3;
    let mut flow = hodge::flow::Flow::new(mesh.clone(), o).unwrap();
    flow.step().unwrap();
    let after = flow.mesh().positions.clone();
    let (l, m) = s
        .laplacian_of(LaplacianKind::IntrinsicDelaunay, MassKind::Mixed)
        .unwrap();
    let bary = s
        .laplacian_of(LaplacianKind::IntrinsicDelaunay, MassKind::Barycentric)
        .unwrap()
        .1;
    assert_ne!(m, bary);
    let n = mesh.n_vertices();
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut worst = 0.0f64;
    let scale = mesh
        .positions
        .iter()
        .zip(m)
        .map(|(p, w)| (p.abs() * *w).max_element())
        .fold(0.0, f64::max);
    for c in 0..3 {
        let x: Vec<f64> = after.iter().map(|p| p[c]).collect();
        let mut lx = vec![0.0; n];
        for j in 0..n {
            for q in cp[j]..cp[j + 1] {
                lx[ri[q]] += v[q] * x[j];
            }
        }
        for i in 0..n {
            let r = m[i] * x[i] + o.dt * lx[i] - m[i] * mesh.positions[i][c];
            worst = worst.max(r.abs());
        }
    }
    assert!(
        worst <= 1e-10 * scale,
        "residual {worst:e} (scale {scale:e})"
    );
}
