//! The cotan Laplacian, assembled directly into compressed columns on a pattern built once from
//! the topology (no triplet sort, no sparse matrix product).

use super::{SparseMatrix, cotan_weights, csc_from_valid_pattern};
use crate::error::{Error, Location, Result};
use crate::geometry::{
    DegeneratePolicy, FaceStatus, Measures, face_cotangents, face_cotangents_direct,
};
use crate::mesh::TriMesh;
use crate::slices::{
    prefaulted_collect, prefaulted_filled, prefaulted_with_capacity, prefetch, split_lengths,
};
use crate::topology::Topology;
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// The sparsity pattern of the vertex–vertex operators (L, the Galerkin mass, M + tL): the
/// diagonal plus one entry per edge in each of its two columns, rows sorted in every column.
///
/// Built once per topology; [`LaplacianPattern::assemble`] and [`LaplacianPattern::refill`] then
/// fill values in one parallel pass over the columns, so a flow that moves the vertices reuses
/// the pattern (and the symbolic Cholesky built on it).
///
/// Column `j` holds the edges `(a, j)` with `a < j` (increasing `a`), the diagonal, then the
/// edges `(j, b)` (increasing `b`). Because edges are sorted by (tail, head), the upper part is
/// a contiguous range of edge ids, so only the lower part's edge ids are stored.
#[derive(Debug, Clone)]
pub struct LaplacianPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    inc: VertexEdges,
}

/// The edges at each vertex `j` in the order of column `j` of the pattern: the lower part (edges
/// `(a, j)`, increasing `a`) by edge id, the upper part (edges `(j, b)`) as a contiguous range of
/// edge ids. Edges with equal ends are left out. Enough to apply L without storing it.
#[derive(Debug, Clone)]
pub(crate) struct VertexEdges {
    /// CSR offsets of each vertex's lower part in `lower_edge` (length n + 1).
    lower_ptr: Vec<u32>,
    /// Edge ids of the lower parts, vertex by vertex, in increasing tail order.
    lower_edge: Vec<u32>,
    /// First edge id and number of edges of each vertex's upper part.
    upper: Vec<[u32; 2]>,
}

/// The start of each column of the pattern, then the number of entries: column `j` holds its
/// `degrees[j]` edges and the diagonal. (The one formula for the layout of both
/// [`LaplacianPattern::new`] and [`cotan_laplacian`].)
fn column_starts(degrees: impl Iterator<Item = usize>) -> impl Iterator<Item = usize> {
    std::iter::once(0).chain(degrees.scan(0usize, |start, d| {
        *start += d + 1;
        Some(*start)
    }))
}

/// Columns per parallel block of the fill.
const BLOCK: usize = 2048;

impl VertexEdges {
    pub(crate) fn new(topo: &Topology) -> VertexEdges {
        let n = topo.n_vertices();
        let edges = &topo.edges;
        let mut below = vec![0u32; n];
        let mut upper = prefaulted_filled(n, [0u32; 2]);
        for (e, &[a, b]) in edges.iter().enumerate() {
            if a != b {
                below[b as usize] += 1;
                let u = &mut upper[a as usize];
                if u[1] == 0 {
                    u[0] = e as u32;
                }
                u[1] += 1;
            }
        }
        let mut lower_ptr = vec![0u32; n + 1];
        for j in 0..n {
            lower_ptr[j + 1] = lower_ptr[j] + below[j];
        }
        drop(below);
        let mut lower_edge = prefaulted_filled(lower_ptr[n] as usize, 0u32);
        // One block of vertices per thread; each scans the edges in order and keeps those whose
        // head falls in its block, so every lower part is in increasing tail order.
        let block = n.div_ceil(rayon::current_num_threads().max(1)).max(1);
        let starts: Vec<usize> = (0..n).step_by(block).collect();
        let lows = split_lengths(
            &mut lower_edge,
            starts
                .iter()
                .map(|&j0| (lower_ptr[(j0 + block).min(n)] - lower_ptr[j0]) as usize),
        );
        let lp = &lower_ptr;
        starts.into_par_iter().zip(lows).for_each(|(j0, lows)| {
            let j1 = (j0 + block).min(n);
            if lows.is_empty() {
                return;
            }
            let l0 = lp[j0];
            let mut cursor: Vec<u32> = (j0..j1).map(|j| lp[j] - l0).collect();
            // Edges with head in [j0, j1) have tail < j1.
            let end = edges.partition_point(|&[a, _]| (a as usize) < j1);
            for (e, &[a, b]) in edges[..end].iter().enumerate() {
                let bj = b as usize;
                if a == b || bj < j0 || bj >= j1 {
                    continue;
                }
                let c = &mut cursor[bj - j0];
                lows[*c as usize] = e as u32;
                *c += 1;
            }
        });
        VertexEdges {
            lower_ptr,
            lower_edge,
            upper,
        }
    }

