//! A basis of the harmonic 1-forms of a closed orientable surface: the harmonic parts of the
//! tree–cotree cocycles ([`super::cotree`]).

use super::cotree::{TreeCotree, check_mesh};
use super::decomposition::{ExactSolver, OneFormMetric, OneFormProduct};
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
    /// loops (period 1 on their own loop, 0 on the others, for either inner product).
    pub forms: Mat<f64>,
    /// The generator edges (tree–cotree), one per column.
    pub generators: Vec<usize>,
    /// The genus of each connected component, $g_c = (2 - \chi_c)/2$; the columns number
    /// $2\sum_c g_c$.
    pub genus: Vec<i64>,
    /// The inner product the forms are co-closed in.
    pub product: OneFormProduct,
    /// The ⋆1 sign count of the mesh (with the diagonal inner product, negative weights make
    /// "harmonic" relative to an indefinite form).
    pub weight_signs: WeightSigns,
}

/// The harmonic 1-forms of a closed orientable mesh: 2g per component of genus g, harmonic in
/// the inner product `metric` (M: the Whitney $M_1$, positive definite on every mesh, or the
/// diagonal ⋆1).
///
/// Each tree–cotree cocycle η (closed, see [`super::cotree`]) is made co-closed,
/// $\gamma = \eta - d_0\alpha$ with $L\alpha = d_0^\top M\eta$: one solve with 2g right-hand sides on the
/// crate's Poisson problem ([`ExactSolver`]; $d_0^\top M d_0 = L$ for both choices). The
/// result is closed exactly up to rounding ($d_1 d_0 = 0$ and $d_1\eta = 0$ in integers) and
/// co-closed up to the solve ($d_0^\top M\gamma = 0$). Only L is factored: no inverse of M.
/// The two inner products give the same forms on every mesh: on each triangle a closed form
/// is the differential of a linear function, where both give L, so $d_0^\top M_1\eta =
/// d_0^\top\star_1\eta$ for every closed η (tested on obtuse meshes).
///
/// # Errors
/// [`crate::Error::Unsupported`] for a mesh with boundary, non-manifold or inconsistently
/// oriented elements (naming the first one); the errors of [`ExactSolver::new`].
pub fn harmonic_basis(
    topo: &Topology,
    d0: &SparseMatrix,
    weights: &[f64],
    metric: OneFormMetric,
    options: CholeskyOptions,
) -> Result<HarmonicBasis> {
    check_mesh(topo, "harmonic 1-forms", true)?;
    let trees = TreeCotree::new(topo, d0)?;
    let eta = trees.cocycles(topo);
    let genus = topo
        .components()
        .iter()
        .map(|c| (2 - c.euler_characteristic()) / 2)
        .collect();
    let product = metric.kind();
    let solver = ExactSolver::new(topo, d0, weights, metric, options)?;
    let forms = solver.co_closed(&eta)?;
    Ok(HarmonicBasis {
        forms,
        generators: trees.generators,
        genus,
        product,
        weight_signs: solver.weight_signs(),
    })
}
