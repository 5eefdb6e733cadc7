"""The Python API: bad input, dtypes and orders, threads, memory, flows, spectra, solves, I/O."""

import gc
import os
import threading

import numpy as np
import pytest
import scipy.sparse as sp

import hodge


@pytest.fixture(scope="module")
def ico():
    return hodge.builtin("icosphere:3")


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_hodge_error_is_a_value_error():
    assert issubclass(hodge.HodgeError, ValueError)


def test_help_gives_the_conventions():
    doc = hodge.__doc__
    assert "positive semidefinite" in doc and "cotmatrix" in doc and "-L" in doc
    assert "weak" in doc and "pointwise" in doc
    for f in [hodge.cotan_laplacian, hodge.Mesh.laplacian, hodge.Mesh]:
        assert "cotmatrix" in f.__doc__ and "weak" in f.__doc__


@pytest.mark.parametrize(
    "make, pattern",
    [
        (lambda V, F: (V[:, :2], F), r"V: expected shape \(n, 3\), got \(\d+, 2\)"),
        (lambda V, F: (V, F[:, :2]), r"F: expected shape \(n, 3\)"),
        (lambda V, F: (V[0], F), r"V: expected shape"),
        (lambda V, F: (V.astype(str), F), r"V: expected real numbers"),
        (lambda V, F: (V.astype(complex), F), r"V: expected real numbers"),
        (lambda V, F: (V, F.astype(float)), r"F: expected integer indices"),
        (lambda V, F: (V, F.astype(bool)), r"F: expected integer indices"),
        (lambda V, F: (V, np.where(F == 7, len(V), F)), r"F\[\d+, \d\] = \d+ is out of range"),
        (lambda V, F: (V, np.where(F == 7, -1, F)), r"F\[\d+, \d\] = -1 is negative"),
        (lambda V, F: (np.where(np.arange(len(V))[:, None] == 5, np.nan, V), F), r"V\[5, 0\] is NaN|V\[5, 0\] is nan"),
        (lambda V, F: (np.where(np.arange(len(V))[:, None] == 9, np.inf, V), F), r"V\[9, 0\] is inf"),
        (lambda V, F: (V[:0], F), r"V is empty"),
        (lambda V, F: (V, F[:0]), r"F is empty"),
        (lambda V, F: ([[0, 0]], F), r"V: expected shape"),
        (lambda V, F: ([[0, 0, 0], [1, 0]], F), r"V: not an array"),
    ],
)
def test_bad_arrays_raise_naming_argument_and_element(ico, make, pattern):
    V, F = make(*ico)
    for call in (hodge.Mesh, hodge.cotan_laplacian, hodge.mass):
        with pytest.raises(hodge.HodgeError, match=pattern):
            call(V, F)


def test_out_of_range_names_the_face_and_corner(ico):
    V, F = ico
    F = F.copy()
    F[17, 2] = 10**6
    with pytest.raises(hodge.HodgeError, match=rf"F\[17, 2\] = 1000000 is out of range \(V has {len(V)} vertices\)"):
        hodge.Mesh(V, F)
    F[17, 2] = 2**40
    with pytest.raises(hodge.HodgeError, match=r"F\[17, 2\]"):
        hodge.cotan_laplacian(V, F)


def test_bad_files_and_names_raise(tmp_path):
    with pytest.raises(hodge.HodgeError, match="no-such-file.obj"):
        hodge.read(tmp_path / "no-such-file.obj")
    with pytest.raises(hodge.HodgeError, match="no-such-file.obj"):
        hodge.Mesh.load(str(tmp_path / "no-such-file.obj"))
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(hodge.HodgeError, match="bad.off"):
        hodge.read(bad)
    with pytest.raises(hodge.HodgeError, match="not a built-in"):
        hodge.builtin("no-such-surface")
    with pytest.raises(hodge.HodgeError, match="torus"):
        hodge.builtin("torus:2x2")


