//! `hodge curvature` end to end: JSON keys, CSV and PLY output, exit status 2 on bad input.

mod common;

use common::hodge;
use std::path::Path;

fn json(args: &[&str]) -> serde_json::Value {
    let out = hodge(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

const KEYS: [&str; 16] = [
    "mass",
    "vertices",
    "faces",
    "area",
    "euler_characteristic",
    "total_angle_defect",
    "gauss_bonnet_residual",
    "total_mean_curvature",
    "mean_curvature",
    "gaussian_curvature",
    "negative_cotan_weights",
    "obtuse_triangles",
    "negative_circumcentric_areas",
    "non_delaunay_edges",
    "analytic_error",
    "degenerate_policy",
];

#[test]
fn json_has_every_key_the_issue_lists() {
    let v = json(&["curvature", "torus:32x16", "--json"]);
    for k in KEYS {
        assert!(v.get(k).is_some(), "missing key {k} in {v}");
    }
    assert_eq!(v["mass"], "mixed");
    assert_eq!(v["vertices"], 512);
    assert_eq!(v["faces"], 1024);
    assert_eq!(v["euler_characteristic"], 0);
    for s in ["mean_curvature", "gaussian_curvature"] {
        for k in ["min", "median", "max", "mean"] {
            assert!(v[s][k].is_f64(), "{s}.{k} in {v}");
        }
        assert!(v[s]["min"].as_f64() <= v[s]["median"].as_f64());
        assert!(v[s]["median"].as_f64() <= v[s]["max"].as_f64());
    }
    for k in ["H_max", "H_rms", "K_max", "K_rms"] {
        let e = v["analytic_error"][k].as_f64().expect(k);
        assert!(e > 0.0 && e < 0.05, "analytic_error.{k} = {e}");
    }
    assert!(v["gauss_bonnet_residual"].as_f64().unwrap().abs() < 1e-10);
}

#[test]
fn json_reports_the_chosen_mass_and_no_analytic_error_for_files_or_polyhedra() {
    let v = json(&["curvature", "cube", "--mass", "barycentric", "--json"]);
    assert_eq!(v["mass"], "barycentric");
    assert!(v["analytic_error"].is_null(), "{v}");
    let v = json(&[
        "curvature",
        "icosphere:2",
        "--mass",
        "circumcentric",
        "--json",
    ]);
    assert_eq!(v["mass"], "circumcentric");
    assert!(v["analytic_error"]["H_max"].as_f64().unwrap() < 1e-3);
}

#[test]
fn human_output_names_the_main_numbers() {
    let out = hodge(&["curvature", "icosphere:3"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "icosphere:3",
        "mixed",
        "median",
        "Gauss–Bonnet residual",
        "non-Delaunay",
        "analytic",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn csv_has_the_header_and_one_row_per_vertex() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.csv");
    let out = hodge(&["curvature", "cylinder:8x2", "-o", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z,area,H,K,k1,k2,nx,ny,nz,boundary"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 8 * 3);
    let mut boundary = 0;
    for r in &rows {
        assert_eq!(r.len(), 12);
        for x in &r[..11] {
            assert!(x.parse::<f64>().unwrap().is_finite(), "{x}");
        }
        match r[11] {
            "1" => boundary += 1,
            "0" => {
                let h: f64 = r[4].parse().unwrap();
                assert!((h - 0.5).abs() < 1e-9, "interior H {h}");
            }
            b => panic!("boundary column {b}"),
        }
    }
    assert_eq!(boundary, 16);
    // Nothing but the output file was left in the folder (atomic write).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn ply_output_carries_the_fields_as_vertex_properties() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.ply");
    let out = hodge(&["curvature", "tetrahedron", "-o", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).unwrap();
    let end = b"end_header\n";
    let at = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("PLY header");
    let header = String::from_utf8_lossy(&bytes[..at]);
    assert!(header.starts_with("ply\n"));
    assert!(header.contains("element vertex 4"));
    assert!(header.contains("element face 4"));
    for p in [
        "x", "y", "z", "area", "H", "K", "k1", "k2", "nx", "ny", "nz", "boundary",
    ] {
        assert!(header.contains(&format!("property double {p}\n")), "{p}");
    }
    // 4 vertices × 12 doubles + 4 faces × (1 + 3·4) bytes.
    assert_eq!(bytes.len() - at - end.len(), 4 * 12 * 8 + 4 * 13);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn assert_exit_2(args: &[&str], needle: &str) {
    let out = hodge(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("hodge: error"), "{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(out.stdout.is_empty(), "no partial output on error");
}

#[test]
fn bad_meshes_exit_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    assert_exit_2(&["curvature", "no/such/mesh.obj"], "mesh.obj");
    let bad_index = write(
        dir.path(),
        "bad.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    );
    assert_exit_2(&["curvature", &bad_index], "bad.obj");
    let degenerate = write(
        dir.path(),
        "flat.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 4 2\n",
    );
    assert_exit_2(&["curvature", &degenerate], "degenerate");
    assert_exit_2(&["curvature", "torus:2x1"], "torus:2x1");
    let out = dir.path().join("x.txt");
    assert_exit_2(
        &["curvature", "icosphere:1", "-o", out.to_str().unwrap()],
        "x.txt",
    );
}

#[test]
fn degenerate_policy_is_explicit_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let degenerate = write(
        dir.path(),
        "flat.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 4 2\n",
    );
    let v = json(&["curvature", &degenerate, "--degenerate", "drop", "--json"]);
    assert_eq!(v["degenerate_policy"], "drop");
    assert_eq!(v["degenerate_faces"], 1);
    assert!((v["area"].as_f64().unwrap() - 0.5).abs() < 1e-15);
    let v = json(&["curvature", &degenerate, "--degenerate", "clamp", "--json"]);
    assert_eq!(v["degenerate_policy"], "clamp(1e5)");
    assert!(v["gauss_bonnet_residual"].as_f64().unwrap().abs() < 1e-12);
}
