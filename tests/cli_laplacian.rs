//! `--laplacian cotan|intrinsic-delaunay|robust` on `export`, `solve`, `spectrum` and `smooth`,
//! and `spectrum --laplacian-file/--mass-file` (issues 17 and 18).
mod common;

use common::hodge;
use hodge::Surface;
use hodge::export::{read_npy, read_npz};
use hodge::operators::SparseMatrix;
use std::path::Path;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// The one error line of a failed command.
fn fails(o: &std::process::Output) -> String {
    assert!(!o.status.success(), "expected a failure");
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out.trim()).unwrap()
}

fn dense(m: &SparseMatrix) -> Vec<Vec<f64>> {
    let n = m.nrows();
    let mut d = vec![vec![0.0; m.ncols()]; n];
    let (cp, ri, v) = (m.symbolic().col_ptr(), m.symbolic().row_idx(), m.val());
    for j in 0..m.ncols() {
        for q in cp[j]..cp[j + 1] {
            d[ri[q]][j] += v[q];
        }
    }
    d
}

/// A mesh with obtuse triangles, so that intrinsic Delaunay flips (checked in the first test):
/// [`common::jittered_grid`], written once as an OBJ beside the tests' temporary folders.
static MESH_FILE: std::sync::LazyLock<(tempfile::TempDir, String)> =
    std::sync::LazyLock::new(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("jittered.obj");
        hodge::io::write_mesh(&path, &common::jittered_grid(12)).unwrap();
        let s = path.to_str().unwrap().to_string();
        (dir, s)
    });

fn mesh() -> &'static str {
    &MESH_FILE.1
}

#[test]
fn export_laplacian_robust_writes_the_robust_l_and_m_as_l_and_m() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    // The command line of ../shared/anchors/whole_process.py --task laplacian-idt.
    let o = hodge(&[
        "export",
        mesh(),
        "--ops",
        "L,M",
        "--laplacian",
        "robust",
        "--mass",
        "barycentric",
        "--format",
        "npz",
        "-o",
        p(&out),
        "--json",
    ]);
    let j = json(&ok(&o));
    assert_eq!(j["laplacian"], "robust");
    assert_eq!(j["mass"], "barycentric");
    let s = Surface::load(mesh(), Default::default()).unwrap();
    let r = s.robust_laplacian().unwrap();
    assert!(r.n_flips > 0, "the test mesh must flip");
    let l = read_npz(&out.join("L.npz")).unwrap();
    let m = read_npz(&out.join("M.npz")).unwrap();
    assert_eq!(dense(&l), dense(&r.laplacian));
    assert_eq!(dense(&m), dense(&r.mass_matrix));
    // The cotan L differs (the flips changed the connectivity).
    assert_ne!(dense(&l), dense(s.laplacian()));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    for f in manifest["files"].as_array().unwrap() {
        assert_eq!(f["laplacian"], "robust", "{f}");
        assert!(f["description"].as_str().unwrap().contains("robust"), "{f}");
    }
    // Without --mass the intrinsic Laplacians take their barycentric mass.
    let out2 = dir.path().join("i");
    let o = hodge(&[
        "export",
        mesh(),
        "--ops",
        "L,M,d0",
        "--laplacian",
        "intrinsic-delaunay",
        "-o",
        p(&out2),
    ]);
    ok(&o);
    let idt = s.intrinsic_delaunay().unwrap();
    assert_eq!(
        dense(&read_npz(&out2.join("L.npz")).unwrap()),
        dense(&idt.laplacian)
    );
    assert_eq!(
        dense(&read_npz(&out2.join("M.npz")).unwrap()),
        dense(&idt.mass_matrix)
    );
    assert_eq!(
        dense(&read_npz(&out2.join("d0.npz")).unwrap()),
        dense(s.d0())
    );
}

