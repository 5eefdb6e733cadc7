//! Export speed at about 1.5 M triangles (spot.obj split 1:4 four times), L and M together:
//! npz (stored), PETSc binary (the symmetric path `hodge export` takes for L and M) and
//! Matrix Market, each written atomically (temporary file,
//! fsync, rename) exactly as `hodge export` writes them.
//!
//! After the criterion groups, the same writes are timed (median of several runs) next to
//! SciPy's `scipy.sparse.save_npz(compressed=False)` on the same matrices, in the same run
//! (benches/export_scipy.py, with the Python of $HODGE_PYTHON, else the conformance venv in
//! target/, else python3), and the ratios printed. Skipped when the shared meshes are absent.

mod common;

use criterion::{Criterion, Throughput};
use hodge::export::{write_mtx_sparse, write_npz, write_petsc_mat_symmetric};
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::io::atomic::write_atomic;
use hodge::mesh::subdivide::midpoint_subdivide;
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::topology::Topology;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

fn meshes_dir() -> Option<PathBuf> {
    let dir = common::shared_meshes_dir();
    dir.join("spot.obj").is_file().then_some(dir)
}

fn matrices(dir: &Path) -> (SparseMatrix, SparseMatrix, usize) {
    let mut mesh = hodge::io::load(dir.join("spot.obj").to_str().unwrap())
        .unwrap()
        .mesh;
    for _ in 0..4 {
        mesh = midpoint_subdivide(&mesh, None);
    }
    let topo = Topology::new(&mesh);
    let me = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
    let l = operators::laplacian(&topo, &me);
    let m = operators::star0(&mesh, &me, MassKind::Mixed);
    (l, m, mesh.n_faces())
}

type Writer = fn(&Path, &SparseMatrix) -> hodge::Result<()>;

fn npz(p: &Path, m: &SparseMatrix) -> hodge::Result<()> {
    write_atomic(p, |w| write_npz(&mut *w, m, false, p))
}
fn petsc(p: &Path, m: &SparseMatrix) -> hodge::Result<()> {
    write_atomic(p, |w| write_petsc_mat_symmetric(w, m, p))
}
fn mtx(p: &Path, m: &SparseMatrix) -> hodge::Result<()> {
    write_atomic(p, |w| write_mtx_sparse(w, m, true, &["bench".into()], p))
}

const FORMATS: [(&str, &str, Writer); 3] = [
    ("npz", "npz", npz),
    ("petsc", "petsc", petsc),
    ("mtx", "mtx", mtx),
];

fn write_both(out: &Path, ext: &str, f: Writer, l: &SparseMatrix, m: &SparseMatrix) {
    f(&out.join(format!("L.{ext}")), l).unwrap();
    f(&out.join(format!("M.{ext}")), m).unwrap();
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn python() -> Option<PathBuf> {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/conformance-venv/bin/python");
    let candidates = std::env::var_os("HODGE_PYTHON")
        .map(PathBuf::from)
        .into_iter()
        .chain([venv, PathBuf::from("python3")]);
    candidates.into_iter().find(|p| {
        std::process::Command::new(p)
            .args(["-c", "import scipy.sparse"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

fn main() {
    let Some(dir) = meshes_dir() else {
        eprintln!("SKIPPED export bench: no shared meshes (set HODGE_MESHES)");
        return;
    };
    let (l, m, faces) = matrices(&dir);
    let nnz = l.val().len() + m.val().len();
    println!(
        "spot x4: {faces} triangles, L {}x{} with {} nonzeros, M {} nonzeros",
        l.nrows(),
        l.ncols(),
        l.val().len(),
        m.val().len()
    );
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-export");
    std::fs::create_dir_all(&out).unwrap();

    let mut c = Criterion::default().configure_from_args().sample_size(10);
    {
        let mut g = c.benchmark_group("export L+M, 1.5M triangles");
        g.throughput(Throughput::Elements(nnz as u64));
        for (name, ext, f) in FORMATS {
            g.bench_function(name, |b| b.iter(|| write_both(&out, ext, f, &l, &m)));
        }
        g.finish();
    }
    c.final_summary();

    // Same-run comparison with SciPy: wall time of writing L and M, median and minimum of
    // several runs (the minimum is the least disturbed by other work on the machine).
    const RUNS: usize = 7;
    let mut ours = Vec::new();
    for (name, ext, f) in FORMATS {
        let runs = if name == "mtx" { 3 } else { RUNS };
        let t: Vec<f64> = (0..runs)
            .map(|_| {
                let s = Instant::now();
                write_both(&out, ext, f, &l, &m);
                s.elapsed().as_secs_f64()
            })
            .collect();
        let bytes = std::fs::metadata(out.join(format!("L.{ext}")))
            .unwrap()
            .len()
            + std::fs::metadata(out.join(format!("M.{ext}")))
                .unwrap()
                .len();
        let min = t.iter().copied().fold(f64::INFINITY, f64::min);
        ours.push((name, median(t), min, bytes));
    }
    let Some(py) = python() else {
        println!("SciPy comparison SKIPPED: no Python with scipy (set HODGE_PYTHON)");
        return;
    };
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/export_scipy.py");
    let o = std::process::Command::new(&py)
        .arg(&script)
        .arg(&out)
        .arg(RUNS.to_string())
        .output()
        .expect("run the SciPy timing script");
    if !o.status.success() {
        println!(
            "SciPy comparison FAILED: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        return;
    }
    let text = String::from_utf8_lossy(&o.stdout);
    print!("{text}");
    let get = |key: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(' ')))
            .and_then(|v| v.trim().parse().ok())
            .expect("timing line")
    };
    let sp = (get("scipy_save_npz_s"), get("scipy_save_npz_s_min"));
    let sps = (
        get("scipy_save_npz_fsync_s"),
        get("scipy_save_npz_fsync_s_min"),
    );
    println!(
        "\nwriting L and M ({nnz} stored entries), wall time median / min of {RUNS} runs;\n\
         ratio = SciPy time / hodge time (>= 1: hodge at least as fast), median and min"
    );
    println!(
        "{:<30} {:>15} {:>7} {:>18} {:>22}",
        "writer", "s (med / min)", "MB", "vs save_npz", "vs save_npz+fsync"
    );
    println!(
        "{:<30} {:>7.3} / {:.3} {:>7} {:>18} {:>22}",
        "scipy save_npz (no fsync)", sp.0, sp.1, "", "1", ""
    );
    println!(
        "{:<30} {:>7.3} / {:.3} {:>7} {:>18} {:>22}",
        "scipy save_npz + fsync", sps.0, sps.1, "", "", "1"
    );
    for (name, med, min, bytes) in ours {
        println!(
            "{:<30} {:>7.3} / {:.3} {:>7.1} {:>10.2} / {:.2} {:>14.2} / {:.2}",
            format!("hodge {name} (atomic, fsync)"),
            med,
            min,
            bytes as f64 / 1e6,
            sp.0 / med,
            sp.1 / min,
            sps.0 / med,
            sps.1 / min
        );
    }
}
