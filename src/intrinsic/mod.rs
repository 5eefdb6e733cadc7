//! Intrinsic Laplacians: the Laplacian of the intrinsic Delaunay triangulation, and the robust
//! (tufted, mollified) Laplacian of Sharp and Crane 2020, "A Laplacian for Nonmanifold Triangle
//! Meshes" (robust-laplacian's `mesh_laplacian`).
//!
//! Both keep the vertex set and the metric of the mesh and change only the intrinsic
//! connectivity, by edge flips on edge lengths ([`delaunay::flip_to_delaunay`]), so that every
//! edge weight is nonnegative (up to [`DELAUNAY_TOLERANCE`]): the maximum principle holds.
//!
//! | function | triangulation | L, M |
//! |---|---|---|
//! | [`intrinsic_delaunay`] | the mesh's own gluing: edges with two consistently oriented faces flip; boundary, non-manifold and inconsistently oriented edges stay | cotan L and M of the result |
//! | [`robust_laplacian`] | the tufted cover of the mollified mesh ([`tufted::tufted_cover`], [`mollify::mollify_epsilon`]): every edge flips | half the cover's L and M (the cover has every face twice), or one sheet's where the cover is two mirror sheets |
//!
//! Conventions as everywhere in hodge: L is weak and positive semidefinite, $L_{ij} = -w_{ij}$,
//! $L_{ii} = \sum_j w_{ij}$, $w = \tfrac12(\cot\alpha + \cot\beta)$ (one cotangent on an unglued
//! side); M is the diagonal of vertex areas on the intrinsic triangles, of any
//! [`MassKind`] ([`IntrinsicLaplacian::mass_of`], [`mass`]): the
//! barycentric one (a third of each intrinsic triangle's area per corner, robust-laplacian's
//! M) by default, Meyer et al.'s mixed Voronoi one, or the circumcentric one, which on an
//! intrinsic Delaunay triangulation is the Voronoi cell's area and so nonnegative (except
//! possibly at a vertex on an edge that cannot flip: a boundary or kept non-manifold edge);
//! $M^{-1}L$ is pointwise.
//!
//! Formulas from lengths (see [`triangulation`]): the area by Kahan's stable Heron formula,
//! $\cot\theta_k = (\ell_{k+1}^2+\ell_{k+2}^2-\ell_k^2)/(4A)$, the flipped diagonal by laying
//! the two triangles out in the plane.

pub mod delaunay;
pub mod laplacian;
pub mod mass;
pub mod mollify;
pub mod triangulation;
pub mod tufted;

pub use mollify::DEFAULT_MOLLIFY_FACTOR;
pub use triangulation::IntrinsicTriangulation;

use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use crate::operators::{MassKind, SparseMatrix};
use crate::topology::Topology;
use std::sync::OnceLock;

/// Which Laplacian (and mass) a solver, the spectrum, a flow or an export uses.
///
/// | kind | L | M |
/// |---|---|---|
/// | [`LaplacianKind::Cotan`] | the mesh's cotan L ([`crate::operators::laplacian`]) | any [`crate::operators::MassKind`] |
/// | [`LaplacianKind::IntrinsicDelaunay`] | [`intrinsic_delaunay`]'s L | any [`crate::operators::MassKind`] on the intrinsic triangles ([`IntrinsicLaplacian::mass_of`]; barycentric by default) |
/// | [`LaplacianKind::Robust`] | [`robust_laplacian`]'s L ([`DEFAULT_MOLLIFY_FACTOR`]) | any kind: half the tufted cover's mass of that kind (barycentric by default, robust-laplacian's M) |
///
/// Names (`FromStr`, `Display`, [`LaplacianKind::NAMES`]): `cotan`, `intrinsic-delaunay`,
/// `robust`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LaplacianKind {
    /// The cotan Laplacian of the mesh as it is.
    #[default]
    Cotan,
    /// The Laplacian of the intrinsic Delaunay triangulation.
    IntrinsicDelaunay,
    /// The robust (tufted, mollified) Laplacian of Sharp and Crane 2020.
    Robust,
}

crate::flow::names::named!(
    LaplacianKind,
    "laplacian",
    Cotan => "cotan",
    IntrinsicDelaunay => "intrinsic-delaunay",
    Robust => "robust"
);

