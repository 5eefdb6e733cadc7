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
//! | [`whitney_mass1`] | the Whitney mass $M_1$ of 1-forms (E×E, positive definite on every mesh) |
//! | [`HodgeDecomposer`] | $\omega = d_0\alpha + M^{-1}d_1^\top\tilde\beta + \gamma$, M = $M_1$ or ⋆1 |
//! | [`harmonic_basis`] | 2g harmonic 1-forms per closed component (tree–cotree) |
//! | [`whitney_field`], [`integrate_face_field`] | 1-form ↔ per-face vector field |
//!
//! ## Inner products, signs and positivity
//! The decomposition and the harmonic forms are orthogonal in an inner product on 1-forms
//! ([`OneFormProduct`]). The default is the **Whitney** (Galerkin) mass matrix $M_1$,
//! $\int W_e\cdot W_{e'}$ over the Whitney forms: positive definite on every mesh, with
//! $d_0^\top M_1 d_0 = L$ exactly, so the decomposition and the harmonic basis work on real
//! meshes with obtuse triangles (spot, fertility) and right ones (the built-in `torus`).
//!
//! The **diagonal** DEC ⋆1 (the cotan weight per edge) is the other choice. It is **negative**
//! on an edge whose opposite angles sum to more than π (obtuse triangles on a mesh that is not
//! Delaunay) and zero for two right angles. Then the ⋆1 "inner product" on 1-forms is
//! indefinite (or degenerate), the weak Δ1 and Δ2 (built on ⋆1) may have negative
//! eigenvalues, the orthogonality of the decomposition holds for an indefinite form, and the
//! solves may fail. [`WeightSigns`] counts the signs (every result here carries it; the CLI
//! warns when the diagonal product is chosen); the remedy is the Whitney product or a Delaunay
//! mesh ([`crate::intrinsic`] has the intrinsic Delaunay Laplacian for functions; forms on its
//! edges are not built).
//!
//! What the two products share, on every mesh: $d_0^\top M_1 d_0 = d_0^\top\star_1 d_0 = L$,
//! and more, $d_0^\top M_1\eta = d_0^\top\star_1\eta$ for every closed η (on each triangle
//! a closed form is the differential of a linear function). So the exact part of a closed
//! form and the harmonic basis are the same for both. They differ on forms that are not
//! closed (the circulation around a triangle weighs differently), so the decomposition of a
//! general ω differs, on a Delaunay mesh too: the ⋆1 parts are ⋆1-orthogonal, the Whitney
//! parts $M_1$-orthogonal.

pub mod cotree;
mod decomposition;
mod harmonic;
mod hodge_laplacian;
mod whitney;

pub use cotree::TreeCotree;
pub use decomposition::{
    ExactSolver, HodgeDecomposer, HodgeDecomposition, OneFormMetric, OneFormProduct, star1_dot,
    star1_norm,
};
pub use harmonic::{HarmonicBasis, harmonic_basis};
pub use hodge_laplacian::{
    WeightSigns, hodge_laplacian1, hodge_laplacian1_pointwise, hodge_laplacian2,
    hodge_laplacian2_pointwise,
};
pub use whitney::{integrate_face_field, whitney_field, whitney_mass1};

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
