//! Meshes shared by the forms tests (tests/forms.rs) and the forms benchmark
//! (benches/forms.rs, which includes this file by path), so that they are built once.
#![allow(dead_code)]

use glam::DVec3;
use hodge::mesh::TriMesh;

/// A torus (R = 2, r = 1) of `n`×`m` cells whose rows of vertices are staggered by half a
/// cell, so that its triangles are acute (every cotan weight positive, checked where used).
/// `m` must be even (the stagger closes up).
pub fn staggered_torus(n: u32, m: u32) -> TriMesh {
    assert!(m % 2 == 0);
    let id = |i: u32, j: u32| (i % n) + n * (j % m);
    let mut pos = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let u = std::f64::consts::TAU * (i as f64 + 0.5 * (j % 2) as f64) / n as f64;
            let v = std::f64::consts::TAU * j as f64 / m as f64;
            let rho = 2.0 + v.cos();
            pos.push(DVec3::new(rho * u.cos(), rho * u.sin(), v.sin()));
        }
    }
    let mut tri = Vec::new();
    for j in 0..m {
        for i in 0..n {
            if j % 2 == 0 {
                tri.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                tri.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            }
        }
    }
    TriMesh::new(pos, tri).unwrap()
}
