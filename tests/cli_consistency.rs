//! One CLI, one set of habits (issue 16): every command takes `--json` with `input` and
//! `hodge_version`, every command that builds operators takes `--degenerate error|drop|clamp`,
//! errors are one line naming the mesh and the flag as typed, every command prints a summary on
//! stderr (also when piped), and the README's synopses list every flag `--help` lists.

mod common;

use common::hodge;
use std::path::Path;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A unit square in three triangles (one vertex on the bottom edge) and a zero-area triangle
/// along the bottom edge: every vertex keeps a face of non-zero area.
fn flat_mesh(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("flat.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0 0\nf 1 5 3\nf 5 2 3\nf 1 3 4\nf 1 2 5\n",
    )
    .unwrap();
    path
}

const COMMANDS: [&str; 10] = [
    "info",
    "curvature",
    "export",
    "steiner",
    "solve",
    "smooth",
    "spectrum",
    "geodesic",
    "decompose",
    "harmonic",
];

/// The long flags `hodge CMD --help` lists (without --help and --version), each with its short
/// form if it has one (`-o, --output <FILE>`).
fn help_flags(cmd: &str) -> Vec<(String, Option<String>)> {
    let o = hodge(&[cmd, "--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    let mut flags: Vec<(String, Option<String>)> = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        if !t.starts_with('-') {
            continue;
        }
        let words: Vec<&str> = t.split([' ', ',', '=', '<', '[']).collect();
        let short = words
            .iter()
            .find(|w| w.len() == 2 && w.starts_with('-') && *w != &"--")
            .map(|w| w.to_string());
        if let Some(name) = words.iter().find_map(|w| w.strip_prefix("--"))
            && !name.is_empty()
            && name != "help"
            && name != "version"
            && !flags.iter().any(|f| f.0 == name)
        {
            flags.push((name.to_string(), short));
        }
    }
    flags
}

/// Whether `flag` appears in `line` as a whole flag (not the start of a longer one).
fn mentions(line: &str, flag: &str) -> bool {
    line.match_indices(flag).any(|(i, _)| {
        let next = line[i + flag.len()..].chars().next();
        !matches!(next, Some(c) if c.is_ascii_alphanumeric() || c == '-')
    })
}

#[test]
fn readme_synopses_list_every_flag_of_help() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for cmd in COMMANDS {
        let prefix = format!("hodge {cmd} ");
        let synopsis: Vec<&str> = readme.lines().filter(|l| l.starts_with(&prefix)).collect();
        assert!(!synopsis.is_empty(), "no synopsis line for {cmd}");
        let flags = help_flags(cmd);
        assert!(flags.iter().any(|f| f.0 == "json"), "{cmd}: {flags:?}");
        for (long, short) in flags {
            let flag = format!("--{long}");
            let listed = synopsis
                .iter()
                .any(|l| mentions(l, &flag) || short.as_deref().is_some_and(|s| mentions(l, s)));
            assert!(
                listed,
                "README synopsis of {cmd} misses {flag}: {synopsis:?}"
            );
        }
    }
}

#[test]
fn every_command_takes_json_with_input_and_version() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let runs: Vec<Vec<String>> = vec![
        vec!["info".into(), "icosphere:1".into()],
        vec!["curvature".into(), "icosphere:1".into()],
        vec![
            "export".into(),
            "icosphere:1".into(),
            "--ops".into(),
            "L,H".into(),
            "-o".into(),
            p(&d.join("ex")).into(),
        ],
        vec![
            "steiner".into(),
            "cube".into(),
            "--samples".into(),
            "20000".into(),
        ],
        vec![
            "solve".into(),
            "icosphere:1".into(),
            "--t".into(),
            "0.1".into(),
            "--rhs-fn".into(),
            "z".into(),
            "-o".into(),
            p(&d.join("u.npy")).into(),
        ],
        vec![
            "smooth".into(),
            "icosphere:1".into(),
            "--flow".into(),
            "mcf".into(),
            "--steps".into(),
            "2".into(),
            "-o".into(),
            p(&d.join("s.obj")).into(),
        ],
        vec![
            "spectrum".into(),
            "icosphere:1".into(),
            "-k".into(),
            "3".into(),
        ],
    ];
    for mut args in runs {
        args.push("--json".into());
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let o = hodge(&a);
        assert!(o.status.success(), "{a:?}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{a:?}: {e}: {}", String::from_utf8_lossy(&o.stdout)));
        assert_eq!(v["hodge_version"], env!("CARGO_PKG_VERSION"), "{a:?}");
        let input = v["input"].as_str().unwrap_or_else(|| panic!("{a:?}: {v}"));
        assert!(input.starts_with(a[1]), "{a:?}: input {input}");
        for old in ["source", "mesh"] {
            assert!(v.get(old).is_none(), "{a:?}: old key {old} in {v}");
        }
        // The summary goes to stderr, piped as on a terminal, and ends with the time taken.
        let err = stderr(&o);
        let last = err.lines().last().unwrap_or_default();
        assert!(
            last.starts_with(&format!("hodge {}: ", a[0])) && last.ends_with(" s"),
            "{a:?}: {err}"
        );
    }
}

