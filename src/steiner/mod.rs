//! The Steiner-volume check of curvature: predict the volume of the inflated solid from the
//! mesh's curvature, measure it independently, and report where the two agree.
//!
//! For the solid $S$ bounded by a closed mesh and $S_\varepsilon = \{x : d(x, S) \le \varepsilon\}$
//! (the Minkowski sum $S + B_\varepsilon$), the discrete Steiner formula is
//! $$V(S_\varepsilon) = V + \varepsilon A + \varepsilon^2 \sum_e \frac{\psi_e \lvert e\rvert}{2} + \frac{\varepsilon^3}{3}\sum_v D_v,$$
//! with $V$ the enclosed volume (divergence theorem), $A$ the area, $\psi_e$ the turning angle of
//! edge $e$ ([`crate::geometry::turning_angles`], positive on convex edges) and $D_v$ the
//! integrated angle defect ([`crate::curvature::angle_defects`]). The $\varepsilon^2$
//! coefficient $\sum_e \psi_e\lvert e\rvert/2$ is the discrete *total mean curvature*
//! $\int H\,dA$ (the lecture notes print $\int H^2\,dA$ there; that is a slip: the smooth
//! Steiner formula has $\int H\,dA$, as the torus $V = 2\pi^2R(r+\varepsilon)^2$ shows). The
//! $\varepsilon^3$ coefficient is $\tfrac13\sum_v D_v = \tfrac13\langle K, 1\rangle$, the Steiner
//! check of Gaussian curvature.
//!
//! The formula is exact, for every $\varepsilon \ge 0$, on a convex mesh. At a reflex edge
//! ($\psi_e < 0$) the two faces' offset slabs overlap and the true $\varepsilon^2$ contribution is
//! smaller: the cross-section of the overlap is a kite of area $\varepsilon^2\tan(\lvert\psi\rvert/2)$
//! where the formula subtracts $\varepsilon^2\lvert\psi\rvert/2$, so
//! $$V_{\text{true}} - V_{\text{Steiner}} = -\varepsilon^2 \sum_{\psi_e<0} \lvert e\rvert
//!   \Big(\tan\frac{\lvert\psi_e\rvert}{2} - \frac{\lvert\psi_e\rvert}{2}\Big) + O(\varepsilon^3)$$
//! (the same expression for every $\lvert\psi\rvert < \pi$), until the offsets of distant parts
//! of the surface meet, which makes the true volume smaller still. Non-convex vertices change
//! the $\varepsilon^3$ term.
//!
//! [`steiner`] runs the whole check; [`prepare`] computes only the predicted side,
//! [`measure::measure_parallel_volumes`] only the measured one.

pub mod fit;
pub mod measure;

use crate::curvature::angle_defects;
use crate::error::{Error, Result};
use crate::geometry::{DegeneratePolicy, Measures, enclosed_volume, total_area, turning_angles};
use crate::mesh::TriMesh;
use crate::operators::{MassKind, mass_diagonal};
use crate::topology::Topology;
use fit::{PolyFit, weighted_poly_fit};
use measure::{ParallelVolumes, Progress, measure_parallel_volumes};
use serde::Serialize;
use std::f64::consts::PI;

/// Turning angles with $\lvert\psi\rvert \le$ this (radians) count as flat.
pub const FLAT_ANGLE_TOLERANCE: f64 = 1e-8;
/// Measured and predicted agree when they differ by at most this many standard errors.
pub const AGREEMENT_SIGMAS: f64 = 3.0;
/// A cubic fits the measured volumes when no standardised residual exceeds this.
pub const CUBIC_RESIDUAL_Z: f64 = 3.0;
/// The default sample budget of the measurement.
pub const DEFAULT_SAMPLES: u64 = 1_000_000;
/// The default number of radii: half-decades from $10^{-3}$ to $1$ times the bounding-box
/// diagonal.
pub const DEFAULT_EPS_COUNT: usize = 7;