impl LaplacianKind {
    /// Whether L and M come from an intrinsic triangulation (not the mesh's own cotan L).
    pub fn is_intrinsic(&self) -> bool {
        *self != LaplacianKind::Cotan
    }

    /// The mass a caller gets when it names none: [`MassKind::Mixed`] with the cotan L
    /// (libigl's `MASSMATRIX_TYPE_VORONOI`), [`MassKind::Barycentric`] with an intrinsic one
    /// (robust-laplacian's M).
    pub fn default_mass(&self) -> MassKind {
        if self.is_intrinsic() {
            MassKind::Barycentric
        } else {
            MassKind::Mixed
        }
    }
}

/// An edge is flipped when its cotan weight is below minus this (geometry-central's
/// `flipToDelaunay` default, so that hodge and robust-laplacian flip the same edges). Cotan
/// weights are dimensionless, so the tolerance does not depend on the mesh's scale.
pub const DELAUNAY_TOLERANCE: f64 = 1e-6;

/// An intrinsic Laplacian with its mass and the triangulation it was built on.
///
/// The barycentric mass (robust-laplacian's M, the default) is in [`IntrinsicLaplacian::mass`];
/// every kind, computed once on first use, from [`IntrinsicLaplacian::mass_of`].
#[derive(Debug, Clone)]
pub struct IntrinsicLaplacian {
    /// L (V×V, weak, symmetric positive semidefinite, $L\mathbf 1 = 0$).
    pub laplacian: SparseMatrix,
    /// The barycentric mass (V), summing to the intrinsic area.
    pub mass: Vec<f64>,
    /// The same mass as a diagonal matrix (V×V).
    pub mass_matrix: SparseMatrix,
    /// The flipped intrinsic triangulation: for [`intrinsic_delaunay`] the mesh's faces; for
    /// [`robust_laplacian`] the tufted cover (2F faces), or one of its two sheets (F faces)
    /// where the cover is the mesh and its mirror image ([`tufted::glued_everywhere`]).
    pub triangulation: IntrinsicTriangulation,
    /// L and M are `scale` × the cotan L and the mass of [`IntrinsicLaplacian::triangulation`]:
    /// 1 for one sheet, ½ for the whole tufted cover (every face twice).
    pub scale: f64,
    /// The number of edge flips made on [`IntrinsicLaplacian::triangulation`].
    pub n_flips: usize,
    /// The constant added to every edge length by mollification (0 without).
    pub mollify_epsilon: f64,
    /// The circumcentric and mixed masses with their diagonal matrices, made on first use.
    other_masses: [OnceLock<(Vec<f64>, SparseMatrix)>; 2],
}

/// robust-laplacian's mass at a vertex in no face, relative to the smallest positive mass.
pub const ISOLATED_MASS_FACTOR: f64 = 1e-3;

impl IntrinsicLaplacian {
    fn new(tri: IntrinsicTriangulation, scale: f64, n_flips: usize, eps: f64) -> Self {
        let mass = mass::barycentric_mass(&tri, scale);
        IntrinsicLaplacian {
            laplacian: laplacian::laplacian(&tri, scale),
            mass_matrix: crate::operators::diagonal(&mass),
            mass,
            triangulation: tri,
            scale,
            n_flips,
            mollify_epsilon: eps,
            other_masses: Default::default(),
        }
    }

    /// The diagonal mass of `kind` on the intrinsic triangles (length V, weak), the same
    /// scale as L: [`IntrinsicLaplacian::mass`] for [`MassKind::Barycentric`], else
    /// [`mass::mass`] of [`IntrinsicLaplacian::triangulation`] (for [`robust_laplacian`], half
    /// the tufted cover's), computed on first use and kept. Every kind sums to the intrinsic
    /// area; mixed is positive; circumcentric is the Voronoi cell's area
    /// $\tfrac14\sum_j w_{ij}\ell_{ij}^2$ (see [`mass`]), nonnegative up to rounding and
    /// [`DELAUNAY_TOLERANCE`] at every vertex whose edges all flip (every vertex of
    /// [`robust_laplacian`]'s cover), and possibly negative at a vertex of
    /// [`intrinsic_delaunay`] on a boundary or kept non-manifold edge, whose one cotangent may
    /// be negative.
    ///
    /// A vertex in no face has what [`IntrinsicLaplacian::mass`] has there, by the same rule
    /// for every kind: 0 ([`intrinsic_delaunay`]), or [`ISOLATED_MASS_FACTOR`] × the smallest
    /// positive mass of this kind ([`robust_laplacian`], so that M is invertible).
    pub fn mass_of(&self, kind: MassKind) -> &[f64] {
        match kind {
            MassKind::Barycentric => &self.mass,
            _ => &self.other(kind).0,
        }
    }

