//! Intrinsic Delaunay and robust (tufted, mollified) Laplacians: identities after flipping, the
//! agreement with the cotan L on a Delaunay mesh, determinism across threads and relabelling.

mod common;

use hodge::Surface;
use hodge::geometry::DegeneratePolicy;
use hodge::intrinsic::{
    DEFAULT_MOLLIFY_FACTOR, DELAUNAY_TOLERANCE, IntrinsicLaplacian, intrinsic_delaunay,
    robust_laplacian,
};
use hodge::mesh::TriMesh;
use hodge::operators::SparseMatrix;
use hodge::topology::Topology;

use common::load_mesh as load;

fn entries(a: &SparseMatrix) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for j in 0..a.ncols() {
        let r = a.symbolic().col_ptr()[j]..a.symbolic().col_ptr()[j + 1];
        for p in r {
            out.push((a.symbolic().row_idx()[p], j, a.val()[p]));
        }
    }
    out
}

fn area(mesh: &TriMesh) -> f64 {
    (0..mesh.n_faces())
        .map(|f| hodge::geometry::triangle::area(&mesh.corners(f)))
        .sum()
}

/// The identities every intrinsic Laplacian must satisfy; returns the most negative weight of a
/// glued (flippable) edge. Unglued sides (boundary, non-manifold edges of the plain intrinsic
/// Delaunay) keep their one cotangent, which may be negative.
fn check_identities(name: &str, r: &IntrinsicLaplacian, area: f64) -> f64 {
    let l = &r.laplacian;
    let e = entries(l);
    let mut min_w = f64::INFINITY;
    let mut row_sum = vec![0.0; l.nrows()];
    let mut row_abs = vec![0.0f64; l.nrows()];
    let mut map = std::collections::HashMap::new();
    for &(i, j, v) in &e {
        row_sum[i] += v;
        row_abs[i] += v.abs();
        map.insert((i, j), v);
    }
    for &(i, j, v) in &e {
        assert_eq!(
            map.get(&(j, i)),
            Some(&v),
            "{name}: L not symmetric at ({i}, {j})"
        );
    }
    // Vertices in no intrinsic face: robust-laplacian's L_ii = 1, M_ii = 1e-3 min M (robust
    // only); nothing for intrinsic Delaunay.
    let t = &r.triangulation;
    let mut referenced = vec![false; l.nrows()];
    for c in t.faces() {
        for &v in c {
            referenced[v as usize] = true;
        }
    }
    let min_mass = (0..l.nrows())
        .filter(|&i| referenced[i])
        .map(|i| r.mass[i])
        .fold(f64::INFINITY, f64::min);
    let mut isolated_mass = 0.0;
    for i in (0..l.nrows()).filter(|&i| !referenced[i]) {
        assert!(
            row_abs[i] == row_sum[i].abs() && r.mass[i] == row_sum[i] * 1e-3 * min_mass
                || r.mass[i] == 0.0 && row_abs[i] == 0.0,
            "{name}: unreferenced vertex {i}: row sum {} mass {}",
            row_sum[i],
            r.mass[i]
        );
        row_sum[i] = 0.0;
        isolated_mass += r.mass[i];
    }
    for i in 0..l.nrows() {
        assert!(
            row_sum[i].abs() <= 1e-12 * row_abs[i].max(1.0),
            "{name}: (L1)[{i}] = {}",
            row_sum[i]
        );
    }
    for side in 0..3 * t.n_faces() {
        if t.twin(side).is_some() {
            min_w = min_w.min(t.edge_weight(side));
        }
    }
    assert!(
        min_w >= -DELAUNAY_TOLERANCE,
        "{name}: weight {min_w} below -{DELAUNAY_TOLERANCE}"
    );
    let total: f64 = r.mass.iter().sum::<f64>() - isolated_mass;
    assert!(
        (total - area).abs() <= 1e-12 * area,
        "{name}: sum M = {total}, area {area}"
    );
    for f in 0..t.n_faces() {
        let [a, b, c] = t.face_lengths(f);
        assert!(
            a <= b + c && b <= c + a && c <= a + b,
            "{name}: intrinsic face {f} violates the triangle inequality: {a} {b} {c}"
        );
        assert!(
            t.double_area(f) > 0.0,
            "{name}: intrinsic face {f} has no area"
        );
    }
    min_w
}

