//! Property tests (proptest): the readers on mutated and random files, and the operators'
//! identities on randomly perturbed, relabelled built-in surfaces.
//!
//! Failing cases are saved by proptest under `tests/properties.proptest-regressions` and
//! replayed first on every later run: check that file in when it appears.

use faer::Par;
use faer::sparse::linalg::matmul::sparse_sparse_matmul;
use glam::DVec3;
use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, Measures, triangle};
use hodge::io::{obj, off, ply, stl};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use hodge::operators::{self, MassKind};
use hodge::topology::Topology;
use proptest::prelude::*;
use rand::rngs::ChaCha8Rng;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use std::path::Path;

/// Small valid files of every format the readers take (built once).
fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    static SEEDS: std::sync::OnceLock<Vec<(&'static str, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(make_seeds).clone()
}

fn make_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let obj = b"# a tetrahedron, with texture and normal indices and a quad\n\
        v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 0.5\n\
        vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n\
        f 1 3 2\nf 1/1 2/2 4/3\nf 1//1 4//1 3//1\nf -4 -3 -2\n\
        f 2 5 3 4\n"
        .to_vec();
    let off = b"OFF\n# comment\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n\
        3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
        .to_vec();
    let ply_ascii = b"ply\nformat ascii 1.0\ncomment made by hand\n\
        element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
        element face 4\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
        .to_vec();
    let stl_ascii = b"solid t\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n\
        \x20 vertex 0 1 0\n endloop\nendfacet\nfacet normal 0 0 1\n outer loop\n  vertex 1 0 0\n\
        \x20 vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\nendsolid t\n"
        .to_vec();
    let mut stl_binary = vec![0u8; 80];
    let tris: [[[f32; 3]; 3]; 2] = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];
    stl_binary.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        stl_binary.extend_from_slice(&[0u8; 12]);
        for p in t {
            for x in p {
                stl_binary.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl_binary.extend_from_slice(&[0u8; 2]);
    }
    // A binary little-endian PLY as hodge writes it.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ply");
    let mesh = Builtin::parse("icosphere:0").unwrap().unwrap().mesh();
    hodge::io::write_mesh(&path, &mesh).unwrap();
    let ply_binary = std::fs::read(&path).unwrap();
    vec![
        ("fuzz.obj", obj),
        ("fuzz.off", off),
        ("fuzz.ply", ply_ascii),
        ("fuzz.ply", ply_binary),
        ("fuzz.stl", stl_ascii),
        ("fuzz.stl", stl_binary),
    ]
}

/// The seeds themselves are read, with faces: the edited files start from valid input.
#[test]
fn seeds_are_valid_files() {
    for (name, data) in seeds() {
        let m = parse(name, data).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(m.mesh.n_faces() >= 2, "{name}");
    }
}

/// Parse `data` as the format of `name`'s extension.
fn parse(name: &str, data: Vec<u8>) -> hodge::Result<hodge::io::LoadedMesh> {
    let path = Path::new(name);
    match name.rsplit('.').next() {
        Some("obj") => obj::parse_obj(path, &data),
        Some("off") => off::parse_off(path, &data),
        Some("ply") => ply::parse_ply(path, &data),
        Some("stl") => stl::parse_stl(path, data),
        _ => unreachable!("{name}"),
    }
}

/// What every reader promises on any input: no panic; an error names the file; a mesh has
/// faces, indices in range and finite positions.
fn check_read(name: &str, data: Vec<u8>) -> Result<(), TestCaseError> {
    match parse(name, data) {
        Err(e) => {
            let text = e.to_string();
            prop_assert!(text.contains(name), "error without the file name: {text}");
        }
        Ok(m) => {
            let mesh = &m.mesh;
            prop_assert!(mesh.n_faces() > 0);
            prop_assert!(mesh.positions.iter().all(|p| p.is_finite()));
            let nv = mesh.n_vertices() as u32;
            prop_assert!(mesh.triangles.iter().flatten().all(|&v| v < nv));
        }
    }
    Ok(())
}

/// `$PROPTEST_CASES` when set (for a longer search), else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(default)
}

/// One edit of a file: where (a fraction of its length), what, and the byte used.
#[derive(Debug, Clone)]
enum Edit {
    Replace(f64, u8),
    Insert(f64, u8),
    Delete(f64),
    Truncate(f64),
}

/// Bytes that matter to the parsers (digits, signs, separators, keywords' letters, NUL, high
/// bytes), and any byte.
fn byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        3 => prop::sample::select(b"0123456789-+.eE /\n\r\t#vfnaiINFlpxyz\x00\xff".to_vec()),
        1 => any::<u8>(),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0.0..1.0f64;
    prop_oneof![
        4 => (at.clone(), byte()).prop_map(|(a, b)| Edit::Replace(a, b)),
        2 => (at.clone(), byte()).prop_map(|(a, b)| Edit::Insert(a, b)),
        2 => at.clone().prop_map(Edit::Delete),
        1 => at.prop_map(Edit::Truncate),
    ]
}

