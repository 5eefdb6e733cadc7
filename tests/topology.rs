//! Topology: closed-form counts on the built-in surfaces, hand-made soups for every problem
//! kind, and the conventions (edge orientation, face-edge signs, half-edge incidence).
mod common;

use glam::DVec3;
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::topology::Topology;
use std::collections::BTreeSet;

fn topo(b: Builtin) -> (TriMesh, Topology) {
    let m = b.mesh();
    let t = Topology::new(&m);
    (m, t)
}

/// Conventions that must hold on every mesh.
fn check_conventions(m: &TriMesh, t: &Topology) {
    // Edges: unique, lower -> higher, sorted.
    for w in t.edges.windows(2) {
        assert!(w[0] < w[1], "edges not sorted/unique: {w:?}");
    }
    for &[a, b] in &t.edges {
        assert!(a <= b, "edge [{a}, {b}] not lower -> higher");
    }
    // face_edges[f][k] joins corners k+1 and k+2; the sign says whether the face runs it
    // tail -> head.
    let mut seen = vec![0u32; 3 * m.n_faces()];
    for (f, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let e = t.face_edges()[f][k] as usize;
            assert_eq!(t.edges[e], [a.min(b), a.max(b)], "face {f} edge {k}");
            let s = t.face_edge_signs[f][k];
            // (A repeated index makes a degenerate edge [a, a], counted as traversed forwards.)
            assert_eq!(s, if a <= b { 1 } else { -1 }, "face {f} sign {k}");
            assert!(t.edge_half_edges(e).contains(&((3 * f + k) as u32)));
        }
        // d1 d0 = 0 on this face: the signed edges form a closed chain.
        if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
            let mut chain = std::collections::HashMap::new();
            for k in 0..3 {
                let [tail, head] = t.edges[t.face_edges()[f][k] as usize];
                let s = t.face_edge_signs[f][k] as i32;
                *chain.entry(head).or_insert(0) += s;
                *chain.entry(tail).or_insert(0) -= s;
            }
            assert!(chain.values().all(|&c| c == 0), "face {f}: {chain:?}");
        }
    }
    // Every half-edge belongs to exactly one edge.
    for e in 0..t.n_edges() {
        assert_eq!(t.edge_face_count(e), t.edge_half_edges(e).len());
        for &h in t.edge_half_edges(e) {
            seen[h as usize] += 1;
        }
    }
    assert!(seen.iter().all(|&c| c == 1));
    // A vertex is referenced exactly when some face uses it (and then has a component), and the
    // non-manifold edges without the duplicate search are those of the full problem list.
    let mut used = vec![false; m.n_vertices()];
    for tri in &m.triangles {
        for &v in tri {
            used[v as usize] = true;
        }
    }
    for (v, &u) in used.iter().enumerate() {
        assert_eq!(t.is_referenced(v), u, "vertex {v}");
        assert_eq!(t.vertex_component(v).is_some(), u, "vertex {v}");
    }
    assert_eq!(t.non_manifold_edges(), &t.problems().non_manifold_edges[..]);
    // Boundary loops walk boundary edges. On a manifold mesh each loop is a cycle using each
    // boundary edge once; where non-manifold edges make the boundary graph non-Eulerian, the
    // walk (one per component of that graph) may pass an edge twice, but still covers them all.
    let boundary: BTreeSet<[u32; 2]> = t
        .boundary_edges()
        .iter()
        .map(|&e| t.edges[e as usize])
        .collect();
    let strict = t.is_manifold();
    let mut walked = BTreeSet::new();
    for lp in t.boundary_loops() {
        for i in 0..lp.len() {
            let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
            let key = [a.min(b), a.max(b)];
            // (Where the boundary graph has odd-degree vertices no closed walk exists, and the
            // walk may close with a step that is not an edge: only coverage is checked then.)
            assert!(
                boundary.contains(&key) || !strict,
                "loop {lp:?} step {a}-{b} is not a boundary edge"
            );
            assert!(
                walked.insert(key) || !strict,
                "boundary edge {key:?} walked twice"
            );
            walked.retain(|k| boundary.contains(k));
        }
    }
    assert_eq!(walked, boundary);
}

