//! Every mesh in the shared folder, checked against the facts its README lists (computed
//! independently of hodge), and the fast OBJ reader checked against tobj on every OBJ there.
mod common;

use hodge::io::polygon::Triangulation;
use hodge::io::{LoadedMesh, load, obj};
use hodge::report::MeshReport;
use hodge::topology::Topology;
use std::collections::BTreeMap;
use std::path::Path;

/// One row of the README's facts table.
#[derive(Debug)]
struct Facts {
    file: String,
    vertices: usize,
    unreferenced: usize,
    polygon_sizes: BTreeMap<usize, usize>,
    triangles: usize,
    edges: usize,
    chi: i64,
    boundary_edges: usize,
    boundary_loops: usize,
    non_manifold_edges: usize,
    non_manifold_vertices: usize,
    area: f64,
}

/// Parse the facts table (the one whose header starts `| file | vertices |`).
fn read_facts(dir: &Path) -> Vec<Facts> {
    let text = std::fs::read_to_string(dir.join("README.md")).expect("README.md in shared meshes");
    let mut rows = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        let cells: Vec<&str> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect();
        if cells.first() == Some(&"file") && cells.get(1) == Some(&"vertices") {
            let expect = [
                "file",
                "vertices",
                "unreferenced",
                "polygon sizes",
                "triangles",
                "edges",
                "χ",
                "boundary edges",
                "boundary loops",
                "non-manifold edges",
                "non-manifold vertices",
                "area",
            ];
            assert_eq!(cells, expect, "README facts table columns changed");
            in_table = true;
            continue;
        }
        if !in_table {
            continue;
        }
        if !line.trim_start().starts_with('|') {
            break;
        }
        if cells[0].starts_with("---") {
            continue;
        }
        let n = |i: usize| -> usize { cells[i].parse().unwrap_or_else(|_| panic!("{line}")) };
        let polygon_sizes = cells[3]
            .trim_matches(|c| c == '{' || c == '}')
            .split(',')
            .map(|kv| {
                let (k, v) = kv.split_once(':').expect("size: count");
                (k.trim().parse().unwrap(), v.trim().parse().unwrap())
            })
            .collect();
        rows.push(Facts {
            file: cells[0].to_string(),
            vertices: n(1),
            unreferenced: n(2),
            polygon_sizes,
            triangles: n(4),
            edges: n(5),
            chi: cells[6].parse().unwrap(),
            boundary_edges: n(7),
            boundary_loops: n(8),
            non_manifold_edges: n(9),
            non_manifold_vertices: n(10),
            area: cells[11].parse().unwrap(),
        });
    }
    rows
}

fn report(path: &Path) -> (LoadedMesh, MeshReport) {
    let loaded = load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
    let topo = Topology::new(&loaded.mesh);
    let r = MeshReport::new(&loaded, &topo).unwrap_or_else(|e| panic!("{e}"));
    (loaded, r)
}

