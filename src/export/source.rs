//! Computing the quantities: the mesh and what is derived from it once per export ([`Source`]),
//! and a computed quantity ready to write ([`Payload`]).

use super::{CscParts, DenseArray, Quantity};
use crate::curvature::{self, Curvature};
use crate::error::Result;
use crate::geometry::{DegeneratePolicy, Measures};
use crate::io::LoadedMesh;
use crate::operators::{self, LaplacianPattern, MassKind, SparseMatrix};
use crate::topology::Topology;

/// A computed quantity, ready to write.
#[derive(Debug, Clone)]
pub enum Payload {
    /// A sparse operator.
    Sparse(SparseMatrix),
    /// A dense array.
    Dense(DenseArray),
}

impl Payload {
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

/// The mesh and everything derived from it that the quantities need, built once per export.
pub struct Source<'a> {
    loaded: &'a LoadedMesh,
    topo: Topology,
    measures: Measures,
    mass: MassKind,
    pattern: std::cell::OnceCell<LaplacianPattern>,
    curvature: std::cell::OnceCell<Curvature>,
}

impl<'a> Source<'a> {
    /// Build topology and per-face measures of `loaded` with the given degenerate-face policy.
    ///
    /// # Errors
    /// [`Error::DegenerateFaces`](crate::Error::DegenerateFaces) under [`DegeneratePolicy::Error`] when a face has zero area.
    pub fn new(loaded: &'a LoadedMesh, mass: MassKind, policy: DegeneratePolicy) -> Result<Self> {
        Ok(Source {
            loaded,
            topo: Topology::new(&loaded.mesh),
            measures: Measures::new(&loaded.mesh, policy)?,
            mass,
            pattern: Default::default(),
            curvature: Default::default(),
        })
    }

    fn pattern(&self) -> &LaplacianPattern {
        self.pattern
            .get_or_init(|| LaplacianPattern::new(&self.topo))
    }

    fn curvature(&self) -> Result<&Curvature> {
        if let Some(c) = self.curvature.get() {
            return Ok(c);
        }
        let c = Curvature::compute(&self.loaded.mesh, &self.topo, &self.measures, self.mass)?;
        Ok(self.curvature.get_or_init(|| c))
    }

    /// Compute one quantity.
    ///
    /// # Errors
    /// [`Error::Numerical`](crate::Error::Numerical) for an inverse star with a zero diagonal entry (naming the element);
    /// [`Error::InvalidMesh`](crate::Error::InvalidMesh) for ⋆2 on a face of zero area; the curvature's errors for the
    /// curvature fields.
    pub fn compute(&self, q: Quantity) -> Result<Payload> {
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
    ) -> Result<std::result::Result<Payload, operators::NonInvertible>> {
        let mesh = &self.loaded.mesh;
        let (topo, me) = (&self.topo, &self.measures);
        let dense = Payload::Dense;
        let sparse = Payload::Sparse;
        Ok(Ok(match q {
            Quantity::L => sparse(self.pattern().assemble(&operators::cotan_weights(topo, me))),
            Quantity::M | Quantity::Star0 => sparse(operators::star0(mesh, me, self.mass)),
            Quantity::MGalerkin => sparse(operators::galerkin_mass(topo, me, self.pattern())),
            Quantity::D0 => sparse(operators::d0(topo)),
            Quantity::D1 => sparse(operators::d1(topo)),
            Quantity::Star1 => sparse(operators::star1(topo, me)),
            Quantity::Star2 => sparse(operators::star2(me)?),
            Quantity::Star0Inv | Quantity::Star1Inv | Quantity::Star2Inv => {
                // The diagonal to invert, its element kind, and the elements whose entry is
                // the pseudo-inverse's 0 (unreferenced vertices).
                let (d, what, free): (Vec<f64>, &str, &dyn Fn(usize) -> bool) = match q {
                    Quantity::Star0Inv => (
                        operators::mass_diagonal(mesh, me, self.mass),
                        "vertex",
                        &|i| !topo.is_referenced(i),
                    ),
                    Quantity::Star1Inv => (operators::cotan_weights(topo, me), "edge", &|_| false),
                    _ => (operators::star2_diagonal(me)?, "face", &|f| me.is_degenerate(f)),
                };
                match operators::try_invert_diagonal(&d, what, free) {
                    Ok(inv) => sparse(operators::diagonal(&inv)),
                    Err(e) => return Ok(Err(e)),
                }
            }
            Quantity::V => dense(DenseArray::from_rows(
                &mesh
                    .positions
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
            Quantity::F => dense(DenseArray::index_rows(&mesh.triangles)),
            Quantity::E => dense(DenseArray::index_rows(&topo.edges)),
            Quantity::Area => dense(DenseArray::vector(operators::mass_diagonal(
                mesh, me, self.mass,
            ))),
            Quantity::AngleDefect => {
                dense(DenseArray::vector(curvature::angle_defects(mesh, topo, me)))
            }
            Quantity::H => dense(DenseArray::vector(self.curvature()?.mean_curvature.clone())),
            Quantity::K => dense(DenseArray::vector(
                self.curvature()?.gaussian_curvature.clone(),
            )),
            Quantity::HN => dense(DenseArray::from_rows(
                &self
                    .curvature()?
                    .mean_curvature_normal()
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
            Quantity::Normals => dense(DenseArray::from_rows(
                &self
                    .curvature()?
                    .normals
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
        }))
    }

    /// A one-line description of the mesh for file headers: source and counts.
    pub fn mesh_line(&self) -> String {
        format!(
            "{} ({} vertices, {} edges, {} faces)",
            self.loaded.source,
            self.topo.n_vertices(),
            self.topo.n_edges(),
            self.topo.n_faces()
        )
    }
}
