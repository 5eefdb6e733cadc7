//! The hostile-input corpus of the mesh readers (issues 13 and 16): every file under
//! `tests/hostile/io/` is replayed and its outcome checked, either the right mesh (the same
//! vertices and triangles as a plain file of the same surface) or one clear line naming the
//! file and the element. Cases whose input would be large (sparse files of zeros, memory
//! limits) or is not a file (FIFOs, devices, built-in specifications) are made here.
//!
//! Every file in the folder must have an entry in [`expectations`] (a fuzz finding added to
//! the folder without one fails [`every_corpus_file_has_an_expectation`]).

use hodge::Error;
use hodge::error::Location;
use hodge::io::read_mesh;
use hodge::mesh::builtin::Builtin;
use std::path::{Path, PathBuf};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile/io")
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Io,
    Parse,
    Invalid,
}

/// What reading a corpus file must give.
enum Expect {
    /// The same mesh as the named plain file.
    Same(&'static str),
    /// An error of this kind at this location whose message holds every needle.
    Fails(Kind, Location, &'static [&'static str]),
}

use Expect::{Fails, Same};
use Kind::{Invalid, Parse};
use Location::{Byte, Line, None as Nowhere};

/// The corpus: file name, outcome. The reference files (`tet.*`) are the tetrahedron written
/// plainly; the hostile ones must either read as the same tetrahedron or fail as stated.
fn expectations() -> Vec<(&'static str, Expect)> {
    vec![
        ("tet.obj", Same("tet.obj")),
        ("tet.off", Same("tet.obj")),
        ("tet.ply", Same("tet.obj")),
        ("tet.stl", Same("tet.obj")),
        ("tet-binary.stl", Same("tet.obj")),
        // A UTF-8 byte-order mark is skipped (it used to drop the OBJ's first vertex, so every
        // index shifted by one; OFF and PLY refused the header; STL was read as binary).
        ("bom.obj", Same("tet.obj")),
        ("bom.off", Same("tet.obj")),
        ("bom.ply", Same("tet.obj")),
        ("bom.stl", Same("tet.obj")),
        // Classic Mac OS line ends (a bare CR) are line ends.
        ("cr-only.obj", Same("tet.obj")),
        ("cr-only.off", Same("tet.obj")),
        ("cr-only.ply", Same("tet.obj")),
        ("cr-only.stl", Same("tet.obj")),
        // ASCII STL in upper case, with or without a byte-order mark, is ASCII (it used to be
        // "truncated binary STL, 774905904 triangles").
        ("upper.stl", Same("tet.obj")),
        ("bom-upper.stl", Same("tet.obj")),
        // One solid per STL file; data after `endsolid` is refused (it used to be dropped).
        (
            "two-solids.stl",
            Fails(Parse, Line(31), &["second solid", "endsolid", "line 30"]),
        ),
        (
            "after-endsolid.stl",
            Fails(Parse, Line(31), &["after the `endsolid`", "facet"]),
        ),
        // A binary STL is exactly as long as its count says (the extra triangles used to be
        // dropped; a `solid` header with a wrong count was read as broken ASCII).
        (
            "count-smaller.stl",
            Fails(
                Parse,
                Byte(234),
                &["declares 3 triangles", "284 bytes", "room for 4 triangles"],
            ),
        ),
        (
            "count-smaller-solid-header.stl",
            Fails(
                Parse,
                Byte(234),
                &["declares 3 triangles", "284 bytes", "room for 4 triangles"],
            ),
        ),
        (
            "count-larger.stl",
            Fails(
                Parse,
                Byte(284),
                &["truncated", "declares 5 triangles", "room for 4 triangles"],
            ),
        ),
        // NUL bytes: binary data, not text.
        (
            "nul.obj",
            Fails(Parse, Line(3), &["NUL byte at offset 20", "not OBJ text"]),
        ),
        (
            "nul.off",
            Fails(Parse, Line(3), &["NUL byte at offset 14", "not OFF text"]),
        ),
        (
            "nul.ply",
            Fails(Parse, Line(18), &["NUL byte", "not ASCII PLY text"]),
        ),
        // Indices beyond 64 bits are quoted as written (not as 9223372036854775807).
        (
            "huge-index.obj",
            Fails(
                Invalid,
                Line(8),
                &["face 3", "vertex index 99999999999999999999 out of range"],
            ),
        ),
        (
            "huge-negative-index.obj",
            Fails(
                Invalid,
                Line(8),
                &["face 3", "vertex index -99999999999999999999 out of range"],
            ),
        ),
        (
            "huge-index.off",
            Fails(
                Invalid,
                Line(10),
                &["face 3", "vertex index 99999999999999999999 out of range"],
            ),
        ),
        (
            "huge-index.ply",
            Fails(
                Parse,
                Line(17),
                &[
                    "3 1 3 99999999999999999999",
                    "the number 99999999999999999999",
                ],
            ),
        ),
        (
            "huge-count.off",
            Fails(
                Parse,
                Line(2),
                &["vertex count \"99999999999999999999\"", "too large"],
            ),
        ),
        // Another format under the wrong extension says what it looks like (OFF text in a
        // `.obj` used to be "the file has no faces").
        (
            "off-text.obj",
            Fails(
                Invalid,
                Nowhere,
                &["no faces", "looks like OFF text, not OBJ"],
            ),
        ),
        (
            "ply-text.obj",
            Fails(Invalid, Nowhere, &["no faces", "looks like PLY, not OBJ"]),
        ),
        (
            "obj-text.off",
            Fails(
                Parse,
                Line(1),
                &["expected an OFF header", "looks like OBJ text"],
            ),
        ),
        (
            "obj-text.ply",
            Fails(Parse, Line(1), &["not a PLY file", "looks like OBJ text"]),
        ),
        (
            "obj-text.stl",
            Fails(
                Parse,
                Byte(70),
                &[
                    "shorter than the 84-byte header",
                    "looks like OBJ text, not STL",
                ],
            ),
        ),
        // OFF vertex lines run together: said so, at the crowded line (it used to be a message
        // about the faces).
        (
            "run-together.off",
            Fails(
                Parse,
                Line(3),
                &["vertex 0 has 6 values", "run together", "line 9"],
            ),
        ),
        // ply-rs-bw's errors were multi-line debug dumps (`ParseError { location: LineCol ..`).
        (
            "bad-header.ply",
            Fails(
                Parse,
                Line(7),
                &["'elemnt face 4'", "not a PLY header line", "column 1"],
            ),
        ),
        (
            "bad-property-type.ply",
            Fails(
                Parse,
                Line(5),
                &["'property flot y'", "not a PLY header line", "float"],
            ),
        ),
        (
            "bad-value.ply",
            Fails(Parse, Line(13), &["'-1 -1 x'", "not a number at column 7"]),
        ),
        (
            "short-line.ply",
            Fails(Parse, Line(13), &["'-1 -1'", "fewer values"]),
        ),
    ]
}