#[test]
fn solve_prints_a_summary_with_the_file_and_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let u = dir.path().join("u.npy");
    let o = hodge(&[
        "solve",
        "icosphere:2",
        "--poisson",
        "--rhs-fn",
        "x,y",
        "-o",
        p(&u),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let size = std::fs::metadata(&u).unwrap().len();
    assert_eq!(size, 128 + 162 * 2 * 8);
    assert!(err.contains(&format!("wrote {} (2.7 kB)", p(&u))), "{err}");
}

#[test]
fn degenerate_is_one_option_on_every_operator_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let flat = flat_mesh(d);
    let f = p(&flat);
    let u = d.join("u.npy");
    let out = d.join("out");
    let commands: Vec<Vec<&str>> = vec![
        vec!["curvature", f],
        vec!["export", f, "--ops", "L,M", "-o", p(&out), "--force"],
        vec![
            "solve",
            f,
            "--t",
            "0.1",
            "--rhs-fn",
            "x",
            "-o",
            p(&u),
            "--force",
        ],
        vec!["spectrum", f, "-k", "2"],
    ];
    for args in &commands {
        let o = hodge(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with(&format!("hodge: error: {f}: 1 degenerate")),
            "{args:?}: {err}"
        );
        assert!(
            err.contains("--degenerate drop") && err.contains("--degenerate clamp"),
            "{args:?}: {err}"
        );
        let mut a = args.clone();
        a.extend(["--degenerate", "drop"]);
        let o = hodge(&a);
        assert!(o.status.success(), "{a:?}: {}", stderr(&o));
        // Clamped cotangents of ±1e5 may make L indefinite (solve, spectrum): the value is
        // taken, and a failure is the mathematics', one line naming the mesh.
        let mut a = args.clone();
        a.extend(["--degenerate", "clamp"]);
        let o = hodge(&a);
        let err = stderr(&o);
        assert!(
            o.status.success()
                || (err.lines().count() == 1
                    && err.starts_with(&format!(
                        "hodge: error: {f}: matrix is not positive definite"
                    ))),
            "{a:?}: {err}"
        );
        // The values --help lists come from the library's names.
        let o = hodge(&[args[0], "--help"]);
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(
            help.contains("[possible values: error, drop, clamp]"),
            "{}: {help}",
            args[0]
        );
    }
    // smooth: the same values; error stops in one line naming both remedies, drop and clamp go on.
    let s = d.join("s.obj");
    let base = [
        "smooth",
        f,
        "--flow",
        "laplacian",
        "--steps",
        "1",
        "-o",
        p(&s),
        "--force",
    ];
    let o = hodge(&base);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with(&format!("hodge: error: {f}: "))
            && err.contains("--degenerate drop")
            && err.contains("--degenerate clamp"),
        "{err}"
    );
    let mut a = base.to_vec();
    a.extend(["--degenerate", "drop"]);
    let o = hodge(&a);
    assert!(o.status.success(), "{a:?}: {}", stderr(&o));
    let mut a = base.to_vec();
    a.extend(["--degenerate", "clamp"]);
    let o = hodge(&a);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn errors_name_flags_as_typed_not_library_types() {
    let dir = tempfile::tempdir().unwrap();
    let u = dir.path().join("u.npy");
    let o = hodge(&[
        "solve",
        "icosphere:1",
        "--t",
        "-1",
        "--rhs-fn",
        "x",
        "-o",
        p(&u),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--poisson") && !err.contains("`Poisson`"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn smooth_log_time_is_rounded_and_failures_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.obj");
    let log = dir.path().join("s.csv");
    let o = hodge(&[
        "smooth",
        "icosphere:2",
        "--flow",
        "mcf",
        "--steps",
        "10",
        "--dt",
        "0.001",
        "-o",
        p(&out),
        "--log",
        p(&log),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&log).unwrap();
    let times: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(times[8], "0.009", "{text}");
    assert!(times.iter().all(|t| t.len() <= 6), "{times:?}");
    // A step whose matrix is not positive definite: one line, the step, the reason, what to
    // change (no library option names) and what the output holds.
    let o = hodge(&[
        "smooth",
        "icosphere:2",
        "--flow",
        "mcf",
        "--dt",
        "1",
        "--steps",
        "20",
        "-o",
        p(&out),
        "--force",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("hodge: error: icosphere:2: step ")
            && err.contains("not positive definite")
            && err.contains("try a smaller --dt, or --degenerate clamp")
            && err.contains(" holds step "),
        "{err}"
    );
    assert!(!err.contains("Options"), "{err}");
}

#[test]
fn export_manifest_shapes_policy_and_near_zero_weights() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ex");
    let o = hodge(&["export", "torus", "--ops", "all", "-o", p(&out)]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let files = m["files"].as_array().unwrap();
    let get = |name: &str| files.iter().find(|f| f["file"] == name).unwrap();
    assert_eq!(get("H.npy")["shape"], serde_json::json!([2048]));
    assert!(get("H.npy").get("nnz").is_none());
    assert_eq!(get("V.npy")["shape"], serde_json::json!([2048, 3]));
    assert_eq!(get("L.npz")["nnz"], 2048 + 2 * 6144);
    for f in files {
        assert_eq!(f["degenerate_policy"], "error", "{f}");
    }
    // The default torus has cotan weights near 1e-17 on its 2048 (u, v) diagonals... or exact
    // zeros (then star1_inv is skipped): whichever, it is said.
    if let Some(s) = files.iter().find(|f| f["file"] == "star1_inv.npz") {
        let nz = &s["near_zero_weights"];
        let count = nz["count"].as_u64().unwrap();
        assert!(count > 0, "{s}");
        assert_eq!(nz["relative_threshold"], 1e-12);
        assert!(nz["largest_inverse"].as_f64().unwrap() > 1e12);
        // The count, recomputed from the library's cotan weights.
        let surface = hodge::Surface::load("torus", Default::default()).unwrap();
        let w = surface.cotan_weights();
        let max = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let tiny = w
            .iter()
            .filter(|x| **x != 0.0 && x.abs() < 1e-12 * max)
            .count();
        assert_eq!(count as usize, tiny);
        assert!(
            err.contains(&format!("{count} cotan weights are near zero")),
            "{err}"
        );
        assert!(err.contains("1e-12"), "{err}");
    } else {
        assert!(err.contains("skipped star1_inv"), "{err}");
    }
    let o = hodge(&[
        "export",
        "icosphere:2",
        "--ops",
        "L",
        "-o",
        p(&out),
        "--force",
        "--degenerate",
        "clamp",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let files = m["files"].as_array().unwrap();
    let l = files.iter().find(|f| f["file"] == "L.npz").unwrap();
    assert_eq!(l["degenerate_policy"], "clamp(1e5)");
}

/// `hodge curvature --flips` adds the intrinsic Delaunay flip count that `hodge info` always
/// reports (the same number); without it the key is absent (the count runs the flips).
#[test]
fn curvature_flips_on_request_match_info() {
    // spot.obj needs 281 flips (the built-in surfaces need none).
    let Some(dir) = common::shared_meshes("curvature_flips_on_request_match_info") else {
        return;
    };
    let path = dir.join("spot.obj");
    let mesh = path.to_str().expect("utf-8 path");
    let json = |args: &[&str]| -> serde_json::Value {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_hodge"))
            .args(args)
            .output()
            .expect("run hodge");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("json")
    };
    let info = json(&["info", mesh, "--json"]);
    let n = info["intrinsic_delaunay_flips"]
        .as_u64()
        .expect("info has the count");
    assert!(n > 0);
    let with = json(&["curvature", mesh, "--json", "--flips"]);
    assert_eq!(with["intrinsic_delaunay_flips"].as_u64(), Some(n));
    let without = json(&["curvature", mesh, "--json"]);
    assert!(without.get("intrinsic_delaunay_flips").is_none());
}