/// The four Steiner coefficients of a closed mesh (predicted from its geometry).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coefficients {
    /// Enclosed volume $V = \tfrac16\sum_f p_0\cdot(p_1\times p_2)$ (outward orientation).
    pub volume: f64,
    /// Area $A = \sum_f A_f$.
    pub area: f64,
    /// Total mean curvature $\sum_e \psi_e\lvert e\rvert / 2$ (the $\varepsilon^2$ coefficient).
    pub total_mean_curvature: f64,
    /// Total angle defect $\sum_v D_v$ (the $\varepsilon^3$ coefficient is a third of it).
    pub total_angle_defect: f64,
}

impl Coefficients {
    /// The Steiner polynomial $V + \varepsilon A + \varepsilon^2 M + \varepsilon^3 \sum D/3$.
    pub fn volume_at(&self, eps: f64) -> f64 {
        self.volume
            + eps
                * (self.area
                    + eps * (self.total_mean_curvature + eps * self.total_angle_defect / 3.0))
    }

    /// The coefficients of the mesh scaled by `s > 0`: $s^3V, s^2A, sM, \sum D$.
    pub fn scaled(&self, s: f64) -> Coefficients {
        Coefficients {
            volume: s * s * s * self.volume,
            area: s * s * self.area,
            total_mean_curvature: s * self.total_mean_curvature,
            total_angle_defect: self.total_angle_defect,
        }
    }
}

/// Gauss–Bonnet: $\langle K, 1\rangle = \sum_i K_iA_i$ against $2\pi\chi$.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaussBonnet {
    /// $\sum_i K_i A_i$ with $K_i = D_i/A_i$ and $A_i$ the mixed-Voronoi mass (this equals
    /// $\sum_i D_i$ up to rounding; computing it through the mass checks the two agree).
    #[serde(rename = "sum_KA")]
    pub sum_ka: f64,
    /// $\sum_i D_i$ directly.
    pub sum_defects: f64,
    /// $2\pi\chi$.
    pub two_pi_chi: f64,
    /// `sum_KA - two_pi_chi`.
    pub residual: f64,
}

/// Classification of an edge by its turning angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeClass {
    /// $\psi_e > $ [`FLAT_ANGLE_TOLERANCE`]: the offset is a cylindrical wedge, the formula exact.
    Convex,
    /// $\lvert\psi_e\rvert \le$ [`FLAT_ANGLE_TOLERANCE`]: no bend; counts as convex.
    Flat,
    /// $\psi_e < -$[`FLAT_ANGLE_TOLERANCE`]: a reflex (concave) edge, the slabs overlap.
    Reflex,
}

/// Classification of a vertex by the edges around it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VertexClass {
    /// No incident reflex edge: the vertex cone is convex (its defect is then $\ge 0$), the
    /// offset near it a spherical sector of solid angle $D_v$ and the formula exact.
    Convex,
    /// Both convex and reflex incident edges (a saddle, or a mixed cone).
    Saddle,
    /// Reflex incident edges and no convex one: a dent, where no spherical cap forms.
    Concave,
}

/// Where the mesh is convex, and the leading reflex-edge correction.
#[derive(Debug, Clone, Serialize)]
pub struct Convexity {
    /// Per edge (in [`Topology::edges`] order).
    pub edges: Vec<EdgeClass>,
    /// Per vertex; `None` for an unreferenced vertex.
    pub vertices: Vec<Option<VertexClass>>,
    /// Number of reflex edges.
    pub reflex_edges: usize,
    /// Number of saddle/mixed vertices.
    pub saddle_vertices: usize,
    /// Number of concave vertices.
    pub concave_vertices: usize,
    /// Reflex edges over all edges.
    pub nonconvex_edge_fraction: f64,
    /// Non-convex (saddle or concave) vertices over referenced vertices.
    pub nonconvex_vertex_fraction: f64,
    /// Whether the mesh bounds a convex solid: one connected component and no reflex edge
    /// (a closed, connected, locally convex surface bounds a convex body).
    pub convex: bool,
    /// $C = \sum_{\psi_e<0}\lvert e\rvert\,(\tan(\lvert\psi_e\rvert/2) - \lvert\psi_e\rvert/2) \ge 0$:
    /// to leading order the true volume is $V_{\text{Steiner}}(\varepsilon) - C\varepsilon^2$.
    pub reflex_correction: f64,
}