def test_bad_options_raise(ico):
    V, F = ico
    m = hodge.Mesh(V, F)
    with pytest.raises(hodge.HodgeError, match="degenerate"):
        hodge.Mesh(V, F, degenerate="maybe")
    with pytest.raises(hodge.HodgeError, match="mass"):
        m.mass("lumped")
    with pytest.raises(hodge.HodgeError, match="mass"):
        m.curvature(mass="lumped")
    with pytest.raises(hodge.HodgeError, match="t"):
        m.screened_poisson(0.0, np.ones(len(V)))
    with pytest.raises(hodge.HodgeError, match=rf"f: expected {len(V)} rows"):
        m.poisson(np.ones(len(V) - 1))
    f = np.ones(len(V))
    f[3] = np.nan
    with pytest.raises(hodge.HodgeError, match=r"f\[3, 0\] is NaN|f\[3, 0\] is nan"):
        m.screened_poisson(1e-3, f)
    with pytest.raises(hodge.HodgeError, match="flow"):
        m.smooth(flow="wobble")
    with pytest.raises(hodge.HodgeError, match="dt"):
        m.smooth(dt=-1.0)
    with pytest.raises(hodge.HodgeError, match="k"):
        m.spectrum(0)
    with pytest.raises(hodge.HodgeError, match="ops"):
        m.export("/tmp/never-written", "L,nonsense")
    with pytest.raises(hodge.HodgeError, match="positions"):
        m.set_positions(V[:-1])


def test_degenerate_faces_follow_the_policy(ico):
    V, F = ico
    V = V.copy()
    V[F[0, 1]] = V[F[0, 0]]
    with pytest.raises(hodge.HodgeError, match="degenerate"):
        hodge.Mesh(V, F)
    with pytest.raises(hodge.HodgeError, match="degenerate"):
        hodge.cotan_laplacian(V, F)
    L = hodge.cotan_laplacian(V, F, degenerate="drop")
    assert np.isfinite(L.data).all()
    assert np.isfinite(hodge.Mesh(V, F, degenerate="clamp").laplacian().data).all()


def test_the_extension_refuses_what_it_would_misread(ico):
    # The public functions convert other orders once; the extension under them reads (n, 3)
    # rows from C-contiguous memory only. A Fortran-ordered array is contiguous too, and its flat
    # values taken as rows would be another mesh: the extension refuses it by name.
    from hodge import _hodge

    V, F = ico
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    _hodge.cotan_laplacian(V, F, "error")
    with pytest.raises(hodge.HodgeError, match="F: not C-contiguous"):
        _hodge.cotan_laplacian(V, np.asfortranarray(F), "error")
    with pytest.raises(hodge.HodgeError, match="V: not C-contiguous"):
        _hodge.Mesh(np.asfortranarray(V), F, "error")
    m = _hodge.Mesh(V, F, "error")
    field = np.ascontiguousarray(np.random.default_rng(0).standard_normal((len(F), 3)))
    m.integrate_face_field(field)
    with pytest.raises(hodge.HodgeError, match="field: not C-contiguous"):
        m.integrate_face_field(np.asfortranarray(field))
    f = np.ascontiguousarray(np.random.default_rng(1).standard_normal((len(V), 2)))
    m.screened_poisson(1e-2, f, "mixed")
    with pytest.raises(hodge.HodgeError, match="f: not C-contiguous"):
        m.screened_poisson(1e-2, np.asfortranarray(f), "mixed")


def test_dtypes_and_orders_give_the_same_matrix(ico):
    V, F = ico
    L = hodge.cotan_laplacian(V, F)
    for V2, F2 in [
        (np.asfortranarray(V), F),
        (V, F.astype(np.int32)),
        (V, F.astype(np.uint32)),
        (V, np.asfortranarray(F)),
        (V[::1], F[:, [0, 1, 2]]),
        (V.tolist(), F.tolist()),
    ]:
        L2 = hodge.cotan_laplacian(V2, F2)
        assert (L2 != L).nnz == 0
    # float32 positions are converted once: the matrix of the rounded positions.
    V32 = V.astype(np.float32)
    assert (hodge.cotan_laplacian(V32, F) != hodge.cotan_laplacian(V32.astype(np.float64), F)).nnz == 0


def test_handover_does_not_copy_values(ico):
    V, F = ico
    L = hodge.cotan_laplacian(V, F)
    assert L.indices.dtype == np.int32 and L.indptr.dtype == np.int32
    assert L.has_sorted_indices
    # The values array SciPy holds is the one Rust made (owned elsewhere, not a NumPy copy).
    assert L.data.base is not None and L.data.flags.owndata is False


