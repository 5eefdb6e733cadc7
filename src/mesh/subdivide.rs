//! 1:4 midpoint subdivision, used for refinement studies and for making large benchmark meshes.

use super::TriMesh;
use std::collections::HashMap;

/// Split every triangle into four at its edge midpoints (shared midpoints are shared vertices).
///
/// Corner `k` of the input triangle keeps its orientation in each child. If `project` is given,
/// each new midpoint is mapped through it (for example onto the unit sphere).
pub fn midpoint_subdivide(
    mesh: &TriMesh,
    project: Option<&dyn Fn(glam::DVec3) -> glam::DVec3>,
) -> TriMesh {
    let mut positions = mesh.positions.clone();
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3 / 2);
    let mut midpoint = |a: u32, b: u32, positions: &mut Vec<glam::DVec3>| -> u32 {
        let key = (a.min(b), a.max(b));
        *mid.entry(key).or_insert_with(|| {
            let mut p = 0.5 * (positions[a as usize] + positions[b as usize]);
            if let Some(f) = project {
                p = f(p);
            }
            positions.push(p);
            (positions.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 4);
    for &[a, b, c] in &mesh.triangles {
        let ab = midpoint(a, b, &mut positions);
        let bc = midpoint(b, c, &mut positions);
        let ca = midpoint(c, a, &mut positions);
        triangles.push([a, ab, ca]);
        triangles.push([ab, b, bc]);
        triangles.push([ca, bc, c]);
        triangles.push([ab, bc, ca]);
    }
    TriMesh {
        positions,
        triangles,
    }
}
