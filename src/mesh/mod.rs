//! The triangle mesh: positions and triangles, nothing more.
//!
//! [`TriMesh`] is the input to everything after it. Files are read by [`crate::io`]; the
//! built-in surfaces (icosphere, torus, cube, ...) live in [`builtin`], each with its analytic
//! curvature where one exists.

pub mod builtin;
pub mod subdivide;

use crate::error::{Error, Location, Result};
use glam::DVec3;

/// A triangle mesh: `positions` (V×3, f64) and `triangles` (F×3, 0-based vertex indices).
///
/// No other structure is required. A `TriMesh` may be any triangle soup whose indices are in
/// range and whose positions are finite (see [`TriMesh::new`]); what is wrong with it
/// topologically is reported by [`crate::report::MeshReport`], not refused here.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Triangles as vertex indices; the order of the corners gives the orientation.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Build a mesh, checking that it has at least one triangle, that every index is in range and
    /// that every position is finite.
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] naming the first offending face or vertex.
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        let m = TriMesh {
            positions,
            triangles,
        };
        m.validate()?;
        Ok(m)
    }

    /// Check the invariants of [`TriMesh::new`] on an existing mesh.
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] naming the first offending face or vertex.
    pub fn validate(&self) -> Result<()> {
        validate_arrays(&self.positions, &self.triangles)
    }

    /// Number of vertices (referenced or not).
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [DVec3; 3] {
        let t = self.triangles[f];
        [
            self.positions[t[0] as usize],
            self.positions[t[1] as usize],
            self.positions[t[2] as usize],
        ]
    }

    /// The same mesh with every position mapped through `f` (a rigid motion, a scaling, ...).
    pub fn map_positions(&self, f: impl Fn(DVec3) -> DVec3) -> TriMesh {
        TriMesh {
            positions: self.positions.iter().map(|&p| f(p)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The same mesh with the vertices renumbered: new vertex `perm[i]` is old vertex `i`.
    ///
    /// # Panics
    /// If `perm` is not a permutation of `0..n_vertices()`.
    pub fn relabel_vertices(&self, perm: &[u32]) -> TriMesh {
        assert_eq!(perm.len(), self.positions.len(), "permutation length");
        let mut positions = vec![DVec3::ZERO; perm.len()];
        let mut seen = vec![false; perm.len()];
        for (old, &new) in perm.iter().enumerate() {
            assert!(!seen[new as usize], "not a permutation");
            seen[new as usize] = true;
            positions[new as usize] = self.positions[old];
        }
        let triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|v| perm[v as usize]))
            .collect();
        TriMesh {
            positions,
            triangles,
        }
    }

    /// Axis-aligned bounding box `(min, max)` of the referenced vertices.
    pub fn bounding_box(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for t in &self.triangles {
            for &v in t {
                let p = self.positions[v as usize];
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }
}

/// Check the invariants of [`TriMesh::new`] on borrowed arrays (positions, and triangles of
/// any integer index type, as a caller's flat arrays hold them): at least one triangle, at
/// most 2³² − 1 vertices, finite positions, every index in `0..positions.len()`.
///
/// # Errors
/// [`Error::InvalidMesh`] naming the first offending face or vertex, as [`TriMesh::new`].
pub fn validate_arrays<T: Copy + Into<i64>>(
    positions: &[DVec3],
    triangles: &[[T; 3]],
) -> Result<()> {
    if triangles.is_empty() {
        return Err(Error::invalid(Location::None, "the mesh has no faces"));
    }
    if positions.len() > u32::MAX as usize {
        return Err(Error::invalid(
            Location::None,
            "more than 2^32 - 1 vertices are not supported",
        ));
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::invalid(
            Location::Vertex(i),
            format!("non-finite coordinate {:?}", positions[i].to_array()),
        ));
    }
    let n = positions.len() as i64;
    let bad = |v: &T| !(0..n).contains(&(*v).into());
    if let Some(f) = triangles.iter().position(|t| t.iter().any(bad)) {
        let v: i64 = triangles[f]
            .into_iter()
            .find(|v| bad(v))
            .expect("found above")
            .into();
        return Err(Error::invalid(
            Location::Face(f),
            format!("vertex index {v} out of range (the mesh has {n} vertices)"),
        ));
    }
    Ok(())
}
