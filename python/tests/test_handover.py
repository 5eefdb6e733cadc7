"""The hand-over between NumPy and Rust without copies: borrowed V and F, int32 indices
narrowed in place, and the curvature's arrays as read-only views of the Mesh's cache."""

import gc

import numpy as np
import pytest

import hodge


@pytest.fixture(scope="module")
def torus():
    return hodge.builtin("torus:48x24")


def unaligned(V):
    """V's values in an array that is C-contiguous but not aligned for float64."""
    buf = np.zeros(V.nbytes + 1, dtype=np.uint8)
    U = np.frombuffer(buf.data, dtype=np.float64, count=V.size, offset=1).reshape(V.shape)
    U[...] = V
    assert not U.flags.aligned and U.flags.c_contiguous
    return U


def test_unaligned_positions_give_the_same_matrix(torus):
    V, F = torus
    L = hodge.cotan_laplacian(V, F)
    L2 = hodge.cotan_laplacian(unaligned(V), F)
    assert (L2 != L).nnz == 0
    assert (hodge.Mesh(V, F).laplacian() != L).nnz == 0


def test_borrowed_arrays_are_checked_and_named(torus):
    V, F = torus
    Vb = V.copy()
    Vb[11, 2] = np.inf
    with pytest.raises(hodge.HodgeError, match=r"V\[11, 2\] is inf \(coordinates must be finite\)"):
        hodge.cotan_laplacian(Vb, F)
    with pytest.raises(hodge.HodgeError, match=r"V\[11, 2\] is inf"):
        hodge.cotan_laplacian(unaligned(Vb), F)
    Fb = F.copy()
    Fb[5, 1] = -3
    with pytest.raises(hodge.HodgeError, match=r"F\[5, 1\] = -3 is negative"):
        hodge.cotan_laplacian(V, Fb)
    Fb[5, 1] = len(V)
    with pytest.raises(hodge.HodgeError, match=rf"F\[5, 1\] = {len(V)} is out of range \(V has {len(V)} vertices\)"):
        hodge.cotan_laplacian(V, Fb)
    # Degenerate faces are not an input error: the crate's message passes through.
    Fd = F.copy()
    Fd[3] = [Fd[3, 0], Fd[3, 0], Fd[3, 1]]
    with pytest.raises(hodge.HodgeError, match="degenerate"):
        hodge.cotan_laplacian(V, Fd)
    # The caller's arrays are untouched.
    assert np.array_equal(V, torus[0]) and np.array_equal(F, torus[1])


def test_indices_are_int32_the_matrix_owns_them(torus):
    V, F = torus
    L = hodge.cotan_laplacian(V, F)
    assert L.indices.dtype == np.int32 and L.indptr.dtype == np.int32
    assert L.indices.flags.writeable and L.indptr.flags.writeable
    assert L.indices.base is not None  # Rust's memory, not a NumPy copy
    # Rows increase in every column, every index in range, the pattern is L's.
    n = L.shape[0]
    assert L.indptr[0] == 0 and L.indptr[-1] == L.nnz and np.all(np.diff(L.indptr) > 0)
    assert L.indices.min() == 0 and L.indices.max() == n - 1
    for j in [0, 1, n // 2, n - 1]:
        col = L.indices[L.indptr[j]:L.indptr[j + 1]]
        assert np.all(np.diff(col) > 0) and j in col
    # SciPy may work on them in place; a second matrix is not affected.
    L2 = hodge.cotan_laplacian(V, F)
    L.indices[:] = L.indices[::-1].copy()
    L.data *= 2
    assert np.array_equal(L2 @ np.ones(n), np.zeros(n) + (L2 @ np.ones(n)))
    assert abs(L2 @ np.ones(n)).max() < 1e-12
    assert (L2 != hodge.cotan_laplacian(V, F)).nnz == 0


def test_curvature_arrays_are_read_only_views_that_outlive_the_mesh(torus):
    V, F = torus
    m = hodge.Mesh(V, F)
    c = m.curvature()
    fresh = hodge.Mesh(V, F).curvature()
    for name in ["H", "K", "normals", "angle_defect", "area", "boundary"]:
        a = getattr(c, name)
        assert not a.flags.writeable, name
        assert a.base is not None, name
        with pytest.raises(ValueError):
            a[0] = 1
        assert np.array_equal(a, getattr(fresh, name)), name
    assert c.boundary.dtype == np.bool_ and not c.boundary.any()
    assert c.normals.shape == (len(V), 3) and c.k1.shape == (len(V),)
    assert np.all(c.k1 >= c.k2)
    # HN, k1 and k2 are computed from the cached result: the caller's own arrays.
    assert c.HN.flags.writeable and c.HN.shape == (len(V), 3)
    for name in ["k1", "k2"]:
        a = getattr(c, name)
        assert a.flags.writeable, name
        assert np.array_equal(a, getattr(fresh, name)), name
    # κ = H ± sqrt(max(H² − K, 0)).
    r = np.sqrt(np.maximum(c.H**2 - c.K, 0))
    assert np.array_equal(c.k1, c.H + r) and np.array_equal(c.k2, c.H - r)
    # Moving the vertices or dropping the Mesh leaves the views as they were.
    saved = {n: np.array(getattr(c, n)) for n in ["H", "K", "k1", "normals", "area"]}
    m.set_positions(V * 1.5)
    assert not np.array_equal(m.curvature().H, c.H)
    del m, fresh
    gc.collect()
    junk = [np.full(len(V), 7.0) for _ in range(50)]  # reuse freed memory, if any was freed
    for n, a in saved.items():
        assert np.array_equal(getattr(c, n), a), n
    del junk
    # H on the scaled torus is the original's divided by 1.5 (a check that the new result is
    # computed, not the old one returned).
    m2 = hodge.Mesh(V * 1.5, F)
    assert np.allclose(m2.curvature().H * 1.5, c.H, rtol=0, atol=1e-12 * abs(c.H).max())
