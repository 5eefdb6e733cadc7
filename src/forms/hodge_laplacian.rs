//! The Hodge Laplacians on 1-forms and 2-forms, weak and pointwise, and the sign count of ⋆1
//! that says whether they are semidefinite.

use crate::operators::SparseMatrix;
use faer::Par;
use faer::sparse::linalg::matmul::sparse_sparse_matmul;

/// `a · b` for sparse matrices (faer's sparse product, sequential).
///
/// # Panics
/// If the shapes do not match, or on allocation failure (as the crate's other assemblies).
pub(crate) fn product(a: &SparseMatrix, b: &SparseMatrix) -> SparseMatrix {
    sparse_sparse_matmul(a.as_ref(), b.as_ref(), 1.0, Par::Seq).expect("allocation")
}

/// `aᵀ` column-compressed.
pub(crate) fn transpose(a: &SparseMatrix) -> SparseMatrix {
    a.as_ref().transpose().to_col_major().expect("allocation")
}

/// `a + b` for sparse matrices of one shape.
pub(crate) fn sum(a: &SparseMatrix, b: &SparseMatrix) -> SparseMatrix {
    faer::sparse::ops::add(a.as_ref(), b.as_ref()).expect("allocation")
}

/// $(A + A^\top)/2$: exactly symmetric in floating point (the sparse products above round
/// $(a_i m) a_j$ and $(a_j m) a_i$ differently), as the symmetric writers require.
fn symmetrize(a: SparseMatrix) -> SparseMatrix {
    let mut s = sum(&a, &transpose(&a));
    for v in s.val_mut() {
        *v *= 0.5;
    }
    s
}

/// How many cotan weights (entries of ⋆1) are negative, zero or positive.
///
/// Where every weight is positive, ⋆1 is an inner product on 1-forms and the weak Hodge
/// Laplacians are positive semidefinite. A negative weight (an edge whose two opposite angles
/// sum to more than π: obtuse triangles on a non-Delaunay mesh) makes the ⋆1 "inner product"
/// indefinite, and with it the Hodge Laplacians and the decomposition's orthogonality; a zero
/// weight (two right angles, as on the built-in `torus` whose quads split into right triangles)
/// leaves ⋆1 singular, so that ⋆1⁻¹ (the pointwise Laplacians, the coexact solve) is not
/// defined. The remedy is a Delaunay mesh (edge flips). hodge's intrinsic Delaunay
/// triangulation ([`crate::intrinsic`]) gives nonnegative weights for functions, but forms on
/// its intrinsic edges are not built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WeightSigns {
    /// Edges with a negative cotan weight.
    pub negative: usize,
    /// Edges with a zero cotan weight.
    pub zero: usize,
    /// Edges with a positive cotan weight.
    pub positive: usize,
}

impl WeightSigns {
    /// Count the signs of `weights` (the cotan weights, the diagonal of ⋆1).
    pub fn of(weights: &[f64]) -> WeightSigns {
        let mut s = WeightSigns::default();
        for &w in weights {
            if w < 0.0 {
                s.negative += 1;
            } else if w == 0.0 {
                s.zero += 1;
            } else {
                s.positive += 1;
            }
        }
        s
    }

    /// Whether every weight is positive (⋆1 is an inner product).
    pub fn is_positive(&self) -> bool {
        self.negative == 0 && self.zero == 0
    }

    /// A one-line warning when some weight is not positive, `None` otherwise.
    pub fn warning(&self) -> Option<String> {
        (!self.is_positive()).then(|| {
            format!(
                "⋆1 has {} negative and {} zero cotan weights (obtuse or right triangles): the ⋆1 inner product on 1-forms is {}; use the Whitney inner product, or a Delaunay mesh (forms on the intrinsic Delaunay triangulation are not built)",
                self.negative,
                self.zero,
                if self.negative > 0 { "indefinite" } else { "degenerate" }
            )
        })
    }
}