/// The predicted side of the check for one closed mesh.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The mesh, outward oriented (its faces reversed when it came inward oriented).
    pub mesh: TriMesh,
    /// Its topology.
    pub topology: Topology,
    /// Whether the input was inward oriented (negative volume) and its faces were reversed.
    pub orientation_flipped: bool,
    /// Turning angles $\psi_e$ of the outward-oriented mesh.
    pub turning_angles: Vec<f64>,
    /// Integrated angle defects $D_v$.
    pub angle_defects: Vec<f64>,
    /// The predicted coefficients.
    pub predicted: Coefficients,
    /// The Gauss–Bonnet check.
    pub gauss_bonnet: GaussBonnet,
    /// The convexity classification.
    pub convexity: Convexity,
}

/// Check that the Steiner check applies to `mesh`: closed, manifold, consistently oriented.
///
/// # Errors
/// [`Error::Unsupported`] naming what is missing (boundary edges, non-manifold elements or
/// inconsistently oriented edges, with counts).
pub fn check_mesh(topo: &Topology) -> Result<()> {
    let unsupported = |details: String| Error::Unsupported {
        operation: "the Steiner volume check".into(),
        requirement: "a closed, oriented, manifold mesh".into(),
        details,
    };
    if topo.n_faces() == 0 {
        return Err(unsupported("the mesh has no faces".into()));
    }
    if !topo.is_closed() {
        let n = topo.boundary_edges().len();
        return Err(unsupported(format!(
            "the mesh is open: {n} boundary edges in {} loops",
            topo.boundary_loops().len()
        )));
    }
    if !topo.is_manifold() {
        let p = topo.problems();
        return Err(unsupported(format!(
            "the mesh is not manifold: {} non-manifold edges, {} non-manifold vertices",
            p.non_manifold_edges.len(),
            p.non_manifold_vertices.len()
        )));
    }
    if !topo.is_oriented() {
        let p = topo.problems();
        return Err(unsupported(format!(
            "the mesh is not consistently oriented: {} edges traversed the same way by both faces (first: edge {})",
            p.inconsistent_edges.len(),
            p.inconsistent_edges[0]
        )));
    }
    Ok(())
}

/// Compute the predicted coefficients, Gauss–Bonnet and the convexity classification.
///
/// An inward-oriented mesh (negative enclosed volume) is flipped to outward orientation first
/// (the solid is the same; [`Prepared::orientation_flipped`] says so).
///
/// # Errors
/// [`Error::Unsupported`] for an open, non-manifold or inconsistently oriented mesh, or one that
/// encloses no volume; [`Error::DegenerateFaces`] when a face has zero area (its normal, hence
/// the turning angles, are undefined).
pub fn prepare(mesh: &TriMesh) -> Result<Prepared> {
    let topo = Topology::new(mesh);
    check_mesh(&topo)?;
    let measures = Measures::new(mesh, DegeneratePolicy::Error)?;
    let signed = enclosed_volume(mesh);
    let (lo, hi) = mesh.bounding_box();
    let diag = (hi - lo).length();
    // NaN (non-finite input) fails the comparison too.
    if signed.abs().partial_cmp(&(1e-12 * diag.powi(3))) != Some(std::cmp::Ordering::Greater) {
        return Err(Error::Unsupported {
            operation: "the Steiner volume check".into(),
            requirement: "a mesh that encloses a solid".into(),
            details: format!("the enclosed volume is {signed:e}"),
        });
    }
    let orientation_flipped = signed < 0.0;
    let mesh = if orientation_flipped {
        TriMesh {
            positions: mesh.positions.clone(),
            triangles: mesh.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        }
    } else {
        mesh.clone()
    };
    // Reversing every face keeps the combinatorics (edges, closedness), not the signs.
    let topology = if orientation_flipped {
        Topology::new(&mesh)
    } else {
        topo
    };
    let psi = turning_angles(&mesh, &topology);
    let defects = angle_defects(&mesh, &topology, &measures);
    let total_mean_curvature = topology
        .edges
        .iter()
        .zip(&psi)
        .map(|(&[a, b], &p)| {
            0.5 * p * (mesh.positions[b as usize] - mesh.positions[a as usize]).length()
        })
        .sum();
    let sum_defects: f64 = defects.iter().sum();
    // About the bounding-box centre: the divergence-theorem sum cancels less far from the origin.
    let centre = 0.5 * (lo + hi);
    let predicted = Coefficients {
        volume: enclosed_volume(&mesh.map_positions(|p| p - centre)),
        area: total_area(&mesh),
        total_mean_curvature,
        total_angle_defect: sum_defects,
    };
    let mass = mass_diagonal(&mesh, &measures, MassKind::Mixed);
    // K_i = D_i / A_i pointwise, integrated back with the mass: ⟨K, 1⟩ = Σ K_i A_i.
    let sum_ka: f64 = defects
        .iter()
        .zip(&mass)
        .filter(|(_, a)| **a > 0.0)
        .map(|(d, a)| (d / a) * a)
        .sum();
    let two_pi_chi = 2.0 * PI * topology.euler_characteristic() as f64;
    let gauss_bonnet = GaussBonnet {
        sum_ka,
        sum_defects,
        two_pi_chi,
        residual: sum_ka - two_pi_chi,
    };
    let convexity = classify_convexity(&mesh, &topology, &psi);
    Ok(Prepared {
        mesh,
        topology,
        orientation_flipped,
        turning_angles: psi,
        angle_defects: defects,
        predicted,
        gauss_bonnet,
        convexity,
    })
}