#[test]
fn torus_counts() {
    for (n, m) in [(3, 3), (8, 5), (64, 32)] {
        let (mesh, t) = topo(Builtin::Torus { n, m });
        let (n, m) = (n as usize, m as usize);
        assert_eq!(mesh.n_vertices(), n * m);
        assert_eq!(t.n_edges(), 3 * n * m);
        assert_eq!(t.n_faces(), 2 * n * m);
        assert_eq!(t.euler_characteristic(), 0);
        assert_eq!(t.genus(), Some(1));
        assert!(t.is_closed() && t.is_manifold() && t.is_oriented());
        assert_eq!(t.n_components(), 1);
        check_conventions(&mesh, &t);
    }
}

#[test]
fn icosphere_counts() {
    for level in 0..=4u32 {
        let (mesh, t) = topo(Builtin::Icosphere { level });
        let p = 4usize.pow(level);
        assert_eq!(mesh.n_vertices(), 10 * p + 2, "level {level}");
        assert_eq!(t.n_edges(), 30 * p);
        assert_eq!(t.n_faces(), 20 * p);
        assert_eq!(t.euler_characteristic(), 2);
        assert_eq!(t.genus(), Some(0));
        assert!(t.is_closed() && t.is_manifold() && t.is_oriented());
        assert!(t.problems().unreferenced_vertices.is_empty());
        check_conventions(&mesh, &t);
    }
}

#[test]
fn grid_has_one_boundary_loop_of_4n_edges() {
    for n in [1u32, 2, 7, 16] {
        let (mesh, t) = topo(Builtin::Grid { n });
        let n = n as usize;
        assert_eq!(mesh.n_vertices(), (n + 1) * (n + 1));
        assert_eq!(t.n_faces(), 2 * n * n);
        assert_eq!(t.n_edges(), 3 * n * n + 2 * n);
        assert_eq!(t.boundary_edges().len(), 4 * n);
        assert_eq!(t.boundary_loops().len(), 1);
        assert_eq!(t.boundary_loops()[0].len(), 4 * n);
        assert_eq!(t.euler_characteristic(), 1);
        assert!(!t.is_closed() && t.is_manifold() && t.is_oriented());
        assert_eq!(t.genus(), None);
        let on_boundary = t.boundary_vertices().iter().filter(|&&b| b).count();
        assert_eq!(on_boundary, 4 * n);
        check_conventions(&mesh, &t);
    }
}

#[test]
fn cylinder_has_two_boundary_loops() {
    for (n, m) in [(3u32, 1u32), (16, 4), (64, 16)] {
        let (mesh, t) = topo(Builtin::Cylinder { n, m });
        let (n, m) = (n as usize, m as usize);
        assert_eq!(mesh.n_vertices(), n * (m + 1));
        assert_eq!(t.n_faces(), 2 * n * m);
        assert_eq!(t.euler_characteristic(), 0);
        assert_eq!(t.boundary_loops().len(), 2);
        for lp in t.boundary_loops() {
            assert_eq!(lp.len(), n);
        }
        assert_eq!(t.boundary_edges().len(), 2 * n);
        assert_eq!(t.genus(), None);
        check_conventions(&mesh, &t);
    }
}

#[test]
fn platonic_solids_are_spheres() {
    for (b, v, f) in [
        (Builtin::Tetrahedron, 4, 4),
        (Builtin::Cube, 8, 12),
        (Builtin::Octahedron, 6, 8),
        (Builtin::Icosahedron, 12, 20),
    ] {
        let (mesh, t) = topo(b);
        assert_eq!(mesh.n_vertices(), v, "{b:?}");
        assert_eq!(t.n_faces(), f);
        assert_eq!(t.n_edges(), 3 * f / 2);
        assert_eq!(t.euler_characteristic(), 2);
        assert_eq!(t.genus(), Some(0), "{b:?}");
        check_conventions(&mesh, &t);
    }
}