    /// [`IntrinsicLaplacian::mass_of`] as a diagonal matrix (V×V), kept as well.
    pub fn mass_matrix_of(&self, kind: MassKind) -> &SparseMatrix {
        match kind {
            MassKind::Barycentric => &self.mass_matrix,
            _ => &self.other(kind).1,
        }
    }

    /// The circumcentric or mixed mass and its matrix, made once.
    fn other(&self, kind: MassKind) -> &(Vec<f64>, SparseMatrix) {
        let slot = match kind {
            MassKind::Circumcentric => 0,
            _ => 1,
        };
        self.other_masses[slot].get_or_init(|| {
            let tri = &self.triangulation;
            let mut m = mass::mass(tri, kind, self.scale);
            // The vertices in no face get what the barycentric mass got there.
            let faced = mass::in_a_face(tri);
            let isolated: Vec<usize> = (0..m.len()).filter(|&i| !faced[i]).collect();
            if isolated.iter().any(|&i| self.mass[i] != 0.0) {
                mass::fill_isolated(&mut m, &isolated, ISOLATED_MASS_FACTOR);
            }
            let matrix = crate::operators::diagonal(&m);
            (m, matrix)
        })
    }
}

/// The Laplacian of the intrinsic Delaunay triangulation of `mesh` (its own gluing; boundary,
/// non-manifold and inconsistently oriented edges are kept), with the barycentric mass (the
/// others from [`IntrinsicLaplacian::mass_of`]).
///
/// On an already Delaunay mesh no edge flips and L is the cotan L
/// ([`crate::operators::laplacian`]) up to rounding: the cotangents come from lengths here and
/// from positions there (a few ulps apart).
///
/// # Errors
/// [`Error::DegenerateFaces`] when a face has zero area (its cotangents would be infinite);
/// [`Error::Numerical`] if the flips do not end (see [`delaunay::flip_to_delaunay`]).
pub fn intrinsic_delaunay(mesh: &TriMesh, topo: &Topology) -> Result<IntrinsicLaplacian> {
    let (tri, n_flips) = flipped_mesh(mesh, topo)?;
    Ok(IntrinsicLaplacian::new(tri, 1.0, n_flips, 0.0))
}

/// The mesh's own gluing flipped to intrinsic Delaunay, with the number of flips.
fn flipped_mesh(mesh: &TriMesh, topo: &Topology) -> Result<(IntrinsicTriangulation, usize)> {
    let lengths = tufted::edge_lengths(mesh, topo);
    let mut tri = tufted::mesh_triangulation(mesh, topo, &lengths);
    tri.check_faces()?;
    let n_flips = delaunay::flip_to_delaunay(&mut tri, DELAUNAY_TOLERANCE)?;
    Ok((tri, n_flips))
}

/// The number of edge flips [`intrinsic_delaunay`] makes on `mesh`, without building its L
/// and M (what `hodge info` and `hodge curvature` report).
///
/// # Errors
/// As [`intrinsic_delaunay`].
pub fn intrinsic_delaunay_flips(mesh: &TriMesh, topo: &Topology) -> Result<usize> {
    Ok(flipped_mesh(mesh, topo)?.1)
}