/// Classify edges and vertices (see [`EdgeClass`], [`VertexClass`]) and sum the reflex-edge
/// correction, from the turning angles `psi` of an outward-oriented mesh.
pub fn classify_convexity(mesh: &TriMesh, topo: &Topology, psi: &[f64]) -> Convexity {
    let edges: Vec<EdgeClass> = psi
        .iter()
        .map(|&p| {
            if p > FLAT_ANGLE_TOLERANCE {
                EdgeClass::Convex
            } else if p < -FLAT_ANGLE_TOLERANCE {
                EdgeClass::Reflex
            } else {
                EdgeClass::Flat
            }
        })
        .collect();
    let nv = mesh.n_vertices();
    let (mut has_convex, mut has_reflex) = (vec![false; nv], vec![false; nv]);
    let mut reflex_correction = 0.0;
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        match edges[e] {
            EdgeClass::Convex => {
                has_convex[a as usize] = true;
                has_convex[b as usize] = true;
            }
            EdgeClass::Reflex => {
                has_reflex[a as usize] = true;
                has_reflex[b as usize] = true;
                let t = psi[e].abs();
                let len = (mesh.positions[b as usize] - mesh.positions[a as usize]).length();
                reflex_correction += len * ((0.5 * t).tan() - 0.5 * t);
            }
            EdgeClass::Flat => {}
        }
    }
    let vertices: Vec<Option<VertexClass>> = (0..nv)
        .map(|v| {
            if !topo.is_referenced(v) {
                None
            } else if !has_reflex[v] {
                Some(VertexClass::Convex)
            } else if has_convex[v] {
                Some(VertexClass::Saddle)
            } else {
                Some(VertexClass::Concave)
            }
        })
        .collect();
    let reflex_edges = edges.iter().filter(|c| **c == EdgeClass::Reflex).count();
    let saddle_vertices = vertices
        .iter()
        .filter(|c| **c == Some(VertexClass::Saddle))
        .count();
    let concave_vertices = vertices
        .iter()
        .filter(|c| **c == Some(VertexClass::Concave))
        .count();
    let referenced = topo.n_referenced_vertices().max(1);
    Convexity {
        nonconvex_edge_fraction: reflex_edges as f64 / edges.len().max(1) as f64,
        nonconvex_vertex_fraction: (saddle_vertices + concave_vertices) as f64 / referenced as f64,
        convex: reflex_edges == 0 && topo.n_components() == 1,
        edges,
        vertices,
        reflex_edges,
        saddle_vertices,
        concave_vertices,
        reflex_correction,
    }
}

/// The default radii: [`DEFAULT_EPS_COUNT`] values spaced geometrically from $10^{-3}$ to $1$
/// times the bounding-box diagonal.
pub fn default_eps(mesh: &TriMesh) -> Vec<f64> {
    let (lo, hi) = mesh.bounding_box();
    let diag = (hi - lo).length();
    let n = DEFAULT_EPS_COUNT;
    (0..n)
        .map(|i| diag * 10f64.powf(-3.0 + 3.0 * i as f64 / (n - 1) as f64))
        .collect()
}

