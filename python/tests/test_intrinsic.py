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


def jittered():
    """A torus with its vertices moved, so that intrinsic Delaunay flips."""
    V, F = hodge.builtin("torus:24x12")
    return V + 0.05 * np.sin(7 * V[:, [1, 2, 0]]), F


def test_laplacian_keyword_on_spectrum_solves_smooth_and_export(tmp_path):
    V, F = jittered()
    m = hodge.Mesh(V, F)
    L, M, n = m.intrinsic_delaunay()
    assert n > 0
    Li, mi = m.laplacian_of("intrinsic-delaunay")
    assert abs(Li - L).max() == 0 and np.array_equal(mi, M.diagonal())
    Lc, mc = m.laplacian_of()
    assert abs(Lc - m.laplacian()).max() == 0
    assert np.array_equal(mc, m.mass_diagonal("mixed"))
    # The spectrum of L phi = lambda M phi with the chosen L: the pencil's equation holds.
    for kind in ["intrinsic-delaunay", "robust"]:
        Lk, mk = m.laplacian_of(kind)
        w, phi = m.spectrum(6, laplacian=kind)
        r = Lk @ phi - mk[:, None] * phi * w[None, :]
        assert np.abs(r).max() <= 1e-8 * abs(Lk).max()
        assert abs(w[0]) < 1e-9 * w[-1]
        # Solves: (M + tL) u = M f, checked through the operator itself.
        f = V[:, 0]
        u = m.screened_poisson(0.1, f, laplacian=kind)
        assert np.abs(mk * u + 0.1 * (Lk @ u) - mk * f).max() <= 1e-10 * np.abs(mk * f).max()
        u = m.poisson(f, laplacian=kind)
        g = f - (mk @ f) / mk.sum()
        assert np.abs(Lk @ u - mk * g).max() <= 1e-9 * np.abs(mk * g).max()
    # Export writes the robust L and M as L and M.
    man = m.export(tmp_path / "r", ops="L,M", laplacian="robust")
    assert {e["laplacian"] for e in man["files"]} == {"robust"}
    Lr, Mr, _ = hodge.robust_laplacian(V, F)
    assert abs(sp.load_npz(tmp_path / "r" / "L.npz") - Lr).max() == 0
    assert abs(sp.load_npz(tmp_path / "r" / "M.npz") - Mr).max() == 0
    # Smoothing with an intrinsic Laplacian runs; uniform weights refuse it.
    Vs, _, log = m.smooth("laplacian", steps=2, laplacian="intrinsic-delaunay")
    assert len(log) == 2 and np.isfinite(Vs).all()
    with pytest.raises(hodge.HodgeError, match="uniform weights"):
        m.smooth("taubin", steps=1, laplacian="robust")
    # Every mass kind goes with an intrinsic Laplacian: the pencil with the mixed mass.
    Lk, mk = m.laplacian_of("robust", "mixed")
    assert not np.array_equal(mk, m.laplacian_of("robust")[1])
    w, phi = m.spectrum(3, mass="mixed", laplacian="robust")
    assert np.abs(Lk @ phi - mk[:, None] * phi * w[None, :]).max() <= 1e-8 * abs(Lk).max()
    with pytest.raises(hodge.HodgeError, match="intrinsic-delaunay"):
        m.spectrum(3, laplacian="delaunay")


def test_info_and_curvature_carry_the_flip_count():
    V, F = jittered()
    m = hodge.Mesh(V, F)
    _, _, n = m.intrinsic_delaunay()
    assert m.info()["intrinsic_delaunay_flips"] == n
    # The curvature summary is `hodge curvature --json` without --flips: no count (it costs a
    # third of the job at 1.5M triangles); info() has it.
    assert "intrinsic_delaunay_flips" not in m.curvature().summary


def area_of(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()


def test_intrinsic_masses_of_every_kind():
    # Icosphere (no flip): the intrinsic masses are the cotan ones.
    V, F = hodge.builtin("icosphere:3")
    m = hodge.Mesh(V, F)
    for kind in ["mixed", "circumcentric", "barycentric"]:
        M = m.mass(kind, laplacian="intrinsic-delaunay")
        C = m.mass(kind)
        assert M.shape == C.shape
        assert abs(M - C).max() <= 1e-13 * C.diagonal().max()
        assert abs(M.diagonal().sum() - area_of(V, F)) <= 1e-12 * area_of(V, F)
        assert np.array_equal(m.mass_diagonal(kind, laplacian="intrinsic-delaunay"), M.diagonal())
    # The default kind with an intrinsic Laplacian is barycentric (robust-laplacian's M).
    _, Mb, _ = m.intrinsic_delaunay()
    assert abs(m.mass(laplacian="intrinsic-delaunay") - Mb).max() == 0
    # After flips: every kind sums to the area, mixed is positive, and circumcentric (the
    # Voronoi cell areas) is nonnegative on the closed jittered torus, where every edge flips.
    V, F = jittered()
    m = hodge.Mesh(V, F)
    assert m.intrinsic_delaunay()[2] > 0
    for kind in ["mixed", "circumcentric", "barycentric"]:
        d = m.mass_diagonal(kind, laplacian="intrinsic-delaunay")
        assert abs(d.sum() - area_of(V, F)) <= 1e-12 * area_of(V, F)
        if kind == "circumcentric":
            assert d.min() >= -1e-9 * d.max()
        else:
            assert d.min() > 0
    assert not np.array_equal(
        m.mass_diagonal("mixed", laplacian="intrinsic-delaunay"),
        m.mass_diagonal("mixed"),
    )
    # Export writes the chosen kind as M and says so.
    import tempfile, os

    with tempfile.TemporaryDirectory() as d:
        man = m.export(os.path.join(d, "x"), ops="M", laplacian="intrinsic-delaunay", mass="mixed")
        (e,) = man["files"]
        assert e["mass_kind"] == "mixed" and e["laplacian"] == "intrinsic-delaunay"
        M = sp.load_npz(os.path.join(d, "x", "M.npz"))
        assert abs(M - m.mass("mixed", laplacian="intrinsic-delaunay")).max() == 0
