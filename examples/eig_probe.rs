use hodge::mesh::builtin::Builtin;
use hodge::operators::MassKind;
use hodge::spectrum::{SpectrumOptions, laplacian_spectrum};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let level: u32 = a[1].parse().unwrap();
    let k: usize = a[2].parse().unwrap();
    let sub: usize = a[3].parse().unwrap();
    let tol: f64 = a[4].parse().unwrap();
    let mesh = Builtin::Icosphere { level }.mesh();
    let t = std::time::Instant::now();
    let s = laplacian_spectrum(&mesh, k, MassKind::Mixed, SpectrumOptions { subspace: sub, tolerance: tol, ..Default::default() });
    match s {
        Ok(s) => println!("{:?} {:.3?} maxres {:e}", t.elapsed(), &s.eigenvalues[k.saturating_sub(3)..], s.residuals.iter().cloned().fold(0.0, f64::max)),
        Err(e) => println!("{e}"),
    }
}
