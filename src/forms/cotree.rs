//! Homology generators by tree–cotree (Eppstein 2003) and the closed 1-forms dual to them.
//!
//! On a closed orientable manifold component: a spanning tree T of the vertices (breadth-first
//! through the edges), a spanning tree C of the faces through the dual edges of the edges not
//! in T, and the edges in neither. Their number is $E - (V-1) - (F-1) = 2 - \chi = 2g$; each
//! closes one loop of T (and one of C), and these loops generate the first homology.
//!
//! A component with boundary has one more node in its dual graph, outside it, joined to every
//! face through its boundary edges; C is rooted there (entered through the first boundary edge
//! not in T) and spans the F faces with F dual edges, which leaves $E - (V-1) - F = 1 - \chi =
//! 2g + b - 1$ generators (b boundary loops): the dimension of the first cohomology, loops
//! around all but one boundary included. Non-manifold vertices are allowed (each face-connected
//! part gets its own dual tree); non-manifold edges and inconsistent orientation are not.
//!
//! For each generator edge g the *cocycle* $\eta_g$ is the 1-form with $\eta_g(g) = 1$, 0 on
//! the tree edges and on the other generators, and on the cotree edges the values that make
//! every face closed ($d_1\eta_g = 0$): the faces are visited leaves first along C, each
//! setting the one unknown value on the edge to its parent (the root face of a closed part is
//! then closed too, as the sum of $d_1\eta$ over a closed oriented surface is zero; the outer
//! node of a part with boundary is not a face and needs nothing). The $\eta_g$ are closed and
//! independent modulo exact forms (an exact form $d_0u$ that vanishes on T has u constant, so
//! it is 0), hence a basis of the first cohomology.

use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use crate::topology::Topology;
use faer::Mat;
use std::collections::VecDeque;

/// A tree–cotree decomposition of the edges (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct TreeCotree {
    /// Whether each edge is in the primal spanning tree.
    pub in_tree: Vec<bool>,
    /// Whether each edge is dual to an edge of the face spanning tree.
    pub in_cotree: Vec<bool>,
    /// The edges in neither, one per homology generator, in increasing edge index.
    pub generators: Vec<usize>,
    /// Faces in breadth-first order of the cotree, each component's root first.
    face_order: Vec<usize>,
    /// The edge to each face's parent in the cotree (`usize::MAX` for a root).
    face_parent_edge: Vec<usize>,
    /// Each face's parent face (`usize::MAX` for a root, or for a face entered from the outer
    /// node of a part with boundary).
    face_parent: Vec<usize>,
    /// The orientations (±1) of the parent edge in the face and in its parent (0 if none).
    parent_signs: Vec<[i8; 2]>,
}

/// Refuse a mesh with a non-manifold edge or an inconsistently oriented one; with
/// `closed`, also a boundary and non-manifold vertices.
pub(crate) fn check_mesh(topo: &Topology, operation: &str, closed: bool) -> Result<()> {
    let p = topo.problems();
    let fail = |details: String| Error::Unsupported {
        operation: operation.into(),
        requirement: if closed {
            "a closed orientable manifold mesh (every component)".into()
        } else {
            "no non-manifold edge and a consistent orientation".into()
        },
        details,
    };
    if let Some(&e) = p.non_manifold_edges.first() {
        return Err(fail(format!(
            "{} non-manifold edges, first: edge {e}",
            p.non_manifold_edges.len()
        )));
    }
    if let Some(&e) = p.inconsistent_edges.first() {
        return Err(fail(format!(
            "{} inconsistently oriented edges, first: edge {e}",
            p.inconsistent_edges.len()
        )));
    }
    if !closed {
        return Ok(());
    }
    if let Some(&v) = p.non_manifold_vertices.first() {
        return Err(fail(format!(
            "{} non-manifold vertices, first: vertex {v}",
            p.non_manifold_vertices.len()
        )));
    }
    let boundary = topo.boundary_edges();
    if let Some(&e) = boundary.first() {
        return Err(fail(format!(
            "{} boundary edges in {} loops, first: edge {e} (the harmonic basis of a surface with boundary is not built; the decomposition takes it)",
            boundary.len(),
            topo.boundary_loops().len()
        )));
    }
    Ok(())
}

