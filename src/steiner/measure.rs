//! The independent measurement: volumes of the parallel bodies $\{x : d(x, S) \le \varepsilon\}$
//! of the solid $S$ bounded by a closed mesh, by adaptive stratified Monte Carlo on an octree.
//!
//! Nothing here uses turning angles or angle defects. The only geometric inputs are exact
//! point-to-triangle distances and an inside/outside test, both from a parry3d `TriMesh` (a BVH
//! over the triangles; inside/outside from the sign of the offset against the angle-weighted
//! pseudo-normal of the nearest feature, Bærentzen & Aanæs 2005, exact for a closed, oriented,
//! manifold, non-self-intersecting mesh).
//!
//! # The estimator
//! Let $u(x)$ be the unsigned distance from $x$ to the surface. The distance is 1-Lipschitz, so
//! for a cube $C$ of centre $c$ and half-diagonal $h$, every $x \in C$ has
//! $u(x) \in [u(c) - h, u(c) + h]$. Hence, for each "level set" $k$ (the solid, $k = 0$, and the
//! parallel body of radius $\varepsilon_k$), the indicator of the body is *proven* constant on $C$
//! when
//! - $u(c) > h$ (the cube does not meet the surface) and the centre is inside: $1$;
//! - $u(c) + h \le \varepsilon_k$: $1$ (every point is inside or within $\varepsilon_k$);
//! - the centre is outside and $u(c) - h > \varepsilon_k$: $0$.
//!
//! Cubes proven constant are integrated exactly. The others ("mixed" for $k$) are split 1:8,
//! breadth first, each level set refining while its number of mixed cells stays within its share
//! of the sample budget; the mixed leaves get $q \ge 2$ independent uniform samples each. The
//! estimate of every level set uses the *same* samples (common random numbers), so differences
//! such as $V(\varepsilon) - V(0)$ keep no noise from the parts they share.
//!
//! # The error estimate
//! With $q \ge 2$ independent samples in each leaf, the sample covariance of the indicator vector
//! in the leaf, divided by $q$ and multiplied by the leaf volume squared, is an unbiased estimate
//! of the covariance of that leaf's contribution; leaves are independent, so the sum is an
//! unbiased estimate of the full covariance matrix of the estimated volumes (all level sets,
//! solid included). Standard errors are its diagonal's square roots.
//!
//! # Determinism
//! Leaf $\ell$ draws its samples from ChaCha8 seeded with the user's seed on stream
//! $\mathrm{id}(\ell)$ (its depth and integer coordinates), and the root cube's seeded random
//! offset comes from its own stream, so the result depends on the seed
//! only, not on the number of threads or their scheduling; sums are reduced in a fixed order.

use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use glam::DVec3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh as PTriMesh, TriMeshFlags};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// The deepest octree level (cells $2^{-19}$ of the root): keeps leaf ids in 64 bits.
pub const MAX_DEPTH: u32 = 19;
/// The most level sets (solid plus radii) measured at once.
pub const MAX_LEVEL_SETS: usize = 64;
/// The largest sample budget: the octree's cells and leaves are held in memory, about 20 bytes
/// per sample of the budget (3·10⁷ samples: 614 MB), so a larger budget is refused rather than
/// allowed to exhaust memory.
pub const MAX_SAMPLES: u64 = 100_000_000;
/// The most samples one leaf cell gets.
const MAX_SAMPLES_PER_LEAF: u64 = 64;
/// Cells handed to one rayon task.
const CHUNK: usize = 256;

/// Progress of a long measurement, for a progress bar. Every method has a no-op default.
pub trait Progress: Sync {
    /// A new stage starts with `total` work units (cells to evaluate).
    fn stage(&self, _name: &str, _total: u64) {}
    /// `n` more work units of the current stage are done.
    fn advance(&self, _n: u64) {}
    /// The measurement is over.
    fn finish(&self) {}
}

/// No progress reporting.
impl Progress for () {}

/// The measured volumes of the solid and of its parallel bodies, with their covariance.
#[derive(Debug, Clone)]
pub struct ParallelVolumes {
    /// The radii $\varepsilon_k$, in the order given.
    pub eps: Vec<f64>,
    /// Measured volume of the solid itself, $\hat V(0)$ (same samples as the rest).
    pub solid_volume: f64,
    /// Measured volumes $\hat V(\varepsilon_k)$ of $\{x : d(x, S) \le \varepsilon_k\}$.
    pub volumes: Vec<f64>,
    /// Estimated covariance of $(\hat V(0), \hat V(\varepsilon_1), \dots)$, row-major,
    /// $(K+1)\times(K+1)$, index 0 the solid.
    pub covariance: Vec<f64>,
    /// Random samples drawn (distance queries at sample points).
    pub samples: u64,
    /// All distance queries (cell centres and samples).
    pub distance_queries: u64,
    /// Leaf cells that were sampled.
    pub leaf_cells: u64,
    /// Deepest octree level reached.
    pub depth: u32,
    /// Side of the root cube: 1.1 times that of the bounding box grown by the largest radius,
    /// shifted by a seeded random offset of up to a tenth of it.
    pub root_side: f64,
}

