//! `Mesh`: a triangle mesh with its topology, measures and cached operators (`hodge::Surface`),
//! and every quantity of the package as its methods.

use crate::flow::Flow;
use crate::{arrays, envelope, err, hodge_err, json, laplacian_kind, mass_kind, policy, run};
use arrays::{
    Owner, csc_parts, dense, index_rows, points, points_owned, read_field, read_mesh,
    read_positions, read_values, vector,
};
use glam::DVec3;
use hodge::Surface;
use hodge::export::{ExportFormat, ExportOptions, Quantity};
use hodge::flow::{Boundary, DegenerateMode, FlowKind, FlowOptions, Weights};
use hodge::spectrum::SpectrumOptions;
use hodge::steiner::SteinerOptions;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;

/// A triangle mesh with its topology, measures and cached operators (hodge::Surface).
#[pyclass(module = "hodge._hodge", name = "Mesh")]
pub(crate) struct Mesh {
    surface: Surface,
    /// The heat-method solver of the last `geodesic` call, with its t_factor's bits and its
    /// boundary condition.
    #[allow(clippy::type_complexity)]
    geodesic: std::sync::Mutex<
        Option<(
            u64,
            hodge::geodesic::HeatBoundary,
            std::sync::Arc<hodge::geodesic::HeatGeodesic>,
        )>,
    >,
}

#[pymethods]
impl Mesh {
    #[new]
    #[pyo3(signature = (v, f, degenerate = "error"))]
    fn new(
        py: Python<'_>,
        v: PyReadonlyArray2<'_, f64>,
        f: PyReadonlyArray2<'_, i64>,
        degenerate: &str,
    ) -> PyResult<Mesh> {
        let pol = policy(degenerate)?;
        let mesh = read_mesh(py, &v, &f)?;
        let surface = run(py, move || Surface::new(mesh, pol))?;
        Ok(Mesh {
            surface,
            geodesic: Default::default(),
        })
    }

    /// load(spec, degenerate) -> Mesh: a mesh file or a built-in surface, keeping its name.
    #[staticmethod]
    #[pyo3(signature = (spec, degenerate = "error"))]
    fn load(py: Python<'_>, spec: String, degenerate: &str) -> PyResult<Mesh> {
        let pol = policy(degenerate)?;
        let surface = run(py, move || Surface::load(&spec, pol))?;
        Ok(Mesh {
            surface,
            geodesic: Default::default(),
        })
    }

    fn set_positions(&mut self, py: Python<'_>, v: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let p = read_positions(py, &v, "V")?;
        let s = &mut self.surface;
        run(py, move || s.set_positions(p))?;
        *self.geodesic.lock().unwrap_or_else(|e| e.into_inner()) = None;
        Ok(())
    }

    fn source(&self) -> Option<String> {
        self.surface.source().map(str::to_string)
    }

    fn n_vertices(&self) -> usize {
        self.surface.mesh().n_vertices()
    }

    fn n_faces(&self) -> usize {
        self.surface.mesh().n_faces()
    }

