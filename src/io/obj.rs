//! Wavefront OBJ via tobj (groups re-joined so that shared vertices stay shared).

use super::LoadedMesh;
use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use glam::DVec3;
use std::path::Path;

/// Read an OBJ file with tobj (`triangulate`, `ignore_points`, `ignore_lines`, `single_index:
/// false`), re-joining the models tobj splits at `g`/`o` groups.
///
/// # Errors
/// As [`super::read_mesh`].
pub fn read_obj_tobj(path: &Path) -> Result<LoadedMesh> {
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &opts)
        .map_err(|e| Error::parse(path, Location::None, format!("OBJ: {e}")))?;
    // Without single_index, each model's positions are the whole file's positions, so the
    // groups already share one vertex array: take it once and concatenate the faces.
    let positions: Vec<DVec3> = match models.first() {
        Some(m) => m
            .mesh
            .positions
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
            .collect(),
        None => Vec::new(),
    };
    let mut triangles = Vec::new();
    let mut polygons_split = 0;
    for m in &models {
        let mesh = &m.mesh;
        let arities: Vec<u32> = if mesh.face_arities.is_empty() {
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.clone()
        };
        let mut at = 0usize;
        for n in arities {
            let n = n as usize;
            let poly = &mesh.indices[at..at + n];
            at += n;
            if n > 3 {
                polygons_split += 1;
            }
            for i in 1..n.saturating_sub(1) {
                triangles.push([poly[0], poly[i], poly[i + 1]]);
            }
        }
    }
    let mesh = TriMesh::new(positions, triangles)
        .map_err(|e| e.with_source(&path.display().to_string()))?;
    Ok(LoadedMesh {
        mesh,
        polygons_split,
        source: path.display().to_string(),
        builtin: None,
    })
}
