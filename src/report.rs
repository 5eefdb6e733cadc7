//! The mesh report behind `hodge info`: topology counts and problems plus the geometric facts
//! (area, bounding box, zero-area faces).

use crate::geometry::triangle;
use crate::io::LoadedMesh;
use crate::topology::Topology;
use serde::Serialize;

/// Everything `hodge info` reports; its JSON form (field names) is a stable interface.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MeshReport {
    /// Vertices in the file (referenced or not).
    pub vertices: usize,
    /// Vertices no face uses.
    pub unreferenced_vertices: usize,
    /// Triangles after triangulation.
    pub faces: usize,
    /// Polygons with more than three corners that were split.
    pub polygons_split: usize,
    /// Unique edges.
    pub edges: usize,
    /// V − E + F over referenced vertices.
    pub euler_characteristic: i64,
    /// Connected components.
    pub components: usize,
    /// Edges with one face.
    pub boundary_edges: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Edges with three or more faces.
    pub non_manifold_edges: usize,
    /// Vertices whose faces form more than one fan.
    pub non_manifold_vertices: usize,
    /// Edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: usize,
    /// Faces with a repeated vertex index or (numerically) zero area.
    pub degenerate_faces: usize,
    /// Faces with the vertex set of an earlier face.
    pub duplicate_faces: usize,
    /// No boundary edges.
    pub closed: bool,
    /// No non-manifold edges or vertices.
    pub manifold: bool,
    /// Consistently oriented.
    pub oriented: bool,
    /// Genus when the mesh is one closed orientable manifold component.
    pub genus: Option<i64>,
    /// Total area.
    pub area: f64,
    /// `[[xmin, ymin, zmin], [xmax, ymax, zmax]]` over referenced vertices.
    pub bounding_box: [[f64; 3]; 2],
    /// The edge flips the intrinsic Delaunay triangulation needs
    /// ([`crate::intrinsic::intrinsic_delaunay_flips`]); `None` (JSON `null`) where it is not
    /// defined (a zero-area face).
    pub intrinsic_delaunay_flips: Option<usize>,
}

impl MeshReport {
    /// Build the report for a loaded mesh and its topology.
    ///
    /// # Errors
    /// [`crate::Error::InvalidMesh`] when the total area is not representable in f64 (the
    /// coordinates are so large, about 1e154 and more, that the areas overflow): no field of
    /// the report is ever non-finite.
    pub fn new(loaded: &LoadedMesh, topo: &Topology) -> crate::Result<MeshReport> {
        let mesh = &loaded.mesh;
        let p = topo.problems();
        let degenerate = (0..mesh.n_faces())
            .filter(|&f| {
                let t = mesh.triangles[f];
                t[0] == t[1]
                    || t[1] == t[2]
                    || t[0] == t[2]
                    || triangle::is_degenerate(&mesh.corners(f))
            })
            .count();
        let (lo, hi) = mesh.bounding_box();
        let area = crate::geometry::total_area(mesh);
        if !area.is_finite() {
            return Err(crate::Error::invalid(
                crate::error::Location::None,
                format!(
                    "the total area overflows f64 (coordinates up to {:e}): scale the mesh down",
                    lo.abs().max(hi.abs()).max_element()
                ),
            )
            .with_source(&loaded.source));
        }
        Ok(MeshReport {
            vertices: mesh.n_vertices(),
            unreferenced_vertices: p.unreferenced_vertices.len(),
            faces: mesh.n_faces(),
            polygons_split: loaded.polygons_split,
            edges: topo.n_edges(),
            euler_characteristic: topo.euler_characteristic(),
            components: topo.n_components(),
            boundary_edges: topo.boundary_edges().len(),
            boundary_loops: topo.boundary_loops().len(),
            non_manifold_edges: p.non_manifold_edges.len(),
            non_manifold_vertices: p.non_manifold_vertices.len(),
            inconsistent_edges: p.inconsistent_edges.len(),
            degenerate_faces: degenerate,
            duplicate_faces: p.duplicate_faces.len(),
            closed: topo.is_closed(),
            manifold: topo.is_manifold(),
            oriented: topo.is_oriented(),
            genus: topo.genus(),
            area,
            bounding_box: [lo.to_array(), hi.to_array()],
            intrinsic_delaunay_flips: crate::intrinsic::intrinsic_delaunay_flips(mesh, topo).ok(),
        })
    }
}

/// What `hodge curvature --json` prints (and Python's curvature `summary` holds): the
/// [`CurvatureSummary`](crate::curvature::CurvatureSummary)'s fields and, when asked for
/// (`hodge curvature --flips`), the intrinsic Delaunay flip count.
#[derive(Debug, Clone, Serialize)]
pub struct CurvatureReport {
    /// The summary.
    #[serde(flatten)]
    pub summary: crate::curvature::CurvatureSummary,
    /// `None` (no JSON key) when not asked for; else as
    /// [`MeshReport::intrinsic_delaunay_flips`] (`null` where it is not defined).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intrinsic_delaunay_flips: Option<Option<usize>>,
}

impl CurvatureReport {
    /// The report of `surface`'s curvature summary of the mass `mass` (computed once there),
    /// with the intrinsic Delaunay flip count if `flips`. The count runs the flips themselves:
    /// at 1.5M triangles about half a second, a third of a whole `hodge curvature` process
    /// (BENCHMARKS.md), which is why it is asked for, not always given.
    ///
    /// # Errors
    /// Those of [`crate::Surface::curvature_summary`].
    pub fn new(
        surface: &crate::Surface,
        mass: crate::operators::MassKind,
        flips: bool,
    ) -> crate::Result<CurvatureReport> {
        Ok(CurvatureReport::with_summary(
            surface.curvature_summary(mass)?,
            surface,
            flips,
        ))
    }

    /// As [`CurvatureReport::new`] with the summary already made (by
    /// [`crate::Surface::curvature_summary`] on `surface`), so that a caller that has it does
    /// not compute its statistics again.
    pub fn with_summary(
        summary: crate::curvature::CurvatureSummary,
        surface: &crate::Surface,
        flips: bool,
    ) -> CurvatureReport {
        CurvatureReport {
            summary,
            intrinsic_delaunay_flips: flips.then(|| {
                crate::intrinsic::intrinsic_delaunay_flips(surface.mesh(), surface.topology()).ok()
            }),
        }
    }
}

/// The JSON object every `hodge … --json` prints (and Python's `Mesh.info()` and curvature
/// `summary` return): `value`'s fields with `"input"` (the mesh as the user named it) and
/// `"hodge_version"` in front. A `"source"` field of `value` is replaced by `"input"`; a value
/// that is not an object goes under `"result"`.
///
/// # Errors
/// None in practice: the error of `serde_json::to_value` for a value that cannot be written as
/// JSON (a map with non-string keys).
pub fn json_envelope(input: &str, value: &impl Serialize) -> serde_json::Result<serde_json::Value> {
    let mut v = serde_json::to_value(value)?;
    let mut out = serde_json::Map::new();
    out.insert("input".into(), input.into());
    out.insert("hodge_version".into(), env!("CARGO_PKG_VERSION").into());
    if let serde_json::Value::Object(map) = &mut v {
        map.remove("source");
        out.extend(std::mem::take(map));
    } else {
        out.insert("result".into(), v);
    }
    Ok(serde_json::Value::Object(out))
}