impl ParallelVolumes {
    /// Number of level sets, $K + 1$ (the solid and each radius).
    pub fn n_level_sets(&self) -> usize {
        self.eps.len() + 1
    }

    /// Covariance entry between level sets `i` and `j` (0 = solid, `k` = radius `eps[k-1]`).
    pub fn cov(&self, i: usize, j: usize) -> f64 {
        self.covariance[i * self.n_level_sets() + j]
    }

    /// Standard error of $\hat V(\varepsilon_k)$ (`k` indexes `eps`).
    pub fn std_error(&self, k: usize) -> f64 {
        self.cov(k + 1, k + 1).max(0.0).sqrt()
    }

    /// Standard error of $\hat V(0)$.
    pub fn solid_std_error(&self) -> f64 {
        self.cov(0, 0).max(0.0).sqrt()
    }
}

/// Distance and inside/outside oracle over a closed, outward-oriented mesh.
pub struct DistanceOracle {
    shape: PTriMesh,
}

impl DistanceOracle {
    /// Build the BVH and pseudo-normals of `mesh`.
    ///
    /// The mesh must be closed, manifold and outward oriented for [`DistanceOracle::query`]'s
    /// inside flag to mean anything (the caller checks; see [`super::check_mesh`]).
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] when parry refuses the mesh (no triangles).
    pub fn new(mesh: &TriMesh) -> Result<DistanceOracle> {
        let vertices: Vec<PVec> = mesh
            .positions
            .iter()
            .map(|p| PVec::new(p.x, p.y, p.z))
            .collect();
        let shape = PTriMesh::with_flags(vertices, mesh.triangles.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| {
                Error::invalid(
                    crate::error::Location::None,
                    format!("cannot build the distance BVH: {e:?}"),
                )
            })?;
        Ok(DistanceOracle { shape })
    }

    /// Unsigned distance from `p` to the surface, and whether `p` is inside the solid
    /// (points on the surface count as inside).
    #[inline]
    pub fn query(&self, p: DVec3) -> (f64, bool) {
        let q = PVec::new(p.x, p.y, p.z);
        let proj = self.shape.project_local_point(q, false);
        ((q - proj.point).length(), proj.is_inside)
    }
}

#[derive(Clone, Copy)]
struct Cell {
    ijk: [u32; 3],
    /// Level sets for which the indicator is not proven constant on the cell.
    mask: u64,
}

/// What a cell evaluation proves: per level set, constant 0/1 or mixed.
#[inline]
fn classify(
    u: f64,
    inside: bool,
    h: f64,
    eps: &[f64],
    parent_mask: u64,
    known: &mut [f64],
    vol: f64,
) -> u64 {
    let mut mask = 0u64;
    let mut bits = parent_mask;
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let value = if k == 0 {
            if u > h { Some(inside) } else { None }
        } else {
            let e = eps[k - 1];
            if (inside && u > h) || u + h <= e {
                Some(true)
            } else if !inside && u - h > e {
                Some(false)
            } else {
                None
            }
        };
        match value {
            Some(true) => known[k] += vol,
            Some(false) => {}
            None => mask |= 1 << k,
        }
    }
    mask
}

/// The stream id of a leaf: its depth and integer coordinates.
#[inline]
fn cell_id(depth: u32, ijk: [u32; 3]) -> u64 {
    ((depth as u64) << 57) | ((ijk[0] as u64) << 38) | ((ijk[1] as u64) << 19) | ijk[2] as u64
}