fn apply(mut data: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |f: f64, n: usize| ((f * n as f64) as usize).min(n);
        match *e {
            Edit::Replace(f, b) if !data.is_empty() => {
                let i = at(f, data.len() - 1);
                data[i] = b;
            }
            Edit::Insert(f, b) => {
                let i = at(f, data.len());
                data.insert(i, b);
            }
            Edit::Delete(f) if !data.is_empty() => {
                let i = at(f, data.len() - 1);
                data.remove(i);
            }
            Edit::Truncate(f) => {
                let i = at(f, data.len());
                data.truncate(i);
            }
            _ => {}
        }
    }
    data
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(512)))]

    /// Valid files with a few edits: every reader keeps its promises.
    #[test]
    fn readers_keep_their_promises_on_edited_files(
        seed in 0..6usize,
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let (name, data) = seeds().swap_remove(seed);
        check_read(name, apply(data, &edits))?;
    }

    /// Arbitrary bytes, with each format's opening word in front half of the time.
    #[test]
    fn readers_keep_their_promises_on_random_bytes(
        format in 0..4usize,
        header in any::<bool>(),
        body in prop::collection::vec(byte(), 0..300),
    ) {
        let formats: [(&str, &[u8]); 4] =
            [("r.obj", b"v "), ("r.off", b"OFF\n"), ("r.ply", b"ply\n"), ("r.stl", b"solid ")];
        let (name, magic) = formats[format];
        let mut data = if header { magic.to_vec() } else { Vec::new() };
        data.extend(body);
        check_read(name, data)?;
    }
}

/// A built-in surface with every vertex moved by up to `jitter` times the shortest edge in a
/// random direction (small enough that the triangles of these well-shaped surfaces stay far from
/// degenerate), and, with `relabel`, its vertices renumbered at random. The same `seed` moves
/// the vertices the same way with or without the renumbering.
fn perturbed(spec: &str, jitter: f64, seed: u64, relabel: bool) -> TriMesh {
    let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
    let shortest = (0..mesh.n_faces())
        .flat_map(|f| triangle::edge_lengths_squared(&mesh.corners(f)))
        .fold(f64::INFINITY, f64::min)
        .sqrt();
    // The crate's own seeded generator (as the solver and Steiner tests use).
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let moved = TriMesh::new(
        mesh.positions
            .iter()
            .map(|&p| {
                let d: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                p + jitter * shortest * DVec3::from(d) / 3f64.sqrt()
            })
            .collect(),
        mesh.triangles.clone(),
    )
    .unwrap();
    if !relabel {
        return moved;
    }
    // A random permutation: new vertex perm[i] is old vertex i.
    let mut perm: Vec<u32> = (0..moved.n_vertices() as u32).collect();
    perm.shuffle(&mut rng);
    moved.relabel_vertices(&perm)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(48)))]

    /// The identities of DEC on perturbed, relabelled surfaces, closed and open, of several
    /// genera: d1 d0 = 0 exactly, L symmetric, L 1 = 0 to rounding, Σ M_ii = area (barycentric
    /// and mixed), Gauss–Bonnet to rounding, and H, K unchanged by the relabelling alone.
    #[test]
    fn identities_hold_on_perturbed_surfaces(
        surface in 0..5usize,
        jitter in 0.0..0.2f64,
        seed in any::<u64>(),
    ) {
        let spec = ["icosphere:2", "torus:24x12", "cylinder:16x8", "grid:8", "tetrahedron"][surface];
        let mesh = perturbed(spec, jitter, seed, true);
        let topo = Topology::new(&mesh);
        let measures = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
        let nv = mesh.n_vertices();

        // d1 d0 = 0 exactly (each face's three ±1 cancel).
        let d0 = operators::d0(&topo);
        let d1 = operators::d1(&topo);
        let p = sparse_sparse_matmul(d1.as_ref(), d0.as_ref(), 1.0, Par::Seq).unwrap();
        prop_assert!(p.val().iter().all(|&x| x == 0.0), "d1 d0 has a non-zero entry");

        // L symmetric, L 1 = 0.
        let l = operators::laplacian(&topo, &measures);
        let (sym, val) = l.parts();
        let mut scale = 0.0f64;
        for j in 0..nv {
            for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
                let i = sym.row_idx()[p];
                let back = (sym.col_ptr()[i]..sym.col_ptr()[i + 1])
                    .find(|&q| sym.row_idx()[q] == j)
                    .map(|q| val[q]);
                prop_assert_eq!(back, Some(val[p]), "L({},{}) against L({},{})", i, j, j, i);
                scale = scale.max(val[p].abs());
            }
        }
        let l1 = operators::symmetric_mul_points(&l, &vec![DVec3::ONE; nv]);
        prop_assert!(l1.iter().all(|r| r.abs().max_element() <= 1e-13 * scale), "L 1 is not 0");

        // Σ M_ii = area.
        let area = measures.total_area();
        for kind in [MassKind::Barycentric, MassKind::Mixed] {
            let m: f64 = operators::mass_diagonal(&mesh, &measures, kind).iter().sum();
            prop_assert!((m - area).abs() <= 1e-12 * area, "{kind:?}: {m} against {area}");
        }

        // Gauss–Bonnet, closed or not.
        let c = Curvature::compute(&mesh, &topo, &measures, MassKind::Mixed).unwrap();
        prop_assert!(
            c.gauss_bonnet.residual.abs() <= 1e-9 * nv as f64,
            "Gauss–Bonnet residual {}", c.gauss_bonnet.residual
        );

        // The same surface, same positions, not relabelled: H and K per vertex agree.
        let plain = perturbed(spec, jitter, seed, false);
        let pt = Topology::new(&plain);
        let pm = Measures::new(&plain, DegeneratePolicy::Error).unwrap();
        let pc = Curvature::compute(&plain, &pt, &pm, MassKind::Mixed).unwrap();
        let hs = pc.mean_curvature.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let ks = pc.gaussian_curvature.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for v in 0..nv {
            let w = mesh
                .positions
                .iter()
                .position(|&p| p == plain.positions[v])
                .unwrap();
            prop_assert!((c.mean_curvature[w] - pc.mean_curvature[v]).abs() <= 1e-9 * hs);
            prop_assert!((c.gaussian_curvature[w] - pc.gaussian_curvature[v]).abs() <= 1e-9 * ks);
        }
    }
}
