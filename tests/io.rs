//! Mesh input and output: the bad-input corpus (every case of issue 2, each checked for its
//! error type and for a message naming the file and the line, byte, face or vertex), round
//! trips, and the format variants (PLY encodings and index types, tristrips, STL welding, OBJ
//! groups and relative indices, polygons).
mod common;

use glam::DVec3;
use hodge::Error;
use hodge::error::Location;
use hodge::io::{self, LoadedMesh, read_mesh};
use hodge::mesh::TriMesh;
use hodge::mesh::builtin::Builtin;
use std::path::{Path, PathBuf};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn read_err(path: &Path) -> Error {
    match read_mesh(path) {
        Ok(m) => panic!(
            "{}: expected an error, read {} vertices and {} faces",
            path.display(),
            m.mesh.n_vertices(),
            m.mesh.n_faces()
        ),
        Err(e) => e,
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Io,
    UnknownFormat,
    Parse,
    Invalid,
}

/// Read `name` (holding `bytes`) and check the error's kind, its location and that its message
/// names the file, the location and every one of `needles`.
fn expect(name: &str, bytes: &[u8], kind: Kind, loc: Location, needles: &[&str]) -> Error {
    let dir = tmp();
    let p = put(dir.path(), name, bytes);
    let e = read_err(&p);
    check(&p, &e, kind, loc, needles);
    e
}

fn check(p: &Path, e: &Error, kind: Kind, loc: Location, needles: &[&str]) {
    let msg = e.to_string();
    let got_loc = match (kind, e) {
        (Kind::Io, Error::Io { path, .. }) => {
            assert_eq!(path, p);
            Location::None
        }
        (Kind::UnknownFormat, Error::UnknownFormat { path, .. }) => {
            assert_eq!(path, p);
            Location::None
        }
        (Kind::Parse, Error::Parse { path, location, .. }) => {
            assert_eq!(path, p);
            *location
        }
        (
            Kind::Invalid,
            Error::InvalidMesh {
                source_name,
                location,
                ..
            },
        ) => {
            assert_eq!(source_name.as_deref(), Some(p.to_str().unwrap()), "{msg}");
            *location
        }
        _ => panic!("{}: expected {kind:?}, got {e:?} ({msg})", p.display()),
    };
    assert_eq!(got_loc, loc, "{msg}");
    assert!(
        msg.contains(&p.display().to_string()),
        "no file name in {msg:?}"
    );
    if loc != Location::None {
        assert!(msg.contains(&loc.to_string()), "no {loc} in {msg:?}");
    }
    for n in needles {
        assert!(msg.contains(n), "{n:?} not in {msg:?}");
    }
    assert!(!msg.contains('\n'), "multi-line message {msg:?}");
}

// ---------------------------------------------------------------------------------------------
// Files that cannot be read at all.

#[test]
fn missing_file_is_an_io_error() {
    let dir = tmp();
    let p = dir.path().join("nothing-here.obj");
    let e = read_err(&p);
    check(&p, &e, Kind::Io, Location::None, &["No such file"]);
    // Through `load`, as the CLI does.
    let e = io::load(p.to_str().unwrap()).unwrap_err();
    check(&p, &e, Kind::Io, Location::None, &[]);
}

#[test]
fn directory_is_an_io_error() {
    for ext in ["obj", "off", "ply", "stl"] {
        let dir = tmp();
        let p = dir.path().join(format!("folder.{ext}"));
        std::fs::create_dir(&p).unwrap();
        let e = read_err(&p);
        check(&p, &e, Kind::Io, Location::None, &["directory"]);
    }
}

#[test]
fn unreadable_file_is_an_io_error() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tmp();
    let p = put(
        dir.path(),
        "secret.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).unwrap();
    if std::fs::read(&p).is_ok() {
        eprintln!(
            "SKIPPED unreadable_file_is_an_io_error: running with permission to read anything (root)"
        );
        return;
    }
    let e = read_err(&p);
    check(&p, &e, Kind::Io, Location::None, &["ermission"]);
}

#[test]
fn unknown_extension() {
    for name in ["mesh.xyz", "mesh", "mesh.obj.bak"] {
        let e = expect(
            name,
            b"v 0 0 0\n",
            Kind::UnknownFormat,
            Location::None,
            &[".obj"],
        );
        assert!(matches!(e, Error::UnknownFormat { .. }));
    }
}

#[test]
fn empty_files_have_no_faces() {
    for name in ["e.obj", "e.off", "e.ply", "e.stl"] {
        expect(name, b"", Kind::Invalid, Location::None, &["empty"]);
        expect(name, b"  \n\n", Kind::Invalid, Location::None, &["empty"]);
    }
}

// ---------------------------------------------------------------------------------------------
// OBJ.

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn obj_non_utf8() {
    let mut b = b"# a comment\nv 0 0 0\nv 1 0 0 # caf".to_vec();
    b.push(0xe9); // Latin-1 é
    b.extend_from_slice(b"\nv 0 1 0\nf 1 2 3\n");
    expect("latin1.obj", &b, Kind::Parse, Location::Line(3), &["UTF-8"]);
    // In an ignored statement, and inside a number.
    expect(
        "g.obj",
        b"v 0 0 0\ng gr\xfcn\n",
        Kind::Parse,
        Location::Line(2),
        &["UTF-8", "0xfc"],
    );
    expect(
        "num.obj",
        b"v 0 0 0\nv 1 2\xb2 0\n",
        Kind::Parse,
        Location::Line(2),
        &["UTF-8", "0xb2"],
    );
}

#[test]
fn obj_unparsable_numbers() {
    expect(
        "num.obj",
        b"v 0 0 0\nv 1.0 abc 0\nv 0 1 0\nf 1 2 3\n",
        Kind::Parse,
        Location::Line(2),
        &["abc"],
    );
    expect(
        "num2.obj",
        b"v 0 0 0\nv 1.0e 0 0\nv 0 1 0\nf 1 2 3\n",
        Kind::Parse,
        Location::Line(2),
        &["1.0e"],
    );
    expect(
        "short.obj",
        b"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
        Kind::Parse,
        Location::Line(2),
        &["2 coordinates"],
    );
    expect(
        "idx.obj",
        format!("{TRI}\nf 1 two 3\n").as_bytes(),
        Kind::Parse,
        Location::Line(5),
        &["two"],
    );
    expect(
        "idx2.obj",
        format!("{TRI}f 1 2.5 3\n").as_bytes(),
        Kind::Parse,
        Location::Line(4),
        &["2.5"],
    );
}

#[test]
fn obj_non_finite_coordinates() {
    for (bad, txt) in [("nan", "NaN"), ("inf", "inf"), ("-infinity", "inf")] {
        let s = format!("v 0 0 0\nv 1 0 0\nv 0 {bad} 0\nf 1 2 3\n");
        expect(
            "nan.obj",
            s.as_bytes(),
            Kind::Invalid,
            Location::Line(3),
            &["vertex 2", "non-finite", txt],
        );
    }
}

#[test]
fn obj_indices_out_of_range() {
    expect(
        "big.obj",
        format!("{TRI}f 1 2 3\nf 1 2 4\n").as_bytes(),
        Kind::Invalid,
        Location::Line(5),
        &["face 1", "4", "out of range", "3 vertices"],
    );
    // 0 is not an OBJ index (they start at 1).
    expect(
        "zero.obj",
        format!("{TRI}f 0 1 2\n").as_bytes(),
        Kind::Invalid,
        Location::Line(4),
        &["face 0", "index 0"],
    );
    // −4 with three vertices defined so far points before the first.
    expect(
        "neg.obj",
        format!("{TRI}f -1 -2 -4\n").as_bytes(),
        Kind::Invalid,
        Location::Line(4),
        &["face 0", "-4", "3 vertices"],
    );
    // Relative indices count only the vertices defined *before* the face.
    expect(
        "neg2.obj",
        b"v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n",
        Kind::Invalid,
        Location::Line(3),
        &["face 0", "-3", "2 vertices"],
    );
}

#[test]
fn obj_faces_with_fewer_than_three_corners() {
    expect(
        "two.obj",
        format!("{TRI}f 1 2 3\nf 1 2\n").as_bytes(),
        Kind::Invalid,
        Location::Line(5),
        &["face 1", "2 vertex"],
    );
    expect(
        "none.obj",
        format!("{TRI}f\n").as_bytes(),
        Kind::Invalid,
        Location::Line(4),
        &["face 0", "0 vertex"],
    );
}

#[test]
fn obj_without_faces() {
    // Lines and points are not faces.
    expect(
        "lines.obj",
        format!("{TRI}l 1 2\np 3\n").as_bytes(),
        Kind::Invalid,
        Location::None,
        &["no faces"],
    );
}

#[test]
fn obj_errors_deep_in_a_large_file_name_the_right_line() {
    // Larger than the parallel reader's chunks, so the error is found by a later chunk.
    let (text, nlines) = big_grid_obj(300, false);
    assert!(text.len() > 4 << 20, "{} bytes", text.len());
    let bad = format!("{text}v 1 2 oops\nf 1 2 3\n");
    expect(
        "deep.obj",
        bad.as_bytes(),
        Kind::Parse,
        Location::Line(nlines + 1),
        &["oops"],
    );
    let bad = format!("{text}f 1 2 99999999\n");
    let e = expect(
        "deep2.obj",
        bad.as_bytes(),
        Kind::Invalid,
        Location::Line(nlines + 1),
        &["99999999", "out of range"],
    );
    // The face number is global, not per chunk.
    assert!(
        e.to_string().contains(&format!("face {}", 2 * 299 * 299)),
        "{e}"
    );
    let bad = format!("{text}v 0 0 nan\n");
    let e = expect(
        "deep3.obj",
        bad.as_bytes(),
        Kind::Invalid,
        Location::Line(nlines + 1),
        &["non-finite"],
    );
    assert!(
        e.to_string().contains(&format!("vertex {}", 300 * 300)),
        "{e}"
    );
}

/// An N×N-vertex grid as OBJ text (faces interleaved with the vertices they use when
/// `relative`, with negative indices), and its number of lines.
fn big_grid_obj(n: usize, relative: bool) -> (String, usize) {
    use std::fmt::Write;
    let mut s = String::new();
    let mut lines = 0;
    let idx = |i: usize, j: usize| i * n + j + 1;
    for i in 0..n {
        for j in 0..n {
            writeln!(
                s,
                "v {} {} {}",
                j as f64 / 7.0,
                i as f64 / 3.0,
                ((i * j) as f64).sin()
            )
            .unwrap();
            lines += 1;
        }
        if relative && i > 0 {
            // Faces between rows i-1 and i, written right after row i: vertex (r, c) is
            // `idx(r, c) - (defined + 1)` relative to the `defined` vertices so far.
            let defined = (i + 1) * n;
            let rel = |r: usize, c: usize| idx(r, c) as i64 - defined as i64 - 1;
            for j in 0..n - 1 {
                writeln!(
                    s,
                    "f {} {} {}",
                    rel(i - 1, j),
                    rel(i - 1, j + 1),
                    rel(i, j + 1)
                )
                .unwrap();
                writeln!(s, "f {} {} {}", rel(i - 1, j), rel(i, j + 1), rel(i, j)).unwrap();
                lines += 2;
            }
        }
    }
    if !relative {
        for i in 1..n {
            for j in 0..n - 1 {
                writeln!(
                    s,
                    "f {} {} {}",
                    idx(i - 1, j),
                    idx(i - 1, j + 1),
                    idx(i, j + 1)
                )
                .unwrap();
                writeln!(s, "f {} {} {}", idx(i - 1, j), idx(i, j + 1), idx(i, j)).unwrap();
                lines += 2;
            }
        }
    }
    (s, lines)
}

fn sorted_triangles(m: &TriMesh) -> Vec<[u32; 3]> {
    let mut t = m.triangles.clone();
    t.sort_unstable();
    t
}

#[test]
fn obj_relative_indices_across_chunks_match_absolute_ones() {
    let dir = tmp();
    let (abs, _) = big_grid_obj(300, false);
    let (rel, _) = big_grid_obj(300, true);
    assert!(rel.len() > 4 << 20);
    let a = read_mesh(&put(dir.path(), "abs.obj", abs.as_bytes())).unwrap();
    let r = read_mesh(&put(dir.path(), "rel.obj", rel.as_bytes())).unwrap();
    assert_eq!(a.mesh.positions, r.mesh.positions);
    assert_eq!(a.mesh.n_faces(), 2 * 299 * 299);
    assert_eq!(sorted_triangles(&a.mesh), sorted_triangles(&r.mesh));
    // And tobj agrees (it renumbers by first use, so compare corner positions).
    let t = io::obj::read_obj_tobj(&dir.path().join("rel.obj")).unwrap();
    let key = |m: &LoadedMesh| {
        let mut v: Vec<_> = (0..m.mesh.n_faces())
            .map(|f| m.mesh.corners(f).map(|p| p.to_array().map(f64::to_bits)))
            .collect();
        v.sort_unstable();
        v
    };
    assert_eq!(key(&r), key(&t));
}

/// One thread reads a file as one chunk (its vectors become the mesh's), several threads in
/// chunks of about a megabyte: the same mesh, and the same error (line, face, message) for an
/// index out of range or before the first vertex in a triangle or in a polygon, whichever
/// comes first in the file.
#[test]
fn obj_reader_is_the_same_on_one_thread_and_several() {
    let (text, nlines) = big_grid_obj(300, true);
    assert!(text.len() > 4 << 20);
    // A quad with relative indices and a triangle after the grid.
    let mixed = format!("{text}v 9 9 9\nv 9 8 9\nv 8 8 9\nv 8 9 7\nf -4 -3 -2 -1\nf 1 2 3\n");
    let first_bad = 2 * 299 * 299 + 2;
    let line = nlines + 7;
    // (file, what the error says, its face after the first that could be bad)
    let cases: [(String, &str, usize); 5] = [
        (
            format!("{mixed}f 1 2 3 99999999\nf 1 2 99999998\n"),
            "index 99999999 out",
            0,
        ),
        (
            format!("{mixed}f 1 2 99999998\nf 1 2 3 99999999\n"),
            "index 99999998 out",
            0,
        ),
        (
            format!("{mixed}f 1 2 -99999999\nf 1 2 3 -1\n"),
            "index -99999999 points before",
            0,
        ),
        (
            format!("{mixed}f 1 2 3 4 -99999999\nf -1 -2 -99999998\n"),
            "index -99999999 points",
            0,
        ),
        (
            format!("{mixed}f 1 2 3 4 5\nf 1 -2 99999998\n"),
            "index 99999998 out",
            1,
        ),
    ];
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let dir = tmp();
    let p = put(dir.path(), "mixed.obj", mixed.as_bytes());
    let one = pool(1).install(|| read_mesh(&p)).unwrap();
    let three = pool(3).install(|| read_mesh(&p)).unwrap();
    assert_eq!(one.mesh.positions, three.mesh.positions);
    assert_eq!(one.mesh.triangles, three.mesh.triangles);
    assert_eq!(one.polygons_split, 1);
    assert_eq!(one.mesh.n_faces(), first_bad + 1);
    let n = one.mesh.n_vertices() as u32;
    assert_eq!(
        one.mesh.triangles[first_bad - 2..],
        [[n - 4, n - 3, n - 2], [n - 4, n - 2, n - 1], [0, 1, 2]]
    );
    for (i, (text, needle, k)) in cases.iter().enumerate() {
        let face = format!("face {}:", first_bad + k);
        let [a, b] = [1, 3].map(|threads| {
            pool(threads).install(|| {
                expect(
                    &format!("bad{i}.obj"),
                    text.as_bytes(),
                    Kind::Invalid,
                    Location::Line(line + k),
                    &[&face, needle],
                )
            })
        });
        // The same message after the (temporary) path.
        let [a, b] = [a, b].map(|e| e.to_string().split_once(": line").unwrap().1.to_string());
        assert_eq!(a, b);
    }
}

#[test]
fn obj_negative_and_positive_indices_agree() {
    let dir = tmp();
    let pos = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    let neg = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf -4 -2 -1\n";
    let a = read_mesh(&put(dir.path(), "p.obj", pos.as_bytes())).unwrap();
    let b = read_mesh(&put(dir.path(), "n.obj", neg.as_bytes())).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn obj_corner_forms_comments_continuations_and_ignored_statements() {
    let dir = tmp();
    let text = "\
# header comment
mtllib nothing.mtl
o thing
v 0 0 0 # inline comment
v 2 0 0 2
v 0 1 0 0.5 0.5 0.5
vt 0 0
vt 1 0
vn 0 0 1
usemtl red
s off
f 1/1/1 2/2/1 \\
  3//1
g second
	f 1/1 3/2 -1
l 1 2
p 1
\r
v 1 1 0\r
f 2 4 3\r
";
    let m = read_mesh(&put(dir.path(), "forms.obj", text.as_bytes())).unwrap();
    assert_eq!(
        m.mesh.positions,
        vec![
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0), // v 2 0 0 2: divided by w
            DVec3::new(0.0, 1.0, 0.0), // colours ignored
            DVec3::new(1.0, 1.0, 0.0),
        ]
    );
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 2], [1, 3, 2]]);
    assert_eq!(m.polygons_split, 0);
}

