//! Built-in surfaces, usable wherever a mesh path is accepted, with their analytic curvature.
//!
//! | spec | surface | triangles | analytic H, K |
//! |---|---|---|---|
//! | `icosphere[:L]` | unit sphere: icosahedron split 1:4 `L` times (default 3), new vertices projected | 20·4^L | H = 1, K = 1 |
//! | `torus[:NxM]` | R = 2, r = 1, an N×M grid in (u, v), every quad split along the same diagonal (default 64x32) | 2NM | H = (R + 2r cos v)/(2r(R + r cos v)), K = cos v/(r(R + r cos v)) |
//! | `cylinder[:NxM]` | open cylinder of radius 1 and height 1, N around, M along (default 64x16) | 2NM | H = 1/2, K = 0 |
//! | `grid[:N]` | the unit square in the plane z = 0, N×N quads split (default 16) | 2N² | H = 0, K = 0 |
//! | `cube` | the unit cube `[0,1]^3` | 12 | — |
//! | `tetrahedron`, `octahedron`, `icosahedron` | regular solids (octahedron and icosahedron inscribed in the unit sphere) | 4, 8, 20 | — |
//!
//! All closed surfaces are oriented with outward normals, so H > 0 on the sphere.

use super::TriMesh;
use super::subdivide::midpoint_subdivide;
use crate::error::{Error, Result};
use glam::DVec3;
use std::f64::consts::PI;

/// Major radius of the built-in torus.
pub const TORUS_R: f64 = 2.0;
/// Minor radius of the built-in torus.
pub const TORUS_MINOR_R: f64 = 1.0;

/// A built-in surface (see the module documentation for the syntax).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// Unit sphere: icosahedron split 1:4 `level` times, midpoints projected to the sphere.
    Icosphere {
        /// Number of 1:4 splits.
        level: u32,
    },
    /// Torus with R = 2, r = 1 on an `n` (around the axis) × `m` (around the tube) grid.
    Torus {
        /// Samples in the angle u around the symmetry axis.
        n: u32,
        /// Samples in the angle v around the tube.
        m: u32,
    },
    /// Open cylinder, radius 1, height 1: `n` around, `m` along.
    Cylinder {
        /// Samples around.
        n: u32,
        /// Segments along the axis.
        m: u32,
    },
    /// The unit square, `n`×`n` quads each split into two triangles.
    Grid {
        /// Quads per side.
        n: u32,
    },
    /// The unit cube `[0,1]^3`, 12 triangles.
    Cube,
    /// The regular tetrahedron with vertices (±1, ±1, ±1) of even parity.
    Tetrahedron,
    /// The regular octahedron with vertices ±e_i.
    Octahedron,
    /// The regular icosahedron inscribed in the unit sphere.
    Icosahedron,
}

/// Analytic mean (H) and Gaussian (K) curvature at a point of a built-in smooth surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyticCurvature {
    /// Mean curvature (κ₁ + κ₂)/2, positive on the sphere with outward normals.
    pub h: f64,
    /// Gaussian curvature κ₁κ₂.
    pub k: f64,
}

/// The most triangles a built-in surface may have (a larger specification is refused).
pub const MAX_TRIANGLES: u64 = 50_000_000;

fn parse_u32(spec: &str, s: &str, what: &str) -> Result<u32> {
    s.trim().parse::<u32>().map_err(|_| Error::BadBuiltin {
        spec: spec.to_string(),
        message: format!("{what} must be a non-negative integer, got {s:?}"),
    })
}

fn parse_nxm(spec: &str, s: &str) -> Result<(u32, u32)> {
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(|| Error::BadBuiltin {
        spec: spec.to_string(),
        message: format!("expected NxM, got {s:?}"),
    })?;
    Ok((parse_u32(spec, a, "N")?, parse_u32(spec, b, "M")?))
}

