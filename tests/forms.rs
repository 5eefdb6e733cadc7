//! Differential forms: the Hodge Laplacians on 1- and 2-forms, the Hodge decomposition, the
//! harmonic basis (tree–cotree) and Whitney interpolation, against their identities.

mod common;

use faer::{Mat, Side};
use glam::DVec3;
use hodge::Surface;
use hodge::export::{Payload, Quantity, Source};
use hodge::forms::{self, HodgeDecomposition, WeightSigns, star1_dot};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::mesh::TriMesh;
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::solve::CholeskyOptions;
use hodge::topology::Topology;
use std::collections::HashMap;

fn opts() -> CholeskyOptions {
    CholeskyOptions::default()
}

/// Deterministic values in [-1, 1).
fn random(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

fn surface(mesh: TriMesh) -> Surface {
    Surface::new(mesh, DegeneratePolicy::Error).unwrap()
}

fn load(spec: &str) -> Surface {
    Surface::load(spec, DegeneratePolicy::Error).unwrap()
}

/// `a x` for a sparse matrix and a vector.
fn mul(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    let (sym, val) = a.parts();
    let mut y = vec![0.0; a.nrows()];
    for (j, &xj) in x.iter().enumerate().take(a.ncols()) {
        for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
            y[sym.row_idx()[p]] += val[p] * xj;
        }
    }
    y
}

/// `aᵀ x`.
fn mul_t(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    let (sym, val) = a.parts();
    (0..a.ncols())
        .map(|j| {
            (sym.col_ptr()[j]..sym.col_ptr()[j + 1])
                .map(|p| val[p] * x[sym.row_idx()[p]])
                .sum()
        })
        .collect()
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn column(m: &Mat<f64>, j: usize) -> Vec<f64> {
    (0..m.nrows()).map(|i| m[(i, j)]).collect()
}

/// A torus (R = 2, r = 1) whose rows of vertices are staggered by half a cell, so that its
/// triangles are acute (every cotan weight positive, checked where used).
fn staggered_torus(n: u32, m: u32) -> TriMesh {
    assert!(m % 2 == 0);
    let id = |i: u32, j: u32| (i % n) + n * (j % m);
    let mut pos = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let u = std::f64::consts::TAU * (i as f64 + 0.5 * (j % 2) as f64) / n as f64;
            let v = std::f64::consts::TAU * j as f64 / m as f64;
            let rho = 2.0 + v.cos();
            pos.push(DVec3::new(rho * u.cos(), rho * u.sin(), v.sin()));
        }
    }
    let mut tri = Vec::new();
    for j in 0..m {
        for i in 0..n {
            if j % 2 == 0 {
                tri.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                tri.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            }
        }
    }
    TriMesh::new(pos, tri).unwrap()
}

