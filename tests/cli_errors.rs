//! The `hodge` binary on bad input: exit status 2, one line on stderr naming the file (and the
//! line, byte, face or vertex where there is one), no panic, no backtrace, nothing on stdout.

use std::path::Path;
use std::process::Command;

fn hodge(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args(args)
        // A panic would print a backtrace with this set: make sure none happens.
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run hodge")
}

/// Run `hodge info path` (and `--json`) and check the failure is clean and names `needles`.
fn fails_cleanly(path: &Path, needles: &[&str]) {
    for json in [false, true] {
        let p = path.to_str().unwrap();
        let args: Vec<&str> = if json {
            vec!["info", p, "--json"]
        } else {
            vec!["info", p]
        };
        let out = hodge(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{p}: status {:?}, stderr {stderr}",
            out.status
        );
        assert!(
            out.stdout.is_empty(),
            "{p}: stdout {:?}",
            String::from_utf8_lossy(&out.stdout)
        );
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{p}: stderr is not one line: {stderr:?}");
        let line = lines[0];
        assert!(line.starts_with("hodge: error: "), "{line}");
        assert!(line.contains(p), "{line:?} does not name {p}");
        for n in needles {
            assert!(line.contains(n), "{n:?} not in {line:?}");
        }
        for bad in ["panicked", "backtrace", "RUST_BACKTRACE"] {
            assert!(!line.contains(bad), "{line}");
        }
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn bad_files_exit_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    fails_cleanly(&d.join("missing.obj"), &["No such file"]);
    let folder = d.join("folder.ply");
    std::fs::create_dir(&folder).unwrap();
    fails_cleanly(&folder, &["directory"]);
    fails_cleanly(&write(d, "empty.obj", b""), &["empty"]);
    fails_cleanly(
        &write(d, "mesh.xyz", b"v 0 0 0\n"),
        &["unknown mesh format"],
    );
    let mut latin = b"v 0 0 0 # \xe9\n".to_vec();
    latin.extend_from_slice(b"f 1 1 1\n");
    fails_cleanly(&write(d, "latin.obj", &latin), &["line 1", "UTF-8"]);
    fails_cleanly(
        &write(d, "num.obj", b"v 0 0 0\nv 1 x 0\n"),
        &["line 2", "\"x\""],
    );
    fails_cleanly(
        &write(
            d,
            "nan.obj",
            format!("{tri}v nan 0 0\nf 1 2 3\n").as_bytes(),
        ),
        &["line 4", "vertex 3", "non-finite"],
    );
    fails_cleanly(
        &write(d, "range.obj", format!("{tri}f 1 2 7\n").as_bytes()),
        &["line 4", "face 0", "out of range"],
    );
    fails_cleanly(
        &write(d, "zero.obj", format!("{tri}f 0 1 2\n").as_bytes()),
        &["line 4", "index 0"],
    );
    fails_cleanly(
        &write(d, "neg.obj", format!("{tri}f -1 -2 -9\n").as_bytes()),
        &["line 4", "-9"],
    );
    fails_cleanly(
        &write(d, "two.obj", format!("{tri}f 1 2\n").as_bytes()),
        &["line 4", "face 0"],
    );
    fails_cleanly(&write(d, "nofaces.obj", tri.as_bytes()), &["no faces"]);
    fails_cleanly(
        &write(d, "short.off", b"OFF\n4 1 0\n0 0 0\n"),
        &["line 3", "1 of the 4 vertices"],
    );
    // Binary PLY cut inside its vertices; a header that declares too few faces.
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                    property float y\nproperty float z\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n"
        .to_vec();
    let header_len = ply.len();
    for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
        for x in v {
            ply.extend_from_slice(&x.to_le_bytes());
        }
    }
    ply.push(3);
    for i in [0i32, 1, 2] {
        ply.extend_from_slice(&i.to_le_bytes());
    }
    let cut = &ply[..header_len + 20];
    fails_cleanly(
        &write(d, "cut.ply", cut),
        &[&format!("byte {}", cut.len()), "truncated", "vertex"],
    );
    let mut twice = ply.clone();
    twice.extend_from_slice(&ply[ply.len() - 13..]);
    fails_cleanly(&write(d, "lie.ply", &twice), &["13 bytes after"]);
    // Binary STL cut inside triangle 0.
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&2u32.to_le_bytes());
    stl.extend_from_slice(&[0u8; 70]);
    fails_cleanly(
        &write(d, "cut.stl", &stl),
        &["byte 154", "inside triangle 1"],
    );
}

#[test]
fn bad_builtin_and_good_file_for_contrast() {
    let out = hodge(&["info", "icosphere:abc"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("icosphere:abc"), "{stderr}");
    // A good file: status 0 and the JSON report on stdout.
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "ok.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n",
    );
    let out = hodge(&["info", p.to_str().unwrap(), "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["vertices"], 4);
    assert_eq!(v["faces"], 4);
    assert_eq!(v["euler_characteristic"], 2);
    assert_eq!(v["genus"], 0);
}
