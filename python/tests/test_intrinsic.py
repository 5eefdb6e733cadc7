"""Intrinsic Delaunay and robust Laplacians from Python: identities, a non-manifold mesh, bad
input, and robust-laplacian itself when it is installed."""

import numpy as np
import pytest
import scipy.sparse as sp

import hodge


def offdiag_min(L):
    C = sp.coo_array(L)
    keep = C.row != C.col
    return (-C.data[keep]).min()


def check(L, M, area):
    assert L.shape == M.shape
    assert abs(L - L.T).max() == 0
    assert np.abs(L @ np.ones(L.shape[0])).max() <= 1e-12 * abs(L).max()
    assert offdiag_min(L) >= -1e-6
    assert abs(M.diagonal().sum() - area) <= 1e-12 * area


def test_intrinsic_delaunay_on_the_icosphere_flips_nothing_and_is_the_cotan_laplacian():
    m = hodge.Mesh.load("icosphere:3")
    L, M, n = m.intrinsic_delaunay()
    assert n == 0
    assert abs(L - m.laplacian()).max() <= 1e-13 * abs(m.laplacian()).max()
    check(L, M, m.mass("barycentric").diagonal().sum())


def test_robust_laplacian_on_a_non_manifold_fan():
    # Three triangles on one edge, one of them obtuse: a non-manifold edge and negative cotans.
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 0.05]], float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    L, M, n = hodge.robust_laplacian(V, F, 0.0)
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    check(L.toarray(), M.toarray(), area)
    assert n > 0
    C = hodge.cotan_laplacian(V, F)
    assert offdiag_min(C) < 0


def test_robust_laplacian_rejects_a_negative_factor():
    V, F = hodge.builtin("icosphere:1")
    with pytest.raises(hodge.HodgeError, match="mollify_factor"):
        hodge.robust_laplacian(V, F, -1.0)


def test_robust_laplacian_matches_robust_laplacian_package():
    rl = pytest.importorskip("robust_laplacian")
    V, F = hodge.builtin("torus:24x12")
    V = V + 0.01 * np.sin(7 * V[:, [1, 2, 0]])
    for factor in (1e-5, 0.0):
        L, M, _ = hodge.robust_laplacian(V, F, factor)
        L0, M0 = rl.mesh_laplacian(V, F, mollify_factor=factor)
        assert abs(L - L0).max() <= 1e-10 * abs(L0).max()
        assert abs(M - M0).max() <= 1e-10 * abs(M0).max()
