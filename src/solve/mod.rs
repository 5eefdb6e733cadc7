//! Sparse symmetric positive definite solvers on faer's sparse Cholesky.
//!
//! - [`SpdCholesky`]: $PAP^\top = LL^\top$ with a [`SymbolicAnalysis`] (fill-reducing ordering, elimination
//!   tree, supernodes) made once per sparsity pattern and a numeric factorisation refilled in
//!   place per set of values; solves many right-hand sides at once (e.g. the three coordinate
//!   columns of a flow step).
//! - [`ScreenedPoisson`]: $(M + tL)u = Mf$, $t > 0$ (backward Euler for the heat equation, one
//!   step of implicit mean curvature flow).
//! - [`Poisson`]: $Lu = M(f - \bar f)$, $u$ of zero mean per component.
//! - Fixed values (Dirichlet conditions) for both, by elimination:
//!   $A_{II}u_I = b_I - A_{IB}u_B$ with $A = M + tL$ or $L$ ([`ScreenedPoisson::with_fixed`],
//!   [`Poisson::with_fixed`], harmonic interpolation [`Poisson::harmonic`]); the reduced
//!   pattern is analysed once and reused for new values, new $t$ or new weights.
//! - Your own operator: any symmetric sparse L (V×V) with a diagonal mass
//!   ([`ScreenedPoisson::from_matrix`], [`Poisson::from_matrix`], checked by
//!   [`check_operator`]: size, finiteness, symmetry to [`SYMMETRY_TOLERANCE`], mass).
//!
//! L itself is singular (constants per component), so no type here factors it: the typed
//! systems need $t > 0$ and a positive mass, or pin one vertex per component. Handing L to
//! the general [`SpdCholesky`] gives [`crate::Error::NotPositiveDefinite`] (a non-positive or
//! rounding-level pivot, see [`CholeskyOptions::singular_tolerance`]).
//!
//! ## Which factorisation faer picks
//! faer chooses supernodal when the flop count per factor entry exceeds 40 (its
//! `SupernodalThreshold::AUTO`). With the default ordering on cotan Laplacians, icosphere:2 (162 vertices) is
//! factored simplicially, icosphere:5 (10,242 vertices) and spot subdivided to 375k and 1.5M
//! triangles supernodally (`tests/solve.rs::faer_choice_of_factorisation`, `benches/solve.rs`;
//! timings in BENCHMARKS.md). [`FactorKind`] forces either variant.
//!
//! ## Orderings
//! faer 0.24 offers AMD, the identity, or a permutation given to it. The default
//! [`Ordering::NestedDissection`] is hodge's own ([`nested_dissection`], George–Liu nested
//! dissection by breadth-first level structures on the pattern's graph): on spot subdivided to
//! 375k and 1.5M triangles it makes the symbolic analysis about 1.6× faster than faer's AMD
//! (the ordering itself costs about half of what AMD does) and, with 12–18% fewer factor
//! values and about 40% fewer flops, the numeric factorisation 1.3–1.5× faster (table at
//! [`Ordering::NestedDissection`]). [`Ordering::Amd`] remains available.
//!
//! ## After the ordering
//! faer computes the column counts of the factor by walking every row subtree, in
//! $O(\operatorname{nnz}(L))$; hodge computes the elimination tree and the column counts
//! itself (Liu; Gilbert–Ng–Peyton, $O(\operatorname{nnz}(A)\,\alpha(n))$) with 32-bit
//! indices and hands them to faer's supernodal (or simplicial) symbolic routine, and keeps
//! the map from $A$'s entries to the permuted triangle so that each numeric factorisation
//! gathers values instead of permuting $A$. At 1.5M triangles this cut the work after the
//! ordering from 228 to about 165 ms (one thread); tests check the tree and the counts
//! against faer's own and the 32-bit path against faer's 64-bit one, which remains the
//! fallback for factors beyond $2^{31}$ entries.
//!
//! ## Example
//! ```
//! use hodge::{geometry::{Measures, DegeneratePolicy}, mesh::builtin::Builtin, operators, topology::Topology};
//! use hodge::solve::{ScreenedPoisson, CholeskyOptions};
//! let mesh = Builtin::Icosphere { level: 3 }.mesh();
//! let topo = Topology::new(&mesh);
//! let meas = Measures::new(&mesh, DegeneratePolicy::Error)?;
//! let w = operators::cotan_weights(&topo, &meas);
//! let m = operators::mass_diagonal(&mesh, &meas, operators::MassKind::Mixed);
//! let sp = ScreenedPoisson::new(&topo, &w, &m, 0.1, CholeskyOptions::default())?;
//! // f = z is a degree-1 spherical harmonic: u ≈ z / (1 + 2t).
//! let f = faer::Mat::from_fn(mesh.n_vertices(), 1, |i, _| mesh.positions[i].z);
//! let u = sp.solve(f.as_ref())?;
//! let top = (0..mesh.n_vertices()).max_by(|&a, &b| f[(a, 0)].total_cmp(&f[(b, 0)])).unwrap();
//! assert!((u[(top, 0)] - 1.0 / 1.2).abs() < 1e-2);
//! # Ok::<(), hodge::Error>(())
//! ```

mod cholesky;
mod dirichlet;
mod ordering;
mod poisson;
pub(crate) use poisson::pin_identity;
mod symbolic;
mod trisolve;

pub(crate) use cholesky::Failure;
pub use cholesky::{CholeskyOptions, FactorKind, Ordering, SpdCholesky, SymbolicAnalysis};
pub(crate) use dirichlet::MatrixPattern;
pub use dirichlet::{SYMMETRY_TOLERANCE, check_fixed, check_operator};
pub use ordering::nested_dissection;
pub use poisson::{Poisson, ScreenedPoisson};