/// Options of [`steiner`].
#[derive(Debug, Clone)]
pub struct SteinerOptions {
    /// Radii; `None` for [`default_eps`].
    pub eps: Option<Vec<f64>>,
    /// Sample budget of the measurement (see [`measure::measure_parallel_volumes`]).
    pub samples: u64,
    /// Seed of the sampler; the same seed gives the same result.
    pub seed: u64,
}

impl Default for SteinerOptions {
    fn default() -> Self {
        SteinerOptions {
            eps: None,
            samples: DEFAULT_SAMPLES,
            seed: 0,
        }
    }
}

/// A predicted coefficient beside its measured value.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Compared {
    /// From the mesh's geometry (divergence theorem, area, $\psi$, $D$).
    pub predicted: f64,
    /// From the fit of the measured volumes (`None` with too few radii to fit).
    pub measured: Option<f64>,
    /// Standard error of `measured`.
    pub measured_error: Option<f64>,
}

/// The four coefficients, predicted against measured.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ComparedCoefficients {
    /// $V$: the measured volume of the solid, $\hat V(0)$, from the same samples as the
    /// radii (the constant of the cubic fit is in [`SteinerReport::fit_volume`]).
    pub volume: Compared,
    /// $A$: the $\varepsilon$ coefficient of the fit of $V(\varepsilon) - V(0)$.
    pub area: Compared,
    /// $\sum\psi\lvert e\rvert/2$: the $\varepsilon^2$ coefficient of that fit.
    pub total_mean_curvature: Compared,
    /// $\sum D$: three times the $\varepsilon^3$ coefficient of that fit.
    pub total_angle_defect: Compared,
}

/// The full result of the Steiner check (serialises to the `hodge steiner --json` object).
#[derive(Debug, Clone, Serialize)]
pub struct SteinerReport {
    /// Predicted against measured coefficients.
    pub coefficients: ComparedCoefficients,
    /// The radii.
    pub eps: Vec<f64>,
    /// Predicted $V(\varepsilon)$ (the Steiner polynomial).
    pub predicted: Vec<f64>,
    /// Predicted $V(\varepsilon) - C\varepsilon^2$ with the reflex-edge correction $C$.
    pub predicted_reflex_corrected: Vec<f64>,
    /// Measured $V(\varepsilon)$.
    pub measured: Vec<f64>,
    /// Standard error of each measured volume.
    pub measured_error: Vec<f64>,
    /// (measured − predicted) / predicted.
    pub relative_difference: Vec<f64>,
    /// Whether $\lvert\text{measured} - \text{predicted}\rvert \le$ [`AGREEMENT_SIGMAS`] standard
    /// errors.
    pub agree: Vec<bool>,
    /// The largest radius up to which every radius agrees (`None` when the smallest does not).
    pub agree_up_to: Option<f64>,
    /// Whether the mesh bounds a convex solid.
    pub convex: bool,
    /// Fraction of reflex edges.
    pub nonconvex_edges: f64,
    /// Fraction of non-convex (saddle or concave) vertices.
    pub nonconvex_vertices: f64,
    /// Number of reflex edges.
    pub reflex_edges: usize,
    /// Number of saddle/mixed vertices.
    pub saddle_vertices: usize,
    /// Number of concave vertices.
    pub concave_vertices: usize,
    /// The reflex-edge correction $C$ of the $\varepsilon^2$ coefficient (see [`Convexity`]).
    pub reflex_correction: f64,
    /// Gauss–Bonnet.
    pub gauss_bonnet: GaussBonnet,
    /// Whether the input was inward oriented and was flipped.
    pub orientation_flipped: bool,
    /// Measured volume of the solid, $\hat V(0)$, with the same samples.
    pub measured_solid_volume: f64,
    /// Its standard error.
    pub measured_solid_volume_error: f64,
    /// Cubic fit of $\hat V(\varepsilon)$ over $\varepsilon = 0$ and the radii up to
    /// `fit_max_eps` (`None` with fewer than 3 radii).
    pub fit_volume: Option<PolyFit>,
    /// Fit of $\hat V(\varepsilon) - \hat V(0)$ by $c_1\varepsilon + c_2\varepsilon^2 + c_3\varepsilon^3$
    /// over the radii up to `fit_max_eps` (`None` with fewer than 3 radii). The measured
    /// area, total mean curvature and total angle defect come from it.
    pub fit_shell: Option<PolyFit>,
    /// The largest radius of the fits: the longest run of smallest radii on which the measured
    /// $V(\varepsilon) - V(0)$ is a cubic (every standardised residual at most
    /// [`CUBIC_RESIDUAL_Z`], and each radius predicted by the cubic of the smaller ones). All radii on a convex mesh; below the scale where distant parts
    /// of the surface meet on a non-convex one. Chosen from the measurement alone.
    pub fit_max_eps: Option<f64>,
    /// Agreement threshold in standard errors.
    pub agreement_sigmas: f64,
    /// Samples drawn.
    pub samples: u64,
    /// Distance queries made (cell centres and samples).
    pub distance_queries: u64,
    /// Seed used.
    pub seed: u64,
}