/// The weak Hodge Laplacian on 1-forms (E×E, exactly symmetric):
/// $\Delta_1 = \star_1 d_0 \star_0^{-1} d_0^\top \star_1 + d_1^\top \star_2 d_1$.
///
/// The first term is $\star_1 d\delta$, the second $\star_1\delta d$ (with $\delta_1 =
/// \star_0^{-1}d_0^\top\star_1$ and $\delta_2 = \star_1^{-1}d_1^\top\star_2$), so that
/// $\omega^\top\Delta_1\omega = \|d_0^\top\star_1\omega\|^2_{\star_0^{-1}} + \|d_1\omega\|^2_{\star_2}$:
/// positive semidefinite (the sign of L, the opposite of the analyst's $-\Delta$ being
/// negative) when ⋆0 and ⋆1 are positive, with null space the harmonic 1-forms (dimension 2g on
/// a closed orientable surface of genus g). It is **weak** (integrated): it maps a primal
/// 1-form to a dual 1-form; the pointwise operator is $\star_1^{-1}\Delta_1$
/// ([`hodge_laplacian1_pointwise`]). ⋆0 is the diagonal mass of the caller's choice (the
/// Surface methods take a [`MassKind`](crate::operators::MassKind)); a negative ⋆1 entry (see
/// [`WeightSigns`]) or a negative circumcentric mass makes it indefinite.
///
/// Arguments are the crate's operators: `d0` (E×V), `d1` (F×E), `star0_inv` (V×V), `star1`
/// (E×E), `star2` (F×F).
///
/// # Panics
/// On shapes that do not match, or allocation failure.
pub fn hodge_laplacian1(
    d0: &SparseMatrix,
    d1: &SparseMatrix,
    star0_inv: &SparseMatrix,
    star1: &SparseMatrix,
    star2: &SparseMatrix,
) -> SparseMatrix {
    let s1d0 = product(star1, d0);
    let down = product(&product(&s1d0, star0_inv), &transpose(&s1d0));
    let up = product(&product(&transpose(d1), star2), d1);
    symmetrize(sum(&down, &up))
}

/// The pointwise Hodge Laplacian on 1-forms, $\star_1^{-1}\Delta_1$ (E×E, not symmetric):
/// $d_0\star_0^{-1}d_0^\top\star_1 + \star_1^{-1}d_1^\top\star_2 d_1 = d\delta + \delta d$ on
/// primal 1-forms. `weak` is [`hodge_laplacian1`]'s matrix.
pub fn hodge_laplacian1_pointwise(star1_inv: &SparseMatrix, weak: &SparseMatrix) -> SparseMatrix {
    product(star1_inv, weak)
}

/// The weak Hodge Laplacian on 2-forms (F×F, symmetric): $\Delta_2 = \star_2 d_1
/// \star_1^{-1} d_1^\top \star_2$ (the $\delta d$ term vanishes on 2-forms of a surface).
/// $\beta^\top\Delta_2\beta = \|d_1^\top\star_2\beta\|^2_{\star_1^{-1}}$: positive
/// semidefinite when ⋆1 is positive, with the constants of each closed component in its null
/// space. Weak: it maps a primal (integrated) 2-form to a dual 0-form; the pointwise operator
/// is $\star_2^{-1}\Delta_2 = d_1\star_1^{-1}d_1^\top\star_2$ ([`hodge_laplacian2_pointwise`]).
/// Needs ⋆1⁻¹: not defined where a cotan weight is zero.
pub fn hodge_laplacian2(
    d1: &SparseMatrix,
    star1_inv: &SparseMatrix,
    star2: &SparseMatrix,
) -> SparseMatrix {
    let s2d1 = product(star2, d1);
    symmetrize(product(&product(&s2d1, star1_inv), &transpose(&s2d1)))
}

/// The pointwise Hodge Laplacian on 2-forms, $\star_2^{-1}\Delta_2 = d_1\star_1^{-1}d_1^\top
/// \star_2$ (F×F). `weak` is [`hodge_laplacian2`]'s matrix.
pub fn hodge_laplacian2_pointwise(star2_inv: &SparseMatrix, weak: &SparseMatrix) -> SparseMatrix {
    product(star2_inv, weak)
}
