//! Mass matrices: the diagonal (lumped) kinds and the full linear-FEM (Galerkin) mass.

use super::{LaplacianPattern, SparseMatrix, csc_from_parts};
use crate::geometry::scatter::scatter_corners;
use crate::geometry::{DegeneratePolicy, FaceAreas, Measures, triangle};
use crate::mesh::TriMesh;
use crate::topology::Topology;
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// The kind of diagonal mass matrix (vertex dual area, ⋆0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MassKind {
    /// $A_i = \sum_{f\ni i} A_f/3$: positive, sums to the area, does *not* converge pointwise
    /// (on the icosphere the curvature error stays near 0.15 at every level).
    Barycentric,
    /// The signed circumcentric dual-cell areas DEC defines,
    /// $A_i = \tfrac18\sum (\lvert e_{ij}\rvert^2 \cot\theta_k + \lvert e_{ik}\rvert^2\cot\theta_j)$;
    /// negative contributions from obtuse triangles, possibly negative $A_i$.
    Circumcentric,
    /// Meyer et al.'s mixed Voronoi areas (libigl's VORONOI): circumcentric on non-obtuse
    /// triangles, A/2 to an obtuse corner and A/4 to the others. Positive. The default.
    #[default]
    Mixed,
}

impl MassKind {
    /// All kinds, in the order they are documented.
    pub const ALL: [MassKind; 3] = [
        MassKind::Barycentric,
        MassKind::Circumcentric,
        MassKind::Mixed,
    ];

    /// The names [`FromStr`] takes (besides the alias `voronoi` for mixed), in [`MassKind::ALL`]
    /// order.
    pub const NAMES: &'static [&'static str] = &["barycentric", "circumcentric", "mixed"];

    /// The name used on the command line and in export headers.
    pub fn name(&self) -> &'static str {
        match self {
            MassKind::Barycentric => "barycentric",
            MassKind::Circumcentric => "circumcentric",
            MassKind::Mixed => "mixed",
        }
    }
}

impl fmt::Display for MassKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MassKind {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "barycentric" => Ok(MassKind::Barycentric),
            "circumcentric" => Ok(MassKind::Circumcentric),
            "mixed" | "voronoi" => Ok(MassKind::Mixed),
            _ => Err(crate::Error::arg(
                "mass",
                format!("unknown mass kind {s:?} (expected barycentric, circumcentric or mixed)"),
            )),
        }
    }
}

/// The diagonal of the mass matrix of the given kind (length V; zero at unreferenced vertices
/// and, with [`DegeneratePolicy::Drop`], for dropped faces' shares).
///
/// The sum over vertices is the total area for every kind (the circumcentric shares of one
/// triangle sum to its area). With [`DegeneratePolicy::Clamp`] a degenerate face gives a third
/// of its (tiny) area to each corner for every kind, since its circumcentre is at infinity.
///
/// Computed in parallel; each vertex sums its faces in face order, so the result does not
/// depend on the number of threads.
///
/// The cotangents are `measures`' own (which may be intrinsic); [`crate::Surface::mass_diagonal`]
/// recomputes them from the mesh instead (the same bits for [`Measures::new`]'s).
pub fn mass_diagonal(mesh: &TriMesh, measures: &Measures, kind: MassKind) -> Vec<f64> {
    scatter_corners(mesh.n_vertices(), &mesh.triangles, |f| {
        mass_shares_with(
            measures,
            kind,
            f,
            || triangle::edge_lengths_squared(&mesh.corners(f)),
            || measures.cotangents[f],
        )
    })
}

/// [`mass_diagonal`] with each face's cotangents recomputed from `mesh`
/// ([`FaceAreas::cotangents`]) rather than read from a table: the same bits as
/// [`mass_diagonal`] of [`Measures::new`]`(mesh, areas.policy)`.
pub(crate) fn mass_diagonal_of_positions(
    mesh: &TriMesh,
    areas: &FaceAreas,
    kind: MassKind,
) -> Vec<f64> {
    scatter_corners(mesh.n_vertices(), &mesh.triangles, |f| {
        mass_shares_with(
            areas,
            kind,
            f,
            || triangle::edge_lengths_squared(&mesh.corners(f)),
            || areas.cotangents(mesh, f),
        )
    })
}

/// Whether face `f` is degenerate and kept with clamped cotangents.
#[inline]
fn is_clamped_degenerate(measures: &FaceAreas, f: usize) -> bool {
    matches!(measures.policy, DegeneratePolicy::Clamp(_))
        && measures.degenerate_faces.binary_search(&(f as u32)).is_ok()
}

/// The shares of face `f`'s area that the mass of the given kind gives its three corners, with
/// the face's squared edge lengths supplied by `l2` and its cotangents by `cot` (each called at
/// most once, only by the kinds that need them).
#[inline]
pub(crate) fn mass_shares_with(
    measures: &FaceAreas,
    kind: MassKind,
    f: usize,
    l2: impl FnOnce() -> [f64; 3],
    cot: impl FnOnce() -> [f64; 3],
) -> [f64; 3] {
    let area = 0.5 * measures.double_areas[f];
    match kind {
        MassKind::Barycentric => [area / 3.0; 3],
        MassKind::Circumcentric | MassKind::Mixed => {
            let cot = cot();
            if area == 0.0 && cot == [0.0; 3] {
                [0.0; 3] // a dropped degenerate face
            } else if is_clamped_degenerate(measures, f) {
                // The circumcentre of a degenerate triangle is at infinity: clamped cotangents
                // would give arbitrary (even negative) shares of a zero area. Split the area.
                [area / 3.0; 3]
            } else {
                let l2 = l2();
                if kind == MassKind::Mixed {
                    triangle::mixed_shares(cot, l2, area)
                } else {
                    triangle::circumcentric_shares(cot, l2)
                }
            }
        }
    }
}

/// The full linear-FEM (Galerkin) mass matrix (V×V, symmetric positive definite on referenced
/// vertices): $M_{ij} = \sum_{f \ni ij} A_f/12$, $M_{ii} = \sum_{f\ni i} A_f/6$. Its row sums
/// are the barycentric areas. On the same pattern as L.
pub fn galerkin_mass(
    topo: &Topology,
    measures: &FaceAreas,
    pattern: &LaplacianPattern,
) -> SparseMatrix {
    let off: Vec<f64> = (0..topo.n_edges())
        .into_par_iter()
        .map(|e| {
            topo.edge_half_edges(e)
                .iter()
                .map(|&h| measures.double_areas[(h / 3) as usize] / 24.0)
                .sum()
        })
        .collect();
    // The pattern puts −off_e off the diagonal and Σ_{e∋j} off_e on it. The diagonal is already
    // right (each face meets vertex j in two edges: 2·A/12 = A/6); flip the off-diagonal sign.
    let l = pattern.assemble(&off);
    let (sym, vals) = l.parts();
    let col_ptr = sym.col_ptr().to_vec();
    let row_idx = sym.row_idx().to_vec();
    let mut values = vals.to_vec();
    for j in 0..pattern.dim() {
        for p in col_ptr[j]..col_ptr[j + 1] {
            values[p] = if row_idx[p] == j { vals[p] } else { -vals[p] };
        }
    }
    csc_from_parts(pattern.dim(), pattern.dim(), col_ptr, row_idx, values)
}