#[test]
fn icosphere_is_delaunay_and_keeps_the_cotan_laplacian() {
    let s = Surface::load("icosphere:3", DegeneratePolicy::Error).unwrap();
    let r = intrinsic_delaunay(s.mesh(), s.topology()).unwrap();
    assert_eq!(r.n_flips, 0);
    let (a, b) = (entries(&r.laplacian), entries(s.laplacian()));
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(|x| x.2.abs()).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.0, x.1), (y.0, y.1));
        worst = worst.max((x.2 - y.2).abs());
    }
    // Not bit-equal: cotangents from lengths ((b²+c²−a²)/4A, Kahan's Heron) against the
    // crate's from positions (dot over cross). Both are correct to a few ulps.
    assert!(
        worst <= 1e-13 * scale,
        "worst difference {worst} (scale {scale})"
    );
    let m = s.mass_diagonal(hodge::operators::MassKind::Barycentric);
    for (x, y) in r.mass.iter().zip(m) {
        assert!((x - y).abs() <= 1e-14 * y, "{x} vs {y}");
    }
}

#[test]
fn torus_flips_to_nonnegative_weights() {
    let mesh = load("torus");
    let topo = Topology::new(&mesh);
    let (negative, most_negative) = {
        let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
        let w = s.cotan_weights();
        (
            w.iter().filter(|&&w| w < 0.0).count(),
            w.iter().cloned().fold(f64::INFINITY, f64::min),
        )
    };
    // The torus grid's quads are isosceles trapezoids, which are co-circular: their diagonals'
    // weights are 0 in exact arithmetic and negative only by rounding, so no edge flips.
    assert!(negative > 0, "the default torus has negative cotan weights");
    assert!(most_negative > -1e-12, "{most_negative}");
    let r = intrinsic_delaunay(&mesh, &topo).unwrap();
    assert_eq!(r.n_flips, 0);
    check_identities("torus", &r, area(&mesh));
    let rb = robust_laplacian(&mesh, &topo, 0.0).unwrap();
    check_identities("torus robust", &rb, area(&mesh));
    // On a closed oriented manifold the cover is two copies of the mesh: the same L.
    let (a, b) = (entries(&r.laplacian), entries(&rb.laplacian));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.0, x.1), (y.0, y.1));
        assert!((x.2 - y.2).abs() <= 1e-12 * x.2.abs().max(1.0));
    }
}

#[test]
fn shared_meshes_flip_to_nonnegative_weights() {
    let Some(dir) = common::shared_meshes("shared_meshes_flip_to_nonnegative_weights") else {
        return;
    };
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            matches!(p.extension().and_then(|x| x.to_str()), Some("obj" | "off")).then_some(p)
        })
        .collect();
    names.sort();
    assert!(!names.is_empty());
    for p in names {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        let mesh = load(p.to_str().unwrap());
        let topo = Topology::new(&mesh);
        let a = area(&mesh);
        match intrinsic_delaunay(&mesh, &topo) {
            Ok(r) => {
                let w = check_identities(&name, &r, a);
                eprintln!("{name}: {} flips, min weight {w:e}", r.n_flips);
            }
            Err(e) => eprintln!("{name}: intrinsic Delaunay refused: {e}"),
        }
        let r = robust_laplacian(&mesh, &topo, DEFAULT_MOLLIFY_FACTOR).unwrap();
        // Mollification lengthens every edge by epsilon: the area grows; check against the
        // intrinsic area of the cover (or its sheet) times the scale instead.
        let cover_area: f64 = (0..r.triangulation.n_faces())
            .map(|f| r.triangulation.double_area(f) / 2.0 * r.scale)
            .sum();
        let w = check_identities(&format!("{name} robust"), &r, cover_area);
        eprintln!(
            "{name} robust: {} flips, eps {:e}, min weight {w:e}",
            r.n_flips, r.mollify_epsilon
        );
    }
}