    fn n_edges(&self) -> usize {
        self.surface.topology().n_edges()
    }

    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points(py, &self.surface.mesh().positions)
    }

    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        index_rows(py, &self.surface.mesh().triangles)
    }

    fn edges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        index_rows(py, &self.surface.topology().edges)
    }

    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.surface;
        let r = run(py, || s.report())?;
        json(py, &envelope(&s.loaded().source, &r)?)
    }

    fn d0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.d0().clone()))?)
    }

    fn d1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.d1().clone()))?)
    }

    fn star0<'py>(
        &self,
        py: Python<'py>,
        mass: &str,
        inverse: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star0_inv(k)?.clone()
            } else {
                s.star0(k).clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn star1<'py>(&self, py: Python<'py>, inverse: bool) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star1_inv()?.clone()
            } else {
                s.star1().clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn star2<'py>(&self, py: Python<'py>, inverse: bool) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let m = run(py, || {
            Ok(if inverse {
                s.star2_inv()?.clone()
            } else {
                s.star2()?.clone()
            })
        })?;
        csc_parts(py, m)
    }

    fn laplacian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.laplacian().clone()))?)
    }

    fn gradient<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.gradient().clone()))?)
    }

    fn divergence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.divergence().clone()))?)
    }

    fn curl<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.curl().clone()))?)
    }

    fn face_areas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vector(py, self.surface.face_areas().to_vec()))
    }

    fn face_normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points(py, self.surface.face_normals())
    }

    /// The distance from `sources` with t = t_factor·h² and the heat step's `boundary`
    /// ("neumann" or "averaged"), the solver cached per (t_factor, boundary).
    fn geodesic<'py>(
        &self,
        py: Python<'py>,
        sources: Vec<i64>,
        t_factor: f64,
        boundary: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let boundary: hodge::geodesic::HeatBoundary = boundary
            .parse()
            .map_err(|e: hodge::Error| err(e.to_string()))?;
        let sources: Vec<usize> = sources
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                usize::try_from(v).map_err(|_| err(format!("source {k} is vertex {v}, negative")))
            })
            .collect::<PyResult<_>>()?;
        let cached = self
            .geodesic
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .filter(|(bits, b, _)| *bits == t_factor.to_bits() && *b == boundary)
            .map(|(_, _, g)| g.clone());
        let s = &self.surface;
        let solver = match cached {
            Some(g) => g,
            None => {
                let g = std::sync::Arc::new(run(py, || {
                    hodge::geodesic::HeatGeodesic::with_boundary(s, t_factor, boundary)
                })?);
                *self.geodesic.lock().unwrap_or_else(|e| e.into_inner()) =
                    Some((t_factor.to_bits(), boundary, g.clone()));
                g
            }
        };
        Ok(vector(py, run(py, || solver.distance(&sources))?))
    }

    /// laplacian_of(laplacian, mass) -> (csc parts of L, mass vector) of the Laplacian kind.
    fn laplacian_of<'py>(
        &self,
        py: Python<'py>,
        laplacian: &str,
        mass: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (lk, kind) = (laplacian_kind(laplacian)?, mass_kind(mass)?);
        let s = &self.surface;
        let (l, m) = run(py, || {
            let (l, m) = s.laplacian_of(lk, kind)?;
            Ok((l.clone(), m.to_vec()))
        })?;
        PyTuple::new(py, [csc_parts(py, l)?.into_any(), vector(py, m).into_any()])
    }

    /// intrinsic_delaunay() -> (csc parts of L, csc parts of M, n_flips).
    fn intrinsic_delaunay<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let (l, m, n) = run(py, || {
            let r = s.intrinsic_delaunay()?;
            Ok((r.laplacian.clone(), r.mass_matrix.clone(), r.n_flips))
        })?;
        let n = n.into_pyobject(py)?.into_any();
        PyTuple::new(
            py,
            [
                csc_parts(py, l)?.into_any(),
                csc_parts(py, m)?.into_any(),
                n,
            ],
        )
    }

    fn galerkin_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.galerkin_mass().clone()))?)
    }

    fn cotan_weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.cotan_weights().to_vec()))?))
    }

    fn mass_diagonal<'py>(
        &self,
        py: Python<'py>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.mass_diagonal(k).to_vec()))?))
    }

    fn angle_defects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        Ok(vector(py, run(py, || Ok(s.angle_defects().to_vec()))?))
    }

    /// The curvature fields (NumPy arrays).
    fn curvature<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyDict>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let (hn, c) = run(py, || {
            let c = s.curvature_shared(k)?;
            Ok((c.mean_curvature_normal(), c))
        })?;
        // The cached arrays are handed over as read-only views, kept alive by `owner` (an
        // `Arc` of the cache entry: it outlives set_positions and the Mesh).
        let owner = Owner::wrap(py, c.clone())?;
        let d = PyDict::new(py);
        d.set_item("HN", points_owned(py, hn)?)?;
        // κ₁, κ₂ are computed on demand (the Curvature does not store them): owned arrays.
        let (k1, k2): (Vec<f64>, Vec<f64>) = c
            .principal_curvatures()
            .into_iter()
            .map(|k| (k[0], k[1]))
            .unzip();
        d.set_item("k1", vector(py, k1))?;
        d.set_item("k2", vector(py, k2))?;
        // SAFETY: every slice below lies in the Curvature `owner` holds, which is immutable.
        unsafe {
            d.set_item("H", arrays::shared_vector(&owner, &c.mean_curvature)?)?;
            d.set_item("K", arrays::shared_vector(&owner, &c.gaussian_curvature)?)?;

            d.set_item("normals", arrays::shared_points(&owner, &c.normals)?)?;
            d.set_item(
                "angle_defect",
                arrays::shared_vector(&owner, &c.angle_defect)?,
            )?;
            d.set_item("area", arrays::shared_vector(&owner, &c.mass)?)?;
            d.set_item("boundary", arrays::shared_vector(&owner, &c.boundary)?)?;
        }
        Ok(d)
    }

    /// The summary of `hodge curvature --json` (a dict; the flip count is in `info()`).
    fn curvature_summary<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyAny>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        let r = run(py, || hodge::report::CurvatureReport::new(s, k, false))?;
        json(py, &envelope(&r.summary.source, &r)?)
    }

    fn steiner<'py>(
        &self,
        py: Python<'py>,
        eps: Option<Vec<f64>>,
        samples: u64,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.surface;
        let opts = SteinerOptions { eps, samples, seed };
        let r = run(py, || hodge::steiner::steiner(s.mesh(), &opts, &()))?;
        json(py, &r)
    }

    fn spectrum<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        mass: &str,
        laplacian: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let kind = mass_kind(mass)?;
        let lk = laplacian_kind(laplacian)?;
        let s = &self.surface;
        let o = SpectrumOptions::default();
        let sp = run(py, || {
            if lk.is_intrinsic() {
                let (l, m) = s.laplacian_of(lk, kind)?;
                hodge::spectrum::eigenpairs_matrix(l, m, k, o, &())
            } else {
                s.spectrum(k, kind, o)
            }
        })?;
        PyTuple::new(
            py,
            [
                vector(py, sp.eigenvalues.clone()).into_any(),
                dense(py, &sp.eigenvectors)?.into_any(),
            ],
        )
    }

    fn hodge_laplacian1<'py>(&self, py: Python<'py>, mass: &str) -> PyResult<Bound<'py, PyTuple>> {
        let k = mass_kind(mass)?;
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.hodge_laplacian1(k)?.clone()))?)
    }

    fn hodge_laplacian2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.hodge_laplacian2()?.clone()))?)
    }

    /// (negative, zero, positive) counts of the cotan weights.
    fn weight_signs(&self) -> (usize, usize, usize) {
        let w = self.surface.weight_signs();
        (w.negative, w.zero, w.positive)
    }

    /// The Whitney mass matrix of 1-forms M1 (E×E).
    fn whitney_mass1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        csc_parts(py, run(py, || Ok(s.whitney_mass1()))?)
    }

    #[pyo3(signature = (omega, inner_product = "whitney"))]
    fn decompose<'py>(
        &self,
        py: Python<'py>,
        omega: numpy::PyReadonlyArray1<'py, f64>,
        inner_product: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.surface;
        let om = omega
            .as_slice()
            .map_err(|_| err("omega: not contiguous"))?
            .to_vec();
        let r = run(py, || {
            s.hodge_decomposer_with(
                inner_product.parse()?,
                hodge::solve::CholeskyOptions::default(),
            )?
            .decompose(&om)
        })?;
        PyTuple::new(
            py,
            [
                vector(py, r.exact).into_any(),
                vector(py, r.coexact).into_any(),
                vector(py, r.harmonic).into_any(),
                vector(py, r.alpha).into_any(),
                vector(py, r.beta).into_any(),
            ],
        )
    }

    #[pyo3(signature = (inner_product = "whitney"))]
    fn harmonic_basis<'py>(
        &self,
        py: Python<'py>,
        inner_product: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.surface;
        let b = run(py, || {
            s.harmonic_basis_with(
                inner_product.parse()?,
                hodge::solve::CholeskyOptions::default(),
            )
        })?;
        dense(py, &b.forms)
    }

    fn whitney<'py>(
        &self,
        py: Python<'py>,
        omega: numpy::PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.surface;
        let om = omega
            .as_slice()
            .map_err(|_| err("omega: not contiguous"))?
            .to_vec();
        let v = run(py, || s.whitney_field(&om))?;
        points(py, &v)
    }

    fn integrate_face_field<'py>(
        &self,
        py: Python<'py>,
        field: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = &self.surface;
        let shape = field.shape();
        if shape[1] != 3 {
            return Err(err(format!(
                "field: expected shape (F, 3), got ({}, {})",
                shape[0], shape[1]
            )));
        }
        let flat = arrays::c_order_slice(&field, "field")?;
        let v: Vec<DVec3> = flat
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        Ok(vector(py, run(py, || s.integrate_face_field(&v))?))
    }

    fn screened_poisson<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let u = run(py, || s.screened_poisson(t, kind)?.solve(rhs.as_ref()))?;
        dense(py, &u)
    }

    fn poisson<'py>(
        &self,
        py: Python<'py>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let u = run(py, || s.poisson(kind)?.solve(rhs.as_ref()))?;
        dense(py, &u)
    }

    /// (M + tL)_II u_I = (M f)_I − t L_IB u_B with u = values on `fixed`.
    fn screened_poisson_fixed<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.solve_fixed(py, Some(t), f, mass, fixed, values)
    }

    /// L_II u_I = (M f)_I − L_IB u_B with u = values on `fixed` (f = 0: harmonic interpolation).
    fn poisson_fixed<'py>(
        &self,
        py: Python<'py>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.solve_fixed(py, None, f, mass, fixed, values)
    }

    #[allow(clippy::too_many_arguments)]
    fn flow(
        &self,
        py: Python<'_>,
        flow: &str,
        dt: f64,
        mass: &str,
        explicit: bool,
        weights: Option<&str>,
        lambda_: f64,
        mu: f64,
        boundary: &str,
        degenerate: &str,
        pins: Vec<usize>,
        laplacian: &str,
    ) -> PyResult<Flow> {
        let w = |d: Weights| -> PyResult<Weights> {
            match weights {
                None => Ok(d),
                Some("cotan") => Ok(Weights::Cotan),
                Some("uniform") => Ok(Weights::Uniform),
                Some(o) => Err(err(format!(
                    "weights: expected 'cotan' or 'uniform', got {o:?}"
                ))),
            }
        };
        let kind = match flow {
            "mcf" => FlowKind::Mcf,
            "cmcf" => FlowKind::Cmcf,
            "laplacian" if explicit => FlowKind::LaplacianExplicit(w(Weights::Cotan)?),
            "laplacian" => FlowKind::LaplacianImplicit(w(Weights::Cotan)?),
            "taubin" => FlowKind::Taubin {
                lambda: lambda_,
                mu,
                weights: w(Weights::Uniform)?,
            },
            o => {
                return Err(err(format!(
                    "flow: expected 'mcf', 'cmcf', 'laplacian' or 'taubin', got {o:?}"
                )));
            }
        };
        let mut opts = FlowOptions::new(kind);
        opts.dt = dt;
        opts.mass = mass_kind(mass)?;
        opts.laplacian = laplacian_kind(laplacian)?;
        opts.boundary = match boundary {
            "fixed" => Boundary::Fixed,
            "free" => Boundary::Free,
            o => {
                return Err(err(format!(
                    "boundary: expected 'fixed' or 'free', got {o:?}"
                )));
            }
        };
        opts.degenerate = match degenerate {
            "stop" | "error" => DegenerateMode::Stop,
            "clamp" => DegenerateMode::Clamp,
            "drop" => DegenerateMode::Drop,
            o => {
                return Err(err(format!(
                    "degenerate: expected 'stop', 'drop' or 'clamp', got {o:?}"
                )));
            }
        };
        let s = &self.surface;
        let inner = run(py, || {
            hodge::flow::Flow::with_pins(s.mesh().clone(), opts, &pins)
        })?;
        Ok(Flow {
            inner: std::sync::Mutex::new(inner),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn export<'py>(
        &self,
        py: Python<'py>,
        dir: PathBuf,
        ops: &str,
        format: &str,
        mass: &str,
        force: bool,
        compress: bool,
        laplacian: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let requests = Quantity::parse_requests(ops).map_err(hodge_err)?;
        let opts = ExportOptions {
            format: format.parse::<ExportFormat>().map_err(hodge_err)?,
            mass: mass_kind(mass)?,
            force,
            compress,
            laplacian: laplacian_kind(laplacian)?,
        };
        let s = &self.surface;
        let manifest = run(py, || {
            hodge::export::export_requests(s, &requests, &dir, &opts)
        })?;
        json(py, &manifest)
    }
}

impl Mesh {
    /// The screened (`t`) or plain Poisson solve with values fixed on `fixed`.
    fn solve_fixed<'py>(
        &self,
        py: Python<'py>,
        t: Option<f64>,
        f: PyReadonlyArray2<'py, f64>,
        mass: &str,
        fixed: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = mass_kind(mass)?;
        let s = &self.surface;
        let rhs = read_field(&f, s.mesh().n_vertices())?;
        let vals = read_values(&values, fixed.len())?;
        let u = run(py, || match t {
            Some(t) => s
                .screened_poisson_fixed(t, kind, &fixed)?
                .solve_fixed(rhs.as_ref(), vals.as_ref()),
            None => s
                .poisson_fixed(kind, &fixed)?
                .solve_fixed(rhs.as_ref(), vals.as_ref()),
        })?;
        dense(py, &u)
    }
}
