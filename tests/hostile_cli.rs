//! The `hodge` binary against a hostile user (issue 13, "Data loss" and "Hostile sizes"):
//! outputs that exist or are the input, output folders that are missing, `kill -9` in the
//! middle of an export or a flow, sizes that would panic or exhaust memory, and SIGINT/SIGTERM
//! to every long command.
//!
//! The timing tests print the measured times (run with `--nocapture` to see them); they assert
//! only generous bounds.
#![cfg(target_os = "linux")]

mod common;

use hodge::export::{Manifest, read_npy, read_npz};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const EXISTS: &str = "already exists; pass --force to replace";

fn hodge(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run hodge")
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn hodge")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2 with one line naming `path` and containing `needle`.
fn refused(o: &Output, path: &Path, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(s(path)) && err.contains(needle), "{err}");
}

/// Everything in `dir` whose name starts with a dot (temporary files and staging folders).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: sending a signal to our own child, which has not been waited for yet.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

#[test]
fn every_writing_command_refuses_an_existing_output_unless_force() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let cases: Vec<(PathBuf, Vec<String>)> = vec![
        (
            p("s.obj"),
            vec!["smooth", "icosphere:1", "--flow", "mcf", "--steps", "2"]
                .into_iter()
                .map(String::from)
                .chain(["-o".into(), s(&p("s.obj")).into()])
                .collect(),
        ),
        (
            p("log.csv"),
            [
                "smooth",
                "icosphere:1",
                "--flow",
                "mcf",
                "--steps",
                "2",
                "-o",
                s(&p("s2.obj")),
                "--log",
                s(&p("log.csv")),
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            p("f_00002.obj"),
            [
                "smooth",
                "icosphere:1",
                "--flow",
                "mcf",
                "--steps",
                "3",
                "--every",
                "2",
                "-o",
                s(&p("f.obj")),
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            p("u.npy"),
            [
                "solve",
                "icosphere:1",
                "--t",
                "0.1",
                "--rhs-fn",
                "x",
                "-o",
                s(&p("u.npy")),
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            p("eig.npz"),
            ["spectrum", "icosphere:1", "-k", "3", "-o", s(&p("eig.npz"))]
                .map(String::from)
                .to_vec(),
        ),
        (
            p("c.csv"),
            ["curvature", "icosphere:1", "-o", s(&p("c.csv"))]
                .map(String::from)
                .to_vec(),
        ),
        (
            p("st.csv"),
            [
                "steiner",
                "icosphere:1",
                "--eps",
                "0.1",
                "--samples",
                "2000",
                "-o",
                s(&p("st.csv")),
            ]
            .map(String::from)
            .to_vec(),
        ),
    ];
    for (out, args) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        std::fs::write(out, b"old").unwrap();
        let o = hodge(&args);
        refused(&o, out, EXISTS);
        assert_eq!(std::fs::read(out).unwrap(), b"old", "{args:?}");
        let mut forced = args.clone();
        forced.push("--force");
        let o = hodge(&forced);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert_ne!(std::fs::read(out).unwrap(), b"old", "{args:?}");
        // Run again with --force: the output is replaced, and no temporary file is left.
        assert!(hodge(&forced).status.success());
        assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
    }
}

#[test]
fn no_command_writes_over_its_input_mesh_even_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("mine.obj");
    assert!(
        hodge(&[
            "smooth",
            "icosphere:1",
            "--flow",
            "mcf",
            "--steps",
            "1",
            "-o",
            s(&mesh)
        ])
        .status
        .success()
    );
    let ply = dir.path().join("mesh.ply");
    assert!(
        hodge(&[
            "smooth",
            "icosphere:1",
            "--flow",
            "mcf",
            "--steps",
            "1",
            "-o",
            s(&ply)
        ])
        .status
        .success()
    );
    let before = std::fs::read(&mesh).unwrap();
    let ply_before = std::fs::read(&ply).unwrap();
    // The same file under another spelling and through a link counts too.
    let other = dir.path().join(".").join("mine.obj");
    let link = dir.path().join("link.obj");
    std::os::unix::fs::symlink(&mesh, &link).unwrap();
    for out in [&mesh, &other, &link] {
        for force in [false, true] {
            let mut a = vec![
                "smooth",
                s(&mesh),
                "--flow",
                "mcf",
                "--steps",
                "1",
                "-o",
                s(out),
            ];
            if force {
                a.push("--force");
            }
            refused(&hodge(&a), out, "is the input");
        }
    }
    let o = hodge(&["curvature", s(&ply), "-o", s(&ply), "--force"]);
    refused(&o, &ply, "is the input");
    let o = hodge(&[
        "solve",
        s(&mesh),
        "--t",
        "1",
        "--rhs-fn",
        "x",
        "-o",
        s(&mesh),
        "--force",
    ]);
    refused(&o, &mesh, "is the input");
    // A frame that would be the input.
    let frame_in = dir.path().join("fr_00001.obj");
    std::fs::copy(&mesh, &frame_in).unwrap();
    let o = hodge(&[
        "smooth",
        s(&frame_in),
        "--flow",
        "mcf",
        "--steps",
        "2",
        "--every",
        "1",
        "-o",
        s(&dir.path().join("fr.obj")),
        "--force",
    ]);
    refused(&o, &frame_in, "is the input");
    // The export folder cannot be the mesh file.
    let o = hodge(&["export", s(&mesh), "-o", s(&mesh), "--force"]);
    refused(&o, &mesh, "not a folder");
    assert_eq!(std::fs::read(&mesh).unwrap(), before);
    assert_eq!(std::fs::read(&ply).unwrap(), ply_before);
    assert_eq!(std::fs::read(&frame_in).unwrap(), before);
}

