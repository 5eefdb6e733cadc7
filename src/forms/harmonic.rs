//! A basis of the harmonic 1-forms of a closed orientable surface: the harmonic parts of the
//! tree–cotree cocycles ([`super::cotree`]).

use super::cotree::TreeCotree;
use super::decomposition::ExactSolver;
use super::hodge_laplacian::WeightSigns;
use crate::error::Result;
use crate::operators::SparseMatrix;
use crate::solve::CholeskyOptions;
use crate::topology::Topology;
use faer::Mat;

/// The harmonic 1-forms of a closed orientable mesh, from [`harmonic_basis`].
#[derive(Debug, Clone)]
pub struct HarmonicBasis {
    /// E×2g: column j is the harmonic part $\gamma_j = \eta_j - d_0\alpha_j$ of the cocycle
    /// $\eta_j$ of generator edge `generators[j]`. Not orthonormalised: the columns are the
    /// harmonic representatives of the cohomology basis dual to the tree–cotree generator
    /// loops.
    pub forms: Mat<f64>,
    /// The generator edges (tree–cotree), one per column.
    pub generators: Vec<usize>,
    /// The genus of each connected component, $g_c = (2 - \chi_c)/2$; the columns number
    /// $2\sum_c g_c$.
    pub genus: Vec<i64>,
    /// The ⋆1 sign count of the mesh (negative weights make "harmonic" relative to an
    /// indefinite form).
    pub weight_signs: WeightSigns,
}

/// The harmonic 1-forms of a closed orientable mesh: 2g per component of genus g.
///
/// Each tree–cotree cocycle η (closed, see [`super::cotree`]) has no coexact part ($d_1\eta =
/// 0$ makes $\tilde\beta = 0$), so its harmonic part is $\eta - d_0\alpha$ with $L\alpha =
/// d_0^\top\star_1\eta$, one solve with 2g right-hand sides on the crate's Poisson problem
/// ([`ExactSolver`]). The result is closed exactly up to rounding ($d_1 d_0 = 0$ and $d_1\eta =
/// 0$ in integers) and co-closed up to the solve ($d_0^\top\star_1\gamma = 0$). Only L is
/// factored: no ⋆1⁻¹, so zero cotan weights are fine (L must stay positive definite after
/// pinning; negative weights are counted in [`HarmonicBasis::weight_signs`]).
///
/// # Errors
/// [`crate::Error::Unsupported`] for a mesh with boundary, non-manifold or inconsistently
/// oriented elements (naming the first one); the errors of [`ExactSolver::new`].
pub fn harmonic_basis(
    topo: &Topology,
    d0: &SparseMatrix,
    weights: &[f64],
    options: CholeskyOptions,
) -> Result<HarmonicBasis> {
    let trees = TreeCotree::new(topo, d0)?;
    let eta = trees.cocycles(topo);
    let genus = topo
        .components()
        .iter()
        .map(|c| (2 - c.euler_characteristic()) / 2)
        .collect();
    let solver = ExactSolver::new(topo, d0, weights, options)?;
    let mut forms = eta.clone();
    if eta.ncols() > 0 {
        let alpha = solver.potential(eta.as_ref())?;
        forms -= solver.exact(alpha.as_ref());
    }
    Ok(HarmonicBasis {
        forms,
        generators: trees.generators,
        genus,
        weight_signs: solver.weight_signs(),
    })
}