#[test]
fn obj_groups_keep_their_shared_vertices() {
    // Two groups (and an object, and a material switch) sharing an edge: one component.
    let dir = tmp();
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n\
                g left\nf 1 2 3\no other\nusemtl x\nf 1 3 4\ng right\nf 2 5 3\n";
    let p = put(dir.path(), "groups.obj", text.as_bytes());
    let m = read_mesh(&p).unwrap();
    assert_eq!(m.mesh.n_vertices(), 5);
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
    let topo = hodge::topology::Topology::new(&m.mesh);
    assert_eq!(topo.n_components(), 1);
    assert_eq!(topo.boundary_loops().len(), 1);
    // The tobj reference reader splits into models and re-joins them to the same mesh.
    let t = io::obj::read_obj_tobj(&p).unwrap();
    assert_eq!(t.mesh, m.mesh);
}

#[test]
fn obj_polygons_are_split_and_counted() {
    let dir = tmp();
    // A convex quad (fanned from its first corner) and a non-convex pentagon (ear clipped).
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                v 3 0 0\nv 4 0 0\nv 4 1 0\nv 3.5 0.2 0\nv 3 1 0\n\
                f 1 2 3 4\nf 5 6 7 8 9\nf 1 2 4\n";
    let m = read_mesh(&put(dir.path(), "poly.obj", text.as_bytes())).unwrap();
    assert_eq!(m.polygons_split, 2);
    assert_eq!(m.mesh.n_faces(), 2 + 3 + 1);
    assert_eq!(&m.mesh.triangles[..2], &[[0, 1, 2], [0, 2, 3]]);
    // The pentagon: area 1 - 0.5*1*0.8 = 0.6, every triangle counter-clockwise (+z).
    let mut area = 0.0;
    for f in 2..5 {
        let [a, b, c] = m.mesh.corners(f);
        let z = (b - a).cross(c - a).z;
        assert!(z > 0.0, "triangle {f} {:?} is flipped", m.mesh.triangles[f]);
        area += z / 2.0;
    }
    assert!((area - 0.6).abs() < 1e-12, "{area}");
}