/// The robust Laplacian of Sharp and Crane 2020, as robust-laplacian's
/// `mesh_laplacian(V, F, mollify_factor)` defines it: mollify the edge lengths
/// ([`mollify::mollify_epsilon`] with `mollify_factor`, [`DEFAULT_MOLLIFY_FACTOR`] there; 0
/// turns it off), build the tufted cover, flip it to intrinsic Delaunay, and return half of the
/// cover's cotan L and barycentric M (the other kinds from [`IntrinsicLaplacian::mass_of`]). A vertex in no face gets $L_{ii} = 1$ and
/// $M_{ii} = $ [`ISOLATED_MASS_FACTOR`] × the smallest positive mass, as robust-laplacian does. Defined on every mesh: non-manifold edges and vertices,
/// non-orientable and degenerate input (with a positive factor).
///
/// One sheet: where every edge has two faces traversing it in opposite directions
/// ([`tufted::glued_everywhere`]: closed, consistently oriented, manifold edges), the cover is the
/// mesh and its mirror image with no edge between them. The flips on one sheet never reach the
/// other, so the mollified mesh alone is flipped and its L and M are returned (scale 1) instead
/// of half of the cover's: half the memory and work. The two agree exactly up to co-circular
/// ties (an edge with $|w| \le$ [`DELAUNAY_TOLERANCE`], which either diagonal satisfies): the
/// mirror sheet meets its edges in another queue order and may keep the other diagonal there,
/// and the cover's L then averages the two choices (`tests/intrinsic.rs` compares both).
///
/// # Errors
/// [`Error::InvalidArgument`] for a negative or non-finite factor;
/// [`Error::DegenerateFaces`] when, without mollification, a face has zero area;
/// [`Error::Numerical`] if the flips do not end.
pub fn robust_laplacian(
    mesh: &TriMesh,
    topo: &Topology,
    mollify_factor: f64,
) -> Result<IntrinsicLaplacian> {
    if mollify_factor < 0.0 || !mollify_factor.is_finite() {
        return Err(Error::InvalidArgument {
            name: "mollify_factor".into(),
            message: format!("must be finite and nonnegative, got {mollify_factor}"),
        });
    }
    let mut lengths = tufted::edge_lengths(mesh, topo);
    let eps = mollify::mollify_epsilon(&lengths, topo.face_edges(), mollify_factor);
    for l in &mut lengths {
        *l += eps;
    }
    // Where every edge glues two faces front to front, the cover is the mesh and its mirror
    // image, two sheets that share no edge: the flips of one sheet do not see the other, so one
    // sheet gives the cover's L and M divided by two (up to co-circular ties, see below).
    let one_sheet = tufted::glued_everywhere(topo);
    let (mut tri, scale) = if one_sheet {
        (tufted::mesh_triangulation(mesh, topo, &lengths), 1.0)
    } else {
        (tufted::tufted_cover(mesh, topo, &lengths), 0.5)
    };
    // Name the input's faces (the back copy of face f is face F + f of the cover).
    let nf = mesh.n_faces();
    let mut bad: Vec<usize> = tri.degenerate_faces().into_iter().map(|f| f % nf).collect();
    if !bad.is_empty() {
        bad.sort_unstable();
        bad.dedup();
        return Err(Error::DegenerateFaces { faces: bad });
    }
    let n_flips = delaunay::flip_to_delaunay(&mut tri, DELAUNAY_TOLERANCE)?;
    let mut r = IntrinsicLaplacian::new(tri, scale, n_flips, eps);
    // Vertices in no face (unreferenced): L_ii = 1 and M_ii = 1e-3 × the smallest positive
    // mass, as robust-laplacian returns them (measured on stanford-bunny.obj's 1113 and on a
    // one-triangle mesh with one extra vertex), so that M is invertible.
    let isolated: Vec<usize> = (0..r.mass.len()).filter(|&i| r.mass[i] == 0.0).collect();
    if !isolated.is_empty() && r.mass.iter().any(|&m| m > 0.0) {
        mass::fill_isolated(&mut r.mass, &isolated, ISOLATED_MASS_FACTOR);
        let (col_ptr, row_idx) = (
            r.laplacian.symbolic().col_ptr().to_vec(),
            r.laplacian.symbolic().row_idx().to_vec(),
        );
        let vals = r.laplacian.val_mut();
        for &i in &isolated {
            if let Some(p) = (col_ptr[i]..col_ptr[i + 1]).find(|&p| row_idx[p] == i) {
                vals[p] = 1.0;
            }
        }
        r.mass_matrix = crate::operators::diagonal(&r.mass);
    }
    Ok(r)
}