fn soup(n: usize, tris: Vec<[u32; 3]>) -> (TriMesh, Topology) {
    // Distinct generic positions so that no face is degenerate by accident.
    let p = (0..n)
        .map(|i| {
            let x = i as f64;
            DVec3::new(x.sin() + x, (1.3 * x).cos(), 0.1 * x * x)
        })
        .collect();
    let m = TriMesh::new(p, tris).unwrap();
    let t = Topology::new(&m);
    (m, t)
}

fn edge_index(t: &Topology, a: u32, b: u32) -> u32 {
    t.edges
        .iter()
        .position(|&e| e == [a.min(b), a.max(b)])
        .unwrap() as u32
}

#[test]
fn non_manifold_edge() {
    let (m, t) = soup(5, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let e = edge_index(&t, 0, 1);
    assert_eq!(t.problems().non_manifold_edges, vec![e]);
    assert_eq!(t.edge_face_count(e as usize), 3);
    assert!(!t.is_manifold());
    assert_eq!(t.genus(), None);
    // Vertices 0 and 1 have three boundary edges each (odd): the six boundary edges form one
    // component, walked once (check_conventions checks that the walk covers all six).
    assert_eq!(t.boundary_edges().len(), 6);
    assert_eq!(t.boundary_loops().len(), 1);
    check_conventions(&m, &t);
}

#[test]
fn pinched_vertex() {
    // Two triangles touching only at vertex 0: one vertex, two fans.
    let (m, t) = soup(5, vec![[0, 1, 2], [0, 3, 4]]);
    assert_eq!(t.problems().non_manifold_vertices, vec![0]);
    assert_eq!(t.vertex_fans()[0], 2);
    assert!(t.problems().non_manifold_edges.is_empty());
    assert!(!t.is_manifold());
    assert_eq!(t.n_components(), 1);
    // Two closed tetrahedra glued at one vertex (a closed pinched surface).
    let tet = |o: u32| {
        vec![
            [o, o + 2, o + 1],
            [o, o + 1, o + 3],
            [o + 1, o + 2, o + 3],
            [o, o + 3, o + 2],
        ]
    };
    let mut tris = tet(0);
    tris.extend(tet(3)); // shares vertex 3
    let (m2, t2) = soup(7, tris);
    assert_eq!(t2.problems().non_manifold_vertices, vec![3]);
    assert!(t2.is_closed());
    assert_eq!(t2.genus(), None);
    check_conventions(&m, &t);
    check_conventions(&m2, &t2);
}

#[test]
fn flipped_face() {
    let mut m = Builtin::Tetrahedron.mesh();
    assert!(Topology::new(&m).is_oriented());
    m.triangles[2].swap(0, 1);
    let t = Topology::new(&m);
    let tri = m.triangles[2];
    let mut want: Vec<u32> = (0..3)
        .map(|k| edge_index(&t, tri[k], tri[(k + 1) % 3]))
        .collect();
    want.sort_unstable();
    let mut got = t.problems().inconsistent_edges.clone();
    got.sort_unstable();
    assert_eq!(got, want);
    assert!(!t.is_oriented());
    assert!(t.is_manifold() && t.is_closed());
    assert_eq!(t.genus(), None);
    check_conventions(&m, &t);
}

#[test]
fn duplicate_face() {
    // The same face twice, once reversed: found, and reported once (the later copy).
    let (m, t) = soup(4, vec![[0, 1, 2], [1, 2, 3], [2, 1, 0]]);
    assert_eq!(t.problems().duplicate_faces, vec![2]);
    let (_, t2) = soup(4, vec![[0, 1, 2], [0, 1, 2], [1, 3, 2]]);
    assert_eq!(t2.problems().duplicate_faces, vec![1]);
    // Same direction twice: the shared edges are also inconsistently oriented.
    assert!(!t2.is_oriented());
    // Faces sharing two vertices only are not duplicates.
    let (_, t3) = soup(4, vec![[0, 1, 2], [0, 1, 3]]);
    assert!(t3.problems().duplicate_faces.is_empty());
    check_conventions(&m, &t);
}

#[test]
fn repeated_index() {
    let (m, t) = soup(4, vec![[0, 1, 2], [2, 1, 3], [3, 3, 1]]);
    assert_eq!(t.problems().repeated_index_faces, vec![2]);
    // Its edge [3, 3] is degenerate but stored like any other (tail == head).
    assert!(t.edges.contains(&[3, 3]));
    check_conventions(&m, &t);
    let report = hodge::report::MeshReport::new(
        &hodge::io::LoadedMesh {
            mesh: m.clone(),
            polygons_split: 0,
            source: "soup".into(),
            builtin: None,
        },
        &t,
    )
    .unwrap();
    assert_eq!(report.degenerate_faces, 1);
}

#[test]
fn unreferenced_vertices_do_not_count_in_chi() {
    let mut m = Builtin::Icosahedron.mesh();
    m.positions.push(DVec3::new(5.0, 5.0, 5.0));
    m.positions.insert(0, DVec3::new(-5.0, 0.0, 0.0));
    for t in &mut m.triangles {
        for v in t {
            *v += 1;
        }
    }
    let t = Topology::new(&m);
    assert_eq!(t.problems().unreferenced_vertices, vec![0, 13]);
    assert_eq!(t.n_referenced_vertices(), 12);
    assert_eq!(t.euler_characteristic(), 2);
    assert_eq!(t.genus(), Some(0));
    assert_eq!(t.vertex_component(0), None);
    assert_eq!(t.vertex_component(1), Some(0));
    assert!(!t.is_referenced(13));
    check_conventions(&m, &t);
}

#[test]
fn components_are_counted_and_genus_needs_one() {
    let a = Builtin::Tetrahedron.mesh();
    let b = Builtin::Torus { n: 6, m: 4 }.mesh();
    let mut p = a.positions.clone();
    p.extend(b.positions.iter().map(|&q| q + DVec3::splat(10.0)));
    let mut tris = a.triangles.clone();
    tris.extend(b.triangles.iter().map(|t| t.map(|v| v + 4)));
    let m = TriMesh::new(p, tris).unwrap();
    let t = Topology::new(&m);
    assert_eq!(t.n_components(), 2);
    assert_eq!(t.euler_characteristic(), 2);
    let comps = t.components();
    assert_eq!(comps[0].genus(), Some(0));
    assert_eq!(comps[1].genus(), Some(1));
    assert_eq!(comps[1].faces, 48);
    assert_eq!(t.genus(), None, "genus is per component when there are two");
    check_conventions(&m, &t);
}

#[test]
fn shared_meshes_obey_the_conventions() {
    let Some(dir) = common::shared_meshes("shared_meshes_obey_the_conventions") else {
        return;
    };
    for name in [
        "teapot.obj",
        "suzanne.obj",
        "stanford-bunny.obj",
        "beast.obj",
    ] {
        let m = hodge::io::read_mesh(&dir.join(name)).unwrap().mesh;
        let t = Topology::new(&m);
        check_conventions(&m, &t);
    }
}

/// Fans by brute force: faces around `v`, joined when they have a common edge through `v`.
fn brute_force_fans(m: &TriMesh, v: u32) -> u32 {
    let edges_at = |t: &[u32; 3]| -> Vec<[u32; 2]> {
        (0..3)
            .map(|k| {
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                [a.min(b), a.max(b)]
            })
            .filter(|e| e.contains(&v))
            .collect()
    };
    let faces: Vec<usize> = (0..m.n_faces())
        .filter(|&f| m.triangles[f].contains(&v))
        .collect();
    let mut group = vec![usize::MAX; faces.len()];
    let mut n = 0;
    for s in 0..faces.len() {
        if group[s] != usize::MAX {
            continue;
        }
        group[s] = n;
        let mut stack = vec![s];
        while let Some(i) = stack.pop() {
            let ei = edges_at(&m.triangles[faces[i]]);
            for j in 0..faces.len() {
                if group[j] == usize::MAX
                    && edges_at(&m.triangles[faces[j]])
                        .iter()
                        .any(|e| ei.contains(e))
                {
                    group[j] = n;
                    stack.push(j);
                }
            }
        }
        n += 1;
    }
    n as u32
}

/// A small linear congruential generator from `seed`: `next(n)` in `0..n`, deterministic, no
/// dependency.
fn lcg(seed: u64) -> impl FnMut(u32) -> u32 {
    let mut state = seed;
    move |n: u32| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) % n as u64) as u32
    }
}