// ---------------------------------------------------------------------------------------------
// OFF.

const OFF_QUAD: &str = "OFF\n# comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

#[test]
fn off_variants_read() {
    let dir = tmp();
    let m = read_mesh(&put(dir.path(), "q.off", OFF_QUAD.as_bytes())).unwrap();
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.polygons_split, 1);
    // Counts on the header line, colours and normals after the coordinates, face colours.
    let coff =
        "COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2 9 9 9\n";
    let noff = "NOFF\n3 1 3\n\n0 0 0 0 0 1\n1 0 0 0 0 1  # n\n0 1 0 0 0 1\n3 0 1 2\n";
    for (name, t) in [("c.off", coff), ("n.off", noff)] {
        let m = read_mesh(&put(dir.path(), name, t.as_bytes())).unwrap();
        assert_eq!(m.mesh.triangles, vec![[0, 1, 2]], "{name}");
        assert_eq!(m.mesh.positions[1], DVec3::new(1.0, 0.0, 0.0), "{name}");
    }
}

#[test]
fn off_bad_input() {
    expect(
        "h.off",
        b"OFFX\n3 1 0\n",
        Kind::Parse,
        Location::Line(1),
        &["OFFX"],
    );
    expect(
        "b.off",
        b"OFF BINARY\n",
        Kind::Parse,
        Location::Line(1),
        &["binary"],
    );
    expect(
        "c.off",
        b"OFF\n3 one 0\n",
        Kind::Parse,
        Location::Line(2),
        &["one"],
    );
    expect(
        "n.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n",
        Kind::Parse,
        Location::Line(4),
        &["\"x\""],
    );
    expect(
        "nan.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n",
        Kind::Invalid,
        Location::Line(5),
        &["vertex 2", "non-finite"],
    );
    expect(
        "r.off",
        b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n",
        Kind::Invalid,
        Location::Line(7),
        &["face 1", "3 out of range"],
    );
    expect(
        "neg.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
        Kind::Invalid,
        Location::Line(6),
        &["face 0", "-1"],
    );
    expect(
        "two.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
        Kind::Invalid,
        Location::Line(6),
        &["face 0", "2 corners"],
    );
    expect(
        "lists.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
        Kind::Parse,
        Location::Line(6),
        &["face 0", "declares 4"],
    );
    // Truncated, and headers that lie about their counts, both ways.
    expect(
        "t.off",
        b"OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n",
        Kind::Parse,
        Location::Line(5),
        &["3 of the 4 vertices"],
    );
    expect(
        "t2.off",
        b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        Kind::Parse,
        Location::Line(6),
        &["1 of the 2 faces"],
    );
    expect(
        "more.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n",
        Kind::Parse,
        Location::Line(7),
        &["more data"],
    );
    expect(
        "nofaces.off",
        b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n",
        Kind::Invalid,
        Location::None,
        &["no faces"],
    );
    let mut b = b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0 # \xff\n3 0 1 2\n".to_vec();
    b.push(b'\n');
    expect("u.off", &b, Kind::Parse, Location::Line(5), &["UTF-8"]);
}