/// The boundary of a one-voxel-thick slab of `nx`×`ny` cells with the cells `holes` removed
/// (each quad split into two right triangles, outward orientation): genus = number of holes.
fn holed_slab(nx: i32, ny: i32, holes: &[(i32, i32)]) -> TriMesh {
    let solid = |x: i32, y: i32, z: i32| {
        z == 0 && (0..nx).contains(&x) && (0..ny).contains(&y) && !holes.contains(&(x, y))
    };
    let mut ids: HashMap<[i32; 3], u32> = HashMap::new();
    let mut pos = Vec::new();
    let mut vid = |p: [i32; 3], pos: &mut Vec<DVec3>| {
        *ids.entry(p).or_insert_with(|| {
            pos.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            (pos.len() - 1) as u32
        })
    };
    let mut tri = Vec::new();
    for x in 0..nx {
        for y in 0..ny {
            if !solid(x, y, 0) {
                continue;
            }
            for a in 0..3 {
                for s in [1, -1] {
                    let mut nb = [x, y, 0];
                    nb[a] += s;
                    if solid(nb[0], nb[1], nb[2]) {
                        continue;
                    }
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let mut base = [x, y, 0];
                    if s == 1 {
                        base[a] += 1;
                    }
                    let corner = |db: i32, dc: i32| {
                        let mut p = base;
                        p[b] += db;
                        p[c] += dc;
                        p
                    };
                    let mut q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    if s == -1 {
                        q.reverse();
                    }
                    let q = q.map(|p| vid(p, &mut pos));
                    tri.push([q[0], q[1], q[2]]);
                    tri.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    TriMesh::new(pos, tri).unwrap()
}

fn genus3() -> TriMesh {
    holed_slab(7, 3, &[(1, 1), (3, 1), (5, 1)])
}

/// The eigenvalues of a (small) symmetric sparse matrix, ascending.
fn eigenvalues(a: &SparseMatrix) -> Vec<f64> {
    a.to_dense().self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Eigenvalues below 1e-9 of the largest in magnitude.
fn near_null(eig: &[f64]) -> usize {
    let top = eig.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eig.iter().filter(|v| v.abs() < 1e-9 * top).count()
}

#[test]
fn staggered_torus_and_slab_are_what_the_tests_say() {
    let t = surface(staggered_torus(24, 12));
    assert_eq!(t.topology().genus(), Some(1));
    assert!(t.weight_signs().is_positive(), "{:?}", t.weight_signs());
    let s = surface(genus3());
    assert_eq!(s.topology().genus(), Some(3));
    assert!(s.topology().is_manifold() && s.topology().is_oriented());
}

#[test]
fn delta1_is_its_definition_symmetric_and_semidefinite() {
    for s in [load("icosphere:1"), surface(staggered_torus(12, 6))] {
        let kind = MassKind::Mixed;
        let d1l = s.hodge_laplacian1(kind).unwrap();
        let ne = s.topology().n_edges();
        assert_eq!((d1l.nrows(), d1l.ncols()), (ne, ne));
        // Δ1 ω against the operators applied one after the other.
        let w = s.cotan_weights();
        let m = s.mass_diagonal(kind);
        let area2 = &s.measures().double_areas;
        let om = random(ne, 7);
        let sw: Vec<f64> = (0..ne).map(|e| w[e] * om[e]).collect();
        let div: Vec<f64> = mul_t(s.d0(), &sw)
            .iter()
            .zip(m)
            .map(|(x, a)| x / a)
            .collect();
        let down: Vec<f64> = mul(s.d0(), &div)
            .iter()
            .zip(w)
            .map(|(x, w)| x * w)
            .collect();
        let curl: Vec<f64> = mul(s.d1(), &om)
            .iter()
            .zip(area2)
            .map(|(x, a2)| x * 2.0 / a2)
            .collect();
        let up = mul_t(s.d1(), &curl);
        let want: Vec<f64> = (0..ne).map(|e| down[e] + up[e]).collect();
        let got = mul(d1l, &om);
        let diff: Vec<f64> = (0..ne).map(|e| got[e] - want[e]).collect();
        assert!(
            max_abs(&diff) <= 1e-12 * max_abs(&want),
            "{}",
            max_abs(&diff)
        );
        // Symmetric, semidefinite, and the pointwise form is ⋆1⁻¹ of it.
        let dense = d1l.to_dense();
        for i in 0..ne {
            for j in 0..ne {
                assert_eq!(dense[(i, j)], dense[(j, i)], "exactly symmetric");
            }
        }
        let eig = eigenvalues(d1l);
        assert!(eig[0] >= -1e-10 * eig[ne - 1], "{}", eig[0]);
        let p = s.hodge_laplacian1_pointwise(kind).unwrap().to_dense();
        for i in 0..ne {
            for j in 0..ne {
                assert!((w[i] * p[(i, j)] - dense[(i, j)]).abs() <= 1e-12 * dense[(i, i)].abs());
            }
        }
    }
}

#[test]
fn near_null_space_of_delta1_is_2g() {
    for (s, g) in [
        (load("icosphere:1"), 0),
        (load("icosphere:2"), 0),
        (surface(staggered_torus(16, 8)), 1),
        (load("torus:16x8"), 1),
        (surface(genus3()), 3),
    ] {
        let eig = eigenvalues(s.hodge_laplacian1(MassKind::Mixed).unwrap());
        assert_eq!(near_null(&eig), 2 * g, "{:?}", &eig[..8]);
        let basis = s.harmonic_basis(opts()).unwrap();
        assert_eq!(basis.forms.ncols(), 2 * g);
    }
}

#[test]
fn delta2_is_its_definition_with_the_constants_in_its_null_space() {
    let s = load("icosphere:2");
    let d2 = s.hodge_laplacian2().unwrap();
    let nf = s.topology().n_faces();
    let a2 = &s.measures().double_areas;
    let w = s.cotan_weights();
    let b = random(nf, 3);
    let pb: Vec<f64> = (0..nf).map(|f| b[f] * 2.0 / a2[f]).collect();
    let t: Vec<f64> = mul_t(s.d1(), &pb)
        .iter()
        .zip(w)
        .map(|(x, w)| x / w)
        .collect();
    let want: Vec<f64> = mul(s.d1(), &t)
        .iter()
        .zip(a2)
        .map(|(x, a2)| x * 2.0 / a2)
        .collect();
    let got = mul(d2, &b);
    let diff: Vec<f64> = (0..nf).map(|f| got[f] - want[f]).collect();
    assert!(max_abs(&diff) <= 1e-12 * max_abs(&want));
    let eig = eigenvalues(d2);
    assert_eq!(near_null(&eig), 1);
    assert!(eig[0] >= -1e-10 * eig[nf - 1]);
    // ⋆2 of the area form (β = A_f) is 1: in the null space.
    let area: Vec<f64> = a2.iter().map(|a| a / 2.0).collect();
    assert!(max_abs(&mul(d2, &area)) <= 1e-10 * max_abs(&want));
    // Pointwise: ⋆2⁻¹ Δ2.
    let p = s.hodge_laplacian2_pointwise().unwrap();
    let pw = mul(&p, &b);
    for f in 0..nf {
        assert!((pw[f] * 2.0 / a2[f] - got[f]).abs() <= 1e-10 * max_abs(&want));
    }
    // Not defined where a cotan weight is zero: the edge is named.
    let e = load("torus:16x8")
        .hodge_laplacian2()
        .unwrap_err()
        .to_string();
    assert!(e.contains("edge") && e.contains("no inverse"), "{e}");
}

/// Check every identity of a decomposition of `omega` on `s`; returns its parts.
fn check_decomposition(s: &Surface, omega: &[f64]) -> HodgeDecomposition {
    let dec = s.hodge_decomposer(opts()).unwrap();
    let r = dec.decompose(omega).unwrap();
    let w = s.cotan_weights();
    let ne = omega.len();
    let n2 = star1_dot(w, omega, omega);
    let parts = [&r.exact, &r.coexact, &r.harmonic];
    // Orthogonal in ⋆1 to 1e-10 relative.
    for a in 0..3 {
        for b in a + 1..3 {
            let d = star1_dot(w, parts[a], parts[b]);
            assert!(d.abs() <= 1e-10 * n2, "parts {a}, {b}: {d:e} of {n2:e}");
        }
    }
    // They add up to ω.
    for e in 0..ne {
        let sum = r.exact[e] + r.coexact[e] + r.harmonic[e];
        assert!((sum - omega[e]).abs() <= 1e-12 * max_abs(omega));
    }
    // The exact part is d0 α, and d1 d0 = 0 exactly (integer potentials stay integer).
    let da = mul(s.d0(), &r.alpha);
    assert_eq!(da, r.exact);
    let ints: Vec<f64> = random(r.alpha.len(), 3)
        .iter()
        .map(|x| (x * 1e6).round())
        .collect();
    assert!(mul(s.d1(), &mul(s.d0(), &ints)).iter().all(|&x| x == 0.0));
    let dda = mul(s.d1(), &da);
    assert!(
        max_abs(&dda) <= 8.0 * f64::EPSILON * max_abs(&da),
        "{:e}",
        max_abs(&dda)
    );
    // γ closed and co-closed.
    let scale = max_abs(omega);
    assert!(max_abs(&mul(s.d1(), &r.harmonic)) <= 1e-10 * scale);
    let sg: Vec<f64> = (0..ne).map(|e| w[e] * r.harmonic[e]).collect();
    assert!(max_abs(&mul_t(s.d0(), &sg)) <= 1e-10 * scale * max_abs(w));
    // The coexact part is co-closed-free of exact content: d0ᵀ⋆1 δβ = 0, and d1 of it is d1 ω.
    let sc: Vec<f64> = (0..ne).map(|e| w[e] * r.coexact[e]).collect();
    assert!(max_abs(&mul_t(s.d0(), &sc)) <= 1e-10 * scale * max_abs(w));
    // Norms: squared parts add up.
    let [t, a, b, c] = r.norms;
    assert!((a * a + b * b + c * c - t * t).abs() <= 1e-10 * t * t);
    r
}

#[test]
fn random_one_form_on_a_torus_splits_into_orthogonal_parts_with_a_2d_harmonic_part() {
    let s = surface(staggered_torus(24, 12));
    let ne = s.topology().n_edges();
    let omega = random(ne, 11);
    let r = check_decomposition(&s, &omega);
    assert!(r.weight_signs.is_positive());
    // The harmonic part is not zero, and lies in the span of the 2 basis forms.
    let basis = s.harmonic_basis(opts()).unwrap();
    assert_eq!(basis.forms.ncols(), 2);
    assert_eq!(basis.genus, vec![1]);
    let w = s.cotan_weights();
    let g = r.harmonic.clone();
    assert!(star1_dot(w, &g, &g) > 1e-6 * star1_dot(w, &omega, &omega));
    let b0 = column(&basis.forms, 0);
    let b1 = column(&basis.forms, 1);
    // ⋆1 least squares: solve the 2×2 Gram system.
    let (g00, g01, g11) = (
        star1_dot(w, &b0, &b0),
        star1_dot(w, &b0, &b1),
        star1_dot(w, &b1, &b1),
    );
    let (r0, r1) = (star1_dot(w, &b0, &g), star1_dot(w, &b1, &g));
    let det = g00 * g11 - g01 * g01;
    assert!(det > 1e-8 * g00 * g11, "independent");
    let (c0, c1) = ((r0 * g11 - r1 * g01) / det, (g00 * r1 - g01 * r0) / det);
    let resid: Vec<f64> = (0..ne).map(|e| g[e] - c0 * b0[e] - c1 * b1[e]).collect();
    assert!(max_abs(&resid) <= 1e-9 * max_abs(&g), "{}", max_abs(&resid));
    // A basis form decomposes into itself.
    let rb = check_decomposition(&s, &b0);
    assert!(max_abs(&rb.exact) <= 1e-10 * max_abs(&b0));
    assert!(max_abs(&rb.coexact) <= 1e-10 * max_abs(&b0));
}

#[test]
fn exact_and_coexact_inputs_have_no_other_parts() {
    for s in [surface(staggered_torus(24, 12)), load("icosphere:3")] {
        let (nv, ne, nf) = (
            s.topology().n_vertices(),
            s.topology().n_edges(),
            s.topology().n_faces(),
        );
        let exact = mul(s.d0(), &random(nv, 5));
        let r = check_decomposition(&s, &exact);
        assert!(max_abs(&r.coexact) <= 1e-10 * max_abs(&exact));
        assert!(max_abs(&r.harmonic) <= 1e-10 * max_abs(&exact));
        let w = s.cotan_weights();
        let co: Vec<f64> = mul_t(s.d1(), &random(nf, 9))
            .iter()
            .zip(w)
            .map(|(x, w)| x / w)
            .collect();
        let r = check_decomposition(&s, &co);
        assert!(max_abs(&r.exact) <= 1e-10 * max_abs(&co));
        assert!(max_abs(&r.harmonic) <= 1e-10 * max_abs(&co));
        // On the sphere nothing is harmonic.
        if s.topology().genus() == Some(0) {
            let r = check_decomposition(&s, &random(ne, 13));
            assert!(max_abs(&r.harmonic) <= 1e-10);
        }
    }
}

#[test]
fn decomposition_refuses_zero_weights_and_bad_input_naming_the_edge() {
    let s = load("torus:16x8");
    let w = s.cotan_weights();
    let first = w.iter().position(|&x| x == 0.0).unwrap();
    let e = s.hodge_decomposer(opts()).unwrap_err().to_string();
    assert!(e.contains(&format!("edge {first} ")), "{e}");
    let s = surface(staggered_torus(12, 6));
    let dec = s.hodge_decomposer(opts()).unwrap();
    let ne = s.topology().n_edges();
    assert!(dec.decompose(&[0.0; 3]).is_err());
    let mut bad = vec![0.0; ne];
    bad[5] = f64::NAN;
    let e = dec.decompose(&bad).unwrap_err().to_string();
    assert!(e.contains("edge 5 "), "{e}");
}

#[test]
fn harmonic_basis_has_2g_closed_and_coclosed_forms() {
    let mut cases: Vec<(String, Surface, usize)> = vec![
        ("icosphere:3".into(), load("icosphere:3"), 0),
        ("torus:32x16".into(), load("torus:32x16"), 1),
        (
            "staggered torus".into(),
            surface(staggered_torus(24, 12)),
            1,
        ),
        ("genus-3 slab".into(), surface(genus3()), 3),
        (
            "two tori".into(),
            surface({
                // Two disjoint components: genus 1 + genus 3.
                let a = staggered_torus(12, 6);
                let b = genus3();
                let off = a.positions.len() as u32;
                let mut pos = a.positions.clone();
                pos.extend(b.positions.iter().map(|p| *p + DVec3::new(10.0, 0.0, 0.0)));
                let mut tri = a.triangles.clone();
                tri.extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
                TriMesh::new(pos, tri).unwrap()
            }),
            4,
        ),
    ];
    if let Some(dir) = common::shared_meshes("harmonic_basis_has_2g_closed_and_coclosed_forms") {
        for (file, g) in [
            ("fertility.off", 4),
            ("rocker-arm.obj", 1),
            ("bumpy.off", 0),
        ] {
            let path = dir.join(file);
            cases.push((file.into(), load(path.to_str().unwrap()), g));
        }
    }
    for (name, s, g) in cases {
        let basis = s.harmonic_basis(opts()).unwrap();
        let k = basis.forms.ncols();
        assert_eq!(k, 2 * g, "{name}");
        assert_eq!(basis.genus.iter().sum::<i64>() as usize, g, "{name}");
        let w = s.cotan_weights();
        let ne = s.topology().n_edges();
        for j in 0..k {
            let gam = column(&basis.forms, j);
            let scale = max_abs(&gam);
            assert!(scale > 0.0, "{name}: column {j} vanished");
            assert!(
                max_abs(&mul(s.d1(), &gam)) <= 1e-12 * scale,
                "{name}: closed"
            );
            let sg: Vec<f64> = (0..ne).map(|e| w[e] * gam[e]).collect();
            let cc = max_abs(&mul_t(s.d0(), &sg));
            assert!(cc <= 1e-10 * scale * max_abs(w), "{name}: co-closed {cc:e}");
        }
        // Periods: γ_j integrates to δ_jk around the loop of generator k (its edge closed by
        // the primal tree), as the cocycle η_j does (exact parts integrate to 0 on loops).
        let trees = forms::TreeCotree::new(s.topology(), s.d0()).unwrap();
        assert_eq!(trees.generators, basis.generators);
        for (kk, &g) in basis.generators.iter().enumerate() {
            let lp = tree_loop(s.topology(), &trees.in_tree, g);
            for j in 0..k {
                let period: f64 = lp.iter().map(|&(e, sg)| sg * basis.forms[(e, j)]).sum();
                let want = if j == kk { 1.0 } else { 0.0 };
                assert!(
                    (period - want).abs() <= 1e-9,
                    "{name}: period {j} on loop {kk}: {period}"
                );
            }
        }
        // Independent: the plain Gram matrix has full rank.
        if k > 0 {
            let gram = Mat::from_fn(k, k, |a, b| {
                (0..ne)
                    .map(|e| basis.forms[(e, a)] * basis.forms[(e, b)])
                    .sum::<f64>()
            });
            let eig = gram.self_adjoint_eigenvalues(Side::Lower).unwrap();
            assert!(eig[0] > 1e-8 * eig[k - 1], "{name}: {eig:?}");
        }
    }
}

/// The loop of generator edge `g`: `g` tail → head, then the primal tree path back from head
/// to tail, as (edge, ±1 orientation) pairs.
fn tree_loop(topo: &Topology, in_tree: &[bool], g: usize) -> Vec<(usize, f64)> {
    let nv = topo.n_vertices();
    let mut adj: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nv];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        if in_tree[e] {
            adj[a as usize].push((b as usize, e));
            adj[b as usize].push((a as usize, e));
        }
    }
    let [tail, head] = topo.edges[g].map(|v| v as usize);
    let mut prev = vec![usize::MAX; nv];
    let mut queue = std::collections::VecDeque::from([head]);
    prev[head] = head;
    while let Some(v) = queue.pop_front() {
        for &(u, e) in &adj[v] {
            if prev[u] == usize::MAX {
                prev[u] = e;
                queue.push_back(u);
            }
        }
    }
    // Walk back from tail to head, then reverse: the path head → tail.
    let mut path = Vec::new();
    let mut v = tail;
    while v != head {
        let e = prev[v];
        let [a, b] = topo.edges[e].map(|x| x as usize);
        let u = if a == v { b } else { a };
        // Traversed u → v on the way head → tail.
        path.push((e, if u == a { 1.0 } else { -1.0 }));
        v = u;
    }
    path.reverse();
    let mut lp = vec![(g, 1.0)];
    lp.extend(path);
    lp
}

#[test]
fn harmonic_basis_refuses_a_boundary() {
    let e = load("grid:4")
        .harmonic_basis(opts())
        .unwrap_err()
        .to_string();
    assert!(e.contains("boundary edges") && e.contains("edge "), "{e}");
}

/// A flat torus: an `n`×`m` grid of `hx`×`hy` rectangles with wrap-around connectivity, its
/// measures computed from the planar (intrinsic) triangles. Returns the topology, measures and
/// each edge's planar vector tail → head.
fn flat_torus(n: u32, m: u32, hx: f64, hy: f64) -> (Topology, Measures, Vec<[f64; 2]>) {
    let id = |i: u32, j: u32| (i % n) + n * (j % m);
    let mut tri = Vec::new();
    let mut planar = Vec::new();
    for j in 0..m {
        for i in 0..n {
            tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            planar.push([[0.0, 0.0], [hx, 0.0], [hx, hy]]);
            tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            planar.push([[0.0, 0.0], [hx, hy], [0.0, hy]]);
        }
    }
    // Positions only name the vertices (the measures come from the planar triangles).
    let pos = (0..n * m)
        .map(|v| DVec3::new((v % n) as f64, (v / n) as f64, 0.0))
        .collect();
    let mesh = TriMesh::new(pos, tri.clone()).unwrap();
    let topo = Topology::new(&mesh);
    let mut cot = Vec::new();
    let mut a2 = Vec::new();
    for p in &planar {
        let c: [f64; 3] = std::array::from_fn(|k| {
            let o = p[k];
            let (u, v) = (p[(k + 1) % 3], p[(k + 2) % 3]);
            let (a, b) = ([u[0] - o[0], u[1] - o[1]], [v[0] - o[0], v[1] - o[1]]);
            (a[0] * b[0] + a[1] * b[1]) / (a[0] * b[1] - a[1] * b[0])
        });
        cot.push(c);
        a2.push(hx * hy);
    }
    let measures = Measures {
        double_areas: a2,
        cotangents: cot,
        degenerate_faces: vec![],
        policy: DegeneratePolicy::Error,
    };
    // Each edge's planar vector, from a face that uses it.
    let mut vec = vec![[0.0; 2]; topo.n_edges()];
    for (f, t) in tri.iter().enumerate() {
        for k in 0..3 {
            let e = topo.face_edges[f][k] as usize;
            let (p, q) = ((k + 1) % 3, (k + 2) % 3);
            let d = [
                planar[f][q][0] - planar[f][p][0],
                planar[f][q][1] - planar[f][p][1],
            ];
            let s = if t[p] < t[q] { 1.0 } else { -1.0 };
            vec[e] = [s * d[0], s * d[1]];
        }
    }
    (topo, measures, vec)
}

#[test]
fn harmonic_forms_of_a_flat_torus_are_the_constant_ones() {
    let (topo, measures, vec) = flat_torus(12, 9, 1.0, 0.7);
    assert_eq!(topo.genus(), Some(1));
    let w = operators::cotan_weights(&topo, &measures);
    let basis = forms::harmonic_basis(&topo, &operators::d0(&topo), &w, opts()).unwrap();
    assert_eq!(basis.forms.ncols(), 2);
    for j in 0..2 {
        let g = column(&basis.forms, j);
        // Least squares fit γ_e ≈ a Δx_e + b Δy_e.
        let (mut sxx, mut sxy, mut syy, mut sx, mut sy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (e, d) in vec.iter().enumerate() {
            sxx += d[0] * d[0];
            sxy += d[0] * d[1];
            syy += d[1] * d[1];
            sx += d[0] * g[e];
            sy += d[1] * g[e];
        }
        let det = sxx * syy - sxy * sxy;
        let (a, b) = ((sx * syy - sy * sxy) / det, (sxx * sy - sxy * sx) / det);
        let resid = vec
            .iter()
            .enumerate()
            .map(|(e, d)| (g[e] - a * d[0] - b * d[1]).abs())
            .fold(0.0, f64::max);
        assert!(resid <= 1e-10 * max_abs(&g), "column {j}: {resid:e}");
        assert!(a.abs() + b.abs() > 1e-3);
    }
}

#[test]
fn whitney_field_of_an_exact_form_is_the_gradient() {
    for s in [
        load("icosphere:2"),
        surface(staggered_torus(12, 6)),
        load("grid:5"),
    ] {
        let mesh = s.mesh();
        let u = random(mesh.n_vertices(), 17);
        let du = mul(s.d0(), &u);
        let field = s.whitney_field(&du).unwrap();
        for (f, t) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = mesh.corners(f);
            // The gradient of the linear interpolant: g·(b−a) = u_b − u_a, g·(c−a) = u_c − u_a,
            // g·n = 0.
            let n = (b - a).cross(c - a);
            let m = glam::DMat3::from_cols(b - a, c - a, n).transpose();
            let rhs = DVec3::new(
                u[t[1] as usize] - u[t[0] as usize],
                u[t[2] as usize] - u[t[0] as usize],
                0.0,
            );
            let g = m.inverse() * rhs;
            assert!(
                (field[f] - g).length() <= 1e-10 * g.length().max(1.0),
                "face {f}"
            );
        }
    }
}

#[test]
fn a_constant_field_integrates_and_interpolates_back() {
    let s = load("grid:6");
    let c = DVec3::new(0.3, -1.2, 0.0);
    let field = vec![c; s.topology().n_faces()];
    let om = s.integrate_face_field(&field).unwrap();
    for (e, &[a, b]) in s.topology().edges.iter().enumerate() {
        let d = s.mesh().positions[b as usize] - s.mesh().positions[a as usize];
        assert!((om[e] - c.dot(d)).abs() <= 1e-14);
    }
    for x in s.whitney_field(&om).unwrap() {
        assert!((x - c).length() <= 1e-12);
    }
    let mut bad = field.clone();
    bad[3] = DVec3::new(f64::NAN, 0.0, 0.0);
    let e = s.integrate_face_field(&bad).unwrap_err().to_string();
    assert!(e.contains("face 3"), "{e}");
}

#[test]
fn weight_signs_count_an_obtuse_pair() {
    // Two flat triangles on a long edge, both opposite angles obtuse: its weight is negative.
    let mesh = TriMesh::new(
        vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 0.2, 0.0),
            DVec3::new(1.0, -0.2, 0.0),
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    )
    .unwrap();
    let s = surface(mesh);
    let signs = s.weight_signs();
    assert_eq!(
        signs,
        WeightSigns {
            negative: 1,
            zero: 0,
            positive: 4
        }
    );
    assert!(signs.warning().unwrap().contains("1 negative"));
    assert!(load("icosphere:2").weight_signs().warning().is_none());
}

#[test]
fn export_source_gives_the_surface_laplacians() {
    let s = load("icosphere:1");
    let src = Source::new(&s, MassKind::Barycentric);
    let Payload::Sparse(d1) = src.compute(Quantity::Delta1).unwrap() else {
        panic!("sparse")
    };
    assert_eq!(
        d1.val(),
        s.hodge_laplacian1(MassKind::Barycentric).unwrap().val()
    );
    let Payload::Sparse(d2) = src.compute(Quantity::Delta2).unwrap() else {
        panic!("sparse")
    };
    assert_eq!(d2.val(), s.hodge_laplacian2().unwrap().val());
    assert!(Quantity::Delta1.info().symmetric && Quantity::Delta1.info().uses_mass);
    assert_eq!("Delta2".parse::<Quantity>().unwrap(), Quantity::Delta2);
}

fn read(path: &std::path::Path) -> Mat<f64> {
    hodge::export::read_npy_real(path)
        .unwrap()
        .to_mat()
        .unwrap()
}

#[test]
fn cli_decompose_writes_the_parts_and_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let s = load("icosphere:2");
    let (ne, nf) = (s.topology().n_edges(), s.topology().n_faces());
    let omega = random(ne, 21);
    let field = dir.path().join("omega.npy");
    hodge::export::save_npy(&field, &hodge::export::DenseArray::vector(omega.clone())).unwrap();
    let out = dir.path().join("parts");
    let args = |out: &std::path::Path, extra: &[&str]| {
        let mut a = vec![
            "decompose".to_string(),
            "icosphere:2".into(),
            "--field".into(),
            field.to_str().unwrap().into(),
            "-o".into(),
            out.to_str().unwrap().into(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| common::hodge(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let o = run(args(&out, &["--json"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines().all(|l| l.starts_with("hodge decompose: ")),
        "no warning on a Delaunay icosphere, only the summary: {err}"
    );
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let want = s
        .hodge_decomposer(opts())
        .unwrap()
        .decompose(&omega)
        .unwrap();
    for (name, part) in [
        ("exact", &want.exact),
        ("coexact", &want.coexact),
        ("harmonic", &want.harmonic),
        ("alpha", &want.alpha),
        ("beta", &want.beta),
    ] {
        let got = read(&out.join(format!("{name}.npy")));
        assert_eq!(column(&got, 0), *part, "{name}");
    }
    assert_eq!(m["star1_norms"]["exact"].as_f64().unwrap(), want.norms[1]);
    assert_eq!(m["files"].as_array().unwrap().len(), 5);
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    // --json prints the manifest with the command's `input` and `hodge_version`.
    assert_eq!(m["input"], "icosphere:2");
    let mut printed = m.clone();
    printed.as_object_mut().unwrap().remove("input");
    assert_eq!(on_disk, printed);
    // The export manifest reader accepts it.
    let _: hodge::export::Manifest = serde_json::from_value(on_disk).unwrap();
    // Again without --force: refused, one line naming the file, nothing changed.
    let before = std::fs::read(out.join("exact.npy")).unwrap();
    let o = run(args(&out, &[]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("exact.npy") || err.contains("manifest.json"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("exact.npy")).unwrap(), before);
    assert!(run(args(&out, &["--force"])).status.success());
    // A per-face field (F, 3): the 1-form of its edge integration.
    let v: Vec<[f64; 3]> = (0..nf).map(|f| [f as f64 * 1e-3, 1.0, -0.5]).collect();
    let ff = dir.path().join("field.npy");
    hodge::export::save_npy(&ff, &hodge::export::DenseArray::from_rows(&v)).unwrap();
    let out2 = dir.path().join("faces");
    let o = common::hodge(&[
        "decompose",
        "icosphere:2",
        "--field",
        ff.to_str().unwrap(),
        "-o",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let om = s
        .integrate_face_field(&v.iter().map(|a| DVec3::from_array(*a)).collect::<Vec<_>>())
        .unwrap();
    let want = s.hodge_decomposer(opts()).unwrap().decompose(&om).unwrap();
    assert_eq!(column(&read(&out2.join("exact.npy")), 0), want.exact);
    // A field of the wrong shape: one line naming the file and the shapes, nothing written.
    let bad = dir.path().join("bad.npy");
    hodge::export::save_npy(&bad, &hodge::export::DenseArray::vector(vec![1.0; 7])).unwrap();
    let out3 = dir.path().join("bad");
    let o = common::hodge(&[
        "decompose",
        "icosphere:2",
        "--field",
        bad.to_str().unwrap(),
        "-o",
        out3.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.npy") && err.contains(&format!("({ne},)")),
        "{err}"
    );
    assert!(!out3.exists());
    // A mesh with zero cotan weights: the edge is named.
    let torus_field = dir.path().join("t.npy");
    let ne_t = load("torus:16x8").topology().n_edges();
    hodge::export::save_npy(
        &torus_field,
        &hodge::export::DenseArray::vector(vec![1.0; ne_t]),
    )
    .unwrap();
    let o = common::hodge(&[
        "decompose",
        "torus:16x8",
        "--field",
        torus_field.to_str().unwrap(),
        "-o",
        dir.path().join("t").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("edge "), "{err}");
}

#[test]
fn cli_harmonic_writes_the_basis_and_the_genus() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h");
    let o = common::hodge(&[
        "harmonic",
        "torus:32x16",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // torus:32x16 has zero cotan weights: warned in one line, then the summary.
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(
        err.lines().nth(1).unwrap().starts_with("hodge harmonic: "),
        "{err}"
    );
    assert!(
        err.contains("warning") && err.contains("zero cotan weights"),
        "{err}"
    );
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(m["genus"], 1);
    let basis = read(&out.join("harmonic_basis.npy"));
    let s = load("torus:32x16");
    let want = s.harmonic_basis(opts()).unwrap();
    assert_eq!((basis.nrows(), basis.ncols()), (s.topology().n_edges(), 2));
    assert_eq!(basis, want.forms);
    let o = common::hodge(&[
        "harmonic",
        "grid:4",
        "-o",
        dir.path().join("g").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("boundary"), "{err}");
}