def test_two_threads_give_the_results_of_one():
    V, F = hodge.builtin("torus:200x100")
    L1 = hodge.cotan_laplacian(V, F)
    m = hodge.Mesh(V, F)
    H1 = hodge.Mesh(V, F).curvature().H
    out = {}

    def work(i):
        out[i] = (hodge.cotan_laplacian(V, F), m.curvature("mixed").H, m.laplacian())

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        L, H, Lm = out[i]
        assert (L != L1).nnz == 0 and (Lm != L1).nnz == 0
        assert np.array_equal(H, H1)


def test_work_runs_without_the_gil():
    """While one thread is inside hodge, another Python thread keeps running: the longest pause
    between its ticks is a small part of the call (holding the GIL, it would be all of it)."""
    import time

    V, F = hodge.builtin("torus:800x400")
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0005)

    t = threading.Thread(target=ticker)
    t.start()
    windows = []
    try:
        m = None
        for call in [lambda: hodge.cotan_laplacian(V, F), lambda: hodge.Mesh(V, F)]:
            time.sleep(0.05)
            t0 = time.perf_counter()
            m = call()
            windows.append((t0, time.perf_counter()))
        time.sleep(0.05)
        t0 = time.perf_counter()
        m.curvature()
        windows.append((t0, time.perf_counter()))
    finally:
        stop.set()
        t.join()
    for t0, t1 in windows:
        inside = np.array([x for x in ticks if t0 <= x <= t1])
        gaps = np.diff(np.concatenate([[t0], inside, [t1]]))
        assert gaps.max() < 0.5 * (t1 - t0), (gaps.max(), t1 - t0)


def test_a_thousand_calls_keep_memory_bounded(ico):
    V, F = ico
    m = hodge.Mesh(V, F)
    for _ in range(50):
        hodge.cotan_laplacian(V, F)
        m.curvature()
    gc.collect()
    before = rss_bytes()
    for _ in range(1000):
        hodge.cotan_laplacian(V, F)
        hodge.Mesh(V, F).curvature()
        m.laplacian()
    gc.collect()
    growth = rss_bytes() - before
    # One L of icosphere:3 is about 60 kB; a leak of one per call would be 60 MB or more.
    assert growth < 8 * 2**20, growth


def test_laplacian_is_psd_and_mass_sums_to_area(ico):
    V, F = ico
    m = hodge.Mesh(V, F)
    L = m.laplacian()
    assert abs(L - L.T).max() == 0
    w = np.linalg.eigvalsh(L.toarray())
    assert w.min() > -1e-12
    area = m.info()["area"]
    for kind in ["mixed", "barycentric", "circumcentric"]:
        assert abs(m.mass(kind).sum() - area) < 1e-12 * area
    assert abs(m.galerkin_mass().sum() - area) < 1e-12 * area
    # star2 star2^-1 = I, star1 = cotan weights.
    assert np.allclose((m.star2() @ m.star2(inverse=True)).diagonal(), 1, rtol=1e-15)
    assert np.array_equal(m.star1().diagonal(), m.cotan_weights())


def test_star1_inverse_on_torus_names_the_edge():
    m = hodge.Mesh(*hodge.builtin("torus:16x8"))
    with pytest.raises(hodge.HodgeError, match="edge"):
        m.star1(inverse=True)


def test_spectrum_of_the_sphere():
    m = hodge.Mesh(*hodge.builtin("icosphere:4"))
    lam, phi = m.spectrum(9)
    assert lam.shape == (9,) and phi.shape == (m.V.shape[0], 9)
    assert abs(lam[0]) < 1e-9
    assert np.allclose(lam[1:4], 2, rtol=1e-2) and np.allclose(lam[4:9], 6, rtol=2e-2)
    M = m.mass()
    assert np.allclose(phi.T @ (M @ phi), np.eye(9), atol=1e-9)
    L = m.laplacian()
    assert np.abs(L @ phi - (M @ phi) * lam).max() < 1e-8


