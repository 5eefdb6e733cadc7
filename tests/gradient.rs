//! Gradient, divergence and curl (`hodge::operators::{gradient, divergence, curl}`): the
//! identities GᵀAG = L, DG = −L, G1 = 0, CG = 0 at interior vertices; exactness on linear
//! functions and fields of a plane; degenerate faces; the Surface caches.

#![allow(clippy::needless_range_loop)] // dense test matrices indexed by row and column

use glam::DVec3;
use hodge::Surface;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::topology::Topology;

fn builtin(spec: &str) -> TriMesh {
    Builtin::parse(spec).unwrap().unwrap().mesh()
}

/// Deterministic noise in [-0.5, 0.5) from a position.
fn noise(p: DVec3, k: f64) -> f64 {
    let s = (p.x * 12.9898 * k + p.y * 78.233 + p.z * 37.719 + k).sin() * 43758.5453;
    s - s.floor() - 0.5
}

/// A grid with its interior vertices moved in the plane (obtuse triangles, still z = 0).
fn noisy_planar_grid(n: u32) -> TriMesh {
    let amp = 0.3 / n as f64;
    builtin(&format!("grid:{n}")).map_positions(|p| {
        let inside = 1e-9..1.0 - 1e-9;
        let interior = inside.contains(&p.x) && inside.contains(&p.y);
        if interior {
            p + amp * DVec3::new(noise(p, 1.0), noise(p, 2.0), 0.0)
        } else {
            p
        }
    })
}

/// The three-dimensional noisy meshes: obtuse triangles, boundary or not.
fn noisy_3d(spec: &str, amp: f64) -> TriMesh {
    builtin(spec)
        .map_positions(|p| p + amp * DVec3::new(noise(p, 1.0), noise(p, 2.0), noise(p, 3.0)))
}

fn dense(a: &SparseMatrix) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; a.ncols()]; a.nrows()];
    let (sym, val) = a.parts();
    for j in 0..a.ncols() {
        for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
            d[sym.row_idx()[p]][j] += val[p];
        }
    }
    d
}

/// a·b (a is n×k, b is k×m) densely.
fn product(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = b[0].len();
    a.iter()
        .map(|row| {
            let mut out = vec![0.0; m];
            for (x, brow) in row.iter().zip(b) {
                if *x != 0.0 {
                    out.iter_mut().zip(brow).for_each(|(o, y)| *o += x * y);
                }
            }
            out
        })
        .collect()
}

