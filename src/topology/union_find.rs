//! Disjoint sets: sequential (path halving, union by size) and concurrent (lock-free, union by
//! index).

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    pub(crate) fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let p = self.parent[x] as usize;
            self.parent[x] = self.parent[p];
            x = self.parent[x] as usize;
        }
        x
    }

    /// Join the sets of `a` and `b`; whether they were apart.
    pub(crate) fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        if self.size[ra] < self.size[rb] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb] = ra as u32;
        self.size[ra] += self.size[rb];
        true
    }

    /// Make it `n` singletons again, keeping the allocation (for many small uses).
    pub(crate) fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.size.clear();
        self.size.resize(n, 1);
    }
}

/// Disjoint sets that many threads may join at once: parents are atomics, a root is always
/// linked under a *smaller* root by compare-and-swap, and finds halve paths with benign races
/// (a parent is only ever replaced by one of its ancestors). Parent indices decrease along every
/// path, so there are no cycles, and links are never removed, so a union that returns has
/// joined its two sets. Once all unions are done, the root of each set is its smallest
/// element, whatever the order the unions ran in.
pub(crate) struct ConcurrentUnionFind {
    parent: Vec<AtomicU32>,
}

impl ConcurrentUnionFind {
    pub(crate) fn new(n: usize) -> Self {
        ConcurrentUnionFind {
            parent: (0..n as u32).map(AtomicU32::new).collect(),
        }
    }

    pub(crate) fn find(&self, mut x: u32) -> u32 {
        loop {
            let p = self.parent[x as usize].load(Relaxed);
            if p == x {
                return x;
            }
            let g = self.parent[p as usize].load(Relaxed);
            if g != p {
                // Path halving; losing this race only leaves a longer path.
                let _ = self.parent[x as usize].compare_exchange(p, g, Relaxed, Relaxed);
            }
            x = g;
        }
    }

    /// [`find`](Self::find) without atomic operations, for a caller that holds the sets alone.
    pub(crate) fn find_mut(&mut self, mut x: u32) -> u32 {
        loop {
            let p = *self.parent[x as usize].get_mut();
            if p == x {
                return x;
            }
            let g = *self.parent[p as usize].get_mut();
            *self.parent[x as usize].get_mut() = g;
            x = g;
        }
    }

    /// [`union`](Self::union) without atomic operations (the same rule: the larger root is
    /// linked under the smaller, so each root is still its set's smallest element).
    pub(crate) fn union_mut(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find_mut(a), self.find_mut(b));
        if a != b {
            let (hi, lo) = if a > b { (a, b) } else { (b, a) };
            *self.parent[hi as usize].get_mut() = lo;
        }
    }

    pub(crate) fn union(&self, a: u32, b: u32) {
        let (mut a, mut b) = (a, b);
        loop {
            a = self.find(a);
            b = self.find(b);
            if a == b {
                return;
            }
            let (hi, lo) = if a > b { (a, b) } else { (b, a) };
            // Link only if `hi` is still a root; otherwise someone linked it: retry from there.
            if self.parent[hi as usize]
                .compare_exchange(hi, lo, Relaxed, Relaxed)
                .is_ok()
            {
                return;
            }
            (a, b) = (hi, lo);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// The concurrent sets (joined by several threads, or by one without atomics) equal the
    /// sequential ones, and each root is its set's minimum.
    #[test]
    fn concurrent_matches_sequential() {
        let n = 20_000u32;
        let mut state = 12345u64;
        let pairs: Vec<(u32, u32)> = (0..15_000)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                let a = (state >> 33) as u32 % n;
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                (a, (state >> 33) as u32 % n)
            })
            .collect();
        let mut seq = UnionFind::new(n as usize);
        for &(a, b) in &pairs {
            seq.union(a as usize, b as usize);
        }
        let conc = ConcurrentUnionFind::new(n as usize);
        rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap()
            .install(|| pairs.par_iter().for_each(|&(a, b)| conc.union(a, b)));
        let mut min_of = vec![u32::MAX; n as usize];
        for v in 0..n {
            let r = seq.find(v as usize);
            min_of[r] = min_of[r].min(v);
        }
        let mut unshared = ConcurrentUnionFind::new(n as usize);
        for &(a, b) in &pairs {
            unshared.union_mut(a, b);
        }
        for v in 0..n {
            assert_eq!(conc.find(v), min_of[seq.find(v as usize)], "vertex {v}");
            assert_eq!(
                unshared.find_mut(v),
                min_of[seq.find(v as usize)],
                "vertex {v}"
            );
        }
    }
}