/// Check an error: its kind, location, that it is one line naming `path`, quoting no Rust
/// debug dump or saturated integer, and holding every needle.
fn check_error(path: &Path, e: &Error, kind: Kind, loc: Location, needles: &[&str]) {
    let msg = e.to_string();
    let name = path.display().to_string();
    let (got_kind, got_loc) = match e {
        Error::Io { path: p, .. } => {
            assert_eq!(p, path, "{msg}");
            (Kind::Io, Location::None)
        }
        Error::Parse {
            path: p, location, ..
        } => {
            assert_eq!(p, path, "{msg}");
            (Kind::Parse, *location)
        }
        Error::InvalidMesh {
            source_name,
            location,
            ..
        } => {
            assert_eq!(source_name.as_deref(), Some(name.as_str()), "{msg}");
            (Kind::Invalid, *location)
        }
        other => panic!("{name}: unexpected error kind: {other:?}"),
    };
    assert_eq!(got_kind, kind, "{msg}");
    assert_eq!(got_loc, loc, "{msg}");
    assert!(
        msg.starts_with(&name),
        "does not start with the file: {msg}"
    );
    assert!(!msg.contains('\n'), "not one line: {msg:?}");
    for bad in [
        "ParseError {",
        "LineCol",
        "ParseIntError",
        "kind:",
        "9223372036854775807",
        "18446744073709551615",
    ] {
        assert!(!msg.contains(bad), "raw text {bad:?} in: {msg}");
    }
    for n in needles {
        assert!(msg.contains(n), "{n:?} missing from: {msg}");
    }
}