/// Run the Steiner check on `mesh`: predicted coefficients, independent measurement of the
/// parallel volumes, fits and agreement.
///
/// # Errors
/// Those of [`prepare`] (mesh not closed/oriented/manifold, degenerate faces) and of
/// [`measure::measure_parallel_volumes`] (bad radii or sample count).
pub fn steiner(
    mesh: &TriMesh,
    opts: &SteinerOptions,
    progress: &dyn Progress,
) -> Result<SteinerReport> {
    let prep = prepare(mesh)?;
    let eps = opts.eps.clone().unwrap_or_else(|| default_eps(&prep.mesh));
    let meas = measure_parallel_volumes(&prep.mesh, &eps, opts.samples, opts.seed, progress)?;
    Ok(compare(&prep, &meas, opts.seed))
}

/// Assemble the report from the predicted side and a measurement.
pub fn compare(prep: &Prepared, meas: &ParallelVolumes, seed: u64) -> SteinerReport {
    let c = prep.predicted;
    let eps = meas.eps.clone();
    let k = eps.len();
    let predicted: Vec<f64> = eps.iter().map(|&e| c.volume_at(e)).collect();
    let corr = prep.convexity.reflex_correction;
    let predicted_reflex_corrected: Vec<f64> = eps
        .iter()
        .zip(&predicted)
        .map(|(&e, p)| p - corr * e * e)
        .collect();
    let measured = meas.volumes.clone();
    let measured_error: Vec<f64> = (0..k).map(|i| meas.std_error(i)).collect();
    let relative_difference: Vec<f64> = measured
        .iter()
        .zip(&predicted)
        .map(|(m, p)| (m - p) / p)
        .collect();
    let agree: Vec<bool> = (0..k)
        .map(|i| (measured[i] - predicted[i]).abs() <= AGREEMENT_SIGMAS * measured_error[i])
        .collect();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| eps[a].total_cmp(&eps[b]));
    let mut agree_up_to = None;
    for &i in &order {
        if !agree[i] {
            break;
        }
        agree_up_to = Some(eps[i]);
    }

    let (fit_volume, fit_shell, fit_max_eps) = fit_cubic_range(meas, &order);
    let pick = |f: &Option<PolyFit>, i: usize, factor: f64| {
        (
            f.as_ref().map(|f| factor * f.coefficients[i]),
            f.as_ref().map(|f| factor * f.errors[i]),
        )
    };
    let cmp = |predicted: f64, (measured, measured_error): (Option<f64>, Option<f64>)| Compared {
        predicted,
        measured,
        measured_error,
    };
    let coefficients = ComparedCoefficients {
        volume: cmp(
            c.volume,
            (Some(meas.solid_volume), Some(meas.solid_std_error())),
        ),
        area: cmp(c.area, pick(&fit_shell, 0, 1.0)),
        total_mean_curvature: cmp(c.total_mean_curvature, pick(&fit_shell, 1, 1.0)),
        total_angle_defect: cmp(c.total_angle_defect, pick(&fit_shell, 2, 3.0)),
    };
    let cv = &prep.convexity;
    SteinerReport {
        coefficients,
        eps,
        predicted,
        predicted_reflex_corrected,
        measured,
        measured_error,
        relative_difference,
        agree,
        agree_up_to,
        convex: cv.convex,
        nonconvex_edges: cv.nonconvex_edge_fraction,
        nonconvex_vertices: cv.nonconvex_vertex_fraction,
        reflex_edges: cv.reflex_edges,
        saddle_vertices: cv.saddle_vertices,
        concave_vertices: cv.concave_vertices,
        reflex_correction: cv.reflex_correction,
        gauss_bonnet: prep.gauss_bonnet,
        orientation_flipped: prep.orientation_flipped,
        measured_solid_volume: meas.solid_volume,
        measured_solid_volume_error: meas.solid_std_error(),
        fit_volume,
        fit_shell,
        fit_max_eps,
        agreement_sigmas: AGREEMENT_SIGMAS,
        samples: meas.samples,
        distance_queries: meas.distance_queries,
        seed,
    }
}