    #[inline]
    fn lower(&self, j: usize) -> &[u32] {
        &self.lower_edge[self.lower_ptr[j] as usize..self.lower_ptr[j + 1] as usize]
    }

    #[inline]
    fn upper(&self, j: usize) -> std::ops::Range<usize> {
        let [s, n] = self.upper[j];
        s as usize..(s + n) as usize
    }

    /// $L x$ for L with edge weights `w` (off-diagonal $-w_e$, diagonal $\sum_{e\ni j} w_e$),
    /// applied to points, without storing L: the same products in the same order as
    /// [`super::symmetric_mul_points`] on the assembled matrix, so the result is bit-identical
    /// (and does not depend on the number of threads).
    pub(crate) fn mul_points(
        &self,
        edges: &[[u32; 2]],
        w: &[f64],
        x: &[glam::DVec3],
    ) -> Vec<glam::DVec3> {
        prefaulted_collect((0..x.len()).into_par_iter().with_min_len(4096).map(|j| {
            let (lower, upper) = (self.lower(j), self.upper(j));
            let mut d = 0.0;
            for &e in lower {
                d += w[e as usize];
            }
            for &we in &w[upper.clone()] {
                d += we;
            }
            // As the assembled entries: -1·w off the diagonal, 1·Σw + 0 on it.
            let d = d + 0.0;
            let mut acc = glam::DVec3::ZERO;
            for &e in lower {
                acc += -w[e as usize] * x[edges[e as usize][0] as usize];
            }
            acc += d * x[j];
            for e in upper {
                acc += -w[e] * x[edges[e][1] as usize];
            }
            acc
        }))
    }
}

impl LaplacianPattern {
    /// Build the pattern from the edges of `topo` (edges with equal ends are skipped: their d0
    /// row is zero).
    pub fn new(topo: &Topology) -> LaplacianPattern {
        let n = topo.n_vertices();
        let edges = &topo.edges;
        let inc = VertexEdges::new(topo);
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.extend(column_starts(
            (0..n).map(|j| inc.lower(j).len() + inc.upper[j][1] as usize),
        ));
        let mut row_idx = prefaulted_filled(col_ptr[n], 0usize);
        let starts: Vec<usize> = (0..n).step_by(BLOCK).collect();
        let rows = split_lengths(
            &mut row_idx,
            starts
                .iter()
                .map(|&j0| col_ptr[(j0 + BLOCK).min(n)] - col_ptr[j0]),
        );
        let (cp, incr) = (&col_ptr, &inc);
        starts.into_par_iter().zip(rows).for_each(|(j0, rows)| {
            let c0 = cp[j0];
            for j in j0..(j0 + BLOCK).min(n) {
                let col = &mut rows[cp[j] - c0..cp[j + 1] - c0];
                let lower = incr.lower(j);
                for (r, &e) in col.iter_mut().zip(lower) {
                    *r = edges[e as usize][0] as usize;
                }
                col[lower.len()] = j;
                for (r, e) in col[lower.len() + 1..].iter_mut().zip(incr.upper(j)) {
                    *r = edges[e][1] as usize;
                }
            }
        });
        LaplacianPattern {
            n,
            col_ptr,
            row_idx,
            inc,
        }
    }