#[test]
fn every_shared_mesh_matches_its_readme_facts() {
    let Some(dir) = common::shared_meshes("every_shared_mesh_matches_its_readme_facts") else {
        return;
    };
    let facts = read_facts(&dir);
    assert!(facts.len() >= 11, "only {} rows parsed", facts.len());
    // Every mesh file in the folder has a row, and every row a file.
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| hodge::io::Format::from_path(Path::new(n)).is_ok())
        .collect();
    files.sort();
    let mut listed: Vec<String> = facts.iter().map(|f| f.file.clone()).collect();
    listed.sort();
    assert_eq!(files, listed, "mesh files vs README rows");

    let mut failures = Vec::new();
    for f in &facts {
        let (loaded, r) = report(&dir.join(&f.file));
        let split: usize = f
            .polygon_sizes
            .iter()
            .filter(|(k, _)| **k > 3)
            .map(|(_, v)| v)
            .sum();
        let tri_from_sizes: usize = f.polygon_sizes.iter().map(|(k, v)| (k - 2) * v).sum();
        assert_eq!(tri_from_sizes, f.triangles, "{}: README self-check", f.file);
        let checks: [(&str, i64, i64); 10] = [
            ("vertices", r.vertices as i64, f.vertices as i64),
            (
                "unreferenced",
                r.unreferenced_vertices as i64,
                f.unreferenced as i64,
            ),
            ("polygons split", r.polygons_split as i64, split as i64),
            ("triangles", r.faces as i64, f.triangles as i64),
            ("edges", r.edges as i64, f.edges as i64),
            ("chi", r.euler_characteristic, f.chi),
            (
                "boundary edges",
                r.boundary_edges as i64,
                f.boundary_edges as i64,
            ),
            (
                "boundary loops",
                r.boundary_loops as i64,
                f.boundary_loops as i64,
            ),
            (
                "non-manifold edges",
                r.non_manifold_edges as i64,
                f.non_manifold_edges as i64,
            ),
            (
                "non-manifold vertices",
                r.non_manifold_vertices as i64,
                f.non_manifold_vertices as i64,
            ),
        ];
        for (what, got, want) in checks {
            if got != want {
                failures.push(format!("{}: {what} = {got}, README says {want}", f.file));
            }
        }
        // The README gives the area to 6 significant digits, of the polygons fanned from
        // their first corner. hodge ear-clips non-convex polygons by default, which changes
        // the area of non-planar, non-convex ones slightly (beast.obj: 74 such quads,
        // 2.2e-5 relative): check the fan area against the README, and the default within 1e-4.
        let fan_area = if f.file.ends_with(".obj") {
            let fan = obj::read_obj_with(&dir.join(&f.file), Triangulation::Fan).unwrap();
            hodge::geometry::total_area(&fan.mesh)
        } else {
            r.area
        };
        let rel = (fan_area - f.area).abs() / f.area;
        if rel > 1e-5 {
            failures.push(format!(
                "{}: fan area = {fan_area}, README says {} (relative {rel:.2e})",
                f.file, f.area
            ));
        }
        let rel = (r.area - f.area).abs() / f.area;
        if rel > 1e-4 {
            failures.push(format!(
                "{}: area = {}, README says {} (relative {rel:.2e})",
                f.file, r.area, f.area
            ));
        }
        assert_eq!(loaded.mesh.n_faces(), r.faces);
        eprintln!(
            "{}: V {} (unref {}), F {}, E {}, chi {}, boundary {}/{} loops, genus {:?}, area {}",
            f.file,
            r.vertices,
            r.unreferenced_vertices,
            r.faces,
            r.edges,
            r.euler_characteristic,
            r.boundary_edges,
            r.boundary_loops,
            r.genus,
            r.area
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The README's prose claims: genus of the closed ones.
#[test]
fn shared_mesh_genus_claims() {
    let Some(dir) = common::shared_meshes("shared_mesh_genus_claims") else {
        return;
    };
    for (file, genus) in [
        ("spot.obj", Some(0)),
        ("rocker-arm.obj", Some(1)),
        ("armadillo.obj", Some(0)),
        ("fertility.off", Some(4)),
        ("bumpy.off", Some(0)),
        ("camelhead.off", None),
        ("stanford-bunny.obj", None),
    ] {
        let (_, r) = report(&dir.join(file));
        assert_eq!(r.genus, genus, "{file}");
    }
}

/// Corner positions of every triangle, in order: independent of vertex numbering.
fn corner_positions(m: &LoadedMesh) -> Vec<[[u64; 3]; 3]> {
    (0..m.mesh.n_faces())
        .map(|f| m.mesh.corners(f).map(|p| p.to_array().map(f64::to_bits)))
        .collect()
}

#[test]
fn fast_obj_reader_gives_the_same_mesh_as_tobj() {
    let Some(dir) = common::shared_meshes("fast_obj_reader_gives_the_same_mesh_as_tobj") else {
        return;
    };
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("obj") {
            continue;
        }
        n += 1;
        // tobj fans every polygon from its first corner; so does the fast reader when asked.
        let fast = obj::read_obj_with(&path, Triangulation::Fan).unwrap();
        let reference = obj::read_obj_tobj(&path).unwrap();
        let name = path.display();
        // Same triangles in the same order, corner by corner, bit for bit.
        assert_eq!(
            fast.mesh.n_faces(),
            reference.mesh.n_faces(),
            "{name}: triangles"
        );
        assert_eq!(
            fast.polygons_split, reference.polygons_split,
            "{name}: polygons"
        );
        let (a, b) = (corner_positions(&fast), corner_positions(&reference));
        if let Some(f) = (0..a.len()).find(|&f| a[f] != b[f]) {
            panic!("{name}: triangle {f} differs: {:?} vs {:?}", a[f], b[f]);
        }
        // tobj drops unreferenced vertices (it numbers vertices by first use); the fast
        // reader keeps the file's numbering. Referenced vertices correspond one to one unless
        // two file vertices share a position (then tobj's re-join can merge them), and the
        // fast reader's vertex order is the file's: compare the referenced positions in order
        // of first use.
        let topo = Topology::new(&fast.mesh);
        let referenced = fast.mesh.n_vertices() - topo.problems().unreferenced_vertices.len();
        assert!(
            reference.mesh.n_vertices() <= referenced,
            "{name}: tobj has more vertices ({}) than the file references ({referenced})",
            reference.mesh.n_vertices()
        );
        let first_use = |m: &LoadedMesh| {
            let mut seen = vec![false; m.mesh.n_vertices()];
            let mut order = Vec::new();
            for t in &m.mesh.triangles {
                for &v in t {
                    if !std::mem::replace(&mut seen[v as usize], true) {
                        order.push(m.mesh.positions[v as usize].to_array().map(f64::to_bits));
                    }
                }
            }
            order
        };
        let (fa, fb) = (first_use(&fast), first_use(&reference));
        if reference.mesh.n_vertices() == referenced {
            assert_eq!(fa, fb, "{name}: vertices in order of first use");
        }
        eprintln!(
            "{name}: {} triangles, {} vertices in the file ({} referenced), tobj {}",
            fast.mesh.n_faces(),
            fast.mesh.n_vertices(),
            referenced,
            reference.mesh.n_vertices()
        );
    }
    assert!(n >= 8, "only {n} OBJ files found");
}

#[test]
fn stanford_bunny_keeps_its_unreferenced_vertices() {
    let Some(dir) = common::shared_meshes("stanford_bunny_keeps_its_unreferenced_vertices") else {
        return;
    };
    let path = dir.join("stanford-bunny.obj");
    let fast = obj::read_obj(&path).unwrap();
    let topo = Topology::new(&fast.mesh);
    assert_eq!(fast.mesh.n_vertices(), 35947);
    assert_eq!(topo.problems().unreferenced_vertices.len(), 1113);
    // The numbering is the file's: vertex i is the i-th `v` line.
    let text = std::fs::read_to_string(&path).unwrap();
    let vs: Vec<[f64; 3]> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let x: Vec<f64> = l
                .split_whitespace()
                .take(3)
                .map(|w| w.parse().unwrap())
                .collect();
            [x[0], x[1], x[2]]
        })
        .collect();
    assert_eq!(vs.len(), 35947);
    for (i, p) in vs.iter().enumerate() {
        assert_eq!(fast.mesh.positions[i].to_array(), *p, "vertex {i}");
    }
}
