//! # hodge: discrete exterior calculus on triangle meshes
//!
//! hodge builds the sparse operators of discrete exterior calculus (DEC) on a triangle mesh,
//! and the curvature, flows, spectra and exports built from them.
//!
//! The data flow, one way, is the module order: [`mesh`] and [`io`] (input) → [`topology`] →
//! [`geometry`] → [`operators`] → [`curvature`], [`steiner`], [`solve`], [`flow`], [`spectrum`],
//! [`geodesic`], [`forms`] → [`export`].
//!
//! [`Surface`] holds one mesh with its topology and measures and computes every operator, mass,
//! curvature and the symbolic Cholesky analysis of L's pattern on first use, once (it is what
//! Python's `hodge.Mesh` wraps).
//!
//! ## Conventions
//!
//! | quantity | convention |
//! |---|---|
//! | edges | stored once, oriented from the lower to the higher vertex index |
//! | d0 (E×V) | −1 at the tail, +1 at the head |
//! | d1 (F×E) | ±1 following each face's orientation (+1 when the face runs tail → head) |
//! | L (V×V) | $L = d_0^\top\star_1 d_0$, **positive semidefinite**: $L_{ij} = -w_{ij}$, $L_{ii} = \sum_j w_{ij}$, $w_{ij} = \tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})$ (one cotangent on a boundary edge). libigl's `cotmatrix` is $-L$. |
//! | weak vs pointwise | L is weak (integrated); $M^{-1}L$ is pointwise. Angle defects are integrated; K is pointwise. |
//! | mean curvature | $2HN = M^{-1}Lx$; H > 0 on a sphere with outward normals |
//!
//! ## Example
//!
//! ```
//! use hodge::{geometry::{Measures, DegeneratePolicy}, mesh::builtin::Builtin, operators, topology::Topology};
//!
//! let mesh = Builtin::Icosphere { level: 2 }.mesh();
//! let topo = Topology::new(&mesh);
//! let measures = Measures::new(&mesh, DegeneratePolicy::Error)?;
//! let l = operators::laplacian(&topo, &measures);
//! assert_eq!(l.nrows(), mesh.n_vertices());
//! // One-off assembly straight from positions (no topology): the same matrix, bit for bit.
//! let fast = operators::cotan_laplacian(&mesh, DegeneratePolicy::Error)?;
//! assert_eq!(fast.val(), l.val());
//! assert_eq!(topo.euler_characteristic(), 2);
//! # Ok::<(), hodge::Error>(())
//! ```
#![deny(missing_docs)]

pub mod curvature;
pub mod error;
pub mod export;
pub mod flow;
pub mod forms;
pub mod geodesic;
pub mod geometry;
pub mod intrinsic;
pub mod io;
pub mod memory;
pub mod mesh;
pub mod operators;
pub mod report;
pub(crate) mod slices;
pub mod solve;
pub mod spectrum;
pub mod steiner;
pub mod surface;
pub mod topology;

pub use error::{Error, Result};
pub use surface::Surface;