    /// Matrix dimension (the number of vertices).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Column pointers of the pattern.
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    /// Row indices of the pattern.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Fill `values` (length [`nnz`](Self::nnz)) with $-a\,w_e$ off the diagonal and
    /// $d_j + a\sum_{e\ni j} w_e$ on it: with `a = 1` and `d = 0` this is $L$.
    fn fill(&self, off: &[f64], scale: f64, diag_extra: Option<&[f64]>, values: &mut [f64]) {
        assert_eq!(values.len(), self.nnz());
        let col_ptr = &self.col_ptr;
        // Split values into blocks of whole columns so blocks fill in parallel without overlap
        // (a few hundred slices rather than one per column).
        let starts: Vec<usize> = (0..self.n).step_by(BLOCK).collect();
        let blocks = split_lengths(
            values,
            starts
                .iter()
                .map(|&j0| col_ptr[(j0 + BLOCK).min(self.n)] - col_ptr[j0]),
        );
        starts.into_par_iter().zip(blocks).for_each(|(j0, vals)| {
            let j1 = (j0 + BLOCK).min(self.n);
            let offset = col_ptr[j0];
            for j in j0..j1 {
                let col = &mut vals[col_ptr[j] - offset..col_ptr[j + 1] - offset];
                let lower = self.inc.lower(j);
                let nl = lower.len();
                // Summed in row order (lower part, then upper part), as stored.
                let mut diag_sum = 0.0;
                for (v, &e) in col[..nl].iter_mut().zip(lower) {
                    let w = off[e as usize];
                    *v = -scale * w;
                    diag_sum += w;
                }
                for (v, &w) in col[nl + 1..].iter_mut().zip(&off[self.inc.upper(j)]) {
                    *v = -scale * w;
                    diag_sum += w;
                }
                col[nl] = scale * diag_sum + diag_extra.map_or(0.0, |d| d[j]);
            }
        });
    }

    /// The matrix with off-diagonal entries $-w_e$ and diagonal $\sum_{e \ni j} w_e$, i.e.
    /// $d_0^\top \operatorname{diag}(w)\, d_0$, for any per-edge weights `w` (length E).
    pub fn assemble(&self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = prefaulted_filled(self.nnz(), 0.0);
        self.fill(edge_weights, 1.0, None, &mut values);
        csc_from_valid_pattern(self.n, self.col_ptr.clone(), self.row_idx.clone(), values)
    }

    /// As [`assemble`](Self::assemble), consuming the pattern: its index arrays move into the
    /// matrix instead of being copied (for one-off assembly, e.g. [`laplacian`]).
    pub fn into_matrix(self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = prefaulted_filled(self.nnz(), 0.0);
        self.fill(edge_weights, 1.0, None, &mut values);
        let LaplacianPattern {
            n,
            col_ptr,
            row_idx,
            ..
        } = self;
        csc_from_valid_pattern(n, col_ptr, row_idx, values)
    }

    /// Refill the values of a matrix previously returned by [`assemble`](Self::assemble) (same
    /// pattern) with new edge weights, without reallocating.
    ///
    /// # Panics
    /// If `matrix` does not have this pattern's number of entries.
    pub fn refill(&self, edge_weights: &[f64], matrix: &mut SparseMatrix) {
        assert_eq!(matrix.val().len(), self.nnz(), "matrix has another pattern");
        self.fill(edge_weights, 1.0, None, matrix.val_mut());
    }

    /// $D + tL$ on this pattern: off-diagonal $-t\,w_e$, diagonal $d_j + t\sum_{e\ni j} w_e$,
    /// where `diag` is a diagonal matrix (a mass) given as a vector. With `t > 0` and a positive
    /// `diag` this is the symmetric positive definite matrix of a backward-Euler step or a
    /// screened Poisson problem.
    pub fn assemble_shifted(&self, diag: &[f64], t: f64, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = prefaulted_filled(self.nnz(), 0.0);
        self.fill(edge_weights, t, Some(diag), &mut values);
        csc_from_valid_pattern(self.n, self.col_ptr.clone(), self.row_idx.clone(), values)
    }

