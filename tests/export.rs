//! Export formats at the byte level, read-back equality, atomic writes, the manifest, and the
//! nalgebra-sparse / sprs conversions. Rust only: the SciPy/libigl/PETSc checks live in
//! `tests/conformance/` and run from `.ci/run`.
mod common;

use hodge::export::{
    self, DenseArray, DenseData, ExportFormat, ExportOptions, Manifest, PetscObject, Quantity,
};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::topology::Topology;
use std::path::Path;

/// The surface an export reads from (no degenerate faces on these meshes).
fn surface(loaded: &hodge::io::LoadedMesh) -> hodge::Surface {
    hodge::Surface::from_loaded(loaded.clone(), DegeneratePolicy::Error).unwrap()
}

fn ops_of(spec: &str) -> (hodge::io::LoadedMesh, Topology, Measures) {
    let loaded = hodge::io::load(spec).unwrap();
    let topo = Topology::new(&loaded.mesh);
    let me = Measures::new(&loaded.mesh, DegeneratePolicy::Error).unwrap();
    (loaded, topo, me)
}

/// Exact equality of two sparse matrices: shape, pattern and bit-equal values.
fn assert_same(a: &SparseMatrix, b: &SparseMatrix) {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()), "shape");
    let (sa, va) = a.parts();
    let (sb, vb) = b.parts();
    assert_eq!(sa.col_ptr(), sb.col_ptr(), "column pointers");
    assert_eq!(sa.row_idx(), sb.row_idx(), "row indices");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(va), bits(vb), "values");
}

/// Dense copy of a sparse matrix (small test matrices only).
fn dense(m: &SparseMatrix) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; m.ncols()]; m.nrows()];
    let (s, v) = m.parts();
    (0..m.ncols()).for_each(|j| {
        for k in s.col_range(j) {
            d[s.row_idx()[k]][j] += v[k];
        }
    });
    d
}

fn write_to_vec(f: impl FnOnce(&mut std::io::Cursor<Vec<u8>>)) -> Vec<u8> {
    let mut c = std::io::Cursor::new(Vec::new());
    f(&mut c);
    c.into_inner()
}

#[test]
fn npy_headers_match_numpy_bytes_and_align_to_64() {
    // Bytes of np.save(np.zeros(3)), np.save(np.zeros((5,3), int64)), np.save(np.array(b'csc'))
    // from NumPy 2.4, header part only.
    let pad = |dict: &str| {
        let mut s = dict.to_string();
        while (s.len() + 10 + 1) % 64 != 0 {
            s.push(' ');
        }
        s
    };
    let expect = |dict: &str| {
        let mut v = b"\x93NUMPY\x01\x00v\x00".to_vec();
        v.extend(pad(dict).as_bytes());
        v.push(b'\n');
        v
    };
    use hodge::export::npy::{Dtype, npy_header};
    assert_eq!(
        npy_header(Dtype::F64, &[3]).unwrap(),
        expect("{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }")
    );
    assert_eq!(
        npy_header(Dtype::I64, &[5, 3]).unwrap(),
        expect("{'descr': '<i8', 'fortran_order': False, 'shape': (5, 3), }")
    );
    assert_eq!(
        npy_header(Dtype::Bytes(3), &[]).unwrap(),
        expect("{'descr': '|S3', 'fortran_order': False, 'shape': (), }")
    );
    assert_eq!(npy_header(Dtype::F64, &[3]).unwrap().len(), 128);
    for n in [0usize, 1, 9, 10, 99_999, 1 << 40] {
        for shape in [vec![n], vec![n, 3]] {
            let h = npy_header(Dtype::I32, &shape).unwrap();
            assert_eq!(h.len() % 64, 0, "shape {shape:?}");
            assert_eq!(u16::from_le_bytes([h[8], h[9]]) as usize, h.len() - 10);
            assert_eq!(*h.last().unwrap(), b'\n');
        }
    }
}