// ---------------------------------------------------------------------------------------------
// PLY.

/// A unit square (two triangles, as one quad or two faces) with extra properties, in the
/// requested encoding: `fmt` is "ascii", "binary_little_endian" or "binary_big_endian".
fn ply_square(fmt: &str, count_ty: &str, index_ty: &str, list_name: &str) -> Vec<u8> {
    let mut h = format!(
        "ply\nformat {fmt} 1.0\ncomment made by hodge tests\n\
         element vertex 4\nproperty float x\nproperty double y\nproperty float z\n\
         property uchar red\nproperty float nx\n\
         element face 1\nproperty {count_ty} intensity\nproperty list {count_ty} {index_ty} {list_name}\n\
         element camera 1\nproperty float fov\nproperty list uchar int ids\n\
         end_header\n"
    );
    let pos: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    if fmt == "ascii" {
        for (i, p) in pos.iter().enumerate() {
            h += &format!("{} {} {} {} 0.5\n", p[0], p[1], p[2], 10 * i);
        }
        h += "7 4 0 1 2 3\n";
        h += "1.5 2 7 8\n";
        return h.into_bytes();
    }
    let be = fmt == "binary_big_endian";
    let mut b = h.into_bytes();
    macro_rules! put {
        ($v:expr) => {
            if be {
                b.extend_from_slice(&$v.to_be_bytes())
            } else {
                b.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    for (i, p) in pos.iter().enumerate() {
        put!(p[0] as f32);
        put!(p[1]);
        put!(p[2] as f32);
        put!(10u8 * i as u8);
        put!(0.5f32);
    }
    let int = |b: &mut Vec<u8>, ty: &str, v: i64| {
        let bytes: Vec<u8> = match (ty, be) {
            ("uchar" | "uint8", _) => vec![v as u8],
            ("char" | "int8", _) => vec![v as i8 as u8],
            ("short" | "int16", false) => (v as i16).to_le_bytes().to_vec(),
            ("short" | "int16", true) => (v as i16).to_be_bytes().to_vec(),
            ("ushort" | "uint16", false) => (v as u16).to_le_bytes().to_vec(),
            ("ushort" | "uint16", true) => (v as u16).to_be_bytes().to_vec(),
            ("int" | "int32", false) => (v as i32).to_le_bytes().to_vec(),
            ("int" | "int32", true) => (v as i32).to_be_bytes().to_vec(),
            ("uint" | "uint32", false) => (v as u32).to_le_bytes().to_vec(),
            ("uint" | "uint32", true) => (v as u32).to_be_bytes().to_vec(),
            _ => panic!("{ty}"),
        };
        b.extend_from_slice(&bytes);
    };
    int(&mut b, count_ty, 7);
    int(&mut b, count_ty, 4);
    for i in 0..4 {
        int(&mut b, index_ty, i);
    }
    put!(1.5f32);
    b.push(2);
    put!(7i32);
    put!(8i32);
    b
}

#[test]
fn ply_encodings_and_index_types_read_the_same_mesh() {
    let dir = tmp();
    let want = vec![[0, 1, 2], [0, 2, 3]];
    let mut n = 0;
    for fmt in ["ascii", "binary_little_endian", "binary_big_endian"] {
        for (c, i) in [
            ("uchar", "int"),
            ("uchar", "uint"),
            ("int", "int"),
            ("ushort", "ushort"),
            ("char", "short"),
            ("uint8", "uint32"),
            ("uchar", "uchar"),
        ] {
            for list in ["vertex_indices", "vertex_index"] {
                let name = format!("{fmt}-{c}-{i}-{list}.ply");
                let p = put(dir.path(), &name, &ply_square(fmt, c, i, list));
                let m = read_mesh(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(m.mesh.triangles, want, "{name}");
                assert_eq!(m.mesh.positions[2], DVec3::new(1.0, 1.0, 0.0), "{name}");
                assert_eq!(m.polygons_split, 1, "{name}");
                n += 1;
            }
        }
    }
    assert_eq!(n, 42);
}

#[test]
fn ply_tristrips() {
    let dir = tmp();
    // Strip 0 1 2 3 (two triangles, the second reversed to keep the orientation), restart,
    // then 3 2 4 with a stitching repeat (degenerate triangles are not faces).
    let text = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
                property float z\nelement tristrips 1\nproperty list int int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n9 0 1 2 3 -1 3 3 2 4\n";
    let m = read_mesh(&put(dir.path(), "strip.ply", text.as_bytes())).unwrap();
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
    let topo = hodge::topology::Topology::new(&m.mesh);
    assert!(topo.is_oriented());
    assert_eq!(m.polygons_split, 0);
}

/// Cut a binary PLY square after `keep` bytes of payload.
fn ply_cut(fmt: &str, keep: usize) -> Vec<u8> {
    let b = ply_square(fmt, "uchar", "int", "vertex_indices");
    let start = b.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    b[..start + keep].to_vec()
}

#[test]
fn ply_truncated_binary() {
    // Each vertex is 4 + 8 + 4 + 1 + 4 = 21 bytes: cut inside vertex 2.
    for fmt in ["binary_little_endian", "binary_big_endian"] {
        let b = ply_cut(fmt, 2 * 21 + 5);
        let e = expect(
            "cut.ply",
            &b,
            Kind::Parse,
            Location::Byte(b.len() as u64),
            &["truncated", "`vertex`", "declares 4", "2 complete"],
        );
        assert!(matches!(e, Error::Parse { .. }));
        // Cut inside the face list.
        let b = ply_cut(fmt, 4 * 21 + 3);
        expect(
            "cut2.ply",
            &b,
            Kind::Parse,
            Location::Byte(b.len() as u64),
            &["truncated", "`face`"],
        );
    }
}

#[test]
fn ply_headers_that_lie_about_counts() {
    let good = ply_square("binary_little_endian", "uchar", "int", "vertex_indices");
    let text = String::from_utf8_lossy(&good).into_owned();
    let hdr_end = text.find("end_header\n").unwrap() + 11;
    // Fewer cameras declared than present: bytes left over.
    let mut b = good.clone();
    let h = text[..hdr_end].replace("element camera 1", "element camera 0");
    b.splice(..hdr_end, h.bytes());
    expect(
        "less.ply",
        &b,
        Kind::Parse,
        Location::Byte((b.len() - 13) as u64),
        &["13 bytes after"],
    );
    // More faces declared than present: the file ends early.
    let mut b = good.clone();
    let h = text[..hdr_end].replace("element face 1", "element face 3");
    b.splice(..hdr_end, h.bytes());
    let len = b.len() as u64;
    let e = read_err(&put(tmp().path(), "x.ply", &b));
    assert!(
        matches!(
            e,
            Error::Parse {
                location: Location::Byte(_),
                ..
            }
        ),
        "{e}"
    );
    // (The camera bytes are read as faces first; wherever it fails, it is a byte offset ≤ len.)
    if let Error::Parse {
        location: Location::Byte(at),
        ..
    } = e
    {
        assert!(at <= len);
    }
    // ASCII: one vertex too many declared.
    let a = String::from_utf8(ply_square("ascii", "uchar", "int", "vertex_indices")).unwrap();
    let a = a.replace("element vertex 4", "element vertex 5");
    let dir = tmp();
    let p = put(dir.path(), "lie.ply", a.as_bytes());
    let e = read_err(&p);
    match &e {
        Error::Parse {
            location: Location::Line(_),
            ..
        } => check(&p, &e, Kind::Parse, e_loc(&e), &[]),
        _ => panic!("{e:?}"),
    }
    // ASCII: one line too many.
    let a = String::from_utf8(ply_square("ascii", "uchar", "int", "vertex_indices")).unwrap()
        + "1 2 3\n";
    expect(
        "extra.ply",
        a.as_bytes(),
        Kind::Parse,
        Location::Line(23),
        &["more data"],
    );
}

fn e_loc(e: &Error) -> Location {
    match e {
        Error::Parse { location, .. } | Error::InvalidMesh { location, .. } => *location,
        _ => Location::None,
    }
}

#[test]
fn ply_bad_values() {
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    expect(
        "n.ply",
        format!("{head}0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n").as_bytes(),
        Kind::Parse,
        Location::Line(11),
        &["zero"],
    );
    // ply-rs-bw's ASCII grammar has no NaN: a parse error; in binary it is a value.
    expect(
        "nan.ply",
        format!("{head}0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n").as_bytes(),
        Kind::Parse,
        Location::Line(12),
        &["nan"],
    );
    let mut b = ply_square("binary_little_endian", "uchar", "int", "vertex_indices");
    let start = b.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let y2 = start + 2 * 21 + 4; // vertex 2's double y
    b[y2..y2 + 8].copy_from_slice(&f64::INFINITY.to_le_bytes());
    expect(
        "inf.ply",
        &b,
        Kind::Invalid,
        Location::Vertex(2),
        &["non-finite", "inf"],
    );
    expect(
        "r.ply",
        format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").as_bytes(),
        Kind::Invalid,
        Location::Face(0),
        &["3 out of range"],
    );
    expect(
        "neg.ply",
        format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").as_bytes(),
        Kind::Invalid,
        Location::Face(0),
        &["-1 out of range"],
    );
    expect(
        "two.ply",
        format!("{head}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").as_bytes(),
        Kind::Invalid,
        Location::Face(0),
        &["2 corners"],
    );
    expect(
        "nof.ply",
        format!(
            "{}0 0 0\n1 0 0\n0 1 0\n",
            head.replace("element face 1", "element face 0")
        )
        .as_bytes(),
        Kind::Invalid,
        Location::None,
        &["no faces"],
    );
    expect(
        "magic.ply",
        b"PLY?\nformat ascii 1.0\n",
        Kind::Parse,
        Location::Line(1),
        &["not a PLY"],
    );
    expect(
        "fmt.ply",
        b"ply\nformat nonsense 1.0\nend_header\n",
        Kind::Parse,
        Location::Line(2),
        &[],
    );
    expect(
        "noxyz.ply",
        head.replace("property float z\n", "").as_bytes(),
        Kind::Parse,
        Location::None,
        &["`z`"],
    );
    let mut b = head
        .replace("element face 1", "comment caf\u{0}")
        .into_bytes();
    let at = b.iter().position(|&c| c == 0).unwrap();
    b[at] = 0xe9;
    expect("latin.ply", &b, Kind::Parse, Location::Line(7), &["UTF-8"]);
}

// ---------------------------------------------------------------------------------------------
// STL.

/// The 12 triangles of the unit cube, outward.
fn cube_triangles() -> Vec<[DVec3; 3]> {
    let m = Builtin::Cube.mesh();
    (0..m.n_faces()).map(|f| m.corners(f)).collect()
}

fn stl_binary(header: &[u8; 80], tris: &[[DVec3; 3]]) -> Vec<u8> {
    let mut b = header.to_vec();
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for p in t {
            for x in p.to_array() {
                b.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn stl_ascii(first_line: &str, tris: &[[DVec3; 3]]) -> String {
    let mut s = format!("{first_line}\n");
    for t in tris {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for p in t {
            s += &format!("      vertex {} {} {}\n", p.x, p.y, p.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid cube\n"
}

#[test]
fn stl_ascii_and_binary_are_welded() {
    let dir = tmp();
    let tris = cube_triangles();
    let mut solid_header = [b' '; 80];
    solid_header[..11].copy_from_slice(b"solid cube ");
    let files = [
        ("a.stl", stl_ascii("solid cube", &tris).into_bytes()),
        ("bare.stl", stl_ascii("solid", &tris).into_bytes()),
        ("b.stl", stl_binary(&[0u8; 80], &tris)),
        // Binary files whose header starts with "solid" are common: the size decides.
        ("bs.stl", stl_binary(&solid_header, &tris)),
    ];
    for (name, bytes) in files {
        let m = read_mesh(&put(dir.path(), name, &bytes)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.mesh.n_vertices(), 8, "{name}: corners welded");
        assert_eq!(m.mesh.n_faces(), 12, "{name}");
        let topo = hodge::topology::Topology::new(&m.mesh);
        assert!(
            topo.is_closed() && topo.is_manifold() && topo.is_oriented(),
            "{name}"
        );
        assert_eq!(topo.euler_characteristic(), 2, "{name}");
        for (f, t) in tris.iter().enumerate() {
            assert_eq!(m.mesh.corners(f), *t, "{name}: face {f}");
        }
    }
}

#[test]
fn stl_welds_negative_zero_with_zero() {
    let dir = tmp();
    let a = [DVec3::new(0.0, 0.0, 0.0), DVec3::X, DVec3::Y];
    let b = [
        DVec3::new(-0.0, 0.0, -0.0),
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::X,
    ];
    let m = read_mesh(&put(dir.path(), "z.stl", &stl_binary(&[0; 80], &[a, b]))).unwrap();
    assert_eq!(m.mesh.n_vertices(), 4);
}

#[test]
fn stl_bad_input() {
    let tris = cube_triangles();
    let full = stl_binary(&[0u8; 80], &tris);
    let cut = &full[..84 + 50 * 5 + 17];
    expect(
        "cut.stl",
        cut,
        Kind::Parse,
        Location::Byte(cut.len() as u64),
        &["truncated", "12 triangles", "inside triangle 5"],
    );
    expect(
        "hdr.stl",
        &full[..40],
        Kind::Parse,
        Location::Byte(40),
        &["truncated", "84-byte header"],
    );
    let mut nan = full.clone();
    let at = 84 + 50 * 3 + 12 + 4; // triangle 3, corner 0, y
    nan[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    expect(
        "nan.stl",
        &nan,
        Kind::Invalid,
        Location::Face(3),
        &["non-finite"],
    );
    expect(
        "none.stl",
        &stl_binary(&[0u8; 80], &[]),
        Kind::Invalid,
        Location::None,
        &["no facets"],
    );
    // "vertex 1 ..." is the second corner of facet 0 (the cube's first vertex is 0 0 0).
    let bad = stl_ascii("solid cube", &tris[..2]).replacen("vertex 1 ", "vertex one ", 1);
    let line = 1 + bad[..bad.find("vertex one").unwrap()].matches('\n').count();
    expect(
        "t.stl",
        bad.as_bytes(),
        Kind::Parse,
        Location::Line(line),
        &["facet 0", "cannot parse", "\"one\""],
    );
    // ASCII cut inside facet 1.
    let a = stl_ascii("solid cube", &tris[..3]);
    let cut = &a[..a.find("endloop").unwrap()
        + a[a.find("endloop").unwrap()..].find("vertex").unwrap()
        + 9];
    expect(
        "acut.stl",
        cut.as_bytes(),
        Kind::Parse,
        Location::Line(1 + cut.matches('\n').count()),
        &["facet 1", "the file ends"],
    );
    let mut u = stl_ascii("solid cube", &tris[..1]).into_bytes();
    u[20] = 0xff;
    expect("u.stl", &u, Kind::Parse, Location::Line(2), &["UTF-8"]);
}

// ---------------------------------------------------------------------------------------------
// Round trips.

/// A mesh with an unreferenced vertex, awkward coordinates and both orientations.
fn awkward_mesh() -> TriMesh {
    let mut m = Builtin::Torus { n: 12, m: 8 }.mesh();
    m.positions
        .push(DVec3::new(1e-300, -0.1, 123_456_789.123_456_79)); // unreferenced
    m.positions[3] = DVec3::new(1.0 / 3.0, -2.0f64.sqrt(), 5e-324);
    m.triangles[0].swap(1, 2);
    m
}

#[test]
fn round_trips_are_exact() {
    let dir = tmp();
    for m in [
        awkward_mesh(),
        Builtin::Icosphere { level: 2 }.mesh(),
        Builtin::Grid { n: 5 }.mesh(),
    ] {
        for ext in ["obj", "off", "ply"] {
            let p = dir.path().join(format!("rt.{ext}"));
            io::write_mesh(&p, &m).unwrap();
            let back = read_mesh(&p).unwrap_or_else(|e| panic!("{ext}: {e}"));
            assert_eq!(back.mesh, m, "{ext}: written and read back");
            assert_eq!(back.polygons_split, 0);
            // No temporary file left behind by the atomic writer.
            let left = common::temporary_files(dir.path());
            assert!(left.is_empty(), "{left:?}");
        }
    }
    // OBJ written by hodge reads the same through tobj (which numbers vertices by first use:
    // compare the triangles' corner positions).
    let m = Builtin::Icosphere { level: 1 }.mesh();
    let p = dir.path().join("t.obj");
    io::write_mesh(&p, &m).unwrap();
    let t = io::obj::read_obj_tobj(&p).unwrap().mesh;
    assert_eq!(t.n_faces(), m.n_faces());
    for f in 0..m.n_faces() {
        assert_eq!(t.corners(f), m.corners(f), "face {f}");
    }
}

#[test]
fn ply_extra_vertex_properties_round_trip() {
    use ply_rs_bw::ply::{DefaultElement, Property};
    let dir = tmp();
    let m = Builtin::Icosphere { level: 1 }.mesh();
    let h: Vec<f64> = (0..m.n_vertices()).map(|v| v as f64 * 0.25 - 1.0).collect();
    let k: Vec<f64> = (0..m.n_vertices()).map(|v| (v as f64).sqrt()).collect();
    let p = dir.path().join("curv.ply");
    io::ply::write_ply(
        &p,
        &m,
        &[("mean_curvature", &h), ("gaussian_curvature", &k)],
    )
    .unwrap();
    // hodge reads the mesh back, ignoring the extra properties.
    assert_eq!(read_mesh(&p).unwrap().mesh, m);
    // An independent read of the file with ply-rs-bw's generic element.
    let mut f = std::fs::File::open(&p).unwrap();
    let ply = ply_rs_bw::parser::Parser::<DefaultElement>::new()
        .read_ply(&mut f)
        .unwrap();
    assert_eq!(
        ply.header.encoding,
        ply_rs_bw::ply::Encoding::BinaryLittleEndian
    );
    let vs = &ply.payload["vertex"];
    assert_eq!(vs.len(), m.n_vertices());
    for (v, e) in vs.iter().enumerate() {
        assert_eq!(e["mean_curvature"], Property::Double(h[v]));
        assert_eq!(e["gaussian_curvature"], Property::Double(k[v]));
        assert_eq!(e["x"], Property::Double(m.positions[v].x));
    }
    assert_eq!(ply.payload["face"].len(), m.n_faces());
    // Bad property lists are refused before anything is written.
    let q = dir.path().join("bad.ply");
    for props in [
        vec![("h", &h[..3])],
        vec![("two words", &h[..])],
        vec![("x", &h[..])],
        vec![("h", &h[..]), ("h", &k[..])],
    ] {
        let e = io::ply::write_ply(&q, &m, &props).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { .. }), "{e}");
        assert!(!q.exists());
    }
}

#[test]
fn write_mesh_refuses_unknown_extensions() {
    let dir = tmp();
    let m = Builtin::Tetrahedron.mesh();
    for name in ["m.stl", "m.xyz", "m"] {
        let p = dir.path().join(name);
        let e = io::write_mesh(&p, &m).unwrap_err();
        assert!(matches!(e, Error::UnknownFormat { .. }), "{name}: {e}");
        assert!(!p.exists());
    }
    // A folder that does not exist.
    let e = io::write_mesh(&dir.path().join("no/such/folder/m.obj"), &m).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
}

#[test]
fn builtins_load_by_name() {
    let l = io::load("icosphere:1").unwrap();
    assert!(l.builtin.is_some());
    assert_eq!(l.mesh.n_faces(), 80);
    // A path that looks like a file is read as one.
    let e = io::load("./torus").unwrap_err();
    assert!(matches!(e, Error::UnknownFormat { .. }), "{e}");
}