impl Builtin {
    /// Parse a built-in surface specification.
    ///
    /// Returns `Ok(None)` when `spec` does not name a built-in surface (it is then a file path),
    /// and an error when it names one with bad parameters (`torus:2x1`, `icosphere:x`).
    ///
    /// # Errors
    /// [`Error::BadBuiltin`] for a known name with unusable parameters.
    pub fn parse(spec: &str) -> Result<Option<Builtin>> {
        let (name, arg) = match spec.split_once(':') {
            Some((n, a)) => (n, Some(a)),
            None => (spec, None),
        };
        let bad = |message: String| Error::BadBuiltin {
            spec: spec.to_string(),
            message,
        };
        let no_arg = |b: Builtin| match arg {
            None => Ok(Some(b)),
            Some(_) => Err(bad(format!("`{name}` takes no parameter"))),
        };
        let b = match name {
            "icosphere" | "sphere" => {
                let level = match arg {
                    Some(a) => parse_u32(spec, a, "level")?,
                    None => 3,
                };
                Builtin::Icosphere { level }
            }
            "torus" => {
                let (n, m) = match arg {
                    Some(a) => parse_nxm(spec, a)?,
                    None => (64, 32),
                };
                if n < 3 || m < 3 {
                    return Err(bad("N and M must be at least 3".into()));
                }
                Builtin::Torus { n, m }
            }
            "cylinder" => {
                let (n, m) = match arg {
                    Some(a) => parse_nxm(spec, a)?,
                    None => (64, 16),
                };
                if n < 3 || m < 1 {
                    return Err(bad("N must be at least 3 and M at least 1".into()));
                }
                Builtin::Cylinder { n, m }
            }
            "grid" | "plane" => {
                let n = match arg {
                    Some(a) => parse_u32(spec, a, "N")?,
                    None => 16,
                };
                if n < 1 {
                    return Err(bad("N must be at least 1".into()));
                }
                Builtin::Grid { n }
            }
            "cube" => return no_arg(Builtin::Cube),
            "tetrahedron" => return no_arg(Builtin::Tetrahedron),
            "octahedron" => return no_arg(Builtin::Octahedron),
            "icosahedron" => return no_arg(Builtin::Icosahedron),
            _ => return Ok(None),
        };
        if b.n_triangles() > MAX_TRIANGLES {
            let levels = match b {
                Builtin::Icosphere { .. } => {
                    let top = (0..)
                        .take_while(|&l| 20 * 4u64.pow(l) <= MAX_TRIANGLES)
                        .last();
                    format!(" (icosphere levels up to {})", top.unwrap_or(0))
                }
                _ => String::new(),
            };
            return Err(bad(format!(
                "it would have {} triangles; at most {MAX_TRIANGLES} are built{levels}",
                b.triangle_count_text()
            )));
        }
        Ok(Some(b))
    }

    /// The canonical specification, e.g. `torus:64x32`.
    pub fn spec(&self) -> String {
        match self {
            Builtin::Icosphere { level } => format!("icosphere:{level}"),
            Builtin::Torus { n, m } => format!("torus:{n}x{m}"),
            Builtin::Cylinder { n, m } => format!("cylinder:{n}x{m}"),
            Builtin::Grid { n } => format!("grid:{n}"),
            Builtin::Cube => "cube".into(),
            Builtin::Tetrahedron => "tetrahedron".into(),
            Builtin::Octahedron => "octahedron".into(),
            Builtin::Icosahedron => "icosahedron".into(),
        }
    }

    /// Number of triangles the surface has (saturating at `u64::MAX`, which only a
    /// specification that [`Builtin::parse`] refuses reaches).
    pub fn n_triangles(&self) -> u64 {
        match *self {
            Builtin::Icosphere { level } => 20u64.saturating_mul(4u64.saturating_pow(level)),
            Builtin::Torus { n, m } | Builtin::Cylinder { n, m } => {
                (n as u64 * m as u64).saturating_mul(2)
            }
            Builtin::Grid { n } => (n as u64 * n as u64).saturating_mul(2),
            Builtin::Cube => 12,
            Builtin::Tetrahedron => 4,
            Builtin::Octahedron => 8,
            Builtin::Icosahedron => 20,
        }
    }