/// `--laplacian intrinsic-delaunay|robust --mass mixed|circumcentric`: M and star0 are that
/// kind on the intrinsic triangles, the headers and the manifest say so, and `M_idt`/`M_robust`
/// named stay the barycentric mass (robust-laplacian's M) and say that.
#[test]
fn export_intrinsic_laplacian_with_every_mass_kind() {
    use hodge::operators::MassKind;
    let dir = tempfile::tempdir().unwrap();
    let s = Surface::load(mesh(), Default::default()).unwrap();
    for (lk, r) in [
        ("intrinsic-delaunay", s.intrinsic_delaunay().unwrap()),
        ("robust", s.robust_laplacian().unwrap()),
    ] {
        for kind in MassKind::ALL {
            let out = dir.path().join(format!("{lk}-{kind}"));
            let o = hodge(&[
                "export",
                mesh(),
                "--ops",
                "L,M,star0,M_idt,M_robust",
                "--laplacian",
                lk,
                "--mass",
                kind.name(),
                "--format",
                "mtx",
                "-o",
                p(&out),
                "--json",
            ]);
            let j = json(&ok(&o));
            assert_eq!(j["mass"], kind.name());
            let want = dense(r.mass_matrix_of(kind));
            let read = |f: &str| hodge::export::read_mtx(&out.join(f)).unwrap();
            assert_eq!(dense(&read("M.mtx")), want, "{lk} {kind}");
            assert_eq!(dense(&read("star0.mtx")), want, "{lk} {kind}");
            assert_eq!(dense(&read("L.mtx")), dense(&r.laplacian), "{lk} {kind}");
            // M_idt and M_robust named are the barycentric masses whatever --mass says.
            assert_eq!(
                dense(&read("M_idt.mtx")),
                dense(&s.intrinsic_delaunay().unwrap().mass_matrix)
            );
            assert_eq!(
                dense(&read("M_robust.mtx")),
                dense(&s.robust_laplacian().unwrap().mass_matrix)
            );
            let manifest: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                    .unwrap();
            for f in manifest["files"].as_array().unwrap() {
                let file = f["file"].as_str().unwrap();
                let header = std::fs::read_to_string(out.join(file)).unwrap();
                let (mass, described) = match file {
                    "M_idt.mtx" | "M_robust.mtx" => ("barycentric", "barycentric"),
                    "L.mtx" => (kind.name(), ""),
                    _ => (kind.name(), kind.name()),
                };
                assert_eq!(f["mass_kind"], mass, "{lk} {kind} {f}");
                assert!(
                    header.contains(&format!("% mass kind: {mass}\n")),
                    "{lk} {kind} {file}: {header:.600}"
                );
                let d = f["description"].as_str().unwrap();
                assert!(d.contains(described), "{lk} {kind} {file}: {d}");
                if file == "M.mtx" {
                    assert!(
                        d.contains(if lk == "robust" {
                            "robust"
                        } else {
                            "intrinsic Delaunay"
                        }),
                        "{d}"
                    );
                }
            }
        }
    }
}