#[test]
fn fans_match_brute_force_on_random_soups() {
    let mut next = lcg(0x2545_f491_4f6c_dd1d);
    let mut non_manifold_seen = 0;
    for _ in 0..300 {
        let nv = 4 + next(5);
        let nf = 1 + next(12);
        let tris: Vec<[u32; 3]> = (0..nf).map(|_| [next(nv), next(nv), next(nv)]).collect();
        let (m, t) = soup(nv as usize, tris);
        for v in 0..nv {
            assert_eq!(
                t.vertex_fans()[v as usize],
                brute_force_fans(&m, v),
                "vertex {v} of {:?}",
                m.triangles
            );
        }
        non_manifold_seen += t.problems().non_manifold_vertices.len();
        check_conventions(&m, &t);
        // The fast flat angle sums (all faces) are the general ones, bit for bit.
        let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
        assert_eq!(
            bits(t.flat_angle_sums()),
            bits(t.flat_angle_sums_of_faces(|_| true).0),
            "{:?}",
            m.triangles
        );
    }
    assert!(
        non_manifold_seen > 50,
        "the soups should exercise pinched vertices"
    );
}

/// Every field of `t` against a direct construction from the definitions (maps, searches and
/// flood fills, nothing shared with `Topology::new`): the edges and their order, each face's
/// edges and signs, each edge's half-edges in increasing order, the fans, the components
/// numbered by their smallest vertex, and every problem list. (The boundary loops:
/// `check_conventions`.)
fn check_against_definitions(m: &TriMesh, t: &Topology) {
    use std::collections::BTreeMap;
    let mut by_edge: BTreeMap<[u32; 2], Vec<u32>> = BTreeMap::new();
    for (f, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            by_edge
                .entry([a.min(b), a.max(b)])
                .or_default()
                .push((3 * f + k) as u32);
        }
    }
    let edges: Vec<[u32; 2]> = by_edge.keys().copied().collect();
    assert_eq!(t.edges, edges);
    let mut non_manifold_edges = Vec::new();
    let mut inconsistent_edges = Vec::new();
    for (e, hs) in by_edge.values().enumerate() {
        assert_eq!(t.edge_half_edges(e), &hs[..], "edge {e}");
        // Whether the face of half-edge h runs its edge from tail to head.
        let forward = |h: u32| {
            let tri = m.triangles[(h / 3) as usize];
            let k = (h % 3) as usize;
            tri[(k + 1) % 3] <= tri[(k + 2) % 3]
        };
        match hs.len() {
            1 => {}
            2 if forward(hs[0]) == forward(hs[1]) => inconsistent_edges.push(e as u32),
            2 => {}
            _ => non_manifold_edges.push(e as u32),
        }
    }
    for (f, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let e = edges.binary_search(&[a.min(b), a.max(b)]).unwrap();
            assert_eq!(t.face_edges()[f][k] as usize, e, "face {f} edge {k}");
            assert_eq!(t.face_edge_signs[f][k], if a <= b { 1 } else { -1 });
        }
    }
    let fans: Vec<u32> = (0..m.n_vertices() as u32)
        .map(|v| brute_force_fans(m, v))
        .collect();
    assert_eq!(t.vertex_fans(), &fans[..]);
    // Components: flood fills over the edges, started at each unlabelled used vertex in
    // increasing order.
    let mut nbrs = vec![Vec::new(); m.n_vertices()];
    for &[a, b] in &edges {
        nbrs[a as usize].push(b);
        nbrs[b as usize].push(a);
    }
    let used: Vec<bool> = (0..m.n_vertices() as u32)
        .map(|v| m.triangles.iter().any(|tri| tri.contains(&v)))
        .collect();
    let mut comp = vec![None; m.n_vertices()];
    let mut n_components = 0;
    for s in 0..m.n_vertices() {
        if !used[s] || comp[s].is_some() {
            continue;
        }
        comp[s] = Some(n_components);
        let mut stack = vec![s];
        while let Some(v) = stack.pop() {
            for &w in &nbrs[v] {
                if comp[w as usize].is_none() {
                    comp[w as usize] = Some(n_components);
                    stack.push(w as usize);
                }
            }
        }
        n_components += 1;
    }
    assert_eq!(t.n_components(), n_components);
    for (v, &c) in comp.iter().enumerate() {
        assert_eq!(t.vertex_component(v), c, "vertex {v}");
    }
    let sorted = |tri: &[u32; 3]| {
        let mut s = *tri;
        s.sort_unstable();
        s
    };
    let p = t.problems();
    assert_eq!(p.non_manifold_edges, non_manifold_edges);
    assert_eq!(p.inconsistent_edges, inconsistent_edges);
    let positions = |keep: &dyn Fn(usize) -> bool, n: usize| -> Vec<u32> {
        (0..n).filter(|&i| keep(i)).map(|i| i as u32).collect()
    };
    assert_eq!(
        p.non_manifold_vertices,
        positions(&|v| fans[v] > 1, m.n_vertices())
    );
    assert_eq!(
        p.unreferenced_vertices,
        positions(&|v| !used[v], m.n_vertices())
    );
    assert_eq!(
        p.repeated_index_faces,
        positions(
            &|f| {
                let s = sorted(&m.triangles[f]);
                s[0] == s[1] || s[1] == s[2]
            },
            m.n_faces()
        )
    );
    assert_eq!(
        p.duplicate_faces,
        positions(
            &|f| (0..f).any(|g| sorted(&m.triangles[g]) == sorted(&m.triangles[f])),
            m.n_faces()
        )
    );
}

