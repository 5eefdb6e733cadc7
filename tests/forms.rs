//! Differential forms: the Hodge Laplacians on 1- and 2-forms, the Hodge decomposition, the
//! harmonic basis (tree–cotree) and Whitney interpolation, against their identities.

mod common;
mod forms_support;
use forms_support::staggered_torus;

use faer::{Mat, Side};
use glam::DVec3;
use hodge::Surface;
use hodge::export::{Payload, Quantity, Source};
use hodge::forms::{
    self, HodgeDecomposition, OneFormMetric, OneFormProduct, WeightSigns, star1_dot,
};
use hodge::geometry::{DegeneratePolicy, FaceAreas, Measures};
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

/// Check every identity of a decomposition of `omega` on `s` in the inner product `product`;
/// returns its parts.
fn check_decomposition(s: &Surface, omega: &[f64], product: OneFormProduct) -> HodgeDecomposition {
    let dec = s.hodge_decomposer_with(product, opts()).unwrap();
    let r = dec.decompose(omega).unwrap();
    assert_eq!(r.product, product);
    let m = s.one_form_metric(product);
    let ne = omega.len();
    let n2 = m.dot(omega, omega).abs();
    let parts = [&r.exact, &r.coexact, &r.harmonic];
    // Orthogonal in the inner product to 1e-10 relative.
    for a in 0..3 {
        for b in a + 1..3 {
            let d = m.dot(parts[a], parts[b]);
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
    // γ closed and co-closed (d0ᵀ M γ = 0), relative to d0ᵀ M applied to ω's scale.
    let scale = max_abs(omega);
    assert!(max_abs(&mul(s.d1(), &r.harmonic)) <= 1e-10 * scale);
    let apply = |x: &[f64]| -> Vec<f64> {
        let y = m.apply(faer::MatRef::from_column_major_slice(x, ne, 1));
        (0..ne).map(|e| y[(e, 0)]).collect()
    };
    let mscale = max_abs(&mul_t(
        s.d0(),
        &apply(omega).iter().map(|x| x.abs()).collect::<Vec<_>>(),
    ));
    let cc = max_abs(&mul_t(s.d0(), &apply(&r.harmonic)));
    assert!(cc <= 1e-10 * mscale, "co-closed: {cc:e} of {mscale:e}");
    // The coexact part has no exact content (d0ᵀ M δβ = 0), d1 of it is d1 ω, and it is
    // M δβ = d1ᵀ β̃.
    let cc = max_abs(&mul_t(s.d0(), &apply(&r.coexact)));
    assert!(cc <= 1e-10 * mscale, "coexact: {cc:e} of {mscale:e}");
    let mc = apply(&r.coexact);
    let d1tb = mul_t(s.d1(), &r.beta);
    let diff: Vec<f64> = (0..ne).map(|e| mc[e] - d1tb[e]).collect();
    assert!(
        max_abs(&diff) <= 1e-9 * max_abs(&apply(omega)),
        "M coexact = d1^T beta: {:e}",
        max_abs(&diff)
    );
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
    let r = check_decomposition(&s, &omega, OneFormProduct::Diagonal);
    assert!(r.weight_signs.is_positive());
    // The harmonic part is not zero, and lies in the span of the 2 basis forms.
    let basis = s
        .harmonic_basis_with(OneFormProduct::Diagonal, opts())
        .unwrap();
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
    let rb = check_decomposition(&s, &b0, OneFormProduct::Diagonal);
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
        let r = check_decomposition(&s, &exact, OneFormProduct::Diagonal);
        assert!(max_abs(&r.coexact) <= 1e-10 * max_abs(&exact));
        assert!(max_abs(&r.harmonic) <= 1e-10 * max_abs(&exact));
        let w = s.cotan_weights();
        let co: Vec<f64> = mul_t(s.d1(), &random(nf, 9))
            .iter()
            .zip(w)
            .map(|(x, w)| x / w)
            .collect();
        let r = check_decomposition(&s, &co, OneFormProduct::Diagonal);
        assert!(max_abs(&r.exact) <= 1e-10 * max_abs(&co));
        assert!(max_abs(&r.harmonic) <= 1e-10 * max_abs(&co));
        // On the sphere nothing is harmonic.
        if s.topology().genus() == Some(0) {
            let r = check_decomposition(&s, &random(ne, 13), OneFormProduct::Diagonal);
            assert!(max_abs(&r.harmonic) <= 1e-10);
        }
    }
}

#[test]
fn decomposition_refuses_zero_weights_and_bad_input_naming_the_edge() {
    let s = load("torus:16x8");
    let w = s.cotan_weights();
    let first = w.iter().position(|&x| x == 0.0).unwrap();
    let e = s
        .hodge_decomposer_with(OneFormProduct::Diagonal, opts())
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("edge {first} ")), "{e}");
    // The Whitney default takes it.
    check_decomposition(
        &s,
        &random(s.topology().n_edges(), 2),
        OneFormProduct::Whitney,
    );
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
    for ((name, s, g), product) in cases
        .iter()
        .flat_map(|c| [OneFormProduct::Whitney, OneFormProduct::Diagonal].map(|p| (c, p)))
    {
        let (g, name) = (*g, format!("{name} {product:?}"));
        let basis = s.harmonic_basis_with(product, opts()).unwrap();
        assert_eq!(basis.product, product);
        let m = s.one_form_metric(product);
        let apply = |x: &[f64]| -> Vec<f64> {
            let y = m.apply(faer::MatRef::from_column_major_slice(x, x.len(), 1));
            (0..x.len()).map(|e| y[(e, 0)]).collect()
        };
        let k = basis.forms.ncols();
        assert_eq!(k, 2 * g, "{name}");
        assert_eq!(basis.genus.iter().sum::<i64>() as usize, g, "{name}");
        let ne = s.topology().n_edges();
        for j in 0..k {
            let gam = column(&basis.forms, j);
            let scale = max_abs(&gam);
            assert!(scale > 0.0, "{name}: column {j} vanished");
            assert!(
                max_abs(&mul(s.d1(), &gam)) <= 1e-12 * scale,
                "{name}: closed"
            );
            let mg = apply(&gam);
            let cc = max_abs(&mul_t(s.d0(), &mg));
            let abs: Vec<f64> = mg.iter().map(|x| x.abs()).collect();
            let ms = max_abs(&mul_t(s.d0(), &abs));
            assert!(cc <= 1e-10 * ms, "{name}: co-closed {cc:e} of {ms:e}");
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
        areas: FaceAreas {
            double_areas: a2,
            degenerate_faces: vec![],
            policy: DegeneratePolicy::Error,
        },
        cotangents: cot,
    };
    // Each edge's planar vector, from a face that uses it.
    let mut vec = vec![[0.0; 2]; topo.n_edges()];
    for (f, t) in tri.iter().enumerate() {
        for k in 0..3 {
            let e = topo.face_edges()[f][k] as usize;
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
    let basis = forms::harmonic_basis(
        &topo,
        &operators::d0(&topo),
        &w,
        OneFormMetric::Diagonal(w.clone()),
        opts(),
    )
    .unwrap();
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
    assert_eq!(m["norms"]["exact"].as_f64().unwrap(), want.norms[1]);
    assert_eq!(m["inner_product"], "whitney");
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
    // A mesh with zero cotan weights: decomposed in the Whitney product without a warning;
    // with the diagonal ⋆1 refused, naming the edge.
    let torus_field = dir.path().join("t.npy");
    let ne_t = load("torus:16x8").topology().n_edges();
    hodge::export::save_npy(
        &torus_field,
        &hodge::export::DenseArray::vector(vec![1.0; ne_t]),
    )
    .unwrap();
    let torus = |product: &str, out: &str| {
        common::hodge(&[
            "decompose",
            "torus:16x8",
            "--field",
            torus_field.to_str().unwrap(),
            "-o",
            dir.path().join(out).to_str().unwrap(),
            "--inner-product",
            product,
        ])
    };
    let o = torus("whitney", "tw");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("warning"), "{err}");
    let o = torus("diagonal", "td");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("edge ") && err.contains("Whitney"), "{err}");
    assert!(!dir.path().join("td").exists());
}