/// Fit the cubic to the smallest radii: the longest ascending run (at least 3 radii) whose shell
/// fit has every standardised residual within [`CUBIC_RESIDUAL_Z`] and whose every radius past
/// the third is predicted, within as many standard errors, by the cubic of the smaller ones. Returns the volume fit, the
/// shell fit and the largest radius used.
fn fit_cubic_range(
    meas: &ParallelVolumes,
    order: &[usize],
) -> (Option<PolyFit>, Option<PolyFit>, Option<f64>) {
    let n_all = meas.n_level_sets();
    let mut best = (None, None, None);
    let mut prev: Option<PolyFit> = None;
    for m in 3..=order.len() {
        let sel = &order[..m];
        // Level-set indices: 0 the solid, i + 1 radius i.
        let idx: Vec<usize> = std::iter::once(0)
            .chain(sel.iter().map(|&i| i + 1))
            .collect();
        let n = idx.len();
        let x: Vec<f64> = std::iter::once(0.0)
            .chain(sel.iter().map(|&i| meas.eps[i]))
            .collect();
        let y: Vec<f64> = idx
            .iter()
            .map(|&l| {
                if l == 0 {
                    meas.solid_volume
                } else {
                    meas.volumes[l - 1]
                }
            })
            .collect();
        let cov: Vec<f64> = (0..n * n)
            .map(|ij| meas.covariance[idx[ij / n] * n_all + idx[ij % n]])
            .collect();
        // The shell S = V(ε) − V(0): Cov S_ij = C_ij − C_i0 − C_0j + C_00.
        let k = m;
        let shell: Vec<f64> = y[1..].iter().map(|v| v - y[0]).collect();
        let cs: Vec<f64> = (0..k * k)
            .map(|ij| {
                let (i, j) = (ij / k + 1, ij % k + 1);
                cov[i * n + j] - cov[i * n] - cov[j] + cov[0]
            })
            .collect();
        let fs = weighted_poly_fit(&x[1..], &shell, &cs, &[1, 2, 3]);
        let mut ok = fs.as_ref().is_some_and(|f| f.max_abs_z <= CUBIC_RESIDUAL_Z);
        // The newest radius must also be predicted by the cubic of the smaller ones: a free cubic
        // can bend through a kink (a torus's hole filling) that extrapolation exposes.
        if let (true, Some(prev)) = (m > 3, &prev) {
            let r = k - 1;
            let w = prev.eval_weights(x[k]);
            let mut var = cs[r * k + r];
            for i in 0..r {
                var -= 2.0 * w[i] * cs[i * k + r];
                for j in 0..r {
                    var += w[i] * cs[i * k + j] * w[j];
                }
            }
            let z = (shell[r] - prev.eval(x[k])) / var.max(f64::MIN_POSITIVE).sqrt();
            ok &= z.abs() <= CUBIC_RESIDUAL_Z;
        }
        if !ok && m > 3 {
            break;
        }
        let fv = weighted_poly_fit(&x, &y, &cov, &[0, 1, 2, 3]);
        best = (fv, fs.clone(), Some(x[n - 1]));
        if !ok {
            break;
        }
        prev = fs;
    }
    best
}