    /// Refill a matrix returned by [`assemble_shifted`](Self::assemble_shifted) with new values.
    ///
    /// # Panics
    /// If `matrix` does not have this pattern's number of entries.
    pub fn refill_shifted(
        &self,
        diag: &[f64],
        t: f64,
        edge_weights: &[f64],
        matrix: &mut SparseMatrix,
    ) {
        assert_eq!(matrix.val().len(), self.nnz(), "matrix has another pattern");
        self.fill(edge_weights, t, Some(diag), matrix.val_mut());
    }
}

/// The cotan Laplacian $L = d_0^\top \star_1 d_0$ (V×V, symmetric positive semidefinite, weak):
/// $L_{ij} = -\tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})$ for each edge, $L_{ii} = -\sum_{j\ne i} L_{ij}$.
///
/// $L\mathbf 1 = 0$. libigl's `cotmatrix` is $-L$. For repeated assembly on moving positions keep
/// a [`LaplacianPattern`] and call [`LaplacianPattern::refill`]; for one matrix from positions,
/// [`cotan_laplacian`] is faster and gives the same bits.
pub fn laplacian(topo: &Topology, measures: &Measures) -> SparseMatrix {
    LaplacianPattern::new(topo).into_matrix(&cotan_weights(topo, measures))
}

/// The cotan Laplacian straight from positions and topology, for one-off assembly: the same
/// matrix as [`laplacian`]`(topo, &Measures::new(mesh, policy)?)`, bit for bit (same pattern,
/// same values, on any number of threads), without building [`Measures`] or a
/// [`LaplacianPattern`].
///
/// Input: `mesh` with V positions and F triangles, and `topo = Topology::new(mesh)`. Output:
/// L (V×V, symmetric positive semidefinite, weak), $L_{ij} = -w_{ij}$ on each edge,
/// $L_{ii} = \sum_j w_{ij}$, with $w_e = \tfrac12\sum\cot$ of the angles opposite `e` (one
/// cotangent on a boundary edge, all of them on a non-manifold edge); rows sorted in every
/// column. libigl's `cotmatrix` is $-L$.
///
/// Degenerate triangles follow `policy` as in [`Measures::new`]: refused by default, dropped
/// (no contribution) or clamped; no infinity or NaN reaches the matrix.
///
/// How: one pass over the faces sums each face's cotangents (the kernel of [`Measures::new`])
/// into its three edges, in face order; one pass over the edges in order then writes every
/// column: the diagonal and the edges to higher vertices in place, and each edge's entry in its
/// head's column at that column's cursor (the heads' entries arrive in increasing row order
/// because the edges are sorted by tail). On two or more threads, the column layout is laid
/// out and the output's pages are touched while the face pass runs, and each thread then
/// writes one range of columns.
///
/// # Errors
/// [`Error::InvalidMesh`] naming a face whose area is not representable in f64, as
/// [`Measures::new`]; [`Error::DegenerateFaces`] naming every degenerate face when there is one
/// and `policy` is [`DegeneratePolicy::Error`].
///
/// # Panics
/// If `topo` does not have `mesh`'s numbers of vertices and faces.
pub fn cotan_laplacian(
    mesh: &TriMesh,
    topo: &Topology,
    policy: DegeneratePolicy,
) -> Result<SparseMatrix> {
    assert_eq!(
        topo.n_vertices(),
        mesh.n_vertices(),
        "topology of another mesh"
    );
    assert_eq!(topo.n_faces(), mesh.n_faces(), "topology of another mesh");
    let (sums, layout) = if rayon::current_num_threads() == 1 {
        (cotangent_sums(mesh, topo, policy), Layout::new(topo, false))
    } else {
        // The face pass is sequential (its sums must keep face order); the layout and the
        // page faults of the output (a quarter of the one-thread time at 1.5M triangles) go to
        // the other threads meanwhile.
        rayon::join(
            || cotangent_sums(mesh, topo, policy),
            || Layout::new(topo, true),
        )
    };
    Ok(layout.fill(topo, &sums?))
}