/// Every field from its definition on random soups (pinched, non-manifold, repeated-index,
/// vertices with more corners than the bit-mask fan count takes) and on closed surfaces with
/// faces flipped, dropped and repeated, built on pools of one and three threads. (Closed
/// manifold surfaces store no edge offsets; the rest store them: both are checked.)
#[test]
fn every_field_matches_its_definition() {
    let mut next = lcg(0x9e37_79b9_7f4a_7c15);
    let mut meshes = Vec::new();
    for i in 0..240 {
        let (nv, nf) = match i % 3 {
            0 => (4 + next(6), 1 + next(14)),
            1 => (3 + next(5), 40 + next(120)),
            _ => (20 + next(200), 1 + next(400)),
        };
        let repeats = i % 2 == 0;
        let tris: Vec<[u32; 3]> = (0..nf)
            .map(|_| {
                loop {
                    let t = [next(nv), next(nv), next(nv)];
                    if repeats || (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) {
                        break t;
                    }
                }
            })
            .collect();
        meshes.push(soup(nv as usize, tris).0);
    }
    for (i, b) in ["icosphere:2", "torus:9x6", "cylinder:8x3"]
        .iter()
        .enumerate()
    {
        let m = Builtin::parse(b).unwrap().unwrap().mesh();
        for variant in 0..4 {
            let mut tris = Vec::new();
            for t in &m.triangles {
                match (variant, next(20)) {
                    (1, 0) => {}
                    (2, 0) => tris.push([t[0], t[2], t[1]]),
                    (3, 0) => tris.extend([*t, [t[1], t[2], t[0]]]),
                    _ => tris.push(*t),
                }
            }
            // Glue a cone of 40 faces onto vertex 0 (a second fan there, past 32 corners).
            let mut pos = m.positions.clone();
            if i == 0 && variant == 3 {
                let first = pos.len() as u32;
                pos.extend((0..40).map(|j| DVec3::new(3.0, j as f64, (j * j) as f64)));
                tris.extend((0..40).map(|j| [0, first + j, first + (j + 1) % 40]));
            }
            meshes.push(TriMesh::new(pos, tris).unwrap());
        }
    }
    // Closed but for one face among the last ones: on a pool of several threads, the blocks
    // of low vertices have two half-edges at every edge (their offsets are implied) and the
    // last blocks do not (theirs are stored).
    for b in ["icosphere:3", "torus:40x30"] {
        let mut m = Builtin::parse(b).unwrap().unwrap().mesh();
        m.triangles.pop();
        meshes.push(m);
    }
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for m in &meshes {
            let t = pool.install(|| Topology::new(m));
            check_against_definitions(m, &t);
            check_conventions(m, &t);
        }
    }
}