#[test]
fn corpus_replays() {
    let dir = corpus();
    let mut failures = Vec::new();
    for (file, expect) in expectations() {
        let path = dir.join(file);
        let outcome = std::panic::catch_unwind(|| {
            let got = read_mesh(&path);
            match expect {
                Same(reference) => {
                    let want = read_mesh(&dir.join(reference))
                        .unwrap_or_else(|e| panic!("reference {reference}: {e}"));
                    let got = got.unwrap_or_else(|e| panic!("{file}: {e}"));
                    assert_eq!(got.mesh.positions, want.mesh.positions, "{file}");
                    assert_eq!(got.mesh.triangles, want.mesh.triangles, "{file}");
                    assert_eq!(got.source, path.display().to_string());
                }
                Fails(kind, loc, needles) => match got {
                    Ok(m) => panic!(
                        "{file}: read {} vertices and {} faces, expected an error",
                        m.mesh.n_vertices(),
                        m.mesh.n_faces()
                    ),
                    Err(e) => check_error(&path, &e, kind, loc, needles),
                },
            }
        });
        if let Err(p) = outcome {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!("{file}: {msg}"));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_corpus_file_has_an_expectation() {
    let named: Vec<&str> = expectations().iter().map(|e| e.0).collect();
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(corpus()).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if !named.contains(&name.as_str()) {
            missing.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "corpus files without an expectation: {missing:?}"
    );
    for n in &named {
        assert!(corpus().join(n).is_file(), "{n} is listed but missing");
    }
}

/// The corpus through the `parse_*` functions on bytes (what the fuzz targets call) gives
/// the same outcome as through the file.
#[test]
fn parse_functions_agree_with_read_mesh() {
    use hodge::io::{obj, off, ply, stl};
    for (file, _) in expectations() {
        let path = corpus().join(file);
        let data = std::fs::read(&path).unwrap();
        let parsed = match path.extension().and_then(|e| e.to_str()) {
            Some("obj") => obj::parse_obj(&path, &data),
            Some("off") => off::parse_off(&path, &data),
            Some("ply") => ply::parse_ply(&path, &data),
            Some("stl") => stl::parse_stl(&path, &data),
            _ => unreachable!(),
        };
        let read = read_mesh(&path);
        match (parsed, read) {
            (Ok(a), Ok(b)) => assert_eq!(a.mesh, b.mesh, "{file}"),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{file}"),
            (a, b) => panic!("{file}: parse {:?} but read {:?}", a.is_ok(), b.is_ok()),
        }
    }
}

/// A sparse file of zeros, a few GB long (no disk blocks): a NUL byte at line 1, found at
/// once, for every text reader; binary STL says its size disagrees with its count (zero).
/// It used to be read whole: 5 GB resident and 24 s before "the file has no faces", or an
/// abort allocating 3 GB under a memory limit.
#[test]
fn sparse_gigabytes_of_zeros_fail_at_the_first_byte() {
    let dir = tempfile::tempdir().unwrap();
    for (ext, loc, needle) in [
        (
            "obj",
            Line(1),
            "NUL byte at offset 0: binary data, not OBJ text",
        ),
        (
            "off",
            Line(1),
            "NUL byte at offset 0: binary data, not OFF text",
        ),
        ("ply", Line(1), "not a PLY file"),
        ("stl", Byte(84), "declares 0 triangles"),
    ] {
        let path = dir.path().join(format!("zeros.{ext}"));
        let f = std::fs::File::create(&path).unwrap();
        f.set_len(3 << 30).unwrap();
        drop(f);
        let e = read_mesh(&path).expect_err(ext);
        check_error(&path, &e, Parse, loc, &[needle]);
    }
}

/// FIFOs and devices are refused before they are opened: a FIFO without a writer does not
/// hang, `/dev/zero` is not read for ever (both used to be called "empty").
#[test]
fn fifos_and_devices_are_not_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.obj");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let zero = dir.path().join("zero.stl");
    let linked = std::os::unix::fs::symlink("/dev/zero", &zero).is_ok();
    let mut cases = Vec::new();
    if made {
        cases.push((fifo, "is a FIFO (named pipe), not a regular file"));
    } else {
        eprintln!("note: mkfifo failed: the FIFO case is SKIPPED");
    }
    if linked && Path::new("/dev/zero").exists() {
        cases.push((zero, "is a character device, not a regular file"));
    }
    assert!(
        !cases.is_empty(),
        "neither a FIFO nor /dev/zero could be made"
    );
    for (path, needle) in cases {
        // On a thread, so that a reader that blocks fails the test instead of hanging it.
        let (tx, rx) = std::sync::mpsc::channel();
        let p = path.clone();
        std::thread::spawn(move || tx.send(read_mesh(&p).map(|_| ())));
        let got = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("{}: reading blocked", path.display()));
        let e = got.expect_err("not a regular file");
        check_error(&path, &e, Kind::Io, Nowhere, &[needle]);
    }
}

