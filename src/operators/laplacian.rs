//! The cotan Laplacian, assembled directly into compressed columns on a pattern built once from
//! the topology (no triplet sort, no sparse matrix product).

use super::assemble::{PairCounter, Room};
use super::{SparseMatrix, cotan_weights, csc_from_valid_pattern};
use crate::error::{Error, Location, Result};
use crate::geometry::{
    DegeneratePolicy, FaceAreas, FaceStatus, Measures, face_cotangents, face_cotangents_direct,
};
use crate::mesh::TriMesh;
use crate::slices::{filled, split_lengths};
use crate::topology::Topology;
use faer::sparse::SparseColMat;
use glam::DVec3;
use rayon::prelude::*;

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
/// edge ids. Edges with equal ends are left out.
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
        let mut upper = filled(n, [0u32; 2]);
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
        let mut lower_edge = filled(lower_ptr[n] as usize, 0u32);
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
}

/// How many edges ahead [`laplacian_mul_points`] prefetches.
const AHEAD: usize = 16;

/// $L x$ for L with edge weights `w` (off-diagonal $-w_e$, diagonal $\sum_{e\ni j} w_e$) on the
/// sorted `edges` of a [`Topology`], applied to points, without storing L: the same products in
/// the same order as [`super::symmetric_mul_points`] on the assembled matrix, so the result is
/// bit-identical (and the same on any number of threads).
///
/// One sequential pass over the edges in order, scattering into the result, with no incidence
/// structure: column `j` of L sums its lower entries (edges `(a, j)`, increasing `a`), its
/// diagonal, then its upper entries (edges `(j, b)`, increasing `b`). The edges with tail `j`
/// come after every edge with a smaller tail, so when the pass reaches them, row `j`'s lower
/// terms (and their part of the diagonal) have all been added, in increasing tail order; the
/// diagonal's upper part and the upper terms are then that contiguous range. Edges with equal
/// ends are left out (their d0 row is zero).
pub(crate) fn laplacian_mul_points(edges: &[[u32; 2]], w: &[f64], x: &[DVec3]) -> Vec<DVec3> {
    let n = x.len();
    assert_eq!(edges.len(), w.len(), "one weight per edge");
    let mut out = filled(n, DVec3::ZERO);
    // Σ w over each vertex's lower edges so far: the diagonal's first part.
    let mut lower_sum = filled(n, 0.0f64);
    let mut e = 0;
    for a in 0..n {
        let start = e;
        while e < edges.len() && edges[e][0] as usize == a {
            e += 1;
        }
        // As the assembled entries: -1·w off the diagonal, 1·Σw + 0 on it.
        let mut d = lower_sum[a];
        for k in start..e {
            if edges[k][1] as usize != a {
                d += w[k];
            }
        }
        let d = d + 0.0;
        let xa = x[a];
        let mut acc = out[a] + d * xa;
        for k in start..e {
            if let Some(&[_, h]) = edges.get(k + AHEAD) {
                let h = h as usize;
                crate::memory::prefetch(&x[h..]);
                crate::memory::prefetch(&out[h..]);
                crate::memory::prefetch(&lower_sum[h..]);
            }
            let b = edges[k][1] as usize;
            if b == a {
                continue;
            }
            acc += -w[k] * x[b];
            lower_sum[b] += w[k];
            out[b] += -w[k] * xa;
        }
        out[a] = acc;
    }
    out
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
        let mut row_idx = filled(col_ptr[n], 0usize);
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
        let mut values = filled(self.nnz(), 0.0);
        self.fill(edge_weights, 1.0, None, &mut values);
        csc_from_valid_pattern(self.n, self.col_ptr.clone(), self.row_idx.clone(), values)
    }

    /// As [`assemble`](Self::assemble), consuming the pattern: its index arrays move into the
    /// matrix instead of being copied (for one-off assembly, e.g. [`laplacian`]).
    pub fn into_matrix(self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = filled(self.nnz(), 0.0);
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
        let mut values = filled(self.nnz(), 0.0);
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

/// The cotan Laplacian from positions alone, for one-off assembly: the same matrix as
/// [`laplacian`]`(&Topology::new(mesh), &Measures::new(mesh, policy)?)`, bit for bit (same
/// pattern, same values, on any number of threads), without building a [`Topology`],
/// [`Measures`] or a [`LaplacianPattern`].
///
/// Input: `mesh` with V positions and F triangles. Output: L (V×V, symmetric positive
/// semidefinite, weak), $L_{ij} = -w_{ij}$ on each edge, $L_{ii} = \sum_j w_{ij}$, with
/// $w_e = \tfrac12\sum\cot$ of the angles opposite `e` (one cotangent on a boundary edge, all
/// of them on a non-manifold edge); rows sorted in every column. libigl's `cotmatrix` is $-L$.
///
/// Degenerate triangles follow `policy` as in [`Measures::new`]: refused by default, dropped
/// (no contribution) or clamped; no infinity or NaN reaches the matrix.
///
/// How: one pass over the faces counts each vertex's sides, one more computes each face's
/// cotangents (the kernel of [`Measures::new`]) and adds each side's to both columns of its
/// vertex pair, in face order, so that an edge's sides are summed in that order; each column
/// is then sorted by row (the assembly the intrinsic Laplacians use too,
/// [`crate::intrinsic::laplacian`]). A column has room for the neighbours of one fan of faces
/// (half the sides counted at its vertex, plus one); where fans meet at a vertex, the pass
/// runs again with room for every side. One thread.
///
/// # Errors
/// [`Error::InvalidMesh`] naming a face whose area is not representable in f64, as
/// [`Measures::new`]; [`Error::DegenerateFaces`] naming every degenerate face when there is one
/// and `policy` is [`DegeneratePolicy::Error`].
pub fn cotan_laplacian(mesh: &TriMesh, policy: DegeneratePolicy) -> Result<SparseMatrix> {
    direct(&mesh.positions, &mesh.triangles, policy)
}

/// [`cotan_laplacian`] on borrowed arrays, as a caller's flat (V, F) arrays hold them, into a
/// matrix with row indices and column pointers of type `I` (`usize` for a [`SparseMatrix`];
/// `u32` gives half the index memory, and SciPy's int32 when the entries fit below 2³¹): the
/// Python package's `hodge.cotan_laplacian(V, F)` passes NumPy's memory without a copy.
/// `positions` V points, `triangles` F triples of vertex indices of any integer type. The same
/// matrix, bit for bit, as [`cotan_laplacian`] of the [`TriMesh`] of these arrays.
///
/// # Errors
/// Those of [`TriMesh::new`] ([`crate::mesh::validate_arrays`]: no faces, a non-finite
/// position, an index out of range), of [`cotan_laplacian`], and [`Error::InvalidArgument`]
/// when the room for the entries may not fit `I` (more than `I::MAX` slots: about half a slot
/// per face side plus two per vertex, and where fans of faces meet at a vertex, one per face
/// side plus one per vertex).
pub fn cotan_laplacian_of<T: Copy + Into<i64> + Sync, I: faer::Index>(
    positions: &[DVec3],
    triangles: &[[T; 3]],
    policy: DegeneratePolicy,
) -> Result<SparseColMat<I, f64>> {
    crate::mesh::validate_arrays(positions, triangles)?;
    direct(positions, triangles, policy)
}

/// [`cotan_laplacian`] on arrays already validated ([`crate::mesh::validate_arrays`]).
fn direct<T: Copy + Into<i64>, I: faer::Index>(
    positions: &[DVec3],
    triangles: &[[T; 3]],
    policy: DegeneratePolicy,
) -> Result<SparseColMat<I, f64>> {
    // The direct kernel in the loop; where a face needs the scaled one, the whole pass again
    // with it, in the same order.
    let corners = |t: [u32; 3]| t.map(|v| positions[v as usize]);
    // The kernels name a face whose area is not representable; Measures::new's error says
    // what overflows.
    let named = |e| match e {
        Error::InvalidMesh {
            location: Location::Face(f),
            ..
        } => unrepresentable(positions, triangles, policy, f),
        e => e,
    };
    let k = |_, t| face_cotangents_direct(&corners(t), policy);
    if let Some(l) = direct_with(positions.len(), triangles, policy, k).map_err(named)? {
        return Ok(l);
    }
    let k = |_, t| Some(face_cotangents(&corners(t), policy));
    Ok(direct_with(positions.len(), triangles, policy, k)
        .map_err(named)?
        .expect("the full kernel handles every face"))
}

/// [`cotan_laplacian`] of the mesh `areas` were computed from, its cotangents recomputed with
/// [`FaceAreas::cotangents`] (the corner dots over the stored 2A on the faces the direct
/// kernel finds valid), not with the full kernel a second time: the same matrix, bit for bit
/// (the rows of [`crate::geometry::Measures::new`]'s table), for [`crate::Surface::laplacian`]
/// before any topology exists.
pub(crate) fn cotan_laplacian_of_areas(mesh: &TriMesh, areas: &FaceAreas) -> SparseMatrix {
    let k = |f: usize, _| Some((0.0, areas.cotangents(mesh, f), FaceStatus::Valid));
    direct_with(mesh.n_vertices(), &mesh.triangles, areas.policy, k)
        .expect("usize holds every entry, and the faces passed FaceAreas::new")
        .expect("the kernel gives every face")
}

/// A validated triangle's vertex indices as u32 (every index is in `0..V`, V < 2³²).
#[inline(always)]
fn vertices<T: Copy + Into<i64>>(t: &[T; 3]) -> [u32; 3] {
    t.map(|v| v.into() as u32)
}

/// [`direct`] with the per-face kernel `kernel`: `Ok(None)` as soon as it returns `None`
/// for a face.
#[inline(always)]
fn direct_with<T: Copy + Into<i64>, I: faer::Index>(
    n_vertices: usize,
    triangles: &[[T; 3]],
    policy: DegeneratePolicy,
    kernel: impl Fn(usize, [u32; 3]) -> Option<(f64, [f64; 3], FaceStatus)>,
) -> Result<Option<SparseColMat<I, f64>>> {
    // Side k of a face runs between corners k + 1 and k + 2, opposite corner k.
    let count = || {
        let mut counter = PairCounter::new(n_vertices);
        for t in triangles {
            let t = vertices(t);
            for k in 0..3 {
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if a != b {
                    counter.count(a, b);
                }
            }
        }
        counter
    };
    // Room for one fan per vertex (half the sides counted: an interior edge is one entry),
    // and where fans meet at a vertex, the whole pass again with room for every side.
    for room in [Room::OneFan, Room::EveryPair] {
        let mut columns = count().columns::<I>(room)?;
        let mut bad = Vec::new();
        // Faces in order, each side's cotangent to its pair: the order in which
        // `cotan_weights` sums an edge's half-edges; the half is taken after the sum, as there.
        for (f, t) in triangles.iter().enumerate() {
            let t = vertices(t);
            let Some((_, cot, status)) = kernel(f, t) else {
                return Ok(None);
            };
            match status {
                FaceStatus::Valid => {}
                FaceStatus::Degenerate => bad.push(f),
                FaceStatus::Unrepresentable => {
                    return Err(Error::invalid(Location::Face(f), "area out of f64's range"));
                }
            }
            for k in 0..3 {
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if a != b {
                    columns.push(a, b, cot[k]);
                }
            }
        }
        if columns.overflowed() {
            continue;
        }
        if policy == DegeneratePolicy::Error && !bad.is_empty() {
            return Err(Error::DegenerateFaces { faces: bad });
        }
        return Ok(Some(columns.finish(0.5)));
    }
    unreachable!("Room::EveryPair holds every side counted")
}

/// The error of [`Measures::new`] for a face whose area is not representable (its cotangents
/// are fine, its area is not).
#[cold]
fn unrepresentable<T: Copy + Into<i64>>(
    positions: &[DVec3],
    triangles: &[[T; 3]],
    policy: DegeneratePolicy,
    f: usize,
) -> Error {
    let mesh = TriMesh {
        positions: positions.to_vec(),
        triangles: triangles.iter().map(vertices).collect(),
    };
    Measures::new(&mesh, policy)
        .err()
        .unwrap_or_else(|| Error::invalid(Location::Face(f), "area out of f64's range"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::Builtin;

    /// The edge-order product is bit for bit the assembled matrix's, with any weights (of
    /// either sign), on meshes with edges of equal ends (a face with a repeated index),
    /// unreferenced vertices and a boundary, on any number of threads.
    #[test]
    fn laplacian_mul_points_is_the_assembled_product() {
        let mut meshes: Vec<TriMesh> = ["torus:40x30", "cylinder:30x20", "icosphere:3"]
            .iter()
            .map(|s| Builtin::parse(s).unwrap().unwrap().mesh())
            .collect();
        // A fan with a face whose index repeats (edge 2–2) and two unused vertices.
        let p = (0..8)
            .map(|i| DVec3::new(i as f64, (i * i) as f64 * 0.1, (i % 3) as f64))
            .collect();
        meshes.push(
            TriMesh::new(
                p,
                vec![[0, 1, 2], [0, 2, 3], [2, 2, 3], [3, 4, 0], [1, 5, 2]],
            )
            .unwrap(),
        );
        for mesh in meshes {
            let topo = Topology::new(&mesh);
            let w: Vec<f64> = (0..topo.n_edges())
                .map(|e| ((e * 7919) % 23) as f64 / 7.0 - 1.3)
                .collect();
            let want = super::super::symmetric_mul_points(
                &LaplacianPattern::new(&topo).into_matrix(&w),
                &mesh.positions,
            );
            let bits = |v: &[DVec3]| -> Vec<[u64; 3]> {
                v.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
            };
            for t in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .unwrap();
                let got = pool.install(|| laplacian_mul_points(&topo.edges, &w, &mesh.positions));
                assert_eq!(bits(&got), bits(&want), "{t} threads");
            }
        }
    }
}