#[test]
fn every_output_path_is_checked_before_the_work_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.obj");
    let log = dir.path().join("missing").join("l.csv");
    let t = Instant::now();
    let o = hodge(&[
        "smooth",
        "icosphere:4",
        "--flow",
        "mcf",
        "--steps",
        "100000",
        "-o",
        s(&out),
        "--log",
        s(&log),
    ]);
    refused(&o, &log, "does not exist");
    assert!(!out.exists(), "-o was written although the log cannot be");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    // The same file given twice.
    let o = hodge(&[
        "smooth",
        "icosphere:1",
        "--flow",
        "mcf",
        "-o",
        s(&out),
        "--log",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    assert!(!out.exists());
    for (cmd, extra) in [
        ("curvature", vec![]),
        ("spectrum", vec!["-k", "2"]),
        ("solve", vec!["--t", "1", "--rhs-fn", "x"]),
        ("steiner", vec!["--samples", "1000"]),
    ] {
        let missing = dir.path().join("nowhere").join("x.csv");
        let missing = if cmd == "solve" {
            missing.with_extension("npy")
        } else if cmd == "spectrum" {
            missing.with_extension("npz")
        } else {
            missing
        };
        let mut a = vec![cmd, "icosphere:1", "-o", s(&missing)];
        a.extend(extra);
        refused(&hodge(&a), &missing, "does not exist");
    }
}

#[test]
fn a_refused_export_creates_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new").join("deeper").join("exp");
    // star1_inv does not exist on this torus (zero cotan weights): the export fails after
    // it started writing.
    let o = hodge(&[
        "export",
        "torus:32x16",
        "--ops",
        "L,star1_inv",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.path().join("new").exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // Refused for an existing file: nothing else appears either.
    let out = dir.path().join("exp");
    assert!(
        hodge(&["export", "icosphere:1", "-o", s(&out)])
            .status
            .success()
    );
    let o = hodge(&["export", "icosphere:1", "--ops", "L,d0", "-o", s(&out)]);
    refused(&o, &out.join("L.npz"), EXISTS);
    assert!(!out.join("d0.npz").exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn export_removes_what_killed_exports_left_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("exp");
    assert!(
        hodge(&["export", "icosphere:1", "-o", s(&out)])
            .status
            .success()
    );
    // What a killed hodge of an earlier version left in the folder, and what a killed one of
    // this version left beside it; and files that are not hodge's.
    for f in [
        ".L.npz.a1B2c3.tmp",
        ".manifest.json.XyZ123.tmp",
        ".d0.mtx.000000.tmp",
    ] {
        std::fs::write(out.join(f), vec![0u8; 1000]).unwrap();
    }
    for f in [".notes.txt.abcdef.tmp", "notes.txt", ".L.npz.tmp"] {
        std::fs::write(out.join(f), b"mine").unwrap();
    }
    let stale = dir.path().join(".hodge-export.exp.999999-0");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join("L.npz"), b"half").unwrap();
    let other = dir.path().join(".hodge-export.expX.1-0");
    std::fs::create_dir(&other).unwrap();
    let o = hodge(&[
        "export",
        "icosphere:2",
        "--ops",
        "L,M,V",
        "-o",
        s(&out),
        "--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            ".L.npz.tmp",
            ".notes.txt.abcdef.tmp",
            "L.npz",
            "M.npz",
            "V.npy",
            "manifest.json",
            "notes.txt"
        ]
    );
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    assert!(!stale.exists(), "a dead staging folder stays");
    assert!(other.exists(), "another folder's staging was removed");
    let mut beside = hidden(dir.path());
    beside.sort();
    assert_eq!(beside, [".hodge-export.expX.1-0"]);
    // The manifest lists what is there.
    let m: Manifest =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let mut listed: Vec<&str> = m.files.iter().map(|f| f.file.as_str()).collect();
    listed.sort();
    assert_eq!(listed, ["L.npz", "M.npz", "V.npy"]);
    // A folder inside the export folder is refused before any work.
    std::fs::create_dir(out.join("sub")).unwrap();
    let o = hodge(&["export", "icosphere:1", "--ops", "d0", "-o", s(&out)]);
    refused(&o, &out.join("sub"), "folder");
    assert!(!out.join("d0.npz").exists());
}

/// The files of `dir` (not hidden), and whether its manifest lists exactly them with the
/// shapes they have.
fn check_whole(dir: &Path) -> Manifest {
    let text = std::fs::read_to_string(dir.join("manifest.json"))
        .unwrap_or_else(|e| panic!("{}: no manifest: {e}", dir.display()));
    let m: Manifest = serde_json::from_str(&text).expect("a whole manifest");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "manifest.json")
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = m.files.iter().map(|f| f.file.clone()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "the manifest does not match the folder");
    for e in &m.files {
        let p = dir.join(&e.file);
        let shape = if e.file.ends_with(".npz") {
            let a = read_npz(&p).unwrap_or_else(|err| panic!("{err}"));
            vec![a.nrows(), a.ncols()]
        } else {
            let a = read_npy(&p).unwrap_or_else(|err| panic!("{err}"));
            // A vector is listed as [n], as NumPy reads it.
            if a.vector {
                vec![a.rows]
            } else {
                vec![a.rows, a.cols]
            }
        };
        assert_eq!(shape, e.shape, "{}", e.file);
    }
    m
}

#[test]
fn export_killed_at_any_moment_leaves_the_old_export_or_the_new_one_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("exp");
    let o = hodge(&["export", "icosphere:2", "--ops", "L,M,V,F", "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let old = check_whole(&out);
    let big = "torus:500x250";
    let args = ["export", big, "--ops", "all", "-o", s(&out), "--force"];
    let t = Instant::now();
    let o = hodge(&args);
    let full = t.elapsed();
    assert!(o.status.success(), "{}", stderr(&o));
    let new = check_whole(&out);
    eprintln!("export of {big}: {full:?}");
    // Back to the old one, then kill the new one at moments spread over its run.
    let mut outcomes = Vec::new();
    // (The run's length varies with the machine's load: the last moments come after its end.)
    for frac in [
        0.02, 0.1, 0.25, 0.4, 0.55, 0.7, 0.8, 0.85, 0.9, 0.95, 0.98, 1.0, 1.05, 1.2, 1.5, 4.0,
    ] {
        std::fs::remove_dir_all(&out).unwrap();
        let o = hodge(&["export", "icosphere:2", "--ops", "L,M,V,F", "-o", s(&out)]);
        assert!(o.status.success());
        let mut child = spawn(&args);
        std::thread::sleep(full.mul_f64(frac));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let m = check_whole(&out);
        let which = if m.files == old.files {
            "old"
        } else if m
            .files
            .iter()
            .map(|f| &f.file)
            .eq(new.files.iter().map(|f| &f.file))
        {
            "new"
        } else {
            panic!("neither the old export nor the new one: {:?}", m.files);
        };
        outcomes.push((frac, which, hidden(dir.path()).len()));
        // The next export clears what the killed one left.
        let o = hodge(&[
            "export",
            "icosphere:1",
            "--ops",
            "d0",
            "-o",
            s(&out),
            "--force",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
        assert!(hidden(&out).is_empty(), "{:?}", hidden(&out));
        check_whole(&out);
    }
    eprintln!("kill -9 at fraction of the run -> (folder, hidden entries left): {outcomes:?}");
    assert!(outcomes.iter().any(|o| o.1 == "old") && outcomes.iter().any(|o| o.1 == "new"));
}

#[test]
fn smooth_log_is_written_as_it_goes_and_huge_step_counts_allocate_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.obj");
    let log = dir.path().join("l.csv");
    for steps in ["18446744073709551615", "4000000000"] {
        let mut child = spawn(&[
            "smooth",
            "icosphere:3",
            "--flow",
            "laplacian",
            "--dt",
            "1e-6",
            "--steps",
            steps,
            "--every",
            "5",
            "-o",
            s(&out),
            "--log",
            s(&log),
            "--force",
        ]);
        std::thread::sleep(Duration::from_millis(1500));
        assert!(
            child.try_wait().unwrap().is_none(),
            "smooth --steps {steps} ended early"
        );
        let _ = child.kill();
        let status = child.wait().unwrap();
        assert!(status.code().is_none(), "killed");
        let text = std::fs::read_to_string(&log).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 5, "{} log lines after 1.5 s", lines.len());
        assert_eq!(lines[0], "step,time,area,volume,max_displacement,solve_ms");
        assert!(text.ends_with('\n'), "a half line");
        for (i, l) in lines[1..].iter().enumerate() {
            assert!(l.starts_with(&format!("{},", i + 1)), "{l}");
            assert_eq!(l.split(',').count(), 6, "{l}");
        }
        // Frames up to the last fifth step are on disk, whole.
        let last = (lines.len() - 1) / 5 * 5;
        let frame = dir.path().join(format!("o_{last:05}.obj"));
        let m = hodge::io::read_mesh(&frame).unwrap();
        assert_eq!(m.mesh.n_faces(), 1280);
        // At most the one file being written at the kill is left; remove it so that the next
        // run's count is its own (the two runs share the folder).
        let left = common::temporary_files(dir.path());
        assert!(left.len() <= 1, "{left:?}");
        for t in left {
            let _ = std::fs::remove_file(dir.path().join(t));
        }
    }
}

#[test]
fn steiner_refuses_a_sample_budget_it_cannot_hold() {
    let t = Instant::now();
    for samples in ["18446744073709551615", "100000001"] {
        let o = hodge(&["steiner", "icosphere:1", "--samples", samples]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("samples") && err.contains(samples), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

/// Start `args`, check it is still running after `delay`, send `sig`, and return the exit code
/// and the time from the signal to the exit.
fn stop(args: &[&str], delay: Duration, sig: i32) -> (Option<i32>, Duration, String) {
    let mut child = spawn(args);
    std::thread::sleep(delay);
    assert!(
        child.try_wait().unwrap().is_none(),
        "{args:?} ended before the signal"
    );
    let t = Instant::now();
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    (out.status.code(), t.elapsed(), stderr(&out))
}

#[test]
fn every_long_command_stops_on_sigint_and_sigterm_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = |n: &str| s(&d.join(n)).to_string();
    let (exp, curv, st, u, eig, sm, log) = (
        o("exp"),
        o("c.ply"),
        o("s.csv"),
        o("u.npy"),
        o("e.npz"),
        o("sm.obj"),
        o("sm.csv"),
    );
    let commands: Vec<(&str, Vec<&str>)> = vec![
        (
            "export",
            vec![
                "export",
                "torus:600x300",
                "--ops",
                "all",
                "-o",
                &exp,
                "--force",
            ],
        ),
        (
            "curvature",
            // 1.5 s here: well past the signal at 0.7 s (torus:1200x600 had come down to 0.75 s).
            vec!["curvature", "torus:1800x900", "-o", &curv, "--force"],
        ),
        (
            "steiner",
            vec![
                "steiner",
                "icosphere:4",
                "--samples",
                "50000000",
                "-o",
                &st,
                "--force",
            ],
        ),
        (
            "solve",
            vec![
                "solve",
                "torus:1200x600",
                "--t",
                "1",
                "--rhs-fn",
                "x,y,z",
                "-o",
                &u,
                "--force",
            ],
        ),
        (
            "spectrum",
            vec![
                "spectrum",
                "torus:400x200",
                "-k",
                "60",
                "-o",
                &eig,
                "--force",
            ],
        ),
        (
            "smooth",
            vec![
                "smooth",
                "icosphere:4",
                "--flow",
                "laplacian",
                "--dt",
                "1e-6",
                "--steps",
                "1000000",
                "--every",
                "1",
                "-o",
                &sm,
                "--log",
                &log,
                "--force",
            ],
        ),
    ];
    let mut times = Vec::new();
    for (name, args) in &commands {
        for (sig, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
            let (got, took, err) = stop(args, Duration::from_millis(700), sig);
            assert_eq!(got, Some(code), "{name}: {err}");
            assert!(err.contains("interrupted"), "{name}: {err}");
            assert!(took < Duration::from_secs(10), "{name}: {took:?}");
            times.push(format!("{name} {sig}: {:.0} ms", took.as_secs_f64() * 1e3));
            let left = hidden(d);
            assert!(left.is_empty(), "{name}: left {left:?}");
            if Path::new(&exp).is_dir() {
                assert!(hidden(Path::new(&exp)).is_empty());
                check_whole(Path::new(&exp));
            }
        }
    }
    // smooth kept what it had finished: its log, frames and the last step.
    let text = std::fs::read_to_string(&log).unwrap();
    let steps = text.lines().count() - 1;
    assert!(steps >= 1, "{text}");
    assert!(d.join(format!("sm_{steps:05}.obj")).exists());
    assert!(hodge::io::read_mesh(Path::new(&sm)).is_ok());
    eprintln!("signal to exit: {}", times.join(", "));
}

/// `hodge info … | head`: stdout closed before hodge writes. It ends quietly (SIGPIPE or
/// success), never with a panic message.
#[test]
fn closed_stdout_ends_quietly_without_a_panic() {
    use std::process::Stdio;
    for args in [
        &["info", "icosphere:6"][..],
        &["curvature", "icosphere:6"][..],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hodge"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            out.status.success() || out.status.code().is_none(),
            "{args:?}: {:?} {err}",
            out.status
        );
    }
}
