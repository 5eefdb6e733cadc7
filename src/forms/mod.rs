//! Differential forms beyond functions: the Hodge Laplacians on 1- and 2-forms, the Hodge
//! decomposition of 1-forms, harmonic 1-forms and Whitney interpolation.
//!
//! A **1-form** is one value per edge: its integral along the edge from tail (lower vertex
//! index) to head, the orientation of d0. A 2-form is one value per face (integrated, the
//! orientation of d1); ⋆2 makes it pointwise. Everything here is built from the crate's d0, d1
//! and stars ([`crate::operators`], cached on [`Surface`](crate::Surface)).
//!
//! | item | what |
//! |---|---|
//! | [`hodge_laplacian1`] | weak $\Delta_1 = \star_1 d_0\star_0^{-1}d_0^\top\star_1 + d_1^\top\star_2 d_1$ (E×E, symmetric) |
//! | [`hodge_laplacian1_pointwise`] | $\star_1^{-1}\Delta_1 = d\delta + \delta d$ |
//! | [`hodge_laplacian2`] | weak $\Delta_2 = \star_2 d_1\star_1^{-1}d_1^\top\star_2$ (F×F, symmetric) |
//! | [`HodgeDecomposer`] | $\omega = d_0\alpha + \star_1^{-1}d_1^\top\tilde\beta + \gamma$ |
//! | [`harmonic_basis`] | 2g harmonic 1-forms per closed component (tree–cotree) |
//! | [`whitney_field`], [`integrate_face_field`] | 1-form ↔ per-face vector field |
//!
//! ## Signs and positivity
//! The weak Laplacians have the sign of L: positive semidefinite where ⋆0 and ⋆1 are
//! positive. ⋆1 is the cotan weight per edge, which is **negative** on an edge whose opposite
//! angles sum to more than π (obtuse triangles on a mesh that is not Delaunay) and zero for two
//! right angles. Then the ⋆1 "inner product" on 1-forms is indefinite (or degenerate), the
//! weak Δ1 and Δ2 may have negative eigenvalues, the orthogonality of the decomposition holds
//! for an indefinite form, and the solves may fail. [`WeightSigns`] counts the signs (every
//! result here carries it; the CLI warns); the remedy is a Delaunay mesh ([`crate::intrinsic`]
//! has the intrinsic Delaunay Laplacian for functions; forms on its edges are not built).

pub mod cotree;
mod decomposition;
mod harmonic;
mod hodge_laplacian;
mod whitney;

pub use cotree::TreeCotree;
pub use decomposition::{ExactSolver, HodgeDecomposer, HodgeDecomposition, star1_dot, star1_norm};
pub use harmonic::{HarmonicBasis, harmonic_basis};
pub use hodge_laplacian::{
    WeightSigns, hodge_laplacian1, hodge_laplacian1_pointwise, hodge_laplacian2,
    hodge_laplacian2_pointwise,
};
pub use whitney::{integrate_face_field, whitney_field};

/// Refuse a 1-form of a length other than `n_edges` or with a non-finite value (naming the
/// edge).
fn check_one_form(omega: &[f64], n_edges: usize) -> crate::Result<()> {
    if omega.len() != n_edges {
        return Err(crate::Error::arg(
            "omega",
            format!("has length {}, the mesh has {n_edges} edges", omega.len()),
        ));
    }
    if let Some(e) = omega.iter().position(|x| !x.is_finite()) {
        return Err(crate::Error::arg(
            "omega",
            format!("edge {e} has the non-finite value {}", omega[e]),
        ));
    }
    Ok(())
}