#[test]
fn npz_members_are_save_npz_layout_and_read_back_exactly() {
    let (_, topo, me) = ops_of("icosphere:2");
    let l = operators::laplacian(&topo, &me);
    let d0 = operators::d0(&topo);
    let dir = tempfile::tempdir().unwrap();
    for compress in [false, true] {
        for (name, m) in [("L", &l), ("d0", &d0)] {
            let path = dir.path().join(format!("{name}{compress}.npz"));
            let f = std::fs::File::create(&path).unwrap();
            export::write_npz(std::io::BufWriter::new(f), m, compress, &path).unwrap();
            let mut z = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
            let names: Vec<String> = (0..z.len())
                .map(|i| z.by_index(i).unwrap().name().unwrap().to_string())
                .collect();
            // The members, in the order save_npz (np.savez) writes them.
            assert_eq!(
                names,
                [
                    "indices.npy",
                    "indptr.npy",
                    "format.npy",
                    "shape.npy",
                    "data.npy"
                ]
            );
            assert_same(&export::read_npz(&path).unwrap(), m);
        }
    }
    // The `format` member is the 3-byte string csc; indices are int32.
    let path = dir.path().join("Lfalse.npz");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut buf = Vec::new();
    std::io::Read::read_to_end(&mut z.by_name("format.npy").unwrap(), &mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf).contains("'descr': '|S3'"));
    assert_eq!(&buf[buf.len() - 3..], b"csc");
    buf.clear();
    std::io::Read::read_to_end(&mut z.by_name("indices.npy").unwrap(), &mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf[..128]).contains("'descr': '<i4'"));
    assert_eq!(buf.len(), 128 + 4 * l.val().len());
    assert_eq!(
        z.by_name("data.npy").unwrap().compression(),
        zip::CompressionMethod::Stored
    );
}

#[test]
fn npz_reader_rejects_garbage_with_a_parse_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.npz");
    std::fs::write(&p, b"not a zip").unwrap();
    let e = export::read_npz(&p).unwrap_err();
    assert!(matches!(e, hodge::Error::Parse { .. }), "{e}");
    assert!(e.to_string().contains("bad.npz"), "{e}");
}

#[test]
fn npy_dense_round_trip() {
    let (loaded, _, _) = ops_of("torus:8x4");
    let dir = tempfile::tempdir().unwrap();
    let v = DenseArray::from_rows(
        &loaded
            .mesh
            .positions
            .iter()
            .map(|p| p.to_array())
            .collect::<Vec<_>>(),
    );
    let f = DenseArray::index_rows(&loaded.mesh.triangles);
    let s = DenseArray::vector(vec![1.5, -2.0, f64::MIN_POSITIVE]);
    for (n, a) in [("V", &v), ("F", &f), ("s", &s)] {
        let path = dir.path().join(format!("{n}.npy"));
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        export::write_npy(&mut w, a, &path).unwrap();
        drop(w);
        assert_eq!(&export::read_npy(&path).unwrap(), a);
        let path = dir.path().join(format!("{n}.mtx"));
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        export::write_mtx_array(&mut w, a, &["c".into()], &path).unwrap();
        drop(w);
        let back = export::read_mtx_array(&path).unwrap();
        assert_eq!(
            (back.rows, back.cols, &back.data),
            (a.rows, a.cols, &a.data)
        );
    }
}

#[test]
fn petsc_mat_header_and_layout() {
    let (_, topo, me) = ops_of("icosphere:1");
    let l = operators::laplacian(&topo, &me);
    let d0 = operators::d0(&topo);
    let p = Path::new("mem.petsc");
    for m in [&l, &d0] {
        let bytes = write_to_vec(|w| export::write_petsc_mat(w, m, p).unwrap());
        let be = |k: usize| i32::from_be_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap());
        let nnz = m.val().len();
        assert_eq!(be(0), 1211216);
        assert_eq!(bytes[..4], [0x00, 0x12, 0x7b, 0x50]);
        assert_eq!(
            [be(1), be(2), be(3)],
            [m.nrows() as i32, m.ncols() as i32, nnz as i32]
        );
        assert_eq!(bytes.len(), 16 + 4 * m.nrows() + 12 * nnz);
        // Row lengths, then column indices row by row, then values: check against a dense copy.
        let d = dense(m);
        let mut k = 4 + m.nrows();
        let vals_at = 16 + 4 * m.nrows() + 4 * nnz;
        let mut t = 0;
        for (i, row) in d.iter().enumerate() {
            let nz: Vec<usize> = (0..m.ncols()).filter(|&j| row[j] != 0.0).collect();
            assert_eq!(be(4 + i) as usize, nz.len(), "row {i} length");
            for j in nz {
                assert_eq!(be(k) as usize, j);
                let v = f64::from_be_bytes(
                    bytes[vals_at + 8 * t..vals_at + 8 * t + 8]
                        .try_into()
                        .unwrap(),
                );
                assert_eq!(v, row[j]);
                k += 1;
                t += 1;
            }
        }
    }
    let v = write_to_vec(|w| export::write_petsc_vec(w, &[1.0, -0.5], p).unwrap());
    assert_eq!(
        v,
        [
            &1211214i32.to_be_bytes()[..],
            &2i32.to_be_bytes(),
            &1.0f64.to_be_bytes(),
            &(-0.5f64).to_be_bytes()
        ]
        .concat()
    );
}

