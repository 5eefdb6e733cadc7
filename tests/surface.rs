//! `hodge::Surface`: every cached quantity equals the free function's result bit for bit, is
//! computed once, survives (or not) `set_positions` as documented, and the type is Send + Sync.

mod common;
mod fixtures;
use faer::Mat;
use hodge::Surface;
use hodge::curvature::{Curvature, CurvatureSummary};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, LaplacianPattern, MassKind, SparseMatrix};
use hodge::report::MeshReport;
use hodge::solve::{CholeskyOptions, ScreenedPoisson};
use hodge::topology::Topology;

const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Surface>();
};

/// Same shape, pattern and value bits.
fn same(a: &SparseMatrix, b: &SparseMatrix) {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    assert_eq!(a.symbolic().col_ptr(), b.symbolic().col_ptr());
    assert_eq!(a.symbolic().row_idx(), b.symbolic().row_idx());
    let bits = |m: &SparseMatrix| m.val().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a), bits(b));
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A mesh with boundary and obtuse triangles: a noisy open grid (the torus built-in has
/// right triangles only).
fn noisy(spec: &str, amp: f64) -> TriMesh {
    let m = Builtin::parse(spec).unwrap().unwrap().mesh();
    m.map_positions(|p| {
        let s = (p.x * 12.9898 + p.y * 78.233 + p.z * 37.719).sin() * 43758.5453;
        p + amp * glam::DVec3::splat(s - s.floor() - 0.5)
    })
}

fn check_against_free_functions(mesh: &TriMesh, s: &Surface) {
    let topo = Topology::new(mesh);
    let me = Measures::new(mesh, s.policy()).unwrap();
    assert_eq!(s.topology().edges, topo.edges);
    // The surface keeps the areas; the table of cotangents, built when asked for, is
    // Measures::new's, and every quantity below recomputes the cotangents to the same bits.
    assert_eq!(bits(&s.areas().double_areas), bits(&me.double_areas));
    assert_eq!(s.areas().degenerate_faces, me.degenerate_faces);
    assert_eq!(bits(&s.measures().double_areas), bits(&me.double_areas));
    assert_eq!(
        bits(s.measures().cotangents.as_flattened()),
        bits(me.cotangents.as_flattened())
    );
    let w = operators::cotan_weights(&topo, &me);
    assert_eq!(bits(s.cotan_weights()), bits(&w));
    same(s.laplacian(), &operators::laplacian(&topo, &me));
    same(
        s.laplacian(),
        &operators::cotan_laplacian(mesh, s.policy()).unwrap(),
    );
    let pattern = LaplacianPattern::new(&topo);
    assert_eq!(s.pattern().col_ptr(), pattern.col_ptr());
    assert_eq!(s.pattern().row_idx(), pattern.row_idx());
    for kind in MassKind::ALL {
        let d = operators::mass_diagonal(mesh, &me, kind);
        assert_eq!(bits(s.mass_diagonal(kind)), bits(&d));
        same(s.star0(kind), &operators::star0(mesh, &me, kind));
        let inv = operators::try_invert_diagonal(&d, "vertex", |i| !topo.is_referenced(i));
        match (s.star0_inv(kind), inv) {
            (Ok(a), Ok(b)) => same(a, &operators::diagonal(&b)),
            (Err(_), Err(_)) => {}
            (a, b) => panic!("star0_inv {kind}: {:?} vs {:?}", a.is_ok(), b.is_ok()),
        }
        let c = Curvature::compute(mesh, &topo, &me, kind).unwrap();
        let sc = s.curvature(kind).unwrap();
        assert_eq!(bits(&sc.mean_curvature), bits(&c.mean_curvature));
        assert_eq!(bits(&sc.gaussian_curvature), bits(&c.gaussian_curvature));
        assert_eq!(bits(&sc.angle_defect), bits(&c.angle_defect));
        assert_eq!(sc.diagnostics, c.diagnostics);
        let summary = CurvatureSummary::new(mesh, topo.n_edges(), &c, "<arrays>", None);
        assert_eq!(s.curvature_summary(kind).unwrap(), summary);
    }
    same(s.star1(), &operators::star1(&topo, &me));
    match (
        s.star1_inv(),
        operators::try_invert_diagonal(&w, "edge", |_| false),
    ) {
        (Ok(a), Ok(b)) => same(a, &operators::diagonal(&b)),
        (Err(_), Err(_)) => {}
        (a, b) => panic!("star1_inv: {:?} vs {:?}", a.is_ok(), b.is_ok()),
    }
    match (s.star2(), operators::star2(&me)) {
        (Ok(a), Ok(b)) => {
            same(a, &b);
            let s2 = operators::star2_diagonal(&me).unwrap();
            let inv = operators::invert_diagonal(&s2, "face", |f| me.is_degenerate(f)).unwrap();
            same(s.star2_inv().unwrap(), &operators::diagonal(&inv));
        }
        (Err(_), Err(_)) => assert!(s.star2_inv().is_err()),
        (a, b) => panic!("star2: {:?} vs {:?}", a.is_ok(), b.is_ok()),
    }
    same(s.d0(), &operators::d0(&topo));
    same(s.d1(), &operators::d1(&topo));
    same(
        s.galerkin_mass(),
        &operators::galerkin_mass(&topo, &me, &pattern),
    );
    assert_eq!(
        bits(s.angle_defects()),
        bits(&hodge::curvature::angle_defects(mesh, &topo, &me))
    );
}

#[test]
fn cached_values_equal_the_free_functions_bit_for_bit() {
    for mesh in [
        Builtin::Icosphere { level: 2 }.mesh(),
        Builtin::parse("torus:24x12").unwrap().unwrap().mesh(),
        noisy("grid:12", 0.03),
        noisy("torus:20x10", 0.02),
    ] {
        let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
        check_against_free_functions(&mesh, &s);
    }
}

#[test]
fn every_quantity_is_computed_once() {
    let s = Surface::new(noisy("torus:16x8", 0.02), DegeneratePolicy::Error).unwrap();
    // The second call returns the stored value itself, not an equal new one.
    assert!(std::ptr::eq(s.laplacian(), s.laplacian()));
    assert!(std::ptr::eq(s.cotan_weights(), s.cotan_weights()));
    assert!(std::ptr::eq(s.pattern(), s.pattern()));
    assert!(std::ptr::eq(s.d0(), s.d0()));
    assert!(std::ptr::eq(s.d1(), s.d1()));
    assert!(std::ptr::eq(s.star1(), s.star1()));
    assert!(std::ptr::eq(s.star2().unwrap(), s.star2().unwrap()));
    assert!(std::ptr::eq(s.galerkin_mass(), s.galerkin_mass()));
    assert!(std::ptr::eq(s.symbolic().unwrap(), s.symbolic().unwrap()));
    for kind in MassKind::ALL {
        assert!(std::ptr::eq(s.mass_diagonal(kind), s.mass_diagonal(kind)));
        assert!(std::ptr::eq(s.star0(kind), s.star0(kind)));
        assert!(std::ptr::eq(
            s.curvature(kind).unwrap(),
            s.curvature(kind).unwrap()
        ));
    }
    // Kinds are cached apart: barycentric and mixed masses differ on a noisy torus.
    assert_ne!(
        bits(s.mass_diagonal(MassKind::Barycentric)),
        bits(s.mass_diagonal(MassKind::Mixed))
    );
}

#[test]
fn threads_sharing_one_surface_get_the_values_of_one() {
    let mesh = noisy("icosphere:3", 0.01);
    let alone = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
    let shared = Surface::new(mesh, DegeneratePolicy::Error).unwrap();
    std::thread::scope(|sc| {
        for kind in MassKind::ALL {
            let s = &shared;
            sc.spawn(move || {
                s.curvature(kind).unwrap();
                s.laplacian();
                s.symbolic().unwrap();
            });
        }
    });
    same(shared.laplacian(), alone.laplacian());
    for kind in MassKind::ALL {
        assert_eq!(
            bits(&shared.curvature(kind).unwrap().mean_curvature),
            bits(&alone.curvature(kind).unwrap().mean_curvature)
        );
    }
}

#[test]
fn set_positions_keeps_topology_and_symbolic_and_matches_a_fresh_surface() {
    let mesh = noisy("torus:20x10", 0.02);
    let mut s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
    s.laplacian();
    s.curvature(MassKind::Mixed).unwrap();
    let symbolic_before = s.symbolic().unwrap().clone();
    let pattern_before = s.pattern() as *const LaplacianPattern;
    let d0_before = s.d0() as *const SparseMatrix;
    let edges_before = s.topology().edges.clone();

    let moved = mesh.map_positions(|p| glam::DVec3::new(1.3 * p.x, 0.8 * p.y, p.z + 0.1 * p.x));
    s.set_positions(moved.positions.clone()).unwrap();
    // Kept: topology, pattern, d0, and the very same symbolic analysis.
    assert_eq!(s.topology().edges, edges_before);
    assert!(std::ptr::eq(s.pattern(), pattern_before));
    assert!(std::ptr::eq(s.d0(), d0_before));
    let after = s.symbolic().unwrap();
    assert_eq!(after.factor_len(), symbolic_before.factor_len());
    // A ScreenedPoisson built on the surface after the move solves like one built fresh.
    let fresh = Surface::new(moved.clone(), DegeneratePolicy::Error).unwrap();
    check_against_free_functions(&moved, &s);
    same(s.laplacian(), fresh.laplacian());
    for kind in MassKind::ALL {
        assert_eq!(
            bits(&s.curvature(kind).unwrap().gaussian_curvature),
            bits(&fresh.curvature(kind).unwrap().gaussian_curvature)
        );
    }
    let f = Mat::from_fn(moved.n_vertices(), 2, |i, j| ((i * 7 + j * 3) % 11) as f64);
    let u_surface = s
        .screened_poisson(0.01, MassKind::Mixed)
        .unwrap()
        .solve(f.as_ref())
        .unwrap();
    let topo = Topology::new(&moved);
    let u_free = ScreenedPoisson::new(
        &topo,
        fresh.cotan_weights(),
        fresh.mass_diagonal(MassKind::Mixed),
        0.01,
        CholeskyOptions::default(),
    )
    .unwrap()
    .solve(f.as_ref())
    .unwrap();
    for j in 0..2 {
        for i in 0..moved.n_vertices() {
            assert_eq!(u_surface[(i, j)].to_bits(), u_free[(i, j)].to_bits());
        }
    }
}

#[test]
fn set_positions_refuses_bad_positions_and_leaves_the_surface_alone() {
    let mesh = Builtin::Icosphere { level: 1 }.mesh();
    let mut s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
    let l = s.laplacian().clone();
    let e = s.set_positions(mesh.positions[1..].to_vec()).unwrap_err();
    assert!(e.to_string().contains("positions"), "{e}");
    let mut p = mesh.positions.clone();
    p[5].y = f64::NAN;
    let e = s.set_positions(p).unwrap_err();
    assert!(e.to_string().contains("vertex 5"), "{e}");
    // Collapse face 0 onto a point: degenerate under the Error policy.
    let mut p = mesh.positions.clone();
    let t = mesh.triangles[0];
    p[t[1] as usize] = p[t[0] as usize];
    p[t[2] as usize] = p[t[0] as usize];
    assert!(matches!(
        s.set_positions(p),
        Err(hodge::Error::DegenerateFaces { .. })
    ));
    same(s.laplacian(), &l);
    assert_eq!(s.mesh().positions, mesh.positions);
}

#[test]
fn loaded_surfaces_keep_their_name_and_report() {
    let s = Surface::load("torus:24x12", DegeneratePolicy::Error).unwrap();
    assert_eq!(s.source(), Some("torus:24x12"));
    assert!(s.builtin().is_some());
    let loaded = hodge::io::load("torus:24x12").unwrap();
    let topo = Topology::new(&loaded.mesh);
    assert_eq!(
        s.report().unwrap(),
        MeshReport::new(&loaded, &topo).unwrap()
    );
    // The built-in's analytic error is in the summary; it goes with set_positions.
    assert!(
        s.curvature_summary(MassKind::Mixed)
            .unwrap()
            .analytic_error
            .is_some()
    );
    let mut s = s;
    let p = s.mesh().positions.clone();
    s.set_positions(p).unwrap();
    assert!(s.builtin().is_none());
    assert_eq!(s.source(), Some("torus:24x12"));
    let plain = Surface::new(loaded.mesh, DegeneratePolicy::Error).unwrap();
    assert_eq!(plain.source(), None);
    // ⋆1⁻¹ on torus: right triangles give zero cotan weights, an error naming the edge.
    let e = plain.star1_inv().unwrap_err().to_string();
    assert!(e.contains("edge"), "{e}");
}

#[test]
fn degenerate_faces_follow_the_policy() {
    let mut mesh = Builtin::Icosphere { level: 1 }.mesh();
    let t = mesh.triangles[3];
    mesh.positions[t[2] as usize] = mesh.positions[t[0] as usize];
    assert!(matches!(
        Surface::new(mesh.clone(), DegeneratePolicy::Error),
        Err(hodge::Error::DegenerateFaces { .. })
    ));
    let s = Surface::new(mesh.clone(), DegeneratePolicy::Drop).unwrap();
    check_against_free_functions(&mesh, &s);
    // ⋆2 and ⋆2⁻¹ are 0 on the dropped faces (the pseudo-inverse), positive elsewhere.
    let me = s.measures();
    for m in [s.star2().unwrap(), s.star2_inv().unwrap()] {
        // A diagonal stores one entry per column, zeros included.
        let d = m.val();
        assert_eq!(d.len(), mesh.n_faces());
        for (f, v) in d.iter().enumerate() {
            assert_eq!(*v == 0.0, me.is_degenerate(f), "face {f}: {v}");
        }
        assert!(d.contains(&0.0));
    }
}

/// The topology is built on first use only: L first (the one-off assembly) and L after the
/// pattern are the same bits, and E read from L's pattern before the topology exists is the
/// topology's, on the shared meshes, a soup with repeated indices and non-manifold edges, and
/// dropped or clamped degenerate faces.
#[test]
fn l_and_e_without_the_topology_are_those_with_it() {
    let mut meshes = fixtures::all("l_and_e_without_the_topology_are_those_with_it");
    let mut soup = noisy("grid:8", 0.05);
    let t = soup.triangles[5];
    soup.triangles.push([t[0], t[1], t[1]]); // repeated index: an edge t1–t1 in the topology
    soup.triangles.push([t[2], t[2], t[2]]); // all three: one more
    soup.triangles.push([t[1], t[1], t[2]]); // t1–t1 again: no new edge
    soup.triangles.push([t[0], t[1], t[2]]); // duplicate face
    soup.triangles.push([t[1], t[0], 0]); // a third face on edge t0–t1: non-manifold
    meshes.push(("soup".into(), soup));
    let mut flat = Builtin::Icosphere { level: 1 }.mesh();
    let t = flat.triangles[3];
    flat.positions[t[2] as usize] = flat.positions[t[0] as usize];
    meshes.push(("degenerate".into(), flat));
    for (name, mesh) in &meshes {
        for policy in [DegeneratePolicy::Drop, DegeneratePolicy::Clamp(1e5)] {
            let lazy = Surface::new(mesh.clone(), policy).unwrap();
            let e = lazy.n_edges(); // builds L, not the topology
            let topo = Topology::new(mesh);
            assert_eq!(e, topo.n_edges(), "{name}: E from L's pattern");
            let eager = Surface::new(mesh.clone(), policy).unwrap();
            eager.pattern();
            same(lazy.laplacian(), eager.laplacian());
            assert_eq!(eager.n_edges(), e, "{name}: E from the topology");
        }
    }
}
