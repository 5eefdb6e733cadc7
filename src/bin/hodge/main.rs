//! The `hodge` command line: a thin layer over the library (parsing and printing only).

mod constraints;
mod curvature;
mod decompose;
mod export;
mod geodesic;
mod harmonic;
mod info;
mod interrupt;
mod report;
mod smooth;
mod solve;
mod spectrum;
mod steiner;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Large buffers on huge pages: the crate's memory policy (`hodge::memory`).
#[global_allocator]
static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;

const MESH_HELP: &str = "\
MESH is a file (.obj, .off, .ply, .stl) or a built-in surface:
  icosphere[:L]     unit sphere, icosahedron split 1:4 L times (default 3)
  torus[:NxM]       R = 2, r = 1, N x M grid in the (u, v) angles (default 64x32)
  cylinder[:NxM]    open cylinder, radius 1, height 1 (default 64x16)
  grid[:N]          unit square, N x N quads split (default 16), with boundary
  cube, tetrahedron, octahedron, icosahedron
Write ./torus for a file named `torus`.";

/// hodge: sparse discrete-exterior-calculus operators, curvature, flows and spectra for
/// triangle meshes.
///
/// Conventions: L = d0ᵀ ⋆1 d0 is positive semidefinite (libigl's cotmatrix is −L) and weak
/// (integrated); M⁻¹L is pointwise. Mean curvature is positive on a sphere with outward normals.
#[derive(Parser)]
#[command(name = "hodge", version, after_help = MESH_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Topology report: counts, boundary, components, genus, problems.
    Info(info::Args),
    /// Mean, Gaussian and principal curvature, Gauss–Bonnet check and mesh-quality diagnostics.
    Curvature(curvature::Args),
    /// Write operators and fields as Matrix Market, SciPy npz/npy or PETSc binary files.
    Export(export::Args),
    /// Steiner-volume check of curvature: predicted vs measured volume of the inflated solid.
    Steiner(steiner::Args),
    /// Screened Poisson (M + tL)u = Mf or Poisson Lu = M(f − f̄) solve; writes u as .npy.
    Solve(solve::Args),
    /// Curvature flows and smoothing (mcf, cmcf, laplacian, taubin).
    Smooth(smooth::Args),
    /// Smallest eigenpairs of L φ = λ M φ (shift-invert Lanczos).
    Spectrum(spectrum::Args),
    /// Geodesic distance from source vertices by the heat method (Crane et al. 2013).
    Geodesic(geodesic::Args),
    /// Hodge decomposition of a 1-form or per-face field: exact, coexact, harmonic parts.
    Decompose(decompose::Args),
    /// Basis of the harmonic 1-forms (2g per closed component), by tree-cotree.
    Harmonic(harmonic::Args),
}

fn main() -> ExitCode {
    interrupt::default_sigpipe();
    interrupt::install();
    let cli = Cli::parse();
    let (input, result) = match cli.command {
        Command::Info(a) => (a.mesh.clone(), info::run(a).map_err(report::Failure::from)),
        Command::Curvature(a) => (
            a.mesh.clone(),
            curvature::run(a).map_err(report::Failure::from),
        ),
        Command::Export(a) => (
            a.mesh.clone(),
            export::run(a).map_err(report::Failure::from),
        ),
        Command::Steiner(a) => (
            a.mesh.clone(),
            steiner::run(a).map_err(report::Failure::from),
        ),
        Command::Solve(a) => (a.mesh.clone(), solve::run(a).map_err(report::Failure::from)),
        Command::Smooth(a) => (a.mesh.clone(), smooth::run(a)),
        Command::Spectrum(a) => (
            a.mesh.clone(),
            spectrum::run(a).map_err(report::Failure::from),
        ),
        Command::Geodesic(a) => (
            a.mesh.clone(),
            geodesic::run(a).map_err(report::Failure::from),
        ),
        Command::Decompose(a) => (
            a.mesh.clone(),
            decompose::run(a).map_err(report::Failure::from),
        ),
        Command::Harmonic(a) => (
            a.mesh.clone(),
            harmonic::run(a).map_err(report::Failure::from),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // An error caused by the interruption (a file removed under a writer) is not reported.
        Err(_) if interrupt::requested() => interrupt::exit(),
        Err(e) => {
            eprintln!("hodge: error: {}", e.line(&input));
            ExitCode::from(2)
        }
    }
}