#[test]
fn mtx_banner_comments_and_symmetric_lower_triangle() {
    let (loaded, _, _) = ops_of("icosphere:1");
    let dir = tempfile::tempdir().unwrap();
    let opts = ExportOptions {
        format: ExportFormat::Mtx,
        mass: MassKind::Barycentric,
        ..Default::default()
    };
    export::export(
        &surface(&loaded),
        &[Quantity::L, Quantity::M, Quantity::D0, Quantity::V],
        dir.path(),
        &opts,
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.path().join("L.mtx")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "%%MatrixMarket matrix coordinate real symmetric"
    );
    let comments: Vec<&str> = text.lines().filter(|l| l.starts_with("% ")).collect();
    let has = |s: &str| comments.iter().any(|c| c.contains(s));
    assert!(has(&format!("hodge {}", env!("CARGO_PKG_VERSION"))));
    assert!(has("cotmatrix = -L"));
    assert!(has("positive semidefinite"));
    assert!(has("weak (integrated)"));
    assert!(has("rows = vertices, columns = vertices"));
    assert!(has("mesh: icosphere:1"));
    let size: Vec<usize> = text
        .lines()
        .find(|l| !l.starts_with('%'))
        .unwrap()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    let entries: Vec<(usize, usize)> = text
        .lines()
        .filter(|l| !l.starts_with('%'))
        .skip(1)
        .map(|l| {
            let mut it = l.split_whitespace().map(|s| s.parse::<usize>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    assert_eq!(size[2], entries.len());
    assert!(
        entries.iter().all(|&(i, j)| i >= j && j >= 1),
        "lower triangle, 1-based"
    );
    // 42 vertices, 120 edges: lower triangle has 42 + 120 entries.
    assert_eq!(size, [42, 42, 42 + 120]);
    let d0 = std::fs::read_to_string(dir.path().join("d0.mtx")).unwrap();
    assert!(d0.starts_with("%%MatrixMarket matrix coordinate real general\n"));
    assert!(
        d0.contains("rows = edges (oriented lower -> higher vertex index), columns = vertices")
    );
    let m = std::fs::read_to_string(dir.path().join("M.mtx")).unwrap();
    assert!(m.contains("% mass kind: barycentric"));
    let v = std::fs::read_to_string(dir.path().join("V.mtx")).unwrap();
    assert!(v.starts_with("%%MatrixMarket matrix array real general\n"));
    // Every comment line is ASCII (some Matrix Market readers reject anything else).
    assert!(text.is_ascii() && d0.is_ascii() && m.is_ascii() && v.is_ascii());
}

#[test]
#[cfg(all(feature = "sprs", feature = "nalgebra"))]
fn export_read_back_is_exact_in_every_format() {
    let (loaded, topo, me) = ops_of("torus:12x6");
    let expect = [
        (Quantity::L, operators::laplacian(&topo, &me)),
        (
            Quantity::M,
            operators::star0(&loaded.mesh, &me, MassKind::Mixed),
        ),
        (Quantity::D0, operators::d0(&topo)),
        (Quantity::D1, operators::d1(&topo)),
        (Quantity::Star2, operators::star2(&me).unwrap()),
    ];
    let qs: Vec<Quantity> = expect.iter().map(|e| e.0).collect();
    for format in [ExportFormat::Mtx, ExportFormat::Npz, ExportFormat::Petsc] {
        let dir = tempfile::tempdir().unwrap();
        let opts = ExportOptions {
            format,
            ..Default::default()
        };
        export::export(&surface(&loaded), &qs, dir.path(), &opts).unwrap();
        for (q, m) in &expect {
            let path = dir
                .path()
                .join(format!("{}.{}", q.name(), format.extension(true)));
            let back = match format {
                ExportFormat::Mtx => export::read_mtx(&path).unwrap(),
                ExportFormat::Npz => export::read_npz(&path).unwrap(),
                ExportFormat::Petsc => match export::read_petsc(&path).unwrap() {
                    PetscObject::Mat(m) => m,
                    PetscObject::Vec(_) => panic!("{q:?} read as a Vec"),
                },
            };
            assert_same(&back, m);
        }
    }
}

#[test]
#[cfg(all(feature = "sprs", feature = "nalgebra"))]
fn mtx_reader_names_the_line_of_an_out_of_range_entry() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.mtx");
    std::fs::write(
        &p,
        "%%MatrixMarket matrix coordinate real general\n% c\n2 2 2\n1 1 1.0\n3 1 2.0\n",
    )
    .unwrap();
    let e = export::read_mtx(&p).unwrap_err();
    assert!(e.to_string().contains("line 5"), "{e}");
}

#[test]
fn a_failing_export_leaves_no_file() {
    // On this torus some cotan weights are exactly zero, so ⋆1⁻¹ fails after L and M are written
    // to temporary files: none of them, nor the manifest, may appear.
    let (loaded, topo, me) = ops_of("torus:32x16");
    let w = operators::cotan_weights(&topo, &me);
    assert!(w.contains(&0.0), "the test needs a zero cotan weight");
    let dir = tempfile::tempdir().unwrap();
    let opts = ExportOptions::default();
    let e = export::export(
        &surface(&loaded),
        &[Quantity::L, Quantity::M, Quantity::Star1Inv, Quantity::D0],
        dir.path(),
        &opts,
    )
    .unwrap_err();
    assert!(e.to_string().contains("edge"), "{e}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

#[test]
fn existing_files_need_force_and_are_untouched_without_it() {
    let (loaded, _, _) = ops_of("icosphere:1");
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("L.npz");
    std::fs::write(&l, b"old").unwrap();
    let opts = ExportOptions::default();
    let e = export::export(
        &surface(&loaded),
        &[Quantity::M, Quantity::L],
        dir.path(),
        &opts,
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("L.npz") && msg.contains("--force"), "{msg}");
    assert_eq!(std::fs::read(&l).unwrap(), b"old");
    assert!(
        !dir.path().join("M.npz").exists(),
        "nothing is written on refusal"
    );
    let forced = ExportOptions {
        force: true,
        ..opts
    };
    export::export(
        &surface(&loaded),
        &[Quantity::M, Quantity::L],
        dir.path(),
        &forced,
    )
    .unwrap();
    assert_eq!(export::read_npz(&l).unwrap().nrows(), 42);
    // No temporary files remain.
    let left = common::temporary_files(dir.path());
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn manifest_lists_every_file_with_its_facts_and_merges_formats() {
    let (loaded, topo, _) = ops_of("icosphere:2");
    let dir = tempfile::tempdir().unwrap();
    let qs = Quantity::parse_list("L,M,d0,d1,V,F,E,angle_defect,area").unwrap();
    let npz = ExportOptions {
        mass: MassKind::Circumcentric,
        ..Default::default()
    };
    export::export(&surface(&loaded), &qs, dir.path(), &npz).unwrap();
    let petsc = ExportOptions {
        format: ExportFormat::Petsc,
        ..npz
    };
    let returned = export::export(&surface(&loaded), &qs[..2], dir.path(), &petsc).unwrap();
    let text = std::fs::read_to_string(dir.path().join("manifest.json")).unwrap();
    let m: Manifest = serde_json::from_str(&text).unwrap();
    assert_eq!(m, returned);
    assert_eq!(m.files.len(), qs.len() + 2);
    let on_disk: std::collections::BTreeSet<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "manifest.json")
        .collect();
    let listed: std::collections::BTreeSet<String> =
        m.files.iter().map(|f| f.file.clone()).collect();
    assert_eq!(on_disk, listed);
    let (nv, ne, nf) = (topo.n_vertices(), topo.n_edges(), topo.n_faces());
    let get = |f: &str| m.files.iter().find(|e| e.file == f).unwrap();
    let l = get("L.npz");
    assert_eq!(
        (l.shape.clone(), l.nnz, l.mass_kind.as_deref()),
        (vec![nv, nv], Some(nv + 2 * ne), None)
    );
    assert!(l.convention.contains("cotmatrix = -L"));
    assert_eq!(l.hodge_version, env!("CARGO_PKG_VERSION"));
    assert!(l.mesh.starts_with("icosphere:2"));
    assert_eq!(get("M.petsc").mass_kind.as_deref(), Some("circumcentric"));
    assert_eq!(get("M.petsc").format, ExportFormat::Petsc);
    assert_eq!(
        (get("d0.npz").shape.clone(), get("d0.npz").nnz),
        (vec![ne, nv], Some(2 * ne))
    );
    assert_eq!(get("d1.npz").shape, [nf, ne]);
    assert_eq!(
        (get("F.npy").shape.clone(), get("F.npy").dtype.as_str()),
        (vec![nf, 3], "int64")
    );
    assert_eq!(get("E.npy").shape, [ne, 2]);
    // A vector is (n,) as NumPy reads it, and a dense array has no nnz.
    assert_eq!(get("angle_defect.npy").shape, [nv]);
    assert_eq!(get("angle_defect.npy").nnz, None);
    assert_eq!(get("L.npz").degenerate_policy.as_deref(), Some("error"));
    assert!(m.convention.contains("positive semidefinite"));
}

#[test]
fn exported_arrays_are_the_mesh_and_the_defects() {
    let (loaded, topo, me) = ops_of("icosphere:2");
    let dir = tempfile::tempdir().unwrap();
    let qs = Quantity::parse_list("V,F,E,angle_defect,area").unwrap();
    export::export(
        &surface(&loaded),
        &qs,
        dir.path(),
        &ExportOptions::default(),
    )
    .unwrap();
    let rd = |n: &str| export::read_npy(&dir.path().join(n)).unwrap();
    let DenseData::Index(f) = rd("F.npy").data else {
        panic!()
    };
    let tri: Vec<i64> = loaded
        .mesh
        .triangles
        .iter()
        .flatten()
        .map(|&x| x as i64)
        .collect();
    assert_eq!(f, tri);
    let DenseData::Index(e) = rd("E.npy").data else {
        panic!()
    };
    assert!(e.chunks(2).all(|p| p[0] < p[1]));
    assert_eq!(e.len(), 2 * topo.n_edges());
    let DenseData::Real(d) = rd("angle_defect.npy").data else {
        panic!()
    };
    let sum: f64 = d.iter().sum();
    assert!(
        (sum - 4.0 * std::f64::consts::PI).abs() < 1e-12,
        "Gauss-Bonnet: {sum}"
    );
    let DenseData::Real(a) = rd("area.npy").data else {
        panic!()
    };
    let total: f64 = a.iter().sum();
    assert!((total - me.total_area()).abs() < 1e-12 * total);
}

#[test]
fn parse_list_and_errors() {
    assert_eq!(Quantity::parse_list("all").unwrap().len(), 26);
    assert_eq!(
        Quantity::parse_list("L, M,L").unwrap(),
        [Quantity::L, Quantity::M]
    );
    let e = Quantity::parse_list("L,lap").unwrap_err().to_string();
    assert!(e.contains("\"lap\"") && e.contains("star1_inv"), "{e}");
    let (loaded, _, _) = ops_of("icosphere:1");
    let dir = tempfile::tempdir().unwrap();
    let bad = ExportOptions {
        format: ExportFormat::Mtx,
        compress: true,
        ..Default::default()
    };
    assert!(export::export(&surface(&loaded), &[Quantity::L], dir.path(), &bad).is_err());
}

#[test]
fn compressed_npz_is_smaller_and_equal() {
    let (loaded, _, _) = ops_of("icosphere:3");
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let plain = ExportOptions::default();
    let comp = ExportOptions {
        compress: true,
        ..plain
    };
    export::export(&surface(&loaded), &[Quantity::D0], a.path(), &plain).unwrap();
    export::export(&surface(&loaded), &[Quantity::D0], b.path(), &comp).unwrap();
    let (pa, pb) = (a.path().join("d0.npz"), b.path().join("d0.npz"));
    assert!(std::fs::metadata(&pb).unwrap().len() < std::fs::metadata(&pa).unwrap().len() / 2);
    assert_same(
        &export::read_npz(&pa).unwrap(),
        &export::read_npz(&pb).unwrap(),
    );
}

#[test]
#[cfg(all(feature = "sprs", feature = "nalgebra"))]
fn conversions_round_trip_exactly() {
    let (loaded, topo, me) = ops_of("grid:6");
    let pattern = operators::LaplacianPattern::new(&topo);
    let mats = [
        operators::laplacian(&topo, &me),
        operators::d0(&topo),
        operators::d1(&topo),
        operators::star1(&topo, &me),
        operators::galerkin_mass(&topo, &me, &pattern),
        operators::star0(&loaded.mesh, &me, MassKind::Mixed),
    ];
    for m in &mats {
        let n = export::to_nalgebra_csc(m);
        assert_eq!(
            (n.nrows(), n.ncols(), n.nnz()),
            (m.nrows(), m.ncols(), m.val().len())
        );
        assert_same(&export::from_nalgebra_csc(&n), m);
        let s = export::to_sprs(m);
        assert_eq!(
            (s.rows(), s.cols(), s.nnz()),
            (m.nrows(), m.ncols(), m.val().len())
        );
        assert_same(&export::from_sprs(&s), m);
        // A CSR sprs matrix converts too.
        assert_same(&export::from_sprs(&s.to_csr()), m);
        // Entries agree with a dense copy.
        let d = dense(m);
        for (v, (i, j)) in s.iter() {
            assert_eq!(*v, d[i][j]);
        }
    }
    // d0: −1 at the tail, +1 at the head, seen through both crates.
    let d0 = export::to_sprs(&mats[1]);
    let [a, b] = topo.edges[3];
    assert_eq!(d0.get(3, a as usize), Some(&-1.0));
    assert_eq!(d0.get(3, b as usize), Some(&1.0));
    let n = export::to_nalgebra_csc(&mats[1]);
    let dense_n = nalgebra_sparse::convert::serial::convert_csc_dense(&n);
    assert_eq!(dense_n[(3, a as usize)], -1.0);
}

#[test]
#[cfg(all(feature = "sprs", feature = "nalgebra"))]
fn real_mesh_exports_read_back() {
    let Some(dir) = common::shared_meshes("real_mesh_exports_read_back") else {
        return;
    };
    let loaded = hodge::io::load(dir.join("spot.obj").to_str().unwrap()).unwrap();
    let topo = Topology::new(&loaded.mesh);
    let me = Measures::new(&loaded.mesh, DegeneratePolicy::Error).unwrap();
    let l = operators::laplacian(&topo, &me);
    let out = tempfile::tempdir().unwrap();
    for format in [ExportFormat::Npz, ExportFormat::Mtx, ExportFormat::Petsc] {
        let opts = ExportOptions {
            format,
            ..Default::default()
        };
        export::export(&surface(&loaded), &[Quantity::L], out.path(), &opts).unwrap();
    }
    assert_same(&export::read_npz(&out.path().join("L.npz")).unwrap(), &l);
    assert_same(&export::read_mtx(&out.path().join("L.mtx")).unwrap(), &l);
    let PetscObject::Mat(p) = export::read_petsc(&out.path().join("L.petsc")).unwrap() else {
        panic!()
    };
    assert_same(&p, &l);
}

#[test]
fn all_skips_an_inverse_star_that_does_not_exist_and_records_it() {
    // torus:32x16 has cotan weights that are exactly zero: ⋆1⁻¹ does not exist there.
    let (loaded, topo, me) = ops_of("torus:32x16");
    let w = operators::cotan_weights(&topo, &me);
    let first = w
        .iter()
        .position(|&x| x == 0.0)
        .expect("a zero cotan weight");
    let dir = tempfile::tempdir().unwrap();
    let all = Quantity::parse_requests("all").unwrap();
    assert_eq!(all.len(), Quantity::ALL.len());
    assert!(all.iter().all(|r| !r.required));
    let m = export::export_requests(
        &surface(&loaded),
        &all,
        dir.path(),
        &ExportOptions::default(),
    )
    .unwrap();
    // Delta2 = *2 d1 *1^-1 d1^T *2 needs star1_inv too: skipped for the same edge.
    assert_eq!(m.files.len(), Quantity::ALL.len() - 2);
    assert!(m.files.iter().all(|e| e.operator != "star1_inv"));
    assert_eq!(m.skipped.len(), 2, "{:?}", m.skipped);
    assert_eq!(m.skipped[1].operator, "Delta2");
    assert_eq!(m.skipped[1].reason, m.skipped[0].reason);
    let s = &m.skipped[0];
    assert_eq!(
        (s.operator.as_str(), s.file.as_str()),
        ("star1_inv", "star1_inv.npz")
    );
    assert_eq!(s.format, ExportFormat::Npz);
    assert!(
        s.reason
            .starts_with(&format!("edge {first} has diagonal entry 0")),
        "{}",
        s.reason
    );
    assert!(s.mesh.starts_with("torus:32x16"));
    assert!(!dir.path().join("star1_inv.npz").exists());
    let text = std::fs::read_to_string(dir.path().join("manifest.json")).unwrap();
    assert_eq!(serde_json::from_str::<Manifest>(&text).unwrap(), m);
    // A second format into the same folder adds its own skip; an export that does not ask
    // for star1_inv keeps both.
    let mtx = ExportOptions {
        format: ExportFormat::Mtx,
        ..Default::default()
    };
    let m = export::export_requests(&surface(&loaded), &all, dir.path(), &mtx).unwrap();
    assert_eq!(m.skipped.len(), 4);
    let forced = ExportOptions {
        force: true,
        ..Default::default()
    };
    let m = export::export(&surface(&loaded), &[Quantity::L], dir.path(), &forced).unwrap();
    let files: Vec<&str> = m.skipped.iter().map(|s| s.file.as_str()).collect();
    assert_eq!(
        files,
        ["star1_inv.npz", "Delta2.npz", "star1_inv.mtx", "Delta2.mtx"]
    );
    // Named explicitly (alone or next to `all`) it is an error naming the edge.
    let again = tempfile::tempdir().unwrap();
    for list in ["star1_inv", "all,star1_inv", "star1_inv,all"] {
        let r = Quantity::parse_requests(list).unwrap();
        assert!(
            r.iter()
                .any(|r| r.quantity == Quantity::Star1Inv && r.required)
        );
        let e = export::export_requests(
            &surface(&loaded),
            &r,
            again.path(),
            &ExportOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains(&format!("edge {first} ")), "{e}");
        assert_eq!(std::fs::read_dir(again.path()).unwrap().count(), 0);
    }
    // A manifest written before `skipped` existed still reads.
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    old.as_object_mut().unwrap().remove("skipped");
    let old: Manifest = serde_json::from_value(old).unwrap();
    assert!(old.skipped.is_empty());
}

#[test]
fn cli_export_all_notes_the_skip_and_explicit_star1_inv_fails() {
    let dir = tempfile::tempdir().unwrap();
    let run = |ops: &str, out: &Path| {
        common::hodge(&[
            "export",
            "torus:32x16",
            "--ops",
            ops,
            "-o",
            out.to_str().unwrap(),
        ])
    };
    let (_, topo, me) = ops_of("torus:32x16");
    let w = operators::cotan_weights(&topo, &me);
    let first = w
        .iter()
        .position(|&x| x == 0.0)
        .expect("a zero cotan weight");
    let out = dir.path().join("all");
    let o = run("all", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The notes (star1_inv and Delta2), then the summary.
    assert_eq!(err.lines().count(), 3, "{err}");
    assert!(
        err.lines().nth(2).unwrap().starts_with("hodge export: "),
        "{err}"
    );
    assert!(
        err.contains("star1_inv") && err.contains(&format!("edge {first} ")),
        "{err}"
    );
    let m: Manifest =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m.files.len(), Quantity::ALL.len() - 2);
    assert_eq!(m.skipped.len(), 2);
    assert!(!out.join("star1_inv.npz").exists());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().count(), Quantity::ALL.len() - 1, "{stdout}");
    // Named: exit 2, the edge named, nothing written.
    let out = dir.path().join("one");
    let o = run("L,star1_inv", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("edge {first} ")), "{err}");
    assert!(!out.join("L.npz").exists() && !out.join("manifest.json").exists());
}
