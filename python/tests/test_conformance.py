"""hodge's Python API against libigl on the shared meshes, against the CLI's exports bit for
bit, and against closed forms on the built-in surfaces."""

import json
import sys

import numpy as np
import pytest
import scipy.sparse as sp

import hodge
from conftest import ROOT, hodge_cli, shared_mesh

igl = pytest.importorskip("igl")

sys.path.insert(0, str(ROOT / "tests" / "conformance"))
from conformance import interior_manifold_vertices  # noqa: E402  (one definition of "interior")

TOL = 1e-12
# Every shared mesh: clean, with holes and unreferenced vertices, genus 1 and 4, creases,
# non-manifold vertices and edges, quads and polygons.
MESHES = [
    "spot.obj",
    "stanford-bunny.obj",
    "rocker-arm.obj",
    "fandisk.obj",
    "teapot.obj",
    "suzanne.obj",
    "beast.obj",
    "armadillo.obj",
    "fertility.off",
    "camelhead.off",
    "bumpy.off",
]


def rel_sparse(a, b):
    d = sp.csc_array(a) - sp.csc_array(b)
    scale = np.abs(sp.csc_array(b).data).max()
    return (np.abs(d.data).max() if d.nnz else 0.0) / scale


def bits(a):
    a = np.ascontiguousarray(a)
    return a.view(np.uint64) if a.dtype == np.float64 else a


def same_sparse(a, b):
    """Same shape, pattern and value bits (rows sorted in each column on both sides)."""
    a, b = sp.csc_array(a), sp.csc_array(b)
    a.sort_indices()
    b.sort_indices()
    return (
        a.shape == b.shape
        and np.array_equal(a.indptr, b.indptr)
        and np.array_equal(a.indices, b.indices)
        and np.array_equal(bits(a.data), bits(b.data))
    )


@pytest.fixture(scope="module", params=MESHES)
def real(request):
    V, F = hodge.read(shared_mesh(request.param))
    return request.param, V, F, hodge.Mesh(V, F)


def test_laplacian_is_minus_igl_cotmatrix(real):
    name, V, F, m = real
    L = hodge.cotan_laplacian(V, F)
    assert isinstance(L, sp.csc_array) and L.shape == (len(V), len(V))
    assert rel_sparse(L, -igl.cotmatrix(V, F)) <= TOL, name
    # The one-shot function and the Mesh give the same bits.
    assert same_sparse(L, m.laplacian())


def test_masses_are_igl_massmatrix(real):
    name, V, F, m = real
    assert rel_sparse(m.mass("mixed"), igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)) <= TOL
    assert rel_sparse(m.mass("voronoi"), igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)) <= TOL
    assert (
        rel_sparse(m.mass("barycentric"), igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC))
        <= TOL
    )
    assert rel_sparse(m.galerkin_mass(), igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL)) <= TOL
    assert same_sparse(hodge.mass(V, F, "barycentric"), m.mass("barycentric"))


def test_angle_defects_are_igl_gaussian_curvature(real):
    name, V, F, m = real
    interior, _ = interior_manifold_vertices(F, len(V))
    K = igl.gaussian_curvature(V, F)
    D = m.curvature().angle_defect
    assert np.array_equal(bits(D), bits(m.angle_defects()))
    # A defect is 2 pi minus an angle sum: its rounding scales with 2 pi.
    r = np.abs(D[interior] - K[interior]).max() / (2 * np.pi)
    assert r <= TOL, (name, r)


def test_identities(real):
    name, V, F, m = real
    d0, d1, L = m.d0(), m.d1(), m.laplacian()
    assert (d1 @ d0).count_nonzero() == 0
    E = m.edges()
    assert np.all(E[:, 0] < E[:, 1])
    assert d0.shape == (len(E), len(V)) and d1.shape == (len(F), len(E))
    r = np.abs(L @ np.ones(len(V))).max() / np.abs(L.data).max()
    assert r < 1e-13
    assert rel_sparse(d0.T @ m.star1() @ d0, L) < 1e-13


SPARSE = ["L", "M", "M_galerkin", "d0", "d1", "star0", "star1", "star2", "star0_inv", "star2_inv"]
DENSE = ["V", "F", "E", "H", "K", "HN", "normals", "area", "angle_defect"]