impl TreeCotree {
    /// Build the trees. `d0` is the crate's d0 of `topo` (its columns list each vertex's edges).
    ///
    /// # Errors
    /// [`Error::Unsupported`] for a non-manifold edge or an inconsistently oriented one
    /// (naming the first).
    pub fn new(topo: &Topology, d0: &SparseMatrix) -> Result<TreeCotree> {
        check_mesh(topo, "tree-cotree (harmonic 1-forms)", false)?;
        let (nv, ne, nf) = (topo.n_vertices(), topo.n_edges(), topo.n_faces());
        let col_ptr = d0.symbolic().col_ptr();
        let row_idx = d0.symbolic().row_idx();
        // Primal tree: breadth-first from the first vertex of each component.
        let mut in_tree = vec![false; ne];
        let mut seen = vec![false; nv];
        let mut queue = VecDeque::new();
        for root in 0..nv {
            if seen[root] || !topo.is_referenced(root) {
                continue;
            }
            seen[root] = true;
            queue.push_back(root);
            while let Some(v) = queue.pop_front() {
                for &e in &row_idx[col_ptr[v]..col_ptr[v + 1]] {
                    let [a, b] = topo.edges[e];
                    let u = if a as usize == v { b } else { a } as usize;
                    if !seen[u] {
                        seen[u] = true;
                        in_tree[e] = true;
                        queue.push_back(u);
                    }
                }
            }
        }
        // Dual tree: breadth-first over faces through edges not in the primal tree.
        let mut in_cotree = vec![false; ne];
        let mut face_seen = vec![false; nf];
        let mut face_parent_edge = vec![usize::MAX; nf];
        let mut face_order = Vec::with_capacity(nf);
        // Parts with boundary first, rooted at their outer node through a boundary edge not
        // in T (every boundary loop has one: T has no cycle); then the closed parts, rooted at
        // a face.
        let boundary_roots = (0..ne).filter_map(|e| match topo.edge_half_edges(e) {
            [h] if !in_tree[e] => Some((e, (h / 3) as usize)),
            _ => None,
        });
        let roots: Vec<(usize, usize)> = boundary_roots
            .chain((0..nf).map(|f| (usize::MAX, f)))
            .collect();
        for (root_edge, root) in roots {
            if face_seen[root] {
                continue;
            }
            face_seen[root] = true;
            face_parent_edge[root] = root_edge;
            if root_edge != usize::MAX {
                in_cotree[root_edge] = true;
            }
            queue.push_back(root);
            while let Some(f) = queue.pop_front() {
                face_order.push(f);
                for &e in &topo.face_edges()[f] {
                    let e = e as usize;
                    if in_tree[e] {
                        continue;
                    }
                    for &h in topo.edge_half_edges(e) {
                        let g = (h / 3) as usize;
                        if !face_seen[g] {
                            face_seen[g] = true;
                            in_cotree[e] = true;
                            face_parent_edge[g] = e;
                            queue.push_back(g);
                        }
                    }
                }
            }
        }
        let generators = (0..ne).filter(|&e| !in_tree[e] && !in_cotree[e]).collect();
        let sign = |f: usize, e: usize| -> i8 {
            (0..3)
                .find(|&k| topo.face_edges()[f][k] as usize == e)
                .map_or(0, |k| topo.face_edge_signs[f][k])
        };
        let mut face_parent = vec![usize::MAX; nf];
        let mut parent_signs = vec![[0i8; 2]; nf];
        for f in 0..nf {
            let p = face_parent_edge[f];
            if p == usize::MAX {
                continue;
            }
            parent_signs[f][0] = sign(f, p);
            if let Some(g) = topo
                .edge_half_edges(p)
                .iter()
                .map(|&h| (h / 3) as usize)
                .find(|&g| g != f)
            {
                face_parent[f] = g;
                parent_signs[f][1] = sign(g, p);
            }
        }
        Ok(TreeCotree {
            in_tree,
            in_cotree,
            generators,
            face_order,
            face_parent_edge,
            face_parent,
            parent_signs,
        })
    }

    /// The root face of each closed face-connected part (where the cotree has no outer node):
    /// the faces whose potentials a face-side system pins.
    pub fn closed_roots(&self) -> Vec<usize> {
        self.face_order
            .iter()
            .copied()
            .filter(|&f| self.face_parent_edge[f] == usize::MAX)
            .collect()
    }

    /// The face values β (length F) with $d_1^\top\beta = x$, for an `x` (length E) in the
    /// image of $d_1^\top$, by one sweep down the cotree: each face's value from its parent's
    /// across the edge between them ($x_e = \sigma_f\beta_f + \sigma_g\beta_g$, σ the faces'
    /// orientations of e), the root of a closed part set to 0, the root of a part with
    /// boundary from its boundary edge ($x_e = \sigma_f\beta_f$). O(F), no factorisation. The
    /// equations of the cotree edges hold to rounding; the others as far as `x` is in the
    /// image (the caller's residual).
    pub fn integrate_dual(&self, x: &[f64]) -> Vec<f64> {
        let nf = self.face_parent_edge.len();
        let mut beta = vec![0.0; nf];
        for &f in &self.face_order {
            let p = self.face_parent_edge[f];
            if p == usize::MAX {
                continue;
            }
            let [own, parent] = self.parent_signs[f];
            let other = match self.face_parent[f] {
                usize::MAX => 0.0,
                g => parent as f64 * beta[g],
            };
            beta[f] = (x[p] - other) / own as f64;
        }
        beta
    }

    /// The closed cocycles $\eta_g$ of the generators (E×2g, one column per entry of
    /// [`TreeCotree::generators`]): $d_1\eta_g = 0$ exactly, as the values are integers.
    pub fn cocycles(&self, topo: &Topology) -> Mat<f64> {
        let ne = self.in_tree.len();
        let k = self.generators.len();
        let mut eta = Mat::<f64>::zeros(ne, k);
        for (j, &g) in self.generators.iter().enumerate() {
            eta[(g, j)] = 1.0;
            for &f in self.face_order.iter().rev() {
                let p = self.face_parent_edge[f];
                if p == usize::MAX {
                    continue;
                }
                let mut rest = 0.0;
                let mut sign_p = 0.0;
                for k in 0..3 {
                    let e = topo.face_edges()[f][k] as usize;
                    let s = topo.face_edge_signs[f][k] as f64;
                    if e == p {
                        sign_p = s;
                    } else {
                        rest += s * eta[(e, j)];
                    }
                }
                eta[(p, j)] = -rest / sign_p;
            }
        }
        eta
    }
}