#[test]
fn spot_flip_count_is_stable_across_threads_and_relabelling() {
    let Some(dir) = common::shared_meshes("spot_flip_count") else {
        return;
    };
    let mesh = load(dir.join("spot.obj").to_str().unwrap());
    let topo = Topology::new(&mesh);
    let one = common::on_threads(1, || intrinsic_delaunay(&mesh, &topo).unwrap());
    let four = common::on_threads(4, || intrinsic_delaunay(&mesh, &topo).unwrap());
    assert!(one.n_flips > 0);
    assert_eq!(one.n_flips, four.n_flips);
    assert_eq!(one.laplacian.val(), four.laplacian.val());
    // Relabel: vertex i becomes perm[i].
    let n = mesh.n_vertices();
    let perm: Vec<u32> = (0..n as u32).map(|i| (i * 7919 + 13) % n as u32).collect();
    let mut seen = vec![false; n];
    for &p in &perm {
        assert!(!seen[p as usize]);
        seen[p as usize] = true;
    }
    let relabelled = mesh.relabel_vertices(&perm);
    let rt = Topology::new(&relabelled);
    let r = intrinsic_delaunay(&relabelled, &rt).unwrap();
    assert_eq!(r.n_flips, one.n_flips);
    let mut a: Vec<_> = entries(&one.laplacian)
        .into_iter()
        .map(|(i, j, v)| (perm[i] as usize, perm[j] as usize, v))
        .collect();
    a.sort_by_key(|x| (x.1, x.0));
    let b = entries(&r.laplacian);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.0, x.1), (y.0, y.1));
        assert!(
            (x.2 - y.2).abs() <= 1e-12 * x.2.abs().max(1.0),
            "{x:?} {y:?}"
        );
    }
}

/// The robust Laplacian the long way: half the L and M of the whole flipped tufted cover.
fn robust_on_the_whole_cover(mesh: &TriMesh, topo: &Topology) -> (SparseMatrix, Vec<f64>) {
    use hodge::intrinsic::{delaunay, laplacian, mass, mollify, tufted};
    let mut lengths = tufted::edge_lengths(mesh, topo);
    let eps = mollify::mollify_epsilon(&lengths, topo.face_edges(), DEFAULT_MOLLIFY_FACTOR);
    for l in &mut lengths {
        *l += eps;
    }
    let mut cover = tufted::tufted_cover(mesh, topo, &lengths);
    assert_eq!(cover.n_faces(), 2 * mesh.n_faces());
    delaunay::flip_to_delaunay(&mut cover, DELAUNAY_TOLERANCE).unwrap();
    (
        laplacian::laplacian(&cover, 0.5),
        mass::barycentric_mass(&cover, 0.5),
    )
}

#[test]
fn robust_flips_one_sheet_where_the_cover_is_two_and_agrees_with_the_whole_cover() {
    // Closed and oriented: one sheet (scale 1, F faces); with a boundary: the whole cover.
    let mut cases: Vec<(String, TriMesh, bool)> = vec![
        ("torus".into(), load("torus"), true),
        ("icosphere".into(), load("icosphere"), true),
        ("grid".into(), load("grid"), false),
    ];
    if let Some(dir) = common::shared_meshes("robust_one_sheet") {
        for (name, closed) in [
            ("spot.obj", true),
            ("fertility.off", true),
            ("beast.obj", false),
        ] {
            cases.push((name.into(), load(dir.join(name).to_str().unwrap()), closed));
        }
    }
    for (name, mesh, closed) in cases {
        let topo = Topology::new(&mesh);
        assert_eq!(
            hodge::intrinsic::tufted::glued_everywhere(&topo),
            closed,
            "{name}"
        );
        let r = robust_laplacian(&mesh, &topo, DEFAULT_MOLLIFY_FACTOR).unwrap();
        let faces = if closed { 1 } else { 2 } * mesh.n_faces();
        assert_eq!(r.triangulation.n_faces(), faces, "{name}");
        assert_eq!(r.scale, if closed { 1.0 } else { 0.5 }, "{name}");
        let (l, m) = robust_on_the_whole_cover(&mesh, &topo);
        let (a, b) = (entries(&r.laplacian), entries(&l));
        assert_eq!(a.len(), b.len(), "{name}: pattern");
        let scale = b.iter().map(|x| x.2.abs()).fold(0.0, f64::max);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.0, x.1), (y.0, y.1), "{name}: pattern");
            assert!((x.2 - y.2).abs() <= 1e-13 * scale, "{name}: {x:?} {y:?}");
        }
        for (x, y) in r.mass.iter().zip(&m) {
            assert!((x - y).abs() <= 1e-13 * y.abs(), "{name}: mass {x} {y}");
        }
    }
}