/// Built-in specifications whose triangle count overflows or passes the limit are refused
/// with the count written out (`icosphere:100` used to report 18446744073709551615
/// triangles; `torus:4294967295x4294967295` wrapped around).
#[test]
fn huge_builtin_specifications_are_refused_with_their_count() {
    let limit = hodge::mesh::builtin::MAX_TRIANGLES.to_string();
    for (spec, needles) in [
        (
            "icosphere:100",
            &["20·4^100 triangles", "levels up to 10"][..],
        ),
        ("icosphere:11", &["83886080 triangles", "levels up to 10"]),
        (
            "torus:4294967295x4294967295",
            &["36893488130239234050 triangles"],
        ),
        ("grid:4294967295", &["36893488130239234050 triangles"]),
        ("cylinder:100000x100000", &["20000000000 triangles"]),
    ] {
        let e = Builtin::parse(spec).expect_err(spec);
        let msg = e.to_string();
        assert!(matches!(e, Error::BadBuiltin { .. }), "{msg}");
        assert!(msg.contains(spec) && msg.contains(&limit), "{msg}");
        assert!(!msg.contains("18446744073709551615"), "{msg}");
        for n in needles {
            assert!(msg.contains(n), "{n:?} missing from {msg}");
        }
    }
    // The largest accepted level is the one the message names.
    let b = Builtin::parse("icosphere:10").unwrap().unwrap();
    assert_eq!(b.n_triangles(), 20 * 4u64.pow(10));
}

/// The child of [`reading_under_a_memory_limit_never_aborts`]: read the file named by
/// `HOSTILE_IO_CHILD` and print the outcome on one line.
#[test]
#[ignore = "run as a child process by reading_under_a_memory_limit_never_aborts"]
fn memory_limit_child() {
    let Some(path) = std::env::var_os("HOSTILE_IO_CHILD") else {
        return;
    };
    println!("@@start");
    match read_mesh(Path::new(&path)) {
        Ok(m) => println!("@@ok {} {}", m.mesh.n_vertices(), m.mesh.n_faces()),
        Err(e) => println!("@@err {e}"),
    }
}

/// Under `ulimit -v`, reading a large valid file either succeeds or fails with a clear
/// out-of-memory error naming the file: never an abort ("memory allocation of N bytes
/// failed"). The limits are swept so that some fall inside the reader's allocations.
#[test]
fn reading_under_a_memory_limit_never_aborts() {
    if !Path::new("/bin/sh").exists() {
        eprintln!("note: no /bin/sh: SKIPPED");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // 4 M vertices (96 MB of positions, twice while chunks are joined) in a 32 MB file.
    let path = dir.path().join("many-vertices.obj");
    let mut text = "v 0 0 0\n".repeat(4 << 20);
    text.push_str("v 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
    std::fs::write(&path, text).unwrap();
    let exe = std::env::current_exe().unwrap();
    let mut outcomes = Vec::new();
    for mb in (100..=900).step_by(50) {
        let out = std::process::Command::new("/bin/sh")
            .arg("-c")
            .arg(format!("ulimit -v {} && exec \"$0\" \"$@\"", mb * 1024))
            .arg(&exe)
            .args([
                "--ignored",
                "--exact",
                "memory_limit_child",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("HOSTILE_IO_CHILD", &path)
            .env("RAYON_NUM_THREADS", "2")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let started = stdout.lines().any(|l| l == "@@start");
        let line = stdout
            .lines()
            .find(|l| l.starts_with("@@ok") || l.starts_with("@@err"))
            .map(str::to_string);
        match line {
            Some(l) => outcomes.push((mb, l)),
            None if started => panic!(
                "{mb} MB: the reader died ({:?}) instead of returning: {stderr}",
                out.status
            ),
            // Too little memory for the test harness itself to start: no reading was done.
            None => outcomes.push((mb, format!("@@none {:?}", out.status))),
        }
    }
    let name = path.display().to_string();
    eprintln!("outcomes by memory limit: {outcomes:#?}");
    for (mb, l) in &outcomes {
        assert!(
            l.starts_with("@@ok 4194306 1")
                || (l.starts_with(&format!("@@err {name}")) && l.contains("out of memory"))
                || l.starts_with("@@none"),
            "{mb} MB: {l}"
        );
    }
    assert!(
        outcomes.iter().any(|(_, l)| l.contains("out of memory")),
        "no limit made the reader run out of memory: {outcomes:?}"
    );
    assert!(
        outcomes.iter().any(|(_, l)| l.starts_with("@@ok")),
        "no limit let the reader finish: {outcomes:?}"
    );
}
