"""Fixed values, harmonic interpolation, pinned vertices and users' own operators."""

import numpy as np
import pytest
import scipy.sparse as sp

import hodge


@pytest.fixture(scope="module")
def grid():
    return hodge.Mesh.load("grid:10")


def boundary(m):
    E = m.E if hasattr(m, "E") else None
    V, F = m.V, m.F
    # Boundary edges appear in one face only.
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    u, c = np.unique(e, axis=0, return_counts=True)
    return np.unique(u[c == 1])


def test_harmonic_reproduces_linear_boundary_data(grid):
    b = boundary(grid)
    V = grid.V
    u = grid.harmonic(b, V[b, :2])
    assert u.shape == (len(V), 2)
    np.testing.assert_allclose(u, V[:, :2], atol=1e-13)
    ux = grid.harmonic(b, V[b, 0])
    assert ux.shape == (len(V),)
    np.testing.assert_allclose(ux, V[:, 0], atol=1e-13)


def test_poisson_and_screened_with_fixed_values(grid):
    b = boundary(grid)
    V = grid.V
    # u = x^2 + y^2, -Laplace u = -4, boundary fixed to u: second-order accurate.
    exact = V[:, 0] ** 2 + V[:, 1] ** 2
    u = grid.poisson(np.full(len(V), -4.0), fixed=(b, exact[b]))
    assert np.abs(u - exact).max() < 5e-3
    assert np.array_equal(u[b], exact[b])
    # Screened: the full residual vanishes on the free rows.
    L, M = grid.laplacian(), grid.mass_diagonal()
    f = np.sin(3 * V[:, 0])
    t = 0.05
    u = grid.screened_poisson(t, f, fixed=(b, V[b, 1]))
    r = M * u + t * (L @ u) - M * f
    free = np.setdiff1d(np.arange(len(V)), b)
    assert np.abs(r[free]).max() < 1e-14
    assert np.array_equal(u[b], V[b, 1])


def test_fixed_errors_are_hodge_errors(grid):
    n = len(grid.V)
    f = np.zeros(n)
    with pytest.raises(hodge.HodgeError, match=f"vertex {n + 1}, out of range"):
        grid.poisson(f, fixed=([0, n + 1], [0.0, 1.0]))
    with pytest.raises(hodge.HodgeError, match="vertex 3 is repeated"):
        grid.poisson(f, fixed=([3, 3], [0.0, 1.0]))
    with pytest.raises(hodge.HodgeError, match="expected 2 rows|2×1"):
        grid.poisson(f, fixed=([0, 1], [0.0, 1.0, 2.0]))
    with pytest.raises(hodge.HodgeError, match=r"entry \(1, 0\) \(vertex 5\) is NaN"):
        grid.poisson(f, fixed=([0, 5], [0.0, np.nan]))
    with pytest.raises(hodge.HodgeError, match="all 121 vertices are fixed"):
        grid.harmonic(np.arange(n), np.zeros(n))
    with pytest.raises(hodge.HodgeError, match="negative"):
        grid.harmonic([0, -2], [0.0, 1.0])


def test_own_operator_matches_the_mesh_bit_for_bit():
    m = hodge.Mesh.load("torus:24x12")
    V = m.V
    L, M = m.laplacian(), m.mass_diagonal()
    f = np.column_stack([V[:, 0], V[:, 2]])
    assert np.array_equal(hodge.solve_screened_poisson(L, M, 0.1, f), m.screened_poisson(0.1, f))
    assert np.array_equal(hodge.solve_poisson(L, sp.diags_array(M), f), m.poisson(f))
    fx = ([0, 17, 100], np.ones((3, 2)))
    assert np.array_equal(hodge.solve_poisson(L, M, f, fixed=fx), m.poisson(f, fixed=fx))
    assert np.array_equal(
        hodge.solve_screened_poisson(L, M, 0.1, f, fixed=fx), m.screened_poisson(0.1, f, fixed=fx)
    )


def test_own_operator_is_checked():
    m = hodge.Mesh.load("grid:4")
    L, M = m.laplacian().tolil(), m.mass_diagonal()
    L[0, 1] = L[0, 1] * 2
    with pytest.raises(hodge.HodgeError, match=r"not symmetric: entry \((0, 1|1, 0)\)"):
        hodge.solve_screened_poisson(L.tocsc(), M, 1.0, np.zeros(len(M)))
    with pytest.raises(hodge.HodgeError, match="vertex 2 has mass -1"):
        bad = M.copy()
        bad[2] = -1
        hodge.solve_screened_poisson(m.laplacian(), bad, 1.0, np.zeros(len(M)))
    with pytest.raises(hodge.HodgeError, match="diagonal"):
        hodge.solve_poisson(m.laplacian(), m.laplacian(), np.zeros(len(M)))


def test_smooth_pin_holds_vertices():
    m = hodge.Mesh.load("icosphere:3")
    pins = [0, 11, 100]
    V, _, log = m.smooth("mcf", dt=1e-2, steps=3, pin=pins)
    assert np.array_equal(V[pins], m.V[pins])
    assert np.abs(V - m.V).max() > 1e-3
    with pytest.raises(hodge.HodgeError, match="out of range"):
        m.smooth("mcf", steps=1, pin=[10**6])
    # degenerate="drop" is accepted.
    m.smooth("mcf", steps=1, degenerate="drop")