#[test]
fn export_laplacian_refusals_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let e = fails(&hodge(&[
        "export",
        mesh(),
        "--ops",
        "L,star1",
        "--laplacian",
        "robust",
        "-o",
        p(&out),
    ]));
    assert!(
        e.contains("star1 is built on the mesh's cotan weights"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
    let e = fails(&hodge(&[
        "export",
        mesh(),
        "--laplacian",
        "delaunay",
        "-o",
        p(&out),
    ]));
    assert!(e.contains("intrinsic-delaunay"), "{e}");
    // `all` skips the cotan-only operators and lists them.
    let o = hodge(&[
        "export",
        mesh(),
        "--ops",
        "all",
        "--laplacian",
        "robust",
        "-o",
        p(&out),
        "--json",
    ]);
    let j = json(&ok(&o));
    let skipped: Vec<&str> = j["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["operator"].as_str().unwrap())
        .collect();
    assert!(
        skipped.contains(&"star1") && skipped.contains(&"Delta1"),
        "{skipped:?}"
    );
    assert!(
        !skipped.contains(&"L") && !skipped.contains(&"d0"),
        "{skipped:?}"
    );
}

/// The eigenvalues of `spectrum ... --json`.
fn eigenvalues(args: &[&str]) -> Vec<f64> {
    let mut all = vec!["spectrum", mesh(), "-k", "8", "--json"];
    all.extend_from_slice(args);
    let j = json(&ok(&hodge(&all)));
    j["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn spectrum_of_exported_files_equals_spectrum_laplacian() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["cotan", "intrinsic-delaunay", "robust"] {
        let own = eigenvalues(&["--laplacian", kind]);
        for format in ["npz", "mtx"] {
            let out = dir.path().join(format!("{kind}-{format}"));
            let mut args = vec![
                "export",
                mesh(),
                "--ops",
                "L,M",
                "--laplacian",
                kind,
                "--format",
                format,
                "-o",
                p(&out),
            ];
            if kind == "cotan" {
                args.extend(["--mass", "barycentric"]);
            }
            ok(&hodge(&args));
            let l = out.join(format!("L.{format}"));
            let m = out.join(format!("M.{format}"));
            let from_files = eigenvalues(&["--laplacian-file", p(&l), "--mass-file", p(&m)]);
            let own = if kind == "cotan" {
                eigenvalues(&["--mass", "barycentric"])
            } else {
                own.clone()
            };
            assert_eq!(own.len(), from_files.len());
            let scale = own.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for (a, b) in own.iter().zip(&from_files) {
                assert!(
                    (a - b).abs() <= 1e-9 * scale,
                    "{kind} {format}: {own:?} vs {from_files:?}"
                );
            }
        }
        // The intrinsic spectra differ from the cotan one, and their first is 0.
        if kind != "cotan" {
            let cot = eigenvalues(&["--mass", "barycentric"]);
            assert!(own[0].abs() < 1e-10 * own[7]);
            assert!((own[5] - cot[5]).abs() > 1e-9 * cot[5], "{own:?} {cot:?}");
        }
    }
    // The mass file alone, with the mesh's cotan L, equals --mass barycentric.
    let out = dir.path().join("cotan-npz");
    let m = out.join("M.npz");
    let a = eigenvalues(&["--mass-file", p(&m)]);
    let b = eigenvalues(&["--mass", "barycentric"]);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-9 * b[7]);
    }
}

#[test]
fn spectrum_operator_file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.npz");
    let e = fails(&hodge(&[
        "spectrum",
        mesh(),
        "--laplacian-file",
        p(&missing),
    ]));
    assert!(e.contains(p(&missing)), "{e}");
    // A file of another mesh: wrong size, named.
    let other = dir.path().join("ico");
    ok(&hodge(&[
        "export",
        "icosphere:2",
        "--ops",
        "L,M",
        "-o",
        p(&other),
    ]));
    let l = other.join("L.npz");
    let e = fails(&hodge(&["spectrum", mesh(), "--laplacian-file", p(&l)]));
    assert!(e.contains(p(&l)) && e.contains("vertices"), "{e}");
    let m = other.join("M.npz");
    let e = fails(&hodge(&["spectrum", mesh(), "--mass-file", p(&m)]));
    assert!(e.contains(p(&m)), "{e}");
    // A non-symmetric L is refused naming the file and the entry.
    let asym = dir.path().join("asym");
    ok(&hodge(&["export", mesh(), "--ops", "d0", "-o", p(&asym)]));
    let d0 = asym.join("d0.npz");
    let e = fails(&hodge(&["spectrum", mesh(), "--laplacian-file", p(&d0)]));
    assert!(e.contains(p(&d0)), "{e}");
    // --laplacian-file and an intrinsic --laplacian exclude each other.
    let own = dir.path().join("own");
    ok(&hodge(&["export", mesh(), "--ops", "L", "-o", p(&own)]));
    let e = fails(&hodge(&[
        "spectrum",
        mesh(),
        "--laplacian",
        "robust",
        "--laplacian-file",
        p(&own.join("L.npz")),
    ]));
    assert!(e.contains("--laplacian robust"), "{e}");
}

