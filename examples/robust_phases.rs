//! Where the robust Laplacian's time goes (issue 18): `robust_phases <mesh>` times
//! `intrinsic::robust_laplacian` whole, then its steps one by one on the same mesh (read,
//! topology, the measures the CLI's surface builds, lengths with mollification, the one-sheet
//! triangulation or with `COVER=1` the whole tufted cover, the degenerate check, the flips, L
//! (and the least of 7 more assemblies), M). Run as
//! `RAYON_NUM_THREADS=1 target/release/examples/robust_phases spot_s4.obj`.
use hodge::intrinsic::{delaunay, laplacian, mass, mollify, tufted};
use std::hint::black_box;
use std::time::Instant;

/// The `hodge` binary's allocator, so that the phases are timed as the CLI runs them.
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;
fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let t = Instant::now();
    let loaded = hodge::io::load(&path).unwrap();
    let read = ms(t);
    let mesh = &loaded.mesh;
    let t = Instant::now();
    let topo = hodge::topology::Topology::new(mesh);
    let top = ms(t);
    let t = Instant::now();
    let m = hodge::geometry::Measures::new(mesh, hodge::geometry::DegeneratePolicy::Error).unwrap();
    let meas = ms(t);
    black_box(&m);
    let t = Instant::now();
    let mut lengths = tufted::edge_lengths(mesh, &topo);
    let eps = mollify::mollify_epsilon(&lengths, topo.face_edges(), 1e-5);
    for l in &mut lengths {
        *l += eps;
    }
    let len = ms(t);
    let t = Instant::now();
    let mut tri = if std::env::var("COVER").is_ok() {
        tufted::tufted_cover(mesh, &topo, &lengths)
    } else {
        tufted::mesh_triangulation(mesh, &topo, &lengths)
    };
    let cover = ms(t);
    let t = Instant::now();
    let bad = tri.degenerate_faces();
    let degen = ms(t);
    let t = Instant::now();
    let n = delaunay::flip_to_delaunay(&mut tri, 1e-6).unwrap();
    let flips = ms(t);
    let t = Instant::now();
    let l = laplacian::laplacian(&tri, 0.5);
    let lap = ms(t);
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t = Instant::now();
        black_box(laplacian::laplacian(&tri, 0.5));
        best = best.min(ms(t));
    }
    println!("L min of 7: {best:.1} ms");
    let t = Instant::now();
    let mm = mass::barycentric_mass(&tri, 0.5);
    let mass = ms(t);
    black_box((&l, &mm, &bad));
    let t = Instant::now();
    let r = hodge::intrinsic::robust_laplacian(mesh, &topo, 1e-5).unwrap();
    let whole = ms(t);
    black_box(&r);
    println!(
        "robust_laplacian (one sheet: {}) {whole:.0} ms, {} flips",
        r.scale == 1.0,
        r.n_flips
    );
    println!(
        "read {read:.0} topo {top:.0} measures {meas:.0} lengths {len:.0} cover {cover:.0} degen {degen:.0} flips {flips:.0} ({n}) L {lap:.0} M {mass:.0}"
    );
}