/// Measure $V(0)$ and $V(\varepsilon_k)$ for each radius in `eps` (see the module docs).
///
/// `samples` is the sample budget: each of the $K + 1$ level sets gets about
/// `samples / (K+1)` samples in its mixed leaves (fewer when level sets share leaves, as small
/// radii do). Pass `&()` as `progress` for none.
///
/// # Errors
/// [`Error::InvalidArgument`] for an empty or too long `eps`, a radius that is not finite and
/// positive, or `samples` outside 16 to [`MAX_SAMPLES`]; [`Error::InvalidMesh`] when the BVH cannot be built.
pub fn measure_parallel_volumes(
    mesh: &TriMesh,
    eps: &[f64],
    samples: u64,
    seed: u64,
    progress: &dyn Progress,
) -> Result<ParallelVolumes> {
    if eps.is_empty() || eps.len() + 1 > MAX_LEVEL_SETS {
        return Err(Error::arg(
            "eps",
            format!("need 1 to {} radii, got {}", MAX_LEVEL_SETS - 1, eps.len()),
        ));
    }
    if let Some(e) = eps.iter().find(|e| !(e.is_finite() && **e > 0.0)) {
        return Err(Error::arg(
            "eps",
            format!("radius {e} is not finite and positive"),
        ));
    }
    if !(16..=MAX_SAMPLES).contains(&samples) {
        return Err(Error::arg(
            "samples",
            format!(
                "need 16 to {MAX_SAMPLES} samples (memory grows by about 20 bytes per sample), got {samples}"
            ),
        ));
    }
    let oracle = DistanceOracle::new(mesh)?;
    let n_sets = eps.len() + 1;
    let all: u64 = if n_sets == 64 {
        u64::MAX
    } else {
        (1u64 << n_sets) - 1
    };
    let (lo, hi) = mesh.bounding_box();
    let eps_max = eps.iter().cloned().fold(0.0, f64::max);
    // The parallel body of radius ε lies in the bounding box grown by ε; a small margin keeps
    // the boundary cells away from rounding.
    let body = ((hi - lo).max_element() + 2.0 * eps_max) * (1.0 + 1e-9);
    // The root cube is 10% larger and shifted by a seeded random offset, so that no face of the
    // mesh lines up with the cell grid for every seed (such a face would give cells whose
    // samples all agree, a zero variance estimate for a nonzero error).
    let shift = {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(u64::MAX);
        DVec3::new(
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<f64>(),
        )
    };
    let side = 1.1 * body;
    let origin = 0.5 * (lo + hi) - DVec3::splat(0.5 * body) - 0.1 * body * shift;
    let queries = AtomicU64::new(0);

    let cell_side = |d: u32| side / (1u64 << d) as f64;
    let centre = |d: u32, ijk: [u32; 3]| {
        let s = cell_side(d);
        origin
            + DVec3::new(
                ijk[0] as f64 + 0.5,
                ijk[1] as f64 + 0.5,
                ijk[2] as f64 + 0.5,
            ) * s
    };
    // Half-diagonal, enlarged by more than the rounding of a distance query (relative to the
    // coordinates' magnitude) so that rounding cannot prove a wrong constant.
    let slack = 1e-12 * (side + origin.abs().max_element());
    let half_diag = |d: u32| 0.5 * 3f64.sqrt() * cell_side(d) * (1.0 + 1e-12) + slack;

    let mut known = vec![0.0; n_sets];
    let root_vol = side.powi(3);
    let (u, inside) = oracle.query(centre(0, [0; 3]));
    queries.fetch_add(1, Ordering::Relaxed);
    let root_mask = classify(u, inside, half_diag(0), eps, all, &mut known, root_vol);
    let mut frontier = vec![Cell {
        ijk: [0; 3],
        mask: root_mask,
    }];
    frontier.retain(|c| c.mask != 0);

    let budget_cells = (samples / (2 * n_sets as u64)).max(1);
    let mut active = all;
    let mut leaves: Vec<(u32, Cell)> = Vec::new();
    let mut depth = 0u32;
    while !frontier.is_empty() {
        let counts = count_by_level_set(&frontier, n_sets);
        for (k, &m) in counts.iter().enumerate() {
            if depth >= MAX_DEPTH || 4 * m > budget_cells {
                active &= !(1u64 << k);
            }
        }
        let (split, stay): (Vec<Cell>, Vec<Cell>) =
            frontier.into_iter().partition(|c| c.mask & active != 0);
        leaves.extend(stay.into_iter().map(|c| (depth, c)));
        if split.is_empty() {
            break;
        }
        let d = depth + 1;
        let (h, vol) = (half_diag(d), cell_side(d).powi(3));
        progress.stage(&format!("octree level {d}"), split.len() as u64);
        let parts: Vec<(Vec<Cell>, Vec<f64>)> = split
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut kn = vec![0.0; n_sets];
                let mut out = Vec::with_capacity(chunk.len() * 4);
                for c in chunk {
                    for child in 0..8u32 {
                        let ijk = [
                            2 * c.ijk[0] + (child & 1),
                            2 * c.ijk[1] + ((child >> 1) & 1),
                            2 * c.ijk[2] + ((child >> 2) & 1),
                        ];
                        let (u, inside) = oracle.query(centre(d, ijk));
                        let mask = classify(u, inside, h, eps, c.mask, &mut kn, vol);
                        if mask != 0 {
                            out.push(Cell { ijk, mask });
                        }
                    }
                }
                queries.fetch_add(8 * chunk.len() as u64, Ordering::Relaxed);
                progress.advance(chunk.len() as u64);
                (out, kn)
            })
            .collect();
        frontier = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
        for (cells, kn) in parts {
            frontier.extend(cells);
            for k in 0..n_sets {
                known[k] += kn[k];
            }
        }
        depth = d;
    }

    // Samples per leaf: fill each level set's share of the budget.
    let mut leaf_counts = vec![0u64; n_sets];
    for (_, c) in &leaves {
        let mut b = c.mask;
        while b != 0 {
            leaf_counts[b.trailing_zeros() as usize] += 1;
            b &= b - 1;
        }
    }
    let share = samples / n_sets as u64;
    let q_by_set: Vec<u64> = leaf_counts
        .iter()
        .map(|&m| {
            share
                .checked_div(m)
                .unwrap_or(2)
                .clamp(2, MAX_SAMPLES_PER_LEAF)
        })
        .collect();

    progress.stage("sampling", leaves.len() as u64);
    let nn = n_sets * n_sets;
    let reduce = |mut a: (Vec<f64>, Vec<f64>, u64), b: (Vec<f64>, Vec<f64>, u64)| {
        for (x, y) in a.0.iter_mut().zip(&b.0) {
            *x += y;
        }
        for (x, y) in a.1.iter_mut().zip(&b.1) {
            *x += y;
        }
        a.2 += b.2;
        a
    };
    // Chunk results are collected, then reduced in order, so the sums do not depend on threads.
    let parts: Vec<(Vec<f64>, Vec<f64>, u64)> = leaves
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut mean = vec![0.0; n_sets];
            let mut cov = vec![0.0; nn];
            let mut drawn = 0u64;
            let mut idx: Vec<usize> = Vec::with_capacity(n_sets);
            let mut sum = vec![0.0; n_sets];
            let mut cross = vec![0.0; nn];
            let mut hit = vec![0.0; n_sets];
            for &(d, c) in chunk {
                idx.clear();
                let mut b = c.mask;
                let mut q = 2u64;
                while b != 0 {
                    let k = b.trailing_zeros() as usize;
                    idx.push(k);
                    q = q.max(q_by_set[k]);
                    b &= b - 1;
                }
                let s = cell_side(d);
                let vol = s.powi(3);
                let corner =
                    origin + DVec3::new(c.ijk[0] as f64, c.ijk[1] as f64, c.ijk[2] as f64) * s;
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(cell_id(d, c.ijk));
                for &k in &idx {
                    sum[k] = 0.0;
                    for &l in &idx {
                        cross[k * n_sets + l] = 0.0;
                    }
                }
                for _ in 0..q {
                    let r = DVec3::new(
                        rng.random::<f64>(),
                        rng.random::<f64>(),
                        rng.random::<f64>(),
                    );
                    let (u, inside) = oracle.query(corner + r * s);
                    for &k in &idx {
                        let x = if k == 0 {
                            inside
                        } else {
                            inside || u <= eps[k - 1]
                        };
                        hit[k] = if x { 1.0 } else { 0.0 };
                    }
                    for &k in &idx {
                        sum[k] += hit[k];
                        if hit[k] != 0.0 {
                            for &l in &idx {
                                cross[k * n_sets + l] += hit[l];
                            }
                        }
                    }
                }
                let qf = q as f64;
                for &k in &idx {
                    let mk = sum[k] / qf;
                    mean[k] += vol * mk;
                    for &l in &idx {
                        let ml = sum[l] / qf;
                        // Unbiased sample covariance of one draw, over q for the cell mean.
                        let c_kl = (cross[k * n_sets + l] - qf * mk * ml) / (qf - 1.0);
                        cov[k * n_sets + l] += vol * vol * c_kl / qf;
                    }
                }
                drawn += q;
            }
            queries.fetch_add(drawn, Ordering::Relaxed);
            progress.advance(chunk.len() as u64);
            (mean, cov, drawn)
        })
        .collect();
    let (mean, covariance, drawn) = parts
        .into_iter()
        .fold((vec![0.0; n_sets], vec![0.0; nn], 0u64), reduce);
    progress.finish();

    let total: Vec<f64> = (0..n_sets).map(|k| known[k] + mean[k]).collect();
    Ok(ParallelVolumes {
        eps: eps.to_vec(),
        solid_volume: total[0],
        volumes: total[1..].to_vec(),
        covariance,
        samples: drawn,
        distance_queries: queries.into_inner(),
        leaf_cells: leaves.len() as u64,
        depth,
        root_side: side,
    })
}

fn count_by_level_set(cells: &[Cell], n_sets: usize) -> Vec<u64> {
    let mut m = vec![0u64; n_sets];
    for c in cells {
        let mut b = c.mask;
        while b != 0 {
            m[b.trailing_zeros() as usize] += 1;
            b &= b - 1;
        }
    }
    m
}