/// `solve --laplacian KIND [--mass KIND]`: the library's solve with that L and that mass on
/// its intrinsic triangles (barycentric without --mass), to the bit.
#[test]
fn solve_laplacian_matches_the_library_from_matrix_path() {
    use hodge::operators::MassKind;
    let dir = tempfile::tempdir().unwrap();
    let s = Surface::load(mesh(), Default::default()).unwrap();
    let n = s.mesh().n_vertices();
    let x = faer::Mat::from_fn(n, 1, |i, _| s.mesh().positions[i].x);
    for (kind, r, mass) in [
        ("intrinsic-delaunay", s.intrinsic_delaunay().unwrap(), None),
        ("robust", s.robust_laplacian().unwrap(), None),
        (
            "robust",
            s.robust_laplacian().unwrap(),
            Some(MassKind::Mixed),
        ),
        (
            "intrinsic-delaunay",
            s.intrinsic_delaunay().unwrap(),
            Some(MassKind::Circumcentric),
        ),
    ] {
        let out = dir.path().join(format!("{kind}-{mass:?}.npy"));
        let mut args = vec![
            "solve",
            mesh(),
            "--t",
            "0.01",
            "--rhs-fn",
            "x",
            "--laplacian",
            kind,
            "-o",
            p(&out),
            "--json",
        ];
        if let Some(m) = mass {
            args.extend(["--mass", m.name()]);
        }
        let j = json(&ok(&hodge(&args)));
        let mass = mass.unwrap_or(MassKind::Barycentric);
        assert_eq!(j["laplacian"], kind);
        assert_eq!(j["mass"], mass.name());
        let m = r.mass_of(mass);
        if mass != MassKind::Barycentric {
            assert_ne!(m, &r.mass[..]);
        }
        let u = read_npy(&out).unwrap().to_mat().unwrap();
        let v = hodge::solve::ScreenedPoisson::from_matrix(
            &r.laplacian,
            m,
            0.01,
            &[],
            Default::default(),
        )
        .unwrap()
        .solve(x.as_ref())
        .unwrap();
        for i in 0..n {
            assert_eq!(u[(i, 0)], v[(i, 0)], "{kind} {mass} vertex {i}");
        }
    }
}

#[test]
fn smooth_laplacian_runs_the_cotan_flows_and_refuses_uniform_weights() {
    let dir = tempfile::tempdir().unwrap();
    for flow in ["mcf", "cmcf", "laplacian", "laplacian-explicit"] {
        let out = dir.path().join(format!("{flow}.obj"));
        let o = hodge(&[
            "smooth",
            "icosphere:2",
            "--flow",
            flow,
            "--laplacian",
            "intrinsic-delaunay",
            "--steps",
            "2",
            "-o",
            p(&out),
            "--json",
        ]);
        let j = json(&ok(&o));
        assert_eq!(j["laplacian"], "intrinsic-delaunay");
        assert_eq!(j["steps"], 2);
    }
    let e = fails(&hodge(&[
        "smooth",
        mesh(),
        "--flow",
        "taubin",
        "--laplacian",
        "robust",
        "-o",
        p(&dir.path().join("t.obj")),
    ]));
    assert!(e.contains("uniform weights"), "{e}");
    assert!(!dir.path().join("t.obj").exists());
}

/// On an already Delaunay mesh (icosphere: no flip) the intrinsic flows are the cotan flows up
/// to rounding (the cotangents from lengths, not positions).
#[test]
fn smooth_on_a_delaunay_mesh_agrees_with_cotan() {
    let dir = tempfile::tempdir().unwrap();
    let run = |kind: &str| {
        let out = dir.path().join(format!("{kind}.obj"));
        ok(&hodge(&[
            "smooth",
            "icosphere:2",
            "--flow",
            "laplacian",
            "--mass",
            "barycentric",
            "--laplacian",
            kind,
            "--steps",
            "3",
            "-o",
            p(&out),
        ]));
        hodge::io::load(p(&out)).unwrap().mesh.positions
    };
    let a = run("cotan");
    let b = run("intrinsic-delaunay");
    for (x, y) in a.iter().zip(&b) {
        assert!(x.distance(*y) < 1e-5, "{x} {y}");
    }
}
