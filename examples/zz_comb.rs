use hodge::topology::Topology;
use std::hint::black_box;
use std::time::Instant;
fn t<R>(name: &str, f: impl Fn() -> R) {
    let mut v = vec![];
    for _ in 0..7 {
        let s = Instant::now();
        black_box(f());
        v.push(s.elapsed().as_secs_f64() * 1e3);
    }
    v.sort_by(f64::total_cmp);
    println!("{name:24} min {:.2} med {:.2}", v[0], v[3]);
}
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mesh = hodge::io::load(&a[1]).unwrap().mesh;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let topo = Topology::new(&mesh);
    pool.install(|| {
        t("flat_angle_sums", || topo.flat_angle_sums());
        t("boundary_vertices", || topo.boundary_vertices());
        t("boundary_edges", || topo.boundary_edges());
        t("is_closed", || topo.is_closed());
        t("bounding_box", || mesh.bounding_box());
        t("count odd seq", || {
            (0..topo.n_edges())
                .filter(|&e| topo.edge_face_count(e) != 2)
                .count()
        });
        t("vec false nv", || vec![false; topo.n_vertices()]);
        t("vec nan nv", || vec![f64::NAN; topo.n_vertices()]);
    });
}