/// Every file of `dir` with its bytes.
fn snapshot(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn cli_forms_folders_are_force_guarded_and_replaced_whole() {
    let dir = tempfile::tempdir().unwrap();
    let ne = load("torus:12x6").topology().n_edges();
    let fields = [1, 2].map(|seed| {
        let f = dir.path().join(format!("omega{seed}.npy"));
        hodge::export::save_npy(&f, &hodge::export::DenseArray::vector(random(ne, seed))).unwrap();
        f
    });
    for cmd in ["decompose", "harmonic"] {
        let out = dir.path().join(cmd);
        let run = |mesh: &str, extra: &[&str]| {
            let mut a = vec![cmd, mesh, "-o", out.to_str().unwrap()];
            if cmd == "decompose" {
                // The second field for the torus:14x6 run (its length is not 14x6's: the
                // decomposition runs on the same mesh).
                let second = mesh == "torus:14x6";
                a[1] = if second { "torus:12x6" } else { mesh };
                a.extend(["--field", fields[second as usize].to_str().unwrap()]);
            }
            a.extend(extra);
            common::hodge(&a)
        };
        assert!(run("torus:12x6", &[]).status.success());
        // An unrelated file in the folder is kept by every later run.
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let before = snapshot(&out);
        // Without --force: refused in one line, the folder untouched.
        let o = run("torus:12x6", &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        assert_eq!(err.lines().count(), 1, "{cmd}: {err}");
        assert!(
            err.contains("--force") || err.contains("exists"),
            "{cmd}: {err}"
        );
        assert_eq!(snapshot(&out), before, "{cmd}");
        // A run that fails after the checks (a mesh with boundary for harmonic, a field of
        // the wrong length for decompose) with --force leaves it as it was too.
        let o = run("grid:4", &["--force"]);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        assert_eq!(snapshot(&out), before, "{cmd}");
        // With --force: replaced whole (a new manifest), the other file kept, nothing left
        // beside the folder.
        let o = run("torus:14x6", &["--force", "--json"]);
        assert!(
            o.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let after = snapshot(&out);
        assert_eq!(
            after.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
            before.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
            "{cmd}"
        );
        assert!(after.contains(&("notes.txt".into(), b"mine".to_vec())));
        let m = after.iter().find(|f| f.0 == "manifest.json").unwrap();
        let old = before.iter().find(|f| f.0 == "manifest.json").unwrap();
        assert_ne!(m.1, old.1, "{cmd}: a new manifest");
        let changed = after
            .iter()
            .zip(&before)
            .filter(|(a, b)| a.1 != b.1)
            .count();
        assert_eq!(
            changed,
            after.len() - 1,
            "{cmd}: every file but notes.txt is new"
        );
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".hodge"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
    // A file where the folder should be: refused before any work.
    let file = dir.path().join("plain");
    std::fs::write(&file, "x").unwrap();
    let o = common::hodge(&["harmonic", "torus:12x6", "-o", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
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
    // torus:32x16 has zero cotan weights: no matter for the Whitney product, only the summary.
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("hodge harmonic: "), "{err}");
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(m["inner_product"], "whitney");
    // With the diagonal ⋆1: warned in one line, then the summary.
    let o = common::hodge(&[
        "harmonic",
        "torus:32x16",
        "-o",
        dir.path().join("hd").to_str().unwrap(),
        "--inner-product",
        "diagonal",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(
        err.contains("warning") && err.contains("zero cotan weights"),
        "{err}"
    );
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

/// `mesh` with every vertex moved by up to `amount` (deterministic), which makes obtuse
/// triangles and negative cotan weights.
fn jitter(mesh: TriMesh, amount: f64, seed: u64) -> TriMesh {
    let r = random(3 * mesh.positions.len(), seed);
    let pos = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(v, p)| *p + amount * DVec3::new(r[3 * v], r[3 * v + 1], r[3 * v + 2]))
        .collect();
    TriMesh::new(pos, mesh.triangles.clone()).unwrap()
}

#[test]
fn whitney_mass1_is_the_galerkin_mass_and_gives_the_cotan_laplacian() {
    let s = surface(jitter(genus3(), 0.2, 4));
    assert!(s.weight_signs().negative > 0, "{:?}", s.weight_signs());
    let m1 = s.whitney_mass1();
    let topo = s.topology();
    let ne = topo.n_edges();
    // Against quadrature: the edge-midpoint rule is exact for the quadratic W_e·W_e', with the
    // Whitney forms built from the 3D positions (independently of the cotangent formula).
    let mut want = Mat::<f64>::zeros(ne, ne);
    for f in 0..topo.n_faces() {
        let [a, b, c] = s.mesh().corners(f);
        let n = (b - a).cross(c - a);
        let n2 = n.length_squared();
        let grad = [
            n.cross(c - b) / n2,
            n.cross(a - c) / n2,
            n.cross(b - a) / n2,
        ];
        let area = 0.5 * n2.sqrt();
        for phi in [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]] {
            let w: Vec<(usize, DVec3)> = (0..3)
                .map(|k| {
                    let (p, q) = ((k + 1) % 3, (k + 2) % 3);
                    let s = topo.face_edge_signs[f][k] as f64;
                    (
                        topo.face_edges()[f][k] as usize,
                        s * (phi[p] * grad[q] - phi[q] * grad[p]),
                    )
                })
                .collect();
            for &(e, x) in &w {
                for &(g, y) in &w {
                    want[(e, g)] += area / 3.0 * x.dot(y);
                }
            }
        }
    }
    let got = m1.to_dense();
    let top = (0..ne).map(|e| want[(e, e)]).fold(0.0, f64::max);
    for e in 0..ne {
        for g in 0..ne {
            assert!(
                (got[(e, g)] - want[(e, g)]).abs() <= 1e-12 * top,
                "({e}, {g}): {} vs {}",
                got[(e, g)],
                want[(e, g)]
            );
        }
    }
    // Positive definite although some cotan weights are negative.
    let eig = got.self_adjoint_eigenvalues(Side::Lower).unwrap();
    assert!(eig[0] > 1e-6 * eig[ne - 1], "{:e}", eig[0]);
    // d0ᵀ M1 d0 = L.
    let l = s.laplacian().to_dense();
    let d0 = s.d0().to_dense();
    let dmd = d0.transpose() * &got * &d0;
    let lmax = (0..l.nrows()).map(|i| l[(i, i)]).fold(0.0, f64::max);
    for i in 0..l.nrows() {
        for j in 0..l.ncols() {
            assert!(
                (dmd[(i, j)] - l[(i, j)]).abs() <= 1e-12 * lmax,
                "({i}, {j})"
            );
        }
    }
}

/// Random closed forms d0 u + Σ c_i η_i (η the tree–cotree cocycles).
fn random_closed(s: &Surface, seed: u64) -> Vec<f64> {
    let mut x = mul(s.d0(), &random(s.topology().n_vertices(), seed));
    let trees = forms::TreeCotree::new(s.topology(), s.d0()).unwrap();
    let eta = trees.cocycles(s.topology());
    let c = random(eta.ncols(), seed + 1);
    for (j, cj) in c.iter().enumerate() {
        for (e, xe) in x.iter_mut().enumerate() {
            *xe += cj * eta[(e, j)];
        }
    }
    x
}

#[test]
fn whitney_decomposition_works_on_obtuse_and_right_angled_meshes() {
    let mut cases: Vec<(String, Surface, usize)> = vec![
        ("torus".into(), load("torus"), 2),
        ("icosphere:3".into(), load("icosphere:3"), 0),
        ("genus-3 slab".into(), surface(genus3()), 6),
        (
            "jittered genus-3 slab".into(),
            surface(jitter(genus3(), 0.2, 4)),
            6,
        ),
        // Boundary: Neumann exact part, 2g + b − 1 harmonic forms.
        ("grid:8".into(), load("grid:8"), 0),
        ("cylinder:24x6".into(), load("cylinder:24x6"), 1),
    ];
    if let Some(dir) =
        common::shared_meshes("whitney_decomposition_works_on_obtuse_and_right_angled_meshes")
    {
        for (file, k) in [
            ("spot.obj", 0),
            ("fertility.off", 8),
            ("stanford-bunny.obj", 4),
        ] {
            let path = dir.join(file);
            cases.push((file.into(), load(path.to_str().unwrap()), k));
        }
    }
    for (name, s, k) in cases {
        let signs = s.weight_signs();
        let dec = s.hodge_decomposer(opts()).unwrap();
        assert_eq!(dec.harmonic_dimension(), Some(k), "{name}");
        let ne = s.topology().n_edges();
        let omega = random(ne, 21);
        let r = check_decomposition(&s, &omega, OneFormProduct::Whitney);
        assert_eq!(r.weight_signs, signs);
        let m = s.one_form_metric(OneFormProduct::Whitney);
        let n2 = m.dot(&omega, &omega);
        // The coexact part is M1-orthogonal to every closed form, the harmonic part is not
        // zero exactly when k > 0.
        if s.topology().boundary_edges().is_empty() || k > 0 {
            let closed = random_closed(&s, 5);
            let d = m.dot(&r.coexact, &closed);
            let scale = (n2 * m.dot(&closed, &closed)).sqrt();
            assert!(d.abs() <= 1e-10 * scale, "{name}: {d:e} of {scale:e}");
        }
        let h2 = m.dot(&r.harmonic, &r.harmonic);
        if k > 0 {
            assert!(h2 > 1e-8 * n2, "{name}: harmonic part vanished");
        } else {
            assert_eq!(h2, 0.0, "{name}");
        }
        // An exact input is all exact; a closed one has no coexact part.
        let exact = mul(s.d0(), &random(s.topology().n_vertices(), 8));
        let re = dec.decompose(&exact).unwrap();
        assert!(max_abs(&re.coexact) <= 1e-9 * max_abs(&exact), "{name}");
        assert!(max_abs(&re.harmonic) <= 1e-9 * max_abs(&exact), "{name}");
        if s.topology().boundary_edges().is_empty() {
            let closed = random_closed(&s, 9);
            let rc = dec.decompose(&closed).unwrap();
            assert!(
                max_abs(&rc.coexact) <= 1e-9 * max_abs(&closed),
                "{name}: {:e}",
                max_abs(&rc.coexact)
            );
        }
        // The coexact part decomposes into itself.
        let rr = dec.decompose(&r.coexact).unwrap();
        let scale = max_abs(&r.coexact);
        assert!(max_abs(&rr.exact) <= 1e-9 * scale, "{name}");
        assert!(max_abs(&rr.harmonic) <= 1e-9 * scale, "{name}");
    }
}

#[test]
fn the_two_inner_products_agree_on_closed_forms_and_differ_elsewhere() {
    // On each triangle a closed form is the differential of a linear function, on which both
    // products give L: d0ᵀ M1 η = d0ᵀ ⋆1 η for every closed η, on every mesh (obtuse ones
    // too). So the harmonic bases (η − d0 a, L a = d0ᵀ M η) and the exact part of a closed
    // form are the same for both products.
    let mut cases = vec![
        surface(jitter(staggered_torus(24, 12), 0.01, 7)),
        surface(jitter(genus3(), 0.2, 4)),
    ];
    if let Some(dir) =
        common::shared_meshes("the_two_inner_products_agree_on_closed_forms_and_differ_elsewhere")
    {
        cases.push(load(dir.join("fertility.off").to_str().unwrap()));
    }
    for s in &cases {
        let ne = s.topology().n_edges();
        let closed = random_closed(s, 3);
        let mw = s.one_form_metric(OneFormProduct::Whitney);
        let md = s.one_form_metric(OneFormProduct::Diagonal);
        let col = |m: &OneFormMetric, x: &[f64]| -> Vec<f64> {
            let y = m.apply(faer::MatRef::from_column_major_slice(x, ne, 1));
            mul_t(s.d0(), &(0..ne).map(|e| y[(e, 0)]).collect::<Vec<_>>())
        };
        let (a, b) = (col(&mw, &closed), col(&md, &closed));
        let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
        assert!(max_abs(&d) <= 1e-12 * max_abs(&a), "{:e}", max_abs(&d));
        let bw = s
            .harmonic_basis_with(OneFormProduct::Whitney, opts())
            .unwrap();
        let bd = s
            .harmonic_basis_with(OneFormProduct::Diagonal, opts())
            .unwrap();
        let diff = &bw.forms - &bd.forms;
        assert!(
            diff.norm_max() <= 1e-10 * bd.forms.norm_max(),
            "{:e}",
            diff.norm_max()
        );
        // A form that is not closed: d0ᵀ M differs, and so does the decomposition, even on
        // the Delaunay torus (every weight positive).
        let omega = random(ne, 5);
        let (a, b) = (col(&mw, &omega), col(&md, &omega));
        let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
        assert!(max_abs(&d) > 1e-3 * max_abs(&a));
    }
    let s = &cases[0];
    assert!(s.weight_signs().is_positive());
    let omega = random(s.topology().n_edges(), 5);
    let rw = check_decomposition(s, &omega, OneFormProduct::Whitney);
    let rd = check_decomposition(s, &omega, OneFormProduct::Diagonal);
    for (x, y) in [(&rw.exact, &rd.exact), (&rw.harmonic, &rd.harmonic)] {
        let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
        assert!(max_abs(&d) > 1e-3 * max_abs(x));
    }
    // A flat torus: both harmonic spaces are the constant forms.
    let (topo, measures, _) = flat_torus(12, 9, 1.0, 0.7);
    let w = operators::cotan_weights(&topo, &measures);
    let d0 = operators::d0(&topo);
    let m1 = forms::whitney_mass1(&topo, &measures);
    let bw = forms::harmonic_basis(&topo, &d0, &w, OneFormMetric::Whitney(m1), opts()).unwrap();
    let bd =
        forms::harmonic_basis(&topo, &d0, &w, OneFormMetric::Diagonal(w.clone()), opts()).unwrap();
    let diff = &bw.forms - &bd.forms;
    assert!(
        diff.norm_max() <= 1e-10 * bd.forms.norm_max(),
        "{:e}",
        diff.norm_max()
    );
}

/// The generalised eigenvalues of (a, b), b symmetric positive definite, ascending (dense).
fn generalised_eigenvalues(a: &SparseMatrix, b: &SparseMatrix) -> Vec<f64> {
    let l = b.to_dense().llt(Side::Lower).unwrap();
    let lm = l.L().to_owned();
    // L⁻¹ A L⁻ᵀ.
    let n = lm.nrows();
    let mut x = a.to_dense();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        lm.as_ref(),
        x.as_mut(),
        faer::Par::Seq,
    );
    let mut y = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        lm.as_ref(),
        y.as_mut(),
        faer::Par::Seq,
    );
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (y[(i, j)] + y[(j, i)]));
    c.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

#[test]
fn near_null_space_of_the_whitney_delta1_is_2g_on_obtuse_meshes() {
    // hodge's Lanczos (spectrum) takes the vertex Laplacian with a diagonal mass only, not an
    // E×E operator with the Whitney mass: dense generalised eigenvalues of (Δ1, M1) here, on
    // small meshes with negative cotan weights; fertility is checked by its harmonic basis.
    for (name, s, g) in [
        (
            "jittered icosphere:2",
            surface(jitter(load("icosphere:2").mesh().clone(), 0.15, 1)),
            0,
        ),
        ("torus:16x8", load("torus:16x8"), 1),
        (
            "jittered genus-3 slab",
            surface(jitter(genus3(), 0.2, 4)),
            3,
        ),
    ] {
        assert!(!s.weight_signs().is_positive(), "{name}");
        let d1w = s.hodge_laplacian1_whitney(MassKind::Mixed).unwrap();
        let eig = generalised_eigenvalues(&d1w, &s.whitney_mass1());
        let top = eig[eig.len() - 1];
        assert!(eig[0] >= -1e-10 * top, "{name}: semidefinite {:e}", eig[0]);
        let small = eig.iter().filter(|&&x| x < 1e-9 * top).count();
        assert_eq!(small, 2 * g, "{name}: {:?}", &eig[..2 * g + 2]);
        // The gap: the next eigenvalue is far from zero.
        assert!(eig[2 * g] > 1e-6 * top, "{name}");
    }
    if let Some(dir) =
        common::shared_meshes("near_null_space_of_the_whitney_delta1_is_2g_on_obtuse_meshes")
    {
        // Fertility: its 8 harmonic forms are in the null space of Δ1 (Δ1 h = 0).
        let s = load(dir.join("fertility.off").to_str().unwrap());
        let basis = s.harmonic_basis(opts()).unwrap();
        assert_eq!(basis.forms.ncols(), 8);
        let d1w = s.hodge_laplacian1_whitney(MassKind::Mixed).unwrap();
        let omega = random(s.topology().n_edges(), 4);
        let ref_scale = max_abs(&mul(&d1w, &omega)) / max_abs(&omega);
        for j in 0..8 {
            let h = column(&basis.forms, j);
            let r = max_abs(&mul(&d1w, &h));
            assert!(r <= 1e-9 * ref_scale * max_abs(&h), "column {j}: {r:e}");
        }
    }
}