fn max_abs(a: &[Vec<f64>]) -> f64 {
    a.iter().flatten().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// GᵀAG, DG and L, dense.
fn identities(mesh: &TriMesh, policy: DegeneratePolicy) -> (f64, f64, f64) {
    let topo = Topology::new(mesh);
    let meas = Measures::new(mesh, policy).unwrap();
    let g = dense(&operators::gradient(mesh, &meas));
    let d = dense(&operators::divergence(mesh, &meas));
    let area = operators::face_areas(&meas);
    let l = dense(&operators::laplacian(&topo, &meas));
    let nf = mesh.n_faces();
    assert_eq!((g.len(), g[0].len()), (3 * nf, mesh.n_vertices()));
    assert_eq!((d.len(), d[0].len()), (mesh.n_vertices(), 3 * nf));
    // GᵀA (V×3F).
    let gta: Vec<Vec<f64>> = (0..mesh.n_vertices())
        .map(|i| (0..3 * nf).map(|r| g[r][i] * area[r / 3]).collect())
        .collect();
    let gtag = product(&gta, &g);
    let dg = product(&d, &g);
    let minus_l: Vec<Vec<f64>> = l.iter().map(|r| r.iter().map(|x| -x).collect()).collect();
    let scale = max_abs(&l);
    (
        max_diff(&gtag, &l) / scale,
        max_diff(&dg, &minus_l) / scale,
        // D = −GᵀA entry by entry.
        max_diff(
            &d,
            &gta.iter()
                .map(|r| r.iter().map(|x| -x).collect())
                .collect::<Vec<_>>(),
        ),
    )
}

#[test]
fn gtag_is_the_cotan_laplacian_and_dg_is_minus_l() {
    for (name, mesh) in [
        ("icosphere:2", builtin("icosphere:2")),
        ("noisy torus", noisy_3d("torus:12x8", 0.1)),
        ("noisy cylinder", noisy_3d("cylinder:10x4", 0.05)),
        ("noisy planar grid", noisy_planar_grid(8)),
    ] {
        let (gtag, dg, d) = identities(&mesh, DegeneratePolicy::Error);
        assert!(gtag < 1e-13, "{name}: |GᵀAG − L| / |L| = {gtag:e}");
        assert!(dg < 1e-13, "{name}: |DG + L| / |L| = {dg:e}");
        assert!(d < 1e-15, "{name}: |D + GᵀA| = {d:e}");
    }
}

#[test]
fn constants_have_zero_gradient() {
    let mesh = noisy_3d("torus:16x8", 0.1);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let g = operators::gradient(&mesh, &meas);
    let gu = operators::transpose_mul(
        &g.as_ref().transpose().to_col_major().unwrap(),
        &vec![3.5; mesh.n_vertices()],
    );
    let worst = gu.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // |∇φ| ~ 1/h with h ≈ 0.4: rounding of three entries of size ~2.5 times 3.5.
    assert!(worst < 1e-13, "|G·3.5| = {worst:e}");
    // Three entries per row, rows of a face in x, y, z order.
    assert_eq!(g.nrows(), 3 * mesh.n_faces());
    assert!((0..g.nrows()).all(|r| dense_row_nnz(&g, r) <= 3));
}

fn dense_row_nnz(g: &SparseMatrix, r: usize) -> usize {
    let (sym, _) = g.parts();
    (0..g.ncols())
        .filter(|&j| sym.row_idx()[sym.col_ptr()[j]..sym.col_ptr()[j + 1]].contains(&r))
        .count()
}

/// G applied to vertex values, as per-face vectors.
fn apply_gradient(mesh: &TriMesh, meas: &Measures, u: &[f64]) -> Vec<DVec3> {
    let g = operators::gradient(mesh, meas);
    let gt = g.as_ref().transpose().to_col_major().unwrap();
    operators::transpose_mul(&gt, u)
        .chunks(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

#[test]
fn gradient_of_a_linear_function_on_a_plane_is_exact() {
    // The flat noisy grid, and the same grid rotated and moved in space.
    let flat = noisy_planar_grid(10);
    let axis = DVec3::new(1.0, 2.0, 3.0).normalize();
    let rot = glam::DQuat::from_axis_angle(axis, 0.7);
    let tilted = flat.map_positions(|p| rot * p + DVec3::new(0.3, -1.0, 2.0));
    let normal = rot * DVec3::Z;
    let c = DVec3::new(0.7, -1.3, 2.1);
    for (name, mesh, n) in [("flat", &flat, DVec3::Z), ("tilted", &tilted, normal)] {
        let meas = Measures::new(mesh, DegeneratePolicy::Error).unwrap();
        let u: Vec<f64> = mesh.positions.iter().map(|p| c.dot(*p) + 5.0).collect();
        // The tangential part of c.
        let expect = c - c.dot(n) * n;
        let worst = apply_gradient(mesh, &meas, &u)
            .iter()
            .fold(0.0f64, |m, g| m.max((*g - expect).length()));
        assert!(worst < 1e-12, "{name}: |∇u − c_tangential| = {worst:e}");
    }
}

/// The per-face field of a linear vector field evaluated at each face's centroid (3F).
fn centroid_field(mesh: &TriMesh, x: impl Fn(DVec3) -> DVec3) -> Vec<f64> {
    (0..mesh.n_faces())
        .flat_map(|f| {
            let p = mesh.corners(f);
            x((p[0] + p[1] + p[2]) / 3.0).to_array()
        })
        .collect()
}

/// y = A x for a column-compressed A (rows × cols) and a dense x.
fn mul(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    let at = a.as_ref().transpose().to_col_major().unwrap();
    operators::transpose_mul(&at, x)
}

#[test]
fn weak_divergence_and_curl_of_linear_fields_are_exact_at_interior_vertices() {
    let mesh = noisy_planar_grid(10);
    let topo = Topology::new(&mesh);
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let bary = operators::mass_diagonal(&mesh, &meas, MassKind::Barycentric);
    let boundary = topo.boundary_vertices();
    // div (x + 2y, 3y − x, 0) = 4; curl (−y, x) = 2 (∂x X_y − ∂y X_x with normal +z).
    let div = mul(
        &operators::divergence(&mesh, &meas),
        &centroid_field(&mesh, |p| DVec3::new(p.x + 2.0 * p.y, 3.0 * p.y - p.x, 0.0)),
    );
    let curl = mul(
        &operators::curl(&mesh, &meas),
        &centroid_field(&mesh, |p| DVec3::new(-p.y + 0.5, p.x, 0.0)),
    );
    let mut checked = 0;
    for i in (0..mesh.n_vertices()).filter(|&i| !boundary[i]) {
        assert!(
            (div[i] - 4.0 * bary[i]).abs() < 1e-14,
            "div at {i}: {} vs {}",
            div[i],
            4.0 * bary[i]
        );
        assert!(
            (curl[i] - 2.0 * bary[i]).abs() < 1e-14,
            "curl at {i}: {} vs {}",
            curl[i],
            2.0 * bary[i]
        );
        checked += 1;
    }
    assert_eq!(checked, 81);
    // A gradient field has no curl and a rotated gradient no divergence (interior vertices).
    let u: Vec<f64> = mesh
        .positions
        .iter()
        .map(|p| (3.0 * p.x).sin() * p.y.exp())
        .collect();
    let gu = mul(&operators::gradient(&mesh, &meas), &u);
    let c = mul(&operators::curl(&mesh, &meas), &gu);
    let worst = (0..mesh.n_vertices())
        .filter(|&i| !boundary[i])
        .fold(0.0f64, |m, i| m.max(c[i].abs()));
    assert!(worst < 1e-14, "|CGu| at interior vertices = {worst:e}");
    // At boundary vertices it is the boundary term, not zero.
    let at_boundary = (0..mesh.n_vertices())
        .filter(|&i| boundary[i])
        .fold(0.0f64, |m, i| m.max(c[i].abs()));
    assert!(at_boundary > 1e-3, "boundary term {at_boundary:e}");
}

#[test]
fn curl_of_a_gradient_vanishes_on_a_closed_surface() {
    for mesh in [builtin("icosphere:3"), noisy_3d("torus:16x8", 0.1)] {
        let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
        let c = dense(&operators::curl(&mesh, &meas));
        let g = dense(&operators::gradient(&mesh, &meas));
        let cg = product(&c, &g);
        assert!(max_abs(&cg) < 1e-14, "|CG| = {:e}", max_abs(&cg));
        // Not trivially zero: entries are half edge vectors (edges ≳ 0.05 here).
        assert!(max_abs(&c) > 0.02, "{:e}", max_abs(&c));
    }
}

#[test]
fn face_normals_and_areas() {
    let mesh = builtin("icosphere:2");
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let n = operators::face_normals(&mesh, &meas);
    let a = operators::face_areas(&meas);
    for f in 0..mesh.n_faces() {
        let p = mesh.corners(f);
        let c = (p[0] + p[1] + p[2]) / 3.0;
        assert!((n[f].length() - 1.0).abs() < 1e-15);
        // Outward on the sphere.
        assert!(n[f].dot(c) > 0.9 * c.length());
        let exact = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        assert!((a[f] - exact).abs() < 1e-15 * exact.max(1.0));
    }
    let total: f64 = a.iter().sum();
    assert!((total - meas.total_area()).abs() < 1e-12);
}

#[test]
fn degenerate_faces_have_no_gradient() {
    // The grid plus a separate zero-area triangle (three collinear vertices).
    let mut mesh = builtin("grid:3");
    let v = mesh.positions.len() as u32;
    mesh.positions.extend([
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(4.0, 0.0, 0.0),
    ]);
    mesh.triangles.push([v, v + 1, v + 2]);
    let bad = mesh.n_faces() - 1;
    assert!(Measures::new(&mesh, DegeneratePolicy::Error).is_err());
    for policy in [DegeneratePolicy::Drop, DegeneratePolicy::Clamp(1e5)] {
        let meas = Measures::new(&mesh, policy).unwrap();
        let g = dense(&operators::gradient(&mesh, &meas));
        for r in 3 * bad..3 * bad + 3 {
            assert!(g[r].iter().all(|&x| x == 0.0), "{policy:?}: row {r}");
        }
        assert!(g.iter().flatten().all(|x| x.is_finite()));
        assert_eq!(operators::face_areas(&meas)[bad], 0.0);
        assert_eq!(operators::face_normals(&mesh, &meas)[bad], DVec3::ZERO);
        let d = dense(&operators::divergence(&mesh, &meas));
        assert!(
            d.iter()
                .all(|r| (3 * bad..3 * bad + 3).all(|c| r[c] == 0.0))
        );
    }
    // Under Drop, L has nothing from the dropped face either: GᵀAG = L still.
    let (gtag, dg, _) = identities(&mesh, DegeneratePolicy::Drop);
    assert!(gtag < 1e-13 && dg < 1e-13, "{gtag:e} {dg:e}");
}

#[test]
fn surface_caches_equal_the_free_functions() {
    let mesh = noisy_3d("torus:12x8", 0.1);
    let s = Surface::new(mesh.clone(), DegeneratePolicy::Error).unwrap();
    let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let bits = |m: &SparseMatrix| m.val().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(s.gradient()), bits(&operators::gradient(&mesh, &meas)));
    assert_eq!(
        bits(s.divergence()),
        bits(&operators::divergence(&mesh, &meas))
    );
    assert_eq!(bits(s.curl()), bits(&operators::curl(&mesh, &meas)));
    assert_eq!(s.face_areas(), operators::face_areas(&meas).as_slice());
    assert_eq!(
        s.face_normals(),
        operators::face_normals(&mesh, &meas).as_slice()
    );
    assert!(std::ptr::eq(s.gradient(), s.gradient()));
    assert_eq!(
        s.gradient().symbolic().row_idx(),
        operators::gradient(&mesh, &meas).symbolic().row_idx()
    );
}

#[test]
fn export_writes_g_d_and_the_face_fields() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ops");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args([
            "export",
            "icosphere:2",
            "--ops",
            "G,D,face_area,face_normal",
            "--format",
            "npz",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = Surface::load("icosphere:2", DegeneratePolicy::Error).unwrap();
    let g = hodge::export::read_npz(&out.join("G.npz")).unwrap();
    let d = hodge::export::read_npz(&out.join("D.npz")).unwrap();
    assert_eq!((g.nrows(), g.ncols()), (3 * 320, 162));
    assert_eq!((d.nrows(), d.ncols()), (162, 3 * 320));
    assert_eq!(dense(&g), dense(s.gradient()));
    assert_eq!(dense(&d), dense(s.divergence()));
    let a = hodge::export::read_npy_real(&out.join("face_area.npy"))
        .unwrap()
        .to_mat()
        .unwrap();
    assert!((0..320).all(|f| a[(f, 0)] == s.face_areas()[f]));
    let n = hodge::export::read_npy_real(&out.join("face_normal.npy"))
        .unwrap()
        .to_mat()
        .unwrap();
    assert_eq!((n.nrows(), n.ncols()), (320, 3));
    assert!((0..320).all(|f| (0..3).all(|c| n[(f, c)] == s.face_normals()[f][c])));
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(
        manifest.contains("D G = -L") && manifest.contains("rows 3f, 3f+1, 3f+2"),
        "{manifest}"
    );
}
