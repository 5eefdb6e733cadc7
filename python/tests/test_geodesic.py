"""Gradient, divergence, curl and the heat-method geodesic distance from Python."""

import numpy as np
import pytest
import scipy.sparse as sp

import hodge


@pytest.fixture(scope="module")
def sphere():
    return hodge.Mesh(*hodge.builtin("icosphere:4"))


def test_gradient_identities(sphere):
    G = sphere.gradient()
    D = sphere.divergence()
    C = sphere.curl()
    L = sphere.laplacian()
    A = sp.diags(np.repeat(sphere.face_areas(), 3))
    nv, nf = sphere.V.shape[0], sphere.F.shape[0]
    assert G.shape == (3 * nf, nv) and D.shape == (nv, 3 * nf) and C.shape == (nv, 3 * nf)
    scale = abs(L).max()
    assert abs(G.T @ A @ G - L).max() / scale < 1e-13
    assert abs(D @ G + L).max() / scale < 1e-13
    assert abs(C @ G).max() < 1e-13
    assert np.abs(G @ np.ones(nv)).max() < 1e-12
    n = sphere.face_normals()
    assert n.shape == (nf, 3) and np.allclose(np.linalg.norm(n, axis=1), 1.0)


def test_geodesic_against_great_circles(sphere):
    V = sphere.V
    d = sphere.geodesic([0])
    exact = np.arccos(np.clip(V @ V[0], -1, 1))
    assert d[0] == 0.0
    # tests/geodesic.rs: mean error 1.32e-2 at icosphere:4.
    assert np.abs(d - exact).mean() < 0.014
    # The one-shot function gives the same values.
    assert np.array_equal(hodge.geodesic(V, sphere.F, [0]), d)
    # Several sources: the nearest; t_factor changes the result.
    d2 = sphere.geodesic(np.array([0, 100]), t_factor=1.0)
    assert min(d2[0], d2[100]) == 0.0
    nearest = np.minimum(exact, np.arccos(np.clip(V @ V[100], -1, 1)))
    assert np.abs(d2 - nearest).mean() < 0.014
    assert not np.array_equal(sphere.geodesic([0], t_factor=3.0), d)


def test_geodesic_bad_sources(sphere):
    n = sphere.V.shape[0]
    for bad, msg in [([], "no source"), ([n], "out of range"), ([1, 1], "repeated"), ([-1], "negative")]:
        with pytest.raises(hodge.HodgeError, match=msg):
            sphere.geodesic(bad)
    with pytest.raises(hodge.HodgeError):
        sphere.geodesic([0.5])
    with pytest.raises(hodge.HodgeError, match="t_factor"):
        sphere.geodesic([0], t_factor=0.0)


def test_geodesic_cache_follows_set_positions():
    m = hodge.Mesh(*hodge.builtin("icosphere:3"))
    d = m.geodesic([0])
    m.set_positions(2.0 * m.V)
    assert np.allclose(m.geodesic([0]), 2.0 * d, rtol=1e-9, atol=1e-12)


def test_geodesic_matches_potpourri3d():
    pp3d = pytest.importorskip("potpourri3d")
    V, F = hodge.builtin("icosphere:4")
    ref = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False).compute_distance(0)
    d = hodge.geodesic(V, F, [0])
    # potpourri3d's Poisson matrix is L + 1e-6 I (hodge pins a vertex): 8.0e-5 observed.
    assert np.abs(d - ref).max() / ref.max() < 2e-4


def test_geodesic_averaged_boundary_on_a_flat_square():
    """boundary="averaged" (Crane et al. 2013 §3.2) from Python: at t = 10 h² on the flat grid,
    closer to the Euclidean distance near the boundary than Neumann (the Rust test records the
    figures), cached separately from the Neumann solver, and bad names raise HodgeError."""
    V, F = hodge.builtin("grid:40")
    m = hodge.Mesh(V, F)
    c = int(np.argmin(np.linalg.norm(V[:, :2] - V[:, :2].mean(axis=0), axis=1)))
    exact = np.linalg.norm(V - V[c], axis=1)
    neumann = m.geodesic([c], t_factor=10.0)
    averaged = m.geodesic([c], t_factor=10.0, boundary="averaged")
    assert np.all(np.isfinite(averaged)) and averaged[c] == 0.0
    # The cache is per (t_factor, boundary): asking for Neumann again gives Neumann's answer.
    assert np.array_equal(m.geodesic([c], t_factor=10.0), neumann)
    lo, hi = V[:, :2].min(axis=0), V[:, :2].max(axis=0)
    margin = np.minimum(V[:, :2] - lo, hi - V[:, :2]).min(axis=1)
    near = margin <= 0.1 * (hi - lo).max()
    err_n = np.abs(neumann - exact)[near].mean()
    err_a = np.abs(averaged - exact)[near].mean()
    assert err_a < err_n, (err_a, err_n)
    assert np.array_equal(hodge.geodesic(V, F, [c], 10.0, boundary="averaged"), averaged)
    with pytest.raises(hodge.HodgeError, match="boundary"):
        m.geodesic([c], boundary="dirichlet")