@pytest.mark.parametrize("spec", ["spot.obj", "stanford-bunny.obj", "torus:32x16"])
@pytest.mark.parametrize("kind", ["mixed", "barycentric"])
def test_same_values_as_the_cli_export_bit_for_bit(tmp_path, spec, kind):
    path = spec if ":" in spec else str(shared_mesh(spec))
    cli = tmp_path / "cli"
    hodge_cli("export", path, "--ops", ",".join(SPARSE + DENSE), "--format", "npz",
              "--mass", kind, "-o", str(cli))
    m = hodge.Mesh(*(hodge.builtin(spec) if ":" in spec else hodge.read(path)))
    c = m.curvature(kind)
    ours = {
        "L": m.laplacian(), "M": m.mass(kind), "M_galerkin": m.galerkin_mass(), "d0": m.d0(),
        "d1": m.d1(), "star0": m.star0(kind), "star1": m.star1(), "star2": m.star2(),
        "star0_inv": m.star0(kind, inverse=True), "star2_inv": m.star2(inverse=True),
        "V": m.V, "F": m.F, "E": m.edges(), "H": c.H, "K": c.K, "HN": c.HN,
        "normals": c.normals, "area": c.area, "angle_defect": c.angle_defect,
    }
    for op in SPARSE:
        assert same_sparse(sp.load_npz(cli / f"{op}.npz"), ours[op]), op
    for op in DENSE:
        theirs = np.load(cli / f"{op}.npy")
        assert theirs.shape == ours[op].shape, op
        assert np.array_equal(bits(theirs), bits(ours[op])), op
    # m.export writes the very same files.
    py = tmp_path / "py"
    manifest = m.export(py, SPARSE + DENSE, format="npz", mass=kind)
    assert {e["operator"] for e in manifest["files"]} == set(SPARSE + DENSE)
    for op in SPARSE + DENSE:
        f = f"{op}.npz" if op in SPARSE else f"{op}.npy"
        assert (py / f).read_bytes() == (cli / f).read_bytes(), f


def test_info_and_curvature_json_match_the_cli():
    path = str(shared_mesh("stanford-bunny.obj"))
    m = hodge.Mesh.load(path)
    info = json.loads(hodge_cli("info", path, "--json").stdout)
    assert m.info() == info
    for kind in ["mixed", "barycentric", "circumcentric"]:
        cj = json.loads(hodge_cli("curvature", path, "--mass", kind, "--json").stdout)
        c = m.curvature(kind)
        assert c.summary == cj
        assert c.total_angle_defect == cj["total_angle_defect"]
        assert c.negative_cotan_weights == cj["negative_cotan_weights"]
    # From arrays the keys are the same; only the input differs.
    a = hodge.Mesh(*hodge.read(path))
    ai = a.info()
    assert set(ai) == set(info)
    assert {k: v for k, v in ai.items() if k != "input"} == {k: v for k, v in info.items() if k != "input"}
    assert set(a.curvature().summary) == set(cj)


def test_icosphere_mean_curvature_tends_to_one():
    errs = []
    for level in [2, 3, 4]:
        c = hodge.Mesh(*hodge.builtin(f"icosphere:{level}")).curvature("mixed")
        errs.append(np.abs(c.H - 1).max())
        assert np.all(c.H > 0)
        # Gauss-Bonnet on a sphere: total defect 4 pi.
        assert abs(c.angle_defect.sum() - 4 * np.pi) < 1e-9
        assert abs(c.total_angle_defect - 4 * np.pi) < 1e-12
    assert errs[0] > errs[1] > errs[2] and errs[2] < 2e-3, errs


def test_torus_gaussian_curvature_against_the_closed_form():
    R, r = 2.0, 1.0
    errs = []
    for n, mm in [(32, 16), (64, 32), (128, 64)]:
        V, F = hodge.builtin(f"torus:{n}x{mm}")
        c = hodge.Mesh(V, F).curvature("mixed")
        rho = np.hypot(V[:, 0], V[:, 1])
        cos_v = np.clip((rho - R) / r, -1, 1)
        K = cos_v / (r * (R + r * cos_v))
        H = (R + 2 * r * cos_v) / (2 * r * (R + r * cos_v))
        errs.append(np.abs(c.K - K).max())
        assert np.abs(c.H - H).max() < 0.05
        assert abs(c.total_angle_defect) < 1e-9  # chi = 0
    assert errs[0] > errs[1] > errs[2] and errs[2] < 5e-3, errs