    /// The number of triangles, written out exactly however large (`20·4^100` for an
    /// icosphere beyond 128-bit integers): for messages.
    fn triangle_count_text(&self) -> String {
        let exact: Option<u128> = match *self {
            Builtin::Icosphere { level } => {
                4u128.checked_pow(level).and_then(|p| p.checked_mul(20))
            }
            Builtin::Torus { n, m } | Builtin::Cylinder { n, m } => Some(2 * n as u128 * m as u128),
            Builtin::Grid { n } => Some(2 * n as u128 * n as u128),
            _ => Some(self.n_triangles() as u128),
        };
        match (exact, self) {
            (Some(t), _) => t.to_string(),
            (None, Builtin::Icosphere { level }) => format!("20·4^{level}"),
            (None, _) => unreachable!("only the icosphere grows beyond 128 bits"),
        }
    }

    /// Build the mesh.
    pub fn mesh(&self) -> TriMesh {
        match *self {
            Builtin::Icosphere { level } => {
                let mut m = icosahedron();
                for _ in 0..level {
                    m = midpoint_subdivide(&m, Some(&|p: DVec3| p.normalize()));
                }
                m
            }
            Builtin::Torus { n, m } => torus(n, m),
            Builtin::Cylinder { n, m } => cylinder(n, m),
            Builtin::Grid { n } => grid(n),
            Builtin::Cube => cube(),
            Builtin::Tetrahedron => orient_outward(
                vec![
                    DVec3::new(1.0, 1.0, 1.0),
                    DVec3::new(1.0, -1.0, -1.0),
                    DVec3::new(-1.0, 1.0, -1.0),
                    DVec3::new(-1.0, -1.0, 1.0),
                ],
                vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
                DVec3::ZERO,
            ),
            Builtin::Octahedron => {
                let p = vec![
                    DVec3::X,
                    -DVec3::X,
                    DVec3::Y,
                    -DVec3::Y,
                    DVec3::Z,
                    -DVec3::Z,
                ];
                let mut t = Vec::new();
                for &a in &[0u32, 1] {
                    for &b in &[2u32, 3] {
                        for &c in &[4u32, 5] {
                            t.push([a, b, c]);
                        }
                    }
                }
                orient_outward(p, t, DVec3::ZERO)
            }
            Builtin::Icosahedron => icosahedron(),
        }
    }

    /// Whether the surface is closed (no boundary).
    pub fn is_closed(&self) -> bool {
        !matches!(self, Builtin::Grid { .. } | Builtin::Cylinder { .. })
    }

    /// The analytic curvature at a point of the smooth surface this mesh samples, if it samples one.
    ///
    /// The polyhedra (cube, tetrahedron, ...) have none. On the torus the angle v is recovered
    /// from the point, so `p` should lie on (or near) the surface.
    pub fn analytic_curvature(&self, p: DVec3) -> Option<AnalyticCurvature> {
        match self {
            Builtin::Icosphere { .. } => Some(AnalyticCurvature { h: 1.0, k: 1.0 }),
            Builtin::Torus { .. } => {
                let (big, r) = (TORUS_R, TORUS_MINOR_R);
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                // cos v from the point: rho = R + r cos v.
                let cos_v = ((rho - big) / r).clamp(-1.0, 1.0);
                let s = big + r * cos_v;
                Some(AnalyticCurvature {
                    h: (big + 2.0 * r * cos_v) / (2.0 * r * s),
                    k: cos_v / (r * s),
                })
            }
            Builtin::Cylinder { .. } => Some(AnalyticCurvature { h: 0.5, k: 0.0 }),
            Builtin::Grid { .. } => Some(AnalyticCurvature { h: 0.0, k: 0.0 }),
            _ => None,
        }
    }
}