/// $\sum \cot$ of the angles opposite each edge, summed in half-edge order from −0.0 (as
/// [`cotan_weights`] sums [`Measures::cotangents`], so $w_e$ = 0.5 × this, bit for bit).
fn cotangent_sums(mesh: &TriMesh, topo: &Topology, policy: DegeneratePolicy) -> Result<Vec<f64>> {
    // The direct kernel in the loop; where a face needs the scaled one (coordinates beyond
    // about 1e±75, or a degenerate face), the whole pass again with it, in the same order.
    match cotangent_sums_with(mesh, topo, policy, |p| face_cotangents_direct(p, policy))? {
        Some(sums) => Ok(sums),
        None => Ok(
            cotangent_sums_with(mesh, topo, policy, |p| Some(face_cotangents(p, policy)))?
                .expect("the full kernel handles every face"),
        ),
    }
}

/// [`cotangent_sums`] with the per-face kernel `kernel`: `Ok(None)` as soon as it returns
/// `None` for a face.
#[inline(always)]
fn cotangent_sums_with(
    mesh: &TriMesh,
    topo: &Topology,
    policy: DegeneratePolicy,
    kernel: impl Fn(&[glam::DVec3; 3]) -> Option<(f64, [f64; 3], FaceStatus)>,
) -> Result<Option<Vec<f64>>> {
    let mut sums = prefaulted_filled(topo.n_edges(), -0.0);
    let mut bad = Vec::new();
    // Faces in order, each adding its cotangents to its edges: an edge's half-edges are listed
    // by increasing face, so this is the order in which `cotan_weights` sums them.
    for (f, fe) in topo.face_edges.iter().enumerate() {
        // The positions and sums of a face FACES_AHEAD on miss the cache on large meshes
        // (about 4 ms of 74 at 1.5M triangles; 0.05 ms of 2 at 94k, where they do not).
        if let (Some(t), Some(e)) = (
            mesh.triangles.get(f + FACES_AHEAD),
            topo.face_edges.get(f + FACES_AHEAD),
        ) {
            for k in 0..3 {
                prefetch(&mesh.positions[t[k] as usize..]);
                prefetch(&sums[e[k] as usize..]);
            }
        }
        let Some((_, cot, status)) = kernel(&mesh.corners(f)) else {
            return Ok(None);
        };
        match status {
            FaceStatus::Valid => {}
            FaceStatus::Degenerate => bad.push(f),
            FaceStatus::Unrepresentable => return Err(unrepresentable(mesh, policy, f)),
        }
        for k in 0..3 {
            sums[fe[k] as usize] += cot[k];
        }
    }
    if policy == DegeneratePolicy::Error && !bad.is_empty() {
        return Err(Error::DegenerateFaces { faces: bad });
    }
    Ok(Some(sums))
}

/// The error of [`Measures::new`] for a face whose area is not representable (its cotangents
/// are fine, its area is not).
#[cold]
fn unrepresentable(mesh: &TriMesh, policy: DegeneratePolicy, f: usize) -> Error {
    Measures::new(mesh, policy)
        .err()
        .unwrap_or_else(|| Error::invalid(Location::Face(f), "area out of f64's range"))
}

/// How many faces ahead [`cotangent_sums`] prefetches.
const FACES_AHEAD: usize = 16;

/// How many edges ahead of the pass the head columns' slots are prefetched (their cursors twice
/// as far ahead).
const AHEAD: usize = 32;

