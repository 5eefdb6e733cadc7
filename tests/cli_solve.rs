//! The `hodge solve`, `hodge smooth` and `hodge spectrum` commands.
mod common;

use common::hodge;
use hodge::export::{DenseArray, read_npy, save_npy};
use std::path::Path;
use std::process::Command;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// `hodge solve MESH ARGS... -o OUT`.
fn solve(mesh: &str, args: &[&str], out: &Path) -> std::process::Output {
    let mut all = vec!["solve", mesh];
    all.extend_from_slice(args);
    all.extend(["-o", p(out)]);
    hodge(&all)
}

#[test]
fn solve_1d_npy_matches_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = hodge::io::load("icosphere:3").unwrap().mesh;
    let n = mesh.n_vertices();
    let f: Vec<f64> = mesh.positions.iter().map(|q| q.x * q.y + q.z).collect();
    let rhs = dir.path().join("f.npy");
    save_npy(&rhs, &DenseArray::vector(f.clone())).unwrap();
    let out = dir.path().join("u.npy");
    let o = solve("icosphere:3", &["--t", "0.25", "--rhs", p(&rhs)], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let u = read_npy(&out).unwrap();
    assert_eq!(u.npy_shape(), vec![n]);
    let u = u.to_mat().unwrap();
    // Same system through the library.
    let topo = hodge::topology::Topology::new(&mesh);
    let meas = hodge::geometry::Measures::new(&mesh, Default::default()).unwrap();
    let w = hodge::operators::cotan_weights(&topo, &meas);
    let m = hodge::operators::mass_diagonal(&mesh, &meas, hodge::operators::MassKind::Mixed);
    let sp = hodge::solve::ScreenedPoisson::new(&topo, &w, &m, 0.25, Default::default()).unwrap();
    let fm = faer::Mat::from_fn(n, 1, |i, _| f[i]);
    let v = sp.solve(fm.as_ref()).unwrap();
    for i in 0..n {
        assert_eq!(u[(i, 0)], v[(i, 0)]);
    }
}