def test_solves_satisfy_their_equations():
    m = hodge.Mesh(*hodge.builtin("icosphere:3"))
    V = m.V
    L, M = m.laplacian(), m.mass()
    f = V[:, 2] ** 2 + V[:, 0]
    u = m.screened_poisson(0.1, f)
    assert u.shape == f.shape
    assert np.abs((M + 0.1 * L) @ u - M @ f).max() < 1e-12
    two = m.screened_poisson(0.1, np.stack([f, 2 * f], axis=1))
    assert np.allclose(two[:, 0], u, rtol=0, atol=1e-14) and np.allclose(two[:, 1], 2 * u, atol=1e-13)
    u = m.poisson(f)
    fbar = (M @ f).sum() / M.sum()
    assert np.abs(L @ u - M @ (f - fbar)).max() < 1e-10
    assert abs((M @ u).sum()) < 1e-10
    # Degree-1 harmonics: -Delta z = 2 z on the unit sphere.
    z = V[:, 2]
    assert np.abs(m.poisson(2 * z) - z).max() < 2e-2


def test_smooth_frames_callback_and_generator():
    m = hodge.Mesh(*hodge.builtin("icosphere:2"))
    seen = []
    V, frames, log = m.smooth(flow="mcf", dt=1e-2, steps=6, every=2, callback=lambda r, X: seen.append(r["step"]))
    assert seen == [1, 2, 3, 4, 5, 6] and [r["step"] for r in log] == seen
    assert len(frames) == 3 and all(f.shape == V.shape for f in frames)
    assert np.array_equal(frames[-1], V)
    areas = [r["area"] for r in log]
    assert all(a > b for a, b in zip(areas, areas[1:]))
    # The generator gives the same steps; the Mesh did not move.
    steps = list(m.smooth_steps(flow="mcf", dt=1e-2, steps=6))
    assert np.array_equal(steps[-1][1], V)
    assert np.array_equal(m.V, hodge.builtin("icosphere:2")[0])
    # A callback returning False stops the flow.
    V, _, log = m.smooth(flow="taubin", steps=10, callback=lambda r, X: r["step"] < 3)
    assert len(log) == 3
    V, _, log = m.smooth(flow="laplacian", explicit=True, weights="uniform", dt=0.1, steps=2)
    assert len(log) == 2


def test_set_positions_matches_a_fresh_mesh():
    V, F = hodge.builtin("torus:24x12")
    m = hodge.Mesh(V, F)
    m.laplacian()
    W = V * np.array([1.3, 0.8, 1.0])
    m.set_positions(W)
    fresh = hodge.Mesh(W, F)
    assert (m.laplacian() != fresh.laplacian()).nnz == 0
    assert np.array_equal(m.curvature().K, fresh.curvature().K)
    f = W[:, 0]
    assert np.array_equal(m.screened_poisson(0.05, f), fresh.screened_poisson(0.05, f))
    bad = W.copy()
    bad[4, 1] = np.nan
    with pytest.raises(hodge.HodgeError, match=r"V\[4, 1\]"):
        m.set_positions(bad)
    assert np.array_equal(m.V, W)


def test_write_and_read_back(tmp_path):
    V, F = hodge.builtin("icosphere:2")
    c = hodge.Mesh(V, F).curvature()
    p = tmp_path / "out.ply"
    hodge.write(p, V, F, fields={"H": c.H, "K": c.K})
    V2, F2 = hodge.read(p)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
    assert b"property double H" in p.read_bytes()[:400]
    hodge.write(tmp_path / "out.obj", V, F)
    V3, F3 = hodge.read(tmp_path / "out.obj")
    assert np.array_equal(V3, V) and np.array_equal(F3, F)
    with pytest.raises(hodge.HodgeError, match="ply"):
        hodge.write(tmp_path / "out.obj", V, F, fields={"H": c.H})
    with pytest.raises(hodge.HodgeError, match="fields"):
        hodge.write(tmp_path / "x.ply", V, F, fields={"H": c.H[:-1]})


def test_info_keys(ico):
    info = hodge.Mesh(*ico).info()
    assert info["euler_characteristic"] == 2 and info["genus"] == 0 and info["closed"]
    assert info["vertices"] == len(ico[0]) and info["faces"] == len(ico[1])


def test_steiner_on_the_icosphere():
    r = hodge.Mesh(*hodge.builtin("icosphere:2")).steiner(eps=[0.05, 0.1, 0.2], samples=20000, seed=1)
    c = r["coefficients"]
    assert abs(c["area"]["predicted"] - hodge.Mesh(*hodge.builtin("icosphere:2")).info()["area"]) < 1e-12
    assert abs(c["total_angle_defect"]["predicted"] - 4 * np.pi) < 1e-9
    assert r["convex"]
