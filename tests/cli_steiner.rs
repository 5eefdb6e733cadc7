//! `hodge steiner` on the command line: JSON keys, CSV output, exit codes.
mod common;

use common::hodge;

/// The cube with a fixed seed: run twice, it must give the same bytes.
const CUBE_JSON: [&str; 7] = [
    "steiner",
    "cube",
    "--json",
    "--samples",
    "60000",
    "--seed",
    "4",
];

#[test]
fn json_has_the_documented_keys_and_values() {
    let out = hodge(&CUBE_JSON);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Not a terminal: no progress bar on stderr, only the closing summary.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines().count() == 1 && err.starts_with("hodge steiner: ") && err.ends_with(" s\n"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "coefficients",
        "eps",
        "predicted",
        "measured",
        "measured_error",
        "convex",
        "nonconvex_edges",
        "nonconvex_vertices",
        "gauss_bonnet",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let c = &v["coefficients"];
    for key in [
        "volume",
        "area",
        "total_mean_curvature",
        "total_angle_defect",
    ] {
        for field in ["predicted", "measured", "measured_error"] {
            assert!(
                c[key][field].is_f64(),
                "coefficients.{key}.{field} = {}",
                c[key][field]
            );
        }
    }
    let pi = std::f64::consts::PI;
    assert!((c["total_mean_curvature"]["predicted"].as_f64().unwrap() - 3.0 * pi).abs() < 1e-12);
    assert!((c["total_angle_defect"]["predicted"].as_f64().unwrap() - 4.0 * pi).abs() < 1e-12);
    for key in ["sum_KA", "two_pi_chi", "residual"] {
        assert!(v["gauss_bonnet"][key].is_f64(), "gauss_bonnet.{key}");
    }
    assert_eq!(v["eps"].as_array().unwrap().len(), 7);
    assert_eq!(v["convex"], true);
    assert_eq!(v["nonconvex_edges"].as_f64(), Some(0.0));
    // Same seed, same bytes.
    let again = hodge(&CUBE_JSON);
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn eps_list_and_csv_output() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("table.csv");
    let out = hodge(&[
        "steiner",
        "torus:32x16",
        "--eps",
        "0.1,0.5,2",
        "--samples",
        "40000",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("NOT convex"), "{text}");
    assert!(text.contains("Gauss–Bonnet"), "{text}");
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "eps,predicted,predicted_reflex_corrected,measured,measured_error,relative_difference,agree"
    );
    assert_eq!(lines.len(), 4);
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(first[0].parse::<f64>().unwrap(), 0.1);
    assert!(first[6] == "true" || first[6] == "false");
}

#[test]
fn open_mesh_and_bad_arguments_exit_2() {
    let out = hodge(&["steiner", "grid"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("closed, oriented, manifold"), "{err}");
    let out = hodge(&["steiner", "cube", "--eps", "0.1,-2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("eps"));
    let out = hodge(&["steiner", "cube", "--samples", "5"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn spot_human_output() {
    let Some(dir) = common::shared_meshes("spot_human_output") else {
        return;
    };
    let spot = dir.join("spot.obj");
    if !spot.is_file() {
        eprintln!("SKIPPED spot_human_output: no {}", spot.display());
        return;
    }
    let out = hodge(&["steiner", spot.to_str().unwrap(), "--samples", "200000"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("NOT convex") && text.contains("reflex-edge correction"),
        "{text}"
    );
    assert!(text.contains("agree (within 3σ) up to ε"), "{text}");
}
