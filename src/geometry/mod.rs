//! Geometry from positions: per-triangle kernels, per-edge and per-vertex measures.
//!
//! [`triangle`] holds one kernel per formula; everything else in hodge calls them.
//! [`Measures`] gathers the per-element quantities that depend on positions, rebuilt whenever
//! positions move (it holds no cache that could go stale: it *is* the value for one geometry).

pub mod angle;
mod measures;
pub(crate) mod scatter;
pub(crate) use measures::{
    FaceStatus, face_cotangents, face_cotangents_direct, per_edge_turning, sum_edge_turning,
};
pub mod triangle;

pub use measures::{
    DegeneratePolicy, FaceAreas, Measures, VertexNormalWeighting, dihedral_angles, enclosed_volume,
    face_areas, total_area, turning_angles, vertex_normals,
};
