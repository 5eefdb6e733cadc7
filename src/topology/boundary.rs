//! Boundary loops: the boundary half-edges walked into closed vertex cycles, and cycles that
//! touch at a vertex spliced into one walk per component of the boundary.

use super::Topology;
use super::half_edge_ends;
use super::union_find::UnionFind;

/// Join closed walks that share a vertex into one closed walk (splicing at the shared vertex),
/// so that there is one walk per connected component of the boundary graph.
fn splice_touching_cycles(cycles: Vec<Vec<u32>>, nv: usize) -> Vec<Vec<u32>> {
    if cycles.len() < 2 {
        return cycles;
    }
    let mut owner = vec![u32::MAX; nv];
    let mut uf = UnionFind::new(cycles.len());
    for (c, cyc) in cycles.iter().enumerate() {
        for &v in cyc {
            let o = owner[v as usize];
            if o == u32::MAX {
                owner[v as usize] = c as u32;
            } else {
                uf.union(o as usize, c);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); cycles.len()];
    for c in 0..cycles.len() {
        groups[uf.find(c)].push(c);
    }
    let mut out = Vec::new();
    for g in groups.into_iter().filter(|g| !g.is_empty()) {
        let mut merged = cycles[g[0]].clone();
        let mut pending: Vec<usize> = g[1..].to_vec();
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|&c| {
                let cyc = &cycles[c];
                // Find a vertex of `cyc` already on the merged walk and splice there.
                let hit = cyc
                    .iter()
                    .enumerate()
                    .find_map(|(i, v)| merged.iter().position(|m| m == v).map(|j| (i, j)));
                match hit {
                    Some((i, j)) => {
                        let mut ins: Vec<u32> = cyc[i..].iter().chain(&cyc[..i]).copied().collect();
                        ins.push(cyc[i]);
                        // merged[j] == cyc[i]: replace it by the whole detour cyc[i] .. cyc[i].
                        merged.splice(j..=j, ins);
                        false
                    }
                    None => true,
                }
            });
            if pending.len() == before {
                break; // cannot happen: the group is connected through shared vertices
            }
        }
        out.push(merged);
    }
    out
}

impl Topology {
    /// Walk boundary half-edges (in their face's direction where possible) into vertex cycles.
    pub(super) fn trace_boundary_loops(&self, tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let nv = self.n_vertices;
        // Directed boundary half-edges (from, to, edge).
        let bd: Vec<(u32, u32, u32)> = self
            .boundary_edges()
            .into_iter()
            .map(|e| {
                let e = e as usize;
                let h = self.edge_half_edges(e)[0];
                let (a, b) = half_edge_ends(&tris[(h / 3) as usize], (h % 3) as usize);
                (a, b, e as u32)
            })
            .collect();
        if bd.is_empty() {
            return Vec::new();
        }
        // Incidence lists of boundary edges per vertex (both ends).
        let mut off = vec![0u32; nv + 1];
        for &(a, b, _) in &bd {
            off[a as usize + 1] += 1;
            off[b as usize + 1] += 1;
        }
        for v in 0..nv {
            off[v + 1] += off[v];
        }
        let mut fill = off.clone();
        let mut inc = vec![0u32; 2 * bd.len()];
        for (i, &(a, b, _)) in bd.iter().enumerate() {
            inc[fill[a as usize] as usize] = i as u32;
            fill[a as usize] += 1;
            inc[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
        let mut used = vec![false; bd.len()];
        let mut loops = Vec::new();
        for s in 0..bd.len() {
            if used[s] {
                continue;
            }
            used[s] = true;
            let (start, mut cur, _) = bd[s];
            let mut cycle = vec![start];
            while cur != start {
                cycle.push(cur);
                let cand = &inc[off[cur as usize] as usize..off[cur as usize + 1] as usize];
                // Prefer an edge leaving `cur` in its face's direction; else any unused one.
                let next = cand
                    .iter()
                    .copied()
                    .find(|&i| !used[i as usize] && bd[i as usize].0 == cur)
                    .or_else(|| cand.iter().copied().find(|&i| !used[i as usize]));
                match next {
                    Some(i) => {
                        used[i as usize] = true;
                        let (a, b, _) = bd[i as usize];
                        cur = if a == cur { b } else { a };
                    }
                    None => break, // an open chain (cannot happen on a consistent soup)
                }
            }
            loops.push(cycle);
        }
        splice_touching_cycles(loops, nv)
    }
}
