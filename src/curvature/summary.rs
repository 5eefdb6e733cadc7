//! The summary behind `hodge curvature` (and its `--json` form).

use super::Curvature;
use crate::mesh::TriMesh;
use crate::mesh::builtin::Builtin;
use serde::Serialize;

/// Minimum, median, maximum and mean of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Smallest value.
    pub min: f64,
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean (unweighted: each vertex counts once).
    pub mean: f64,
}

impl Stats {
    /// Statistics of `values`, `None` when it is empty. Values must be finite.
    pub fn of(mut values: Vec<f64>) -> Option<Stats> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let (min, max) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let mid = n / 2;
        let (_, &mut upper, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
        let median = if n % 2 == 1 {
            upper
        } else {
            // The lower middle is the largest of the values left of `mid`.
            let lower = values[..mid]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            0.5 * (lower + upper)
        };
        Some(Stats {
            min,
            median,
            max,
            mean,
        })
    }
}

/// Max and root-mean-square errors of H and K against a built-in surface's analytic curvature,
/// over interior vertices (boundary vertices are excluded on open surfaces: see
/// [`crate::curvature`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AnalyticError {
    /// $\max_i \lvert H_i - H(x_i)\rvert$.
    #[serde(rename = "H_max")]
    pub h_max: f64,
    /// $\sqrt{\tfrac1n\sum_i (H_i - H(x_i))^2}$.
    #[serde(rename = "H_rms")]
    pub h_rms: f64,
    /// $\max_i \lvert K_i - K(x_i)\rvert$.
    #[serde(rename = "K_max")]
    pub k_max: f64,
    /// $\sqrt{\tfrac1n\sum_i (K_i - K(x_i))^2}$.
    #[serde(rename = "K_rms")]
    pub k_rms: f64,
    /// Number of vertices compared.
    pub vertices: usize,
}

/// Errors of `curvature` (computed on `mesh`) against the analytic H and K of `builtin`, over
/// interior vertices. `None` for a surface without analytic curvature (the polyhedra) or when
/// no vertex is interior.
pub fn analytic_error(
    mesh: &TriMesh,
    curvature: &Curvature,
    builtin: &Builtin,
) -> Option<AnalyticError> {
    let (mut h_max, mut h_sq, mut k_max, mut k_sq, mut n) = (0.0f64, 0.0, 0.0f64, 0.0, 0usize);
    for (i, &p) in mesh.positions.iter().enumerate() {
        if !curvature.is_interior(i) {
            continue;
        }
        let exact = builtin.analytic_curvature(p)?;
        let dh = curvature.mean_curvature[i] - exact.h;
        let dk = curvature.gaussian_curvature[i] - exact.k;
        h_max = h_max.max(dh.abs());
        k_max = k_max.max(dk.abs());
        h_sq += dh * dh;
        k_sq += dk * dk;
        n += 1;
    }
    (n > 0).then(|| AnalyticError {
        h_max,
        h_rms: (h_sq / n as f64).sqrt(),
        k_max,
        k_rms: (k_sq / n as f64).sqrt(),
        vertices: n,
    })
}

/// Everything `hodge curvature` reports; its JSON form (field names) is a stable interface.
///
/// Pointwise statistics (`mean_curvature`, `gaussian_curvature`) are over the interior vertices
/// (referenced, non-zero mass, not on the boundary); they are `null` when there are none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvatureSummary {
    /// Where the mesh came from (a path or a built-in specification).
    pub source: String,
    /// The mass matrix kind: `barycentric`, `circumcentric` or `mixed`.
    pub mass: String,
    /// Vertices in the mesh (referenced or not).
    pub vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// Unique edges.
    pub edges: usize,
    /// Total area of the faces taking part.
    pub area: f64,
    /// χ of the faces taking part.
    pub euler_characteristic: i64,
    /// $\sum D_i$ over interior vertices (integrated Gaussian curvature, radians).
    pub total_angle_defect: f64,
    /// $\sum (\pi - \sum\theta)$ over boundary vertices (radians; 0 when closed).
    pub total_geodesic_curvature: f64,
    /// total_angle_defect + total_geodesic_curvature − 2πχ.
    pub gauss_bonnet_residual: f64,
    /// $\sum_e \psi_e\lvert e\rvert/2$.
    pub total_mean_curvature: f64,
    /// Vertices the pointwise statistics are over.
    pub interior_vertices: usize,
    /// Statistics of the signed pointwise mean curvature H.
    pub mean_curvature: Option<Stats>,
    /// Statistics of the pointwise Gaussian curvature K.
    pub gaussian_curvature: Option<Stats>,
    /// The mesh-quality counts of [`super::Diagnostics`], as top-level JSON keys
    /// (`negative_cotan_weights`, `degenerate_policy`, ...).
    #[serde(flatten)]
    pub diagnostics: super::Diagnostics,
    /// For a built-in surface with analytic curvature, the errors against it; else `null`.
    pub analytic_error: Option<AnalyticError>,
}

impl CurvatureSummary {
    /// Summarise `curvature`, computed on `mesh` (`n_edges` its number of edges); `source` names
    /// the mesh and `builtin` is the built-in surface it is, if any.
    pub fn new(
        mesh: &TriMesh,
        n_edges: usize,
        curvature: &Curvature,
        source: &str,
        builtin: Option<&Builtin>,
    ) -> CurvatureSummary {
        let c = curvature;
        // The interior values are gathered for each statistic in turn (Stats::of sorts a copy),
        // without a list of the interior vertices beside them.
        let n = mesh.n_vertices();
        let interior = (0..n).filter(|&i| c.is_interior(i)).count();
        let pick = |v: &[f64]| {
            let mut values = Vec::with_capacity(interior);
            values.extend((0..n).filter(|&i| c.is_interior(i)).map(|i| v[i]));
            Stats::of(values)
        };
        CurvatureSummary {
            source: source.to_string(),
            mass: c.mass_kind.name().to_string(),
            vertices: mesh.n_vertices(),
            faces: mesh.n_faces(),
            edges: n_edges,
            area: c.total_area,
            euler_characteristic: c.gauss_bonnet.euler_characteristic,
            total_angle_defect: c.gauss_bonnet.total_angle_defect,
            total_geodesic_curvature: c.gauss_bonnet.total_geodesic_curvature,
            gauss_bonnet_residual: c.gauss_bonnet.residual,
            total_mean_curvature: c.total_mean_curvature,
            interior_vertices: interior,
            mean_curvature: pick(&c.mean_curvature),
            gaussian_curvature: pick(&c.gaussian_curvature),
            diagnostics: c.diagnostics.clone(),
            analytic_error: builtin.and_then(|b| analytic_error(mesh, c, b)),
        }
    }
}