/// Flip any triangle of a convex solid whose normal points towards `center`.
fn orient_outward(positions: Vec<DVec3>, mut triangles: Vec<[u32; 3]>, center: DVec3) -> TriMesh {
    for t in &mut triangles {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let n = (b - a).cross(c - a);
        if n.dot((a + b + c) / 3.0 - center) < 0.0 {
            t.swap(1, 2);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

fn icosahedron() -> TriMesh {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p = Vec::with_capacity(12);
    for &s1 in &[-1.0, 1.0] {
        for &s2 in &[-1.0, 1.0] {
            p.push(DVec3::new(0.0, s1, s2 * phi));
            p.push(DVec3::new(s1, s2 * phi, 0.0));
            p.push(DVec3::new(s2 * phi, 0.0, s1));
        }
    }
    let p: Vec<DVec3> = p.into_iter().map(|v| v.normalize()).collect();
    // The 20 faces are the triples of mutually adjacent (nearest-neighbour) vertices.
    let mut min_d2 = f64::INFINITY;
    for i in 0..12 {
        for j in i + 1..12 {
            min_d2 = min_d2.min((p[i] - p[j]).length_squared());
        }
    }
    let adj = |i: usize, j: usize| (p[i] - p[j]).length_squared() < min_d2 * 1.01;
    let mut t = Vec::with_capacity(20);
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if adj(i, j) && adj(j, k) && adj(i, k) {
                    t.push([i as u32, j as u32, k as u32]);
                }
            }
        }
    }
    debug_assert_eq!(t.len(), 20);
    orient_outward(p, t, DVec3::ZERO)
}

fn cube() -> TriMesh {
    let mut p = Vec::with_capacity(8);
    for i in 0..8u32 {
        p.push(DVec3::new(
            (i & 1) as f64,
            ((i >> 1) & 1) as f64,
            ((i >> 2) & 1) as f64,
        ));
    }
    // Two triangles per face, as corner-index quads.
    let quads = [
        [0, 2, 3, 1], // z = 0
        [4, 5, 7, 6], // z = 1
        [0, 1, 5, 4], // y = 0
        [2, 6, 7, 3], // y = 1
        [0, 4, 6, 2], // x = 0
        [1, 3, 7, 5], // x = 1
    ];
    let mut t = Vec::with_capacity(12);
    for q in quads {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    orient_outward(p, t, DVec3::splat(0.5))
}

/// Triangles of an `n`×`m` quad grid on vertices `index(i, j)`, each quad split along (i,j)-(i+1,j+1).
fn grid_triangles(n: u32, m: u32, index: impl Fn(u32, u32) -> u32) -> Vec<[u32; 3]> {
    let mut t = Vec::with_capacity(2 * n as usize * m as usize);
    for j in 0..m {
        for i in 0..n {
            let a = index(i, j);
            let b = index(i + 1, j);
            let c = index(i + 1, j + 1);
            let d = index(i, j + 1);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    t
}

fn torus(n: u32, m: u32) -> TriMesh {
    let (big, r) = (TORUS_R, TORUS_MINOR_R);
    let mut p = Vec::with_capacity(n as usize * m as usize);
    for j in 0..m {
        let v = 2.0 * PI * j as f64 / m as f64;
        for i in 0..n {
            let u = 2.0 * PI * i as f64 / n as f64;
            let s = big + r * v.cos();
            p.push(DVec3::new(s * u.cos(), s * u.sin(), r * v.sin()));
        }
    }
    // (u, v) -> (d/du x d/dv) points outward, so (i,j),(i+1,j),(i+1,j+1) is counter-clockwise.
    let t = grid_triangles(n, m, |i, j| (j % m) * n + (i % n));
    TriMesh {
        positions: p,
        triangles: t,
    }
}

fn cylinder(n: u32, m: u32) -> TriMesh {
    let mut p = Vec::with_capacity(n as usize * (m as usize + 1));
    for j in 0..=m {
        let z = j as f64 / m as f64;
        for i in 0..n {
            let u = 2.0 * PI * i as f64 / n as f64;
            p.push(DVec3::new(u.cos(), u.sin(), z));
        }
    }
    let t = grid_triangles(n, m, |i, j| j * n + (i % n));
    TriMesh {
        positions: p,
        triangles: t,
    }
}

fn grid(n: u32) -> TriMesh {
    let mut p = Vec::with_capacity((n as usize + 1).pow(2));
    for j in 0..=n {
        for i in 0..=n {
            p.push(DVec3::new(i as f64 / n as f64, j as f64 / n as f64, 0.0));
        }
    }
    let t = grid_triangles(n, n, |i, j| j * (n + 1) + i);
    TriMesh {
        positions: p,
        triangles: t,
    }
}
