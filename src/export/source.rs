//! Computing the quantities of an export from a [`Surface`] ([`Source`]), and a computed
//! quantity ready to write ([`Payload`]).
//!
//! Every sparse operator and every field comes from the surface's caches, so an export of
//! `L,M,M_galerkin` builds the topology, the measures, the cotan weights and L's pattern once,
//! and a caller that already asked the surface for L (Python's `m.laplacian()`, then
//! `m.export(...)`) does not assemble it again.

use super::{CscParts, DenseArray, Quantity};
use crate::error::Result;
use crate::intrinsic::LaplacianKind;
use crate::operators::{MassKind, NonInvertible, SparseMatrix};
use crate::surface::Surface;

/// A computed quantity, ready to write: sparse operators are borrowed from the surface's
/// cache, dense arrays are built for the file.
#[derive(Debug, Clone)]
pub enum Payload<'a> {
    /// A sparse operator.
    Sparse(&'a SparseMatrix),
    /// A dense array.
    Dense(DenseArray),
}

impl Payload<'_> {
    /// Rows and columns.
    pub(crate) fn shape(&self) -> [usize; 2] {
        match self {
            Payload::Sparse(m) => [m.nrows(), m.ncols()],
            Payload::Dense(a) => [a.rows, a.cols],
        }
    }
    /// Stored entries (a dense array's rows × columns).
    pub(crate) fn nnz(&self) -> usize {
        match self {
            Payload::Sparse(m) => CscParts::of(m).row_idx.len(),
            Payload::Dense(a) => a.rows * a.cols,
        }
    }
}

/// What an export computes its quantities from: a surface and the diagonal mass kind used
/// for M, ⋆0, ⋆0⁻¹, `area` and the pointwise curvatures.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    surface: &'a Surface,
    mass: MassKind,
}

/// Rows of 3-vectors as a V×3 dense array.
fn rows3(v: &[glam::DVec3]) -> DenseArray {
    DenseArray::from_rows(&v.iter().map(|p| p.to_array()).collect::<Vec<_>>())
}

impl<'a> Source<'a> {
    /// The quantities of `surface` with the mass `mass`.
    pub fn new(surface: &'a Surface, mass: MassKind) -> Self {
        Source { surface, mass }
    }

    /// Compute one quantity.
    ///
    /// # Errors
    /// [`Error::Numerical`](crate::Error::Numerical) for an inverse star with a zero diagonal
    /// entry (naming the element); the curvature's errors for the curvature fields.
    pub fn compute(&self, q: Quantity) -> Result<Payload<'a>> {
        Ok(self.try_compute(q)??)
    }

    /// Compute one quantity, or say why it is not defined on this mesh: `Ok(Err(_))` for an
    /// inverse star with no inverse, naming its first zero (or non-finite) diagonal entry.
    ///
    /// # Errors
    /// As [`Source::compute`], except for the inverse stars' missing inverse.
    pub fn try_compute(
        &self,
        q: Quantity,
    ) -> Result<std::result::Result<Payload<'a>, NonInvertible>> {
        let s = self.surface;
        let mesh = s.mesh();
        let sparse = Payload::Sparse;
        let dense = Payload::Dense;
        let inverse = |r: std::result::Result<&'a SparseMatrix, NonInvertible>| r.map(sparse);
        Ok(match q {
            Quantity::L => Ok(sparse(s.laplacian())),
            Quantity::M | Quantity::Star0 => Ok(sparse(s.star0(self.mass))),
            Quantity::MGalerkin => Ok(sparse(s.galerkin_mass())),
            Quantity::D0 => Ok(sparse(s.d0())),
            Quantity::D1 => Ok(sparse(s.d1())),
            Quantity::Star1 => Ok(sparse(s.star1())),
            Quantity::Star2 => Ok(sparse(s.star2()?)),
            Quantity::Star0Inv => inverse(s.star0_inv(self.mass)),
            Quantity::Star1Inv => inverse(s.star1_inv()),
            Quantity::Star2Inv => Ok(sparse(s.star2_inv()?)),
            Quantity::V => Ok(dense(rows3(&mesh.positions))),
            Quantity::F => Ok(dense(DenseArray::index_rows(&mesh.triangles))),
            Quantity::E => Ok(dense(DenseArray::index_rows(&s.topology().edges))),
            Quantity::Area => Ok(dense(DenseArray::vector(
                s.mass_diagonal(self.mass).to_vec(),
            ))),
            Quantity::AngleDefect => Ok(dense(DenseArray::vector(s.angle_defects().to_vec()))),
            Quantity::H => Ok(dense(DenseArray::vector(
                s.curvature(self.mass)?.mean_curvature.clone(),
            ))),
            Quantity::K => Ok(dense(DenseArray::vector(
                s.curvature(self.mass)?.gaussian_curvature.clone(),
            ))),
            Quantity::HN => Ok(dense(rows3(
                &s.curvature(self.mass)?.mean_curvature_normal(),
            ))),
            Quantity::Normals => Ok(dense(rows3(&s.curvature(self.mass)?.normals))),
            Quantity::G => Ok(sparse(s.gradient())),
            Quantity::D => Ok(sparse(s.divergence())),
            Quantity::FaceArea => Ok(dense(DenseArray::vector(s.face_areas().to_vec()))),
            Quantity::FaceNormal => Ok(dense(rows3(s.face_normals()))),
            Quantity::Delta1 => match s.star0_inv(self.mass) {
                Err(e) => Err(e),
                Ok(_) => Ok(sparse(s.hodge_laplacian1(self.mass)?)),
            },
            Quantity::Delta2 => match s.star1_inv() {
                Err(e) => Err(e),
                Ok(_) => Ok(sparse(s.hodge_laplacian2()?)),
            },
            Quantity::LIdt => Ok(sparse(&s.intrinsic_delaunay()?.laplacian)),
            Quantity::MIdt => Ok(sparse(&s.intrinsic_delaunay()?.mass_matrix)),
            Quantity::LRobust => Ok(sparse(&s.robust_laplacian()?.laplacian)),
            Quantity::MRobust => Ok(sparse(&s.robust_laplacian()?.mass_matrix)),
        })
    }

    /// Compute `q` as an export under the Laplacian `kind` writes it ([`Quantity::under`]): L
    /// is that kind's L, and M and ⋆0 are its mass of this source's kind on the intrinsic
    /// triangles ([`IntrinsicLaplacian::mass_matrix_of`](crate::intrinsic::IntrinsicLaplacian::mass_matrix_of));
    /// the rest as [`Source::try_compute`].
    ///
    /// # Errors
    /// As [`Quantity::under`] and [`Source::try_compute`].
    pub fn try_compute_under(
        &self,
        q: Quantity,
        kind: LaplacianKind,
    ) -> Result<std::result::Result<Payload<'a>, NonInvertible>> {
        let computed = q.under(kind)?;
        if computed != q
            && matches!(computed, Quantity::MIdt | Quantity::MRobust)
            && let Some(i) = self.surface.intrinsic(kind)?
        {
            return Ok(Ok(Payload::Sparse(i.mass_matrix_of(self.mass))));
        }
        self.try_compute(computed)
    }

    /// A one-line description of the mesh for file headers: source and counts.
    pub fn mesh_line(&self) -> String {
        let mesh = self.surface.mesh();
        format!(
            "{} ({} vertices, {} edges, {} faces)",
            self.surface.loaded().source,
            mesh.n_vertices(),
            self.surface.n_edges(),
            mesh.n_faces()
        )
    }
}
