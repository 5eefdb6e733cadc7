"""Differential forms from Python: the Hodge Laplacians, decomposition, harmonic basis, Whitney."""

import numpy as np
import pytest
import scipy.sparse as sp

import hodge


def mesh(spec):
    return hodge.Mesh(*hodge.builtin(spec))


def test_hodge_laplacian1_is_symmetric_semidefinite_with_null_space_2g():
    for spec, g in [("icosphere:1", 0), ("torus:16x8", 1)]:
        m = mesh(spec)
        d = m.hodge_laplacian1()
        assert isinstance(d, sp.csc_array)
        a = d.toarray()
        assert np.array_equal(a, a.T)
        ev = np.linalg.eigvalsh(a)
        assert ev[0] >= -1e-10 * ev[-1]
        assert np.sum(np.abs(ev) < 1e-9 * ev[-1]) == 2 * g
        assert m.harmonic_basis().shape == (a.shape[0], 2 * g)


def test_decomposition_parts_are_orthogonal_and_add_up():
    m = mesh("icosphere:3")
    neg, zero, pos = m.weight_signs()
    assert neg == 0 and zero == 0
    w = m.cotan_weights()
    rng = np.random.default_rng(0)
    omega = rng.standard_normal(w.shape[0])
    exact, coexact, harmonic, alpha, beta = m.decompose(omega, inner_product="diagonal")
    assert np.allclose(exact + coexact + harmonic, omega, rtol=0, atol=1e-12)
    n2 = omega @ (w * omega)
    for a, b in [(exact, coexact), (exact, harmonic), (coexact, harmonic)]:
        assert abs(a @ (w * b)) <= 1e-10 * n2
    assert np.abs(harmonic).max() <= 1e-10  # genus 0
    V, F = hodge.builtin("icosphere:3")
    assert np.array_equal(exact, m.d0() @ alpha)
    assert np.abs(m.d1() @ harmonic).max() <= 1e-10
    assert np.abs(m.d0().T @ (w * harmonic)).max() <= 1e-10 * np.abs(w).max()
    # A per-face field is accepted (integrated along edges).
    parts = m.decompose(np.tile([0.0, 0.0, 1.0], (F.shape[0], 1)))
    assert len(parts) == 5 and parts[0].shape == omega.shape


def test_whitney_of_an_exact_form_is_the_gradient():
    V, F = hodge.builtin("icosphere:2")
    m = hodge.Mesh(V, F)
    u = V[:, 2] ** 2 + V[:, 0]
    E = m.edges()
    d0u = u[E[:, 1]] - u[E[:, 0]]
    assert np.allclose(d0u, m.d0() @ u, rtol=0, atol=1e-15)
    g = m.whitney(d0u)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(b - a, c - a)
    for f in range(F.shape[0]):
        A = np.array([b[f] - a[f], c[f] - a[f], n[f]])
        rhs = np.array([u[F[f, 1]] - u[F[f, 0]], u[F[f, 2]] - u[F[f, 0]], 0.0])
        assert np.allclose(g[f], np.linalg.solve(A, rhs), atol=1e-10)
    ex, co, ha, _, _ = m.decompose(d0u)
    assert np.abs(co).max() <= 1e-10 * np.abs(d0u).max()


def test_errors_are_hodge_errors():
    m = mesh("grid:4")
    with pytest.raises(hodge.HodgeError, match="boundary"):
        m.harmonic_basis()
    with pytest.raises(hodge.HodgeError, match="edge"):
        mesh("torus:16x8").decompose(np.zeros(16 * 8 * 3), inner_product="diagonal")
    with pytest.raises(hodge.HodgeError, match="whitney"):
        mesh("torus:16x8").decompose(np.zeros(16 * 8 * 3), inner_product="lumped")
    with pytest.raises(hodge.HodgeError, match="omega"):
        mesh("icosphere:1").decompose(np.zeros(5))
    with pytest.raises(hodge.HodgeError):
        mesh("icosphere:1").whitney(np.zeros((3, 3)))


def test_whitney_decomposition_on_a_mesh_with_zero_weights():
    m = mesh("torus:16x8")
    neg, zero, pos = m.weight_signs()
    assert zero > 0
    m1 = m.whitney_mass1()
    assert isinstance(m1, sp.csc_array)
    d0 = m.d0()
    assert np.abs((d0.T @ m1 @ d0 - m.laplacian()).toarray()).max() <= 1e-12 * np.abs(
        m.laplacian().diagonal()
    ).max()
    rng = np.random.default_rng(1)
    omega = rng.standard_normal(m1.shape[0])
    exact, coexact, harmonic, alpha, beta = m.decompose(omega)
    assert np.allclose(exact + coexact + harmonic, omega, rtol=0, atol=1e-12)
    n2 = omega @ (m1 @ omega)
    for a, b in [(exact, coexact), (exact, harmonic), (coexact, harmonic)]:
        assert abs(a @ (m1 @ b)) <= 1e-10 * n2
    assert np.abs(m.d1() @ harmonic).max() <= 1e-10
    assert harmonic @ (m1 @ harmonic) > 1e-6 * n2
    assert np.allclose(m1 @ coexact, m.d1().T @ beta, rtol=0, atol=1e-9 * np.abs(m1 @ omega).max())
    # The harmonic part lies in the span of the basis, the same for both products.
    h = m.harmonic_basis()
    assert np.allclose(h, m.harmonic_basis(inner_product="diagonal"), rtol=0, atol=1e-10)
    c = np.linalg.lstsq(h, harmonic, rcond=None)[0]
    assert np.abs(h @ c - harmonic).max() <= 1e-9 * np.abs(harmonic).max()


def test_fertility_near_null_space_of_delta1_has_dimension_8():
    """Issue 19: the near-null space of the Hodge Laplacian on 1-forms, counted from its
    smallest eigenpairs, has the dimension 2g = 8 of fertility's harmonic forms (genus 4).
    Δ1 = M1 d0 M0⁻¹ d0ᵀ M1 + d1ᵀ ⋆2 d1 with the Whitney mass M1 (positive definite on this mesh
    with obtuse triangles, where the diagonal ⋆1 is indefinite), the generalised problem
    Δ1 x = λ M1 x by shift-invert Lanczos (SciPy's ARPACK) from hodge's own operators."""
    from scipy.sparse.linalg import eigsh

    from conftest import shared_mesh

    m = hodge.Mesh(*hodge.read(shared_mesh("fertility.off")))
    d0, d1, m1 = m.d0(), m.d1(), m.whitney_mass1()
    m0_inv, s2 = m.star0("mixed", inverse=True), m.star2()
    delta1 = (m1 @ d0 @ m0_inv @ d0.T @ m1 + d1.T @ s2 @ d1).tocsc()
    assert abs(delta1 - delta1.T).max() <= 1e-12 * abs(delta1).max()
    lam = np.sort(eigsh(delta1, k=12, M=m1.tocsc(), sigma=-1e-6, which="LM", v0=np.ones(d0.shape[0]))[0])
    assert lam[0] >= -1e-9 * lam[-1]
    # Eight eigenvalues at zero to rounding, then a gap of many orders of magnitude.
    assert np.all(np.abs(lam[:8]) <= 1e-9 * lam[8]), lam
    assert lam[8] > 1e-3 * lam[-1], lam
    # The same number as the tree-cotree basis, and those forms are in the null space.
    h = m.harmonic_basis()
    assert h.shape == (d0.shape[0], 8)
    r = delta1 @ h
    assert np.abs(r).max() <= 1e-9 * abs(delta1).max() * np.abs(h).max()