#[test]
fn solve_2d_rhs_rhs_fn_and_poisson() {
    let dir = tempfile::tempdir().unwrap();
    let n = hodge::io::load("icosphere:2").unwrap().mesh.n_vertices();
    // 2-D (V×2) in, 2-D out.
    let rhs = dir.path().join("f2.npy");
    let data: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
    save_npy(
        &rhs,
        &DenseArray {
            rows: n,
            cols: 2,
            vector: false,
            data: hodge::export::DenseData::Real(data),
        },
    )
    .unwrap();
    let out = dir.path().join("u2.npy");
    let o = solve("icosphere:2", &["--t", "1e-2", "--rhs", p(&rhs)], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let u2 = read_npy(&out).unwrap();
    assert_eq!(u2.npy_shape(), vec![n, 2]);
    // The same values as float32 in Fortran order (as NumPy writes np.asfortranarray(f32)):
    // widened exactly, so the solution equals that of the float64 file of the f32 values.
    let f32s: Vec<f32> = (0..2 * n).map(|i| (i as f64 * 0.37).sin() as f32).collect();
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    let mut dict = format!("{{'descr': '<f4', 'fortran_order': True, 'shape': ({n}, 2), }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    bytes.extend((dict.len() as u16).to_le_bytes());
    bytes.extend(dict.as_bytes());
    for j in 0..2 {
        for i in 0..n {
            bytes.extend(f32s[2 * i + j].to_le_bytes());
        }
    }
    let rhs32 = dir.path().join("f32.npy");
    std::fs::write(&rhs32, bytes).unwrap();
    let rhs64 = dir.path().join("f64.npy");
    save_npy(
        &rhs64,
        &DenseArray {
            rows: n,
            cols: 2,
            vector: false,
            data: hodge::export::DenseData::Real(f32s.iter().map(|&x| x as f64).collect()),
        },
    )
    .unwrap();
    let mut solved = Vec::new();
    for (rhs, name) in [(&rhs32, "u32.npy"), (&rhs64, "u64.npy")] {
        let out = dir.path().join(name);
        let o = solve("icosphere:2", &["--t", "1e-2", "--rhs", p(rhs)], &out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        solved.push(read_npy(&out).unwrap());
    }
    assert_eq!(solved[0], solved[1]);
    assert_eq!(solved[0].npy_shape(), vec![n, 2]);
    // --rhs-fn z: 1-D; x,y,z: V×3, its z column equal to the 1-D result.
    let oz = dir.path().join("uz.npy");
    let o = solve("icosphere:2", &["--t", "0.1", "--rhs-fn", "z"], &oz);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let uz = read_npy(&oz).unwrap();
    assert_eq!(uz.npy_shape(), vec![n]);
    let uz = uz.to_mat().unwrap();
    let o3 = dir.path().join("u3.npy");
    let o = solve("icosphere:2", &["--t", "0.1", "--rhs-fn", "x,y,z"], &o3);
    assert!(o.status.success());
    let u3 = read_npy(&o3).unwrap();
    assert_eq!(u3.npy_shape(), vec![n, 3]);
    let u3 = u3.to_mat().unwrap();
    for i in 0..n {
        assert!((u3[(i, 2)] - uz[(i, 0)]).abs() < 1e-14);
    }
    // Poisson: −Δu = z → u ≈ z/2, zero mean.
    let op = dir.path().join("up.npy");
    let o = solve("icosphere:4", &["--poisson", "--rhs-fn", "z"], &op);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let up = read_npy(&op).unwrap().to_mat().unwrap();
    let mesh = hodge::io::load("icosphere:4").unwrap().mesh;
    let worst = (0..mesh.n_vertices())
        .map(|i| (up[(i, 0)] - mesh.positions[i].z / 2.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "{worst}");
}

#[test]
fn solve_errors_exit_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u.npy");
    let bad = dir.path().join("short.npy");
    save_npy(&bad, &DenseArray::vector(vec![1.0; 5])).unwrap();
    let n = hodge::io::load("icosphere:2").unwrap().mesh.n_vertices();
    let ints = dir.path().join("ints.npy");
    save_npy(
        &ints,
        &DenseArray {
            rows: n,
            cols: 1,
            vector: true,
            data: hodge::export::DenseData::Index(vec![1; n]),
        },
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--t", "0.1", "--rhs", p(&bad)], "5 rows"),
        (
            vec!["--t", "0.1", "--rhs", p(&ints)],
            "\"<i8\" is not supported",
        ),
        (vec!["--t", "0", "--rhs-fn", "z"], "positive"),
        (vec!["--t", "-1", "--rhs-fn", "z"], "positive"),
        (vec!["--t", "0.1", "--rhs-fn", "w"], "unknown function"),
        (
            vec!["--t", "0.1", "--rhs", "/nonexistent/f.npy"],
            "nonexistent",
        ),
    ];
    for (args, msg) in cases {
        let o = solve("icosphere:2", &args, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
    }
    assert!(!out.exists(), "no output after failures");
    // Circumcentric masses are positive on the icosphere (no obtuse triangles): accepted.
    let o = solve(
        "icosphere:2",
        &["--t", "0.1", "--rhs-fn", "z", "--mass", "circumcentric"],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn smooth_writes_frames_mesh_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.obj");
    let log = dir.path().join("log.csv");
    let o = hodge(&[
        "smooth",
        "icosphere:3",
        "--flow",
        "mcf",
        "--dt",
        "1e-3",
        "--steps",
        "6",
        "--every",
        "2",
        "-o",
        p(&out),
        "--log",
        p(&log),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "step,time,area,volume,max_displacement,solve_ms");
    assert_eq!(lines.len(), 7);
    let areas: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(areas.windows(2).all(|w| w[1] < w[0]));
    for s in [2, 4, 6] {
        let frame = dir.path().join(format!("s_{s:05}.obj"));
        assert!(frame.exists(), "{}", frame.display());
    }
    let m = hodge::io::load(p(&out)).unwrap().mesh;
    let last = hodge::io::load(p(&dir.path().join("s_00006.obj")))
        .unwrap()
        .mesh;
    assert_eq!(m, last);
    let a = hodge::geometry::total_area(&m);
    assert!((a - areas[5]).abs() < 1e-12 * a);
    // PLY output and the other flows run.
    for flow in [
        ["--flow", "cmcf"],
        ["--flow", "taubin"],
        ["--flow", "laplacian"],
    ] {
        let out = dir.path().join("t.ply");
        let o = hodge(&[
            "smooth",
            "icosphere:2",
            flow[0],
            flow[1],
            "--steps",
            "2",
            "-o",
            p(&out),
            // The same output for each flow.
            "--force",
        ]);
        assert!(
            o.status.success(),
            "{flow:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // hodge::io::write_mesh writes binary PLY: check the magic on the bytes, then read it.
        assert!(std::fs::read(&out).unwrap().starts_with(b"ply\n"));
        assert_eq!(hodge::io::load(p(&out)).unwrap().mesh.n_vertices(), 162);
    }
    // An output name hodge cannot write is refused before the flow runs (no log either).
    for bad in ["t.stl", "t.txt"] {
        let out = dir.path().join(bad);
        let log = dir.path().join("bad.csv");
        let o = hodge(&[
            "smooth",
            "icosphere:2",
            "--flow",
            "mcf",
            "-o",
            p(&out),
            "--log",
            p(&log),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(bad), "{err}");
        assert!(!out.exists() && !log.exists());
    }
}

#[test]
fn smooth_stopping_at_degenerate_triangles_keeps_what_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.obj");
    let log = dir.path().join("c.csv");
    let o = hodge(&[
        "smooth",
        "cylinder:16x16",
        "--flow",
        "mcf",
        "--dt",
        "0.05",
        "--steps",
        "50",
        "--boundary",
        "free",
        "--every",
        "1",
        "-o",
        p(&out),
        "--log",
        p(&log),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("degenerate"), "{err}");
    // One line: the mesh, the step, the reason, the flag to pass and what the output holds.
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("hodge: error: cylinder:16x16: step 4 failed: ")
            && err.contains("--degenerate clamp")
            && err.ends_with(&format!("; {} holds step 3\n", p(&out))),
        "{err}"
    );
    let rows = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    assert_eq!(rows, 3);
    let m = hodge::io::load(p(&out)).unwrap().mesh;
    let f3 = hodge::io::load(p(&dir.path().join("c_00003.obj")))
        .unwrap()
        .mesh;
    assert_eq!(m, f3);
    assert!(!dir.path().join("c_00004.obj").exists());
    // No temporary files left behind.
    let leftovers = common::temporary_files(dir.path());
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn spectrum_json_and_npz() {
    let dir = tempfile::tempdir().unwrap();
    let npz = dir.path().join("eig.npz");
    let o = hodge(&[
        "spectrum",
        "icosphere:3",
        "-k",
        "9",
        "--json",
        "-o",
        p(&npz),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ev: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let res = v["residuals"].as_array().unwrap();
    assert_eq!(ev.len(), 9);
    assert_eq!(res.len(), 9);
    assert!(ev[0].abs() < 1e-10 && (ev[1] - 2.0).abs() < 1e-3 && (ev[8] - 6.0).abs() < 0.05);
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&npz).unwrap()).unwrap();
    let names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().unwrap().to_string())
        .collect();
    assert_eq!(names, vec!["eigenvalues.npy", "eigenvectors.npy"]);
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name("eigenvectors.npy").unwrap(), &mut bytes).unwrap();
    let tmp = dir.path().join("vecs.npy");
    std::fs::write(&tmp, bytes).unwrap();
    let vecs = read_npy(&tmp).unwrap();
    assert_eq!(vecs.npy_shape(), vec![642, 9]);
}

#[test]
fn smooth_ctrl_c_keeps_frames_and_writes_whole_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("i.obj");
    let log = dir.path().join("i.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_hodge"))
        .args([
            "smooth",
            "icosphere:4",
            "--flow",
            "mcf",
            "--dt",
            "1e-6",
            "--steps",
            "1000000",
            "--every",
            "3",
            "-o",
            p(&out),
            "--log",
            p(&log),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let rows = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    assert!(rows > 0 && rows < 1_000_000, "{rows}");
    let frames = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("i_"))
        .count();
    assert_eq!(frames, rows / 3, "frames {frames}, steps {rows}");
    // The final mesh is the last completed step, whole.
    let m = hodge::io::load(p(&out)).unwrap().mesh;
    assert_eq!(m.n_vertices(), 2562);
    let leftovers = common::temporary_files(dir.path());
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn index_npy(path: &Path, ix: &[i64]) {
    save_npy(
        path,
        &DenseArray {
            rows: ix.len(),
            cols: 1,
            vector: true,
            data: hodge::export::DenseData::Index(ix.to_vec()),
        },
    )
    .unwrap();
}

fn real_column(a: &DenseArray, j: usize) -> Vec<f64> {
    let hodge::export::DenseData::Real(v) = &a.data else {
        panic!("real data expected")
    };
    (0..a.rows).map(|i| v[i * a.cols + j]).collect()
}

#[test]
fn solve_with_fixed_boundary_reproduces_linear_data() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = hodge::io::load("grid:8").unwrap().mesh;
    // --fix boundary --values-fn x with --poisson and f = 0 (given as --rhs), and --laplace.
    let zero = dir.path().join("zero.npy");
    save_npy(&zero, &DenseArray::vector(vec![0.0; mesh.n_vertices()])).unwrap();
    let out = dir.path().join("u.npy");
    let o = solve(
        "grid:8",
        &[
            "--poisson",
            "--rhs",
            p(&zero),
            "--fix",
            "boundary",
            "--values-fn",
            "x",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let u = real_column(&read_npy(&out).unwrap(), 0);
    for (i, q) in mesh.positions.iter().enumerate() {
        assert!(
            (u[i] - q.x).abs() < 1e-13,
            "vertex {i}: {} vs {}",
            u[i],
            q.x
        );
    }
    // --laplace with index and value files, two columns (x, y).
    let topo = hodge::topology::Topology::new(&mesh);
    let b = topo.boundary_vertices();
    let idx: Vec<i64> = (0..b.len() as i64).filter(|&i| b[i as usize]).collect();
    let fix = dir.path().join("fix.npy");
    index_npy(&fix, &idx);
    let vals = dir.path().join("vals.npy");
    let rows: Vec<[f64; 2]> = idx
        .iter()
        .map(|&i| [mesh.positions[i as usize].x, mesh.positions[i as usize].y])
        .collect();
    save_npy(&vals, &DenseArray::from_rows(&rows)).unwrap();
    let out2 = dir.path().join("u2.npy");
    let o = solve(
        "grid:8",
        &["--laplace", "--fix", p(&fix), "--values", p(&vals)],
        &out2,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = read_npy(&out2).unwrap();
    assert_eq!((a.rows, a.cols), (mesh.n_vertices(), 2));
    for j in 0..2 {
        let u = real_column(&a, j);
        for (i, q) in mesh.positions.iter().enumerate() {
            assert!((u[i] - q[j]).abs() < 1e-13);
        }
    }
}

#[test]
fn exported_operators_load_back_and_give_the_same_solution_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for fmt in ["npz", "mtx"] {
        let ex = d.join(format!("ex-{fmt}"));
        let o = hodge(&[
            "export",
            "torus:24x12",
            "--ops",
            "L,M,area",
            "--format",
            fmt,
            "-o",
            p(&ex),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let fix = d.join("fix.npy");
    index_npy(&fix, &[0, 17, 100]);
    for extra in [
        vec!["--t", "0.1", "--rhs-fn", "x,z"],
        vec!["--poisson", "--rhs-fn", "x"],
        vec![
            "--t",
            "0.1",
            "--rhs-fn",
            "x",
            "--fix",
            p(&fix),
            "--values-fn",
            "y",
        ],
        vec![
            "--poisson",
            "--rhs-fn",
            "z",
            "--fix",
            p(&fix),
            "--values-fn",
            "y",
        ],
    ] {
        let builtin = d.join("builtin.npy");
        let o = solve(
            "torus:24x12",
            &[&extra[..], &["--force"]].concat(),
            &builtin,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let want = std::fs::read(&builtin).unwrap();
        for (l, m) in [
            ("ex-npz/L.npz", "ex-npz/M.npz"),
            ("ex-mtx/L.mtx", "ex-mtx/M.mtx"),
            ("ex-npz/L.npz", "ex-npz/area.npy"),
        ] {
            let (l, m) = (d.join(l), d.join(m));
            let own = d.join("own.npy");
            let files = ["--laplacian-file", p(&l), "--mass-file", p(&m), "--force"];
            let o = solve("torus:24x12", &[&extra[..], &files].concat(), &own);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            assert_eq!(
                std::fs::read(&own).unwrap(),
                want,
                "{extra:?} with {l:?}, {m:?}"
            );
        }
    }
}

#[test]
fn bad_fixed_and_operator_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("u.npy");
    let n = hodge::io::load("grid:4").unwrap().mesh.n_vertices() as i64;
    let far = d.join("far.npy");
    index_npy(&far, &[0, n + 3]);
    let twice = d.join("twice.npy");
    index_npy(&twice, &[2, 5, 2]);
    let neg = d.join("neg.npy");
    index_npy(&neg, &[1, -4]);
    let floats = d.join("floats.npy");
    save_npy(&floats, &DenseArray::vector(vec![1.0, 2.0])).unwrap();
    let two = d.join("two.npy");
    index_npy(&two, &[3, 7]);
    let vals3 = d.join("vals3.npy");
    save_npy(&vals3, &DenseArray::vector(vec![1.0; 3])).unwrap();
    let nan = d.join("nan.npy");
    save_npy(&nan, &DenseArray::vector(vec![1.0, f64::NAN])).unwrap();
    let all = d.join("all.npy");
    index_npy(&all, &(0..n).collect::<Vec<_>>());
    let ex = d.join("ex");
    let o = hodge(&["export", "grid:4", "--ops", "L,M,F", "-o", p(&ex)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let other = d.join("other");
    let o = hodge(&["export", "grid:5", "--ops", "L,M", "-o", p(&other)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (l, m) = (ex.join("L.npz"), ex.join("M.npz"));
    let s = |x: &Path| p(x).to_string();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["--fix".into(), s(&far), "--values-fn".into(), "x".into()],
            format!(
                "--fix {}: index 1 is vertex {}, out of range",
                s(&far),
                n + 3
            ),
        ),
        (
            vec!["--fix".into(), s(&twice), "--values-fn".into(), "x".into()],
            format!(
                "--fix {}: vertex 2 is repeated (at positions 0 and 2)",
                s(&twice)
            ),
        ),
        (
            vec!["--fix".into(), s(&neg), "--values-fn".into(), "x".into()],
            format!("--fix {}: index 1 is -4", s(&neg)),
        ),
        (
            vec!["--fix".into(), s(&floats), "--values-fn".into(), "x".into()],
            format!("--fix {}: holds floating-point values", s(&floats)),
        ),
        (
            vec!["--fix".into(), s(&two), "--values".into(), s(&vals3)],
            format!("--values {}: has 3 rows", s(&vals3)),
        ),
        (
            vec!["--fix".into(), s(&two), "--values".into(), s(&nan)],
            format!("--values {}: entry (1, 0) (vertex 7) is NaN", s(&nan)),
        ),
        (
            vec!["--fix".into(), s(&all), "--values-fn".into(), "x".into()],
            "all 25 vertices are fixed".into(),
        ),
        (
            vec!["--laplacian-file".into(), s(&other.join("L.npz"))],
            format!("--laplacian-file {}: ", s(&other.join("L.npz"))),
        ),
        (
            vec![
                "--laplacian-file".into(),
                s(&l),
                "--mass-file".into(),
                s(&other.join("M.npz")),
            ],
            format!("--mass-file {}: has 36 entries", s(&other.join("M.npz"))),
        ),
        (
            vec!["--laplacian-file".into(), s(&ex.join("F.npy"))],
            format!("--laplacian-file {}: expected a .npz", s(&ex.join("F.npy"))),
        ),
        (
            vec!["--mass-file".into(), s(&l)],
            format!("--mass-file {}: has the off-diagonal entry", s(&l)),
        ),
    ];
    let _ = m;
    for (args, msg) in cases {
        let mut a: Vec<&str> = vec!["--t", "0.1", "--rhs-fn", "x"];
        a.extend(args.iter().map(|x| x.as_str()));
        let o = solve("grid:4", &a, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(&msg), "{a:?}: {err}\nexpected: {msg}");
    }
    assert!(!out.exists());
    // --laplace needs --fix (clap).
    let o = solve("grid:4", &["--laplace"], &out);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn smooth_pin_holds_the_pinned_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pins = d.join("pins.npy");
    index_npy(&pins, &[0, 11, 100]);
    let out = d.join("s.ply");
    let base = [
        "smooth",
        "icosphere:3",
        "--flow",
        "mcf",
        "--dt",
        "1e-2",
        "--steps",
        "3",
    ];
    let o = hodge(&[&base[..], &["--pin", p(&pins), "-o", p(&out)]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = hodge::io::load("icosphere:3").unwrap().mesh;
    let after = hodge::io::load(p(&out)).unwrap().mesh;
    let moved = |i: usize| before.positions[i].distance(after.positions[i]);
    for i in [0, 11, 100] {
        assert!(
            moved(i) < 1e-12,
            "pinned vertex {i} moved by {:e}",
            moved(i)
        );
    }
    assert!(moved(50) > 1e-3, "the flow moved the others");
    // A bad pin file is named.
    let far = d.join("far.npy");
    index_npy(&far, &[1, 1_000_000]);
    let out2 = d.join("t.ply");
    let o = hodge(&[&base[..], &["--pin", p(&far), "-o", p(&out2)]].concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "--pin {}: index 1 is vertex 1000000, out of range",
            p(&far)
        )),
        "{err}"
    );
    assert!(!out2.exists());
}