/// Where L's columns go, before any value is known: each column's degree and start, one range
/// of columns per thread, and the output arrays (allocated, not initialised).
struct Layout {
    /// Off-diagonal entries of each column (the vertex's degree).
    degrees: Vec<u32>,
    /// `col_ptr[j + 1]` is the start of column `j` (the cursor of [`fill_columns`]).
    col_ptr: Vec<usize>,
    /// Column range boundaries, one range per thread.
    bounds: Vec<usize>,
    /// Number of entries.
    nnz: usize,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl Layout {
    /// The output arrays are prefaulted ([`crate::slices::prefault`]); with `touch` every
    /// page is also written once, in parallel, so that where prefaulting does nothing (off
    /// Linux) the page faults are still taken here, beside the face pass, and not in
    /// [`Layout::fill`].
    fn new(topo: &Topology, touch: bool) -> Layout {
        let n = topo.n_vertices();
        let edges = &topo.edges;
        let parts = rayon::current_num_threads().clamp(1, n.max(1));
        let mut degrees = vec![0u32; n];
        let block = n.div_ceil(parts).max(1);
        degrees
            .par_chunks_mut(block)
            .enumerate()
            .for_each(|(i, d)| topo.vertex_degrees_into(i * block, d));
        // Shifted by one column (see `col_ptr`): [0, start of column 0, …, start of column n − 1].
        let mut col_ptr = Vec::with_capacity(n + 2);
        col_ptr.push(0);
        col_ptr.extend(column_starts(degrees.iter().map(|&d| d as usize)));
        let nnz = col_ptr.pop().expect("n + 1 starts");
        // Ranges of about equal work: a column's entry from an edge to a lower vertex is a
        // scattered store (weighted 3 against the others: the ranges then took equal times at
        // 375k and 1.5M triangles), so the cost of columns 0..s is 3·(lower entries) + (upper
        // entries) + s, with the upper entries of 0..s the edges with tail below s (edges are
        // sorted by tail).
        let cost = |s: usize| {
            let start = if s < n { col_ptr[s + 1] } else { nnz };
            let upper = edges.partition_point(|&[a, _]| (a as usize) < s);
            3 * (start - s) - 2 * upper + s
        };
        let total = cost(n);
        let mut bounds = vec![0];
        for t in 1..parts {
            let target = total / parts * t;
            let (mut lo, mut hi) = (*bounds.last().unwrap(), n);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if cost(mid) < target {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            bounds.push(lo);
        }
        bounds.push(n);
        let mut row_idx: Vec<usize> = prefaulted_with_capacity(nnz);
        let mut values: Vec<f64> = prefaulted_with_capacity(nnz);
        if touch {
            touch_pages(&mut row_idx.spare_capacity_mut()[..nnz]);
            touch_pages(&mut values.spare_capacity_mut()[..nnz]);
        }
        Layout {
            degrees,
            col_ptr,
            bounds,
            nnz,
            row_idx,
            values,
        }
    }

    /// L from the per-edge cotangent sums of [`cotangent_sums`], on the pattern of
    /// [`LaplacianPattern`], its arrays written once each (no zero fill, no index copy).
    fn fill(self, topo: &Topology, sums: &[f64]) -> SparseMatrix {
        let Layout {
            degrees,
            mut col_ptr,
            bounds,
            nnz,
            mut row_idx,
            mut values,
        } = self;
        let n = topo.n_vertices();
        let range_start = |v: usize| if v < n { col_ptr[v + 1] } else { nnz };
        let bases: Vec<usize> = bounds.iter().map(|&v| range_start(v)).collect();
        let lens = || bases.windows(2).map(|b| b[1] - b[0]);
        let rows = split_lengths(&mut row_idx.spare_capacity_mut()[..nnz], lens());
        let vals = split_lengths(&mut values.spare_capacity_mut()[..nnz], lens());
        let cursors = split_lengths(&mut col_ptr[1..], bounds.windows(2).map(|b| b[1] - b[0]));
        cursors
            .into_par_iter()
            .zip(rows)
            .zip(vals)
            .enumerate()
            .for_each(|(t, ((cur, rows), vals))| {
                let (v0, v1, base) = (bounds[t], bounds[t + 1], bases[t]);
                let degree = &degrees[v0..v1];
                fill_columns(v0, v1, base, &topo.edges, sums, degree, cur, rows, vals);
            });
        // SAFETY: the columns are consecutive and `fill_columns` checked that each one wrote
        // exactly as many consecutive slots from its start (lower part, diagonal, upper part)
        // as it has, so every slot was written once.
        unsafe {
            row_idx.set_len(nnz);
            values.set_len(nnz);
        }
        csc_from_valid_pattern(n, col_ptr, row_idx, values)
    }
}

/// Write one element in every 4 KiB of `x`, in parallel: the fresh pages are faulted in now.
fn touch_pages<T: Copy + Default + Send>(x: &mut [MaybeUninit<T>]) {
    let step = (4096 / std::mem::size_of::<T>()).max(1);
    x.par_chunks_mut(step * 64).for_each(|c| {
        for s in c.iter_mut().step_by(step) {
            s.write(T::default());
        }
    });
}

/// Write columns `v0..v1` of L (entries `base..` of the matrix, in `rows` and `vals`), with
/// `cur[j − v0]` the start of column `j`; on return it is the column's end.
///
/// Scans the edges with tail below `v1` in order. An edge `(a, b)` with `b` in the range goes to
/// the next slot of column `b` (the lower part, in increasing `a`). At tail `a` in the range,
/// column `a`'s lower part is complete, so its diagonal (the sum of the lower part's weights,
/// read back, then the upper part's, in row order as [`LaplacianPattern::assemble`] sums) and
/// its upper part (the edges `(a, b)`, increasing `b`) are written next to it.
#[allow(clippy::too_many_arguments)]
fn fill_columns(
    v0: usize,
    v1: usize,
    base: usize,
    edges: &[[u32; 2]],
    sums: &[f64],
    degree: &[u32],
    cur: &mut [usize],
    rows: &mut [MaybeUninit<usize>],
    vals: &mut [MaybeUninit<f64>],
) {
    let first = edges.partition_point(|&[a, _]| (a as usize) < v0);
    let end = edges.partition_point(|&[a, _]| (a as usize) < v1);
    // The heads' slots are scattered across the range: fetch them ahead (without, the pass
    // took 40 instead of 22 ms at 1.5M triangles, page faults aside).
    let ahead =
        |e: usize, cur: &[usize], rows: &[MaybeUninit<usize>], vals: &[MaybeUninit<f64>]| {
            if let Some(&[_, b]) = edges[..end].get(e + 2 * AHEAD) {
                if let Some(c) = cur.get((b as usize).wrapping_sub(v0)..) {
                    prefetch(c);
                }
            }
            if let Some(&[_, b]) = edges[..end].get(e + AHEAD) {
                if let Some(&c) = cur.get((b as usize).wrapping_sub(v0)) {
                    prefetch(&rows[c - base..]);
                    prefetch(&vals[c - base..]);
                }
            }
        };
    let lower = |a: usize,
                 b: usize,
                 w: f64,
                 cur: &mut [usize],
                 rows: &mut [MaybeUninit<usize>],
                 vals: &mut [MaybeUninit<f64>]| {
        let c = &mut cur[b - v0];
        rows[*c - base].write(a);
        vals[*c - base].write(-w);
        *c += 1;
    };
    for e in 0..first {
        ahead(e, cur, rows, vals);
        let [a, b] = edges[e];
        let b = b as usize;
        if (v0..v1).contains(&b) {
            lower(a as usize, b, 0.5 * sums[e], cur, rows, vals);
        }
    }
    let mut e = first;
    let mut start = base;
    for a in v0..v1 {
        let p = cur[a - v0];
        // As `fill`: 0 + the weights in row order; the lower part's were stored as −w.
        let mut diag = 0.0;
        for v in &vals[start - base..p - base] {
            // SAFETY: slots start..p of column a are its lower part, written above.
            diag += -unsafe { v.assume_init() };
        }
        rows[p - base].write(a);
        let mut q = p + 1;
        while e < end && edges[e][0] as usize == a {
            ahead(e, cur, rows, vals);
            let b = edges[e][1] as usize;
            if b != a {
                let w = 0.5 * sums[e];
                diag += w;
                rows[q - base].write(b);
                vals[q - base].write(-w);
                q += 1;
                if b < v1 {
                    lower(a, b, w, cur, rows, vals);
                }
            }
            e += 1;
        }
        vals[p - base].write(diag + 0.0);
        // What makes the caller's `set_len` sound: the column filled exactly its own slots.
        assert_eq!(
            q - start,
            degree[a - v0] as usize + 1,
            "column {a}: wrong degree"
        );
        cur[a - v0] = q;
        start = q;
    }
}
