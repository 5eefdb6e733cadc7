"""hodge: discrete exterior calculus on triangle meshes. NumPy arrays in, SciPy sparse out.

Functions take ``(V, F)`` as libigl and gpytoolbox do; ``hodge.Mesh`` keeps the topology,
the measures and every operator it has computed, for repeated work on one mesh.

    >>> import hodge
    >>> V, F = hodge.builtin("icosphere:3")
    >>> m = hodge.Mesh(V, F)
    >>> L, M = m.laplacian(), m.mass("mixed")        # scipy.sparse.csc_array
    >>> c = m.curvature()                            # c.H ~ 1 on the unit sphere

Conventions (the same in the Rust crate, the CLI and every exported file)

==================  =========================================================================
quantity            convention
==================  =========================================================================
edges (E×2)         stored once, oriented from the lower to the higher vertex index
d0 (E×V)            -1 at the tail, +1 at the head
d1 (F×E)            +-1 following each face's orientation; d1 @ d0 == 0
star1 (E×E)         cotan weights w_e = (cot a + cot b) / 2 (one cotangent on a boundary edge)
L (V×V)             L = d0.T @ star1 @ d0, positive semidefinite: L_ij = -w_ij,
                    L_ii = sum_j w_ij, L @ 1 = 0.  libigl's ``cotmatrix`` is -L.
weak / pointwise    L, the masses M (= star0) and the angle defects are weak (integrated over
                    dual cells); M^-1 L, H, K, k1, k2 are pointwise.
mass kinds          "mixed" (Meyer's Voronoi, libigl's MASSMATRIX_TYPE_VORONOI; default),
                    "barycentric", "circumcentric" (may be negative); galerkin_mass() is the
                    full linear-FEM mass.
mean curvature      2 H N = M^-1 L V;  H > 0 on a sphere with outward normals
Gaussian curvature  K = angle_defect / area at interior vertices (0 on the boundary)
==================  =========================================================================

Input: ``V`` float64 of shape (n, 3), ``F`` integers of shape (m, 3), 0-based. C-contiguous
float64 ``V`` and int64 ``F`` are read without an intermediate copy; other dtypes and orders
are converted once. Bad input (a shape, a negative or out-of-range index, NaN or inf, an
empty array, a missing file, an unknown option) raises :class:`HodgeError`, a ``ValueError``,
whose message names the argument and the element. Long computations release the GIL.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Iterator, Optional, Sequence, Tuple, Union

import numpy as np
import scipy.sparse

from . import _hodge
from ._hodge import CONVENTION, DEFAULT_SAMPLES, HodgeError, __version__

__all__ = [
    "CONVENTION",
    "Curvature",
    "HodgeError",
    "Mesh",
    "builtin",
    "cotan_laplacian",
    "geodesic",
    "mass",
    "read",
    "solve_poisson",
    "solve_screened_poisson",
    "robust_laplacian",
    "write",
]

PathLike = Union[str, "os.PathLike[str]"]


def _csc(parts) -> scipy.sparse.csc_array:
    """A csc_array on the arrays Rust returned (no copy: int32 indices when they fit)."""
    data, indices, indptr, shape = parts
    return scipy.sparse.csc_array((data, indices, indptr), shape=shape, copy=False)


def _array(x: Any, name: str, dtype, cols: Optional[int]) -> np.ndarray:
    """``x`` as an aligned C-contiguous array of ``dtype`` (no copy if it already is one)."""
    try:
        a = np.asarray(x)
    except Exception as e:  # ragged lists and the like
        raise HodgeError(f"{name}: not an array ({e})") from None
    if cols is not None and (a.ndim != 2 or a.shape[1] != cols):
        raise HodgeError(f"{name}: expected shape (n, {cols}), got {a.shape}")
    if a.size == 0 and cols is not None:
        raise HodgeError(f"{name} is empty (shape {a.shape})")
    if dtype is np.int64:
        if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
            raise HodgeError(f"{name}: expected integer indices, got dtype {a.dtype}")
        if a.dtype == np.uint64 and a.size and a.max() > np.iinfo(np.int64).max:
            raise HodgeError(f"{name}: index {a.max()} is out of range")
    else:
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)) or a.dtype == np.bool_:
            raise HodgeError(f"{name}: expected real numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=dtype)
    if not a.flags.aligned:  # e.g. a view at an odd byte offset of a buffer
        a = a.copy()
    return a


def _V(V: Any) -> np.ndarray:
    return _array(V, "V", np.float64, 3)


def _F(F: Any) -> np.ndarray:
    return _array(F, "F", np.int64, 3)


def _indices(idx: Any, name: str) -> list:
    a = np.asarray(idx)
    if a.ndim != 1 or not (a.size == 0 or np.issubdtype(a.dtype, np.integer)):
        raise HodgeError(f"{name}: expected a vector of integer vertex indices, got shape {a.shape}, dtype {a.dtype}")
    if a.size and a.min() < 0:
        raise HodgeError(f"{name}: index {int(np.argmin(a))} is {int(a.min())}, a negative vertex index")
    return [int(i) for i in a]


def _fixed(fixed: Any, k: int) -> Tuple[list, np.ndarray]:
    try:
        idx, values = fixed
    except (TypeError, ValueError):
        raise HodgeError("fixed: expected a pair (indices, values)") from None
    idx = _indices(idx, "fixed")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v.reshape(-1, 1)
    if v.ndim != 2:
        raise HodgeError(f"fixed values: expected shape ({len(idx)},) or ({len(idx)}, {k}), got {v.shape}")
    return idx, np.ascontiguousarray(v)


def _field(f: Any, n: int) -> Tuple[np.ndarray, bool]:
    a = np.asarray(f)
    vec = a.ndim == 1
    if a.ndim not in (1, 2):
        raise HodgeError(f"f: expected shape ({n},) or ({n}, k), got {a.shape}")
    a = _array(a.reshape(a.shape[0], -1) if a.ndim == 1 else a, "f", np.float64, None)
    if a.shape[1] == 0:
        raise HodgeError("f has no columns")
    return a, vec


# ------------------------------------------------------------------------------- functions


def read(path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """Read a mesh file (.obj, .off, .ply, .stl, ASCII or binary) -> ``(V, F)``.

    ``V`` float64 (n, 3), ``F`` int64 (m, 3), 0-based; polygons are fan-split from their first
    corner. Raises :class:`HodgeError` naming the file (and line or element) when it is
    missing, unreadable or malformed.
    """
    return _hodge.read(os.fspath(path))


def builtin(spec: str) -> Tuple[np.ndarray, np.ndarray]:
    """A built-in surface -> ``(V, F)``: ``"icosphere:3"``, ``"torus:64x32"``, ``"sphere"``,
    ... (the names ``hodge --help`` lists). The unit icosphere has H = K = 1."""
    return _hodge.builtin(spec)


def write(
    path: PathLike,
    V: Any,
    F: Any,
    fields: Optional[Dict[str, Any]] = None,
) -> None:
    """Write a mesh (.obj, .off or .ply by extension), atomically.

    ``fields`` maps names to per-vertex arrays (length n): written as double vertex
    properties of a binary PLY (as ``hodge curvature -o out.ply`` does), so the path must end
    in ``.ply``.
    """
    V, F = _V(V), _F(F)
    names, values = [], []
    for name, vals in (fields or {}).items():
        a = np.ascontiguousarray(np.asarray(vals, dtype=np.float64).reshape(-1))
        if a.shape[0] != V.shape[0]:
            raise HodgeError(f"fields[{name!r}]: {a.shape[0]} values for {V.shape[0]} vertices")
        names.append(str(name))
        values.append(a)
    _hodge.write(os.fspath(path), V, F, names, values)


def cotan_laplacian(V: Any, F: Any, degenerate: str = "error") -> scipy.sparse.csc_array:
    """The cotan Laplacian L (V×V csc_array), straight from arrays.

    L is **positive semidefinite** and **weak** (integrated): L_ij = -(cot a + cot b)/2 on each
    edge, L_ii = sum_j w_ij, L @ 1 = 0. libigl's ``igl.cotmatrix(V, F)`` is -L. The pointwise
    Laplace-Beltrami operator is M^-1 L. ``degenerate``: "error" (refuse zero-area faces,
    naming them), "drop" (ignore them) or "clamp" (clamp their cotangents to +-1e5). The same
    matrix as ``Mesh(V, F).laplacian()``, bit for bit. C-contiguous float64 ``V`` and int64
    ``F`` are read where they are (no copy); other dtypes and orders are converted once.
    """
    return _csc(_hodge.cotan_laplacian(_V(V), _F(F), degenerate))


def _operator_solve(L: Any, M: Any, t: Optional[float], f: Any, fixed: Any) -> np.ndarray:
    L = scipy.sparse.csc_array(L)
    n = L.shape[0]
    if L.shape != (n, n):
        raise HodgeError(f"L: must be square, got {L.shape}")
    if scipy.sparse.issparse(M):
        Md = scipy.sparse.csc_array(M)
        if Md.shape != (n, n) or (Md - scipy.sparse.diags_array(Md.diagonal())).count_nonzero():
            raise HodgeError("M: expected a diagonal (lumped) mass, as a vector or a diagonal sparse matrix")
        m = np.ascontiguousarray(Md.diagonal(), dtype=np.float64)
    else:
        m = np.ascontiguousarray(np.asarray(M, dtype=np.float64).reshape(-1))
    a, vec = _field(f, n)
    if fixed is None:
        idx, vals = [], np.zeros((0, a.shape[1]))
    else:
        idx, vals = _fixed(fixed, a.shape[1])
    u = _hodge.solve_with_operator(
        n,
        np.ascontiguousarray(L.data, dtype=np.float64),
        np.ascontiguousarray(L.indices, dtype=np.int64),
        np.ascontiguousarray(L.indptr, dtype=np.int64),
        m, None if t is None else float(t), a, idx, vals,
    )
    return u[:, 0] if vec else u


def _mass_for(laplacian: str, mass: Optional[str]) -> str:
    """The mass kind: ``mass`` if given, else "mixed" with the cotan Laplacian and
    "barycentric" (robust-laplacian's M) with the intrinsic ones."""
    if mass is not None:
        return mass
    return _hodge.default_mass(laplacian)


def solve_poisson(L: Any, M: Any, f: Any, fixed: Any = None) -> np.ndarray:
    """Poisson with your own operator: any symmetric sparse ``L`` (n, n; SciPy sparse, PSD
    convention as hodge's: igl.cotmatrix is -L) and diagonal mass ``M`` (vector (n,) or a
    diagonal sparse matrix). Without ``fixed``: L u = M (f - mean f), zero mean per component
    of L's graph; with ``fixed=(idx, values)``: L_II u_I = (M f)_I - L_IB u_B. L is checked
    (finite, symmetric to 1e-10 x max|L|; the failing entry is named), M positive."""
    return _operator_solve(L, M, None, f, fixed)


def solve_screened_poisson(L: Any, M: Any, t: float, f: Any, fixed: Any = None) -> np.ndarray:
    """Screened Poisson (M + t L) u = M f with your own ``L`` and ``M`` (see
    :func:`solve_poisson`), optionally with ``fixed=(idx, values)``."""
    return _operator_solve(L, M, t, f, fixed)


def geodesic(
    V: Any, F: Any, sources: Any, t_factor: float = 1.0, degenerate: str = "error", boundary: str = "neumann"
) -> np.ndarray:
    """Geodesic distance (V,) from the nearest of ``sources`` by the heat method, one shot:
    ``Mesh(V, F, degenerate).geodesic(sources, t_factor, boundary)`` (see
    :meth:`Mesh.geodesic`; keep a Mesh to reuse the factorisations for further sources)."""
    return Mesh(V, F, degenerate).geodesic(sources, t_factor, boundary)


def mass(V: Any, F: Any, kind: str = "mixed", degenerate: str = "error") -> scipy.sparse.csc_array:
    """The mass matrix (V×V csc_array, **weak**): diagonal vertex dual areas of ``kind``
    ("mixed" = libigl's VORONOI, "barycentric", "circumcentric"), or the full linear-FEM
    mass for ``kind="galerkin"``. Equals ``igl.massmatrix``."""
    return _csc(_hodge.mass(_V(V), _F(F), kind, degenerate))


def robust_laplacian(
    V: Any, F: Any, mollify_factor: float = 1e-5
) -> Tuple[scipy.sparse.csc_array, scipy.sparse.csc_array, int]:
    """The robust Laplacian of Sharp and Crane 2020 (robust_laplacian.mesh_laplacian's L and M)
    and the number of edge flips: ``(L, M, n_flips)``.

    Mollify the edge lengths (every length + eps so that every triangle inequality holds with
    a margin of ``mollify_factor`` times the mean edge length; 0 turns it off), build the
    tufted cover, flip it to intrinsic Delaunay, and take half of the cover's cotan L and
    barycentric M. Defined on every mesh (non-manifold, non-orientable, degenerate faces with
    a positive factor). L is positive semidefinite and weak, L_ij = -w_ij <= 0 (up to 1e-6);
    M is diagonal; the pointwise operator is M^-1 L.
    """
    L, M, n = _hodge.robust_laplacian(_V(V), _F(F), float(mollify_factor))
    return _csc(L), _csc(M), n


# ------------------------------------------------------------------------------- Mesh


class Curvature:
    """Per-vertex curvature of a :class:`Mesh` for one mass kind (``Mesh.curvature``).

    Arrays (length n, or (n, 3)):
      ``HN``  pointwise mean-curvature normal, 2 HN = M^-1 L V (outward on a sphere);
      ``H``   signed pointwise mean curvature (> 0 on a sphere with outward normals; 0 on the
              boundary);
      ``K``   pointwise Gaussian curvature, angle_defect / area (0 on the boundary);
      ``k1``, ``k2``  pointwise principal curvatures H +- sqrt(max(H^2 - K, 0)), k1 >= k2;
      ``normals``  outward unit vertex normals (area weighted);
      ``angle_defect``  integrated (weak): 2 pi - sum of angles (pi - sum on the boundary);
      ``area``  vertex dual areas (the mass diagonal, weak);
      ``boundary``  bool, vertex on the boundary.
    ``summary`` is the dict ``hodge curvature --json`` prints; its keys are attributes too
    (``total_angle_defect``, ``gauss_bonnet_residual``, ``negative_cotan_weights``, ...).

    The arrays other than ``HN``, ``k1`` and ``k2`` are **read-only views** of the Mesh's cached
    result (no copy): they stay valid after ``set_positions`` and after the Mesh is gone, and
    writing to one raises ``ValueError``; ``np.array(c.H)`` makes a copy to change. ``HN``,
    ``k1`` and ``k2`` are computed from the cached result for each call and are the caller's
    own (writeable) arrays.
    """

    HN: np.ndarray
    H: np.ndarray
    K: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    normals: np.ndarray
    angle_defect: np.ndarray
    area: np.ndarray
    boundary: np.ndarray

    def __init__(self, arrays: Dict[str, Any], native: Any = None, mass: str = "mixed"):
        self.__dict__.update(arrays)
        self._native, self._mass = native, mass

    @property
    def summary(self) -> Dict[str, Any]:
        """The dict ``hodge curvature --json`` prints (computed on first access)."""
        if "_summary" not in self.__dict__:
            self.__dict__["_summary"] = self._native.curvature_summary(self._mass)
        return self.__dict__["_summary"]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        summary = self.summary
        if name in summary:
            return summary[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"Curvature(mass={s['mass']!r}, vertices={s['vertices']}, "
            f"total_angle_defect={s['total_angle_defect']:.6g}, "
            f"gauss_bonnet_residual={s['gauss_bonnet_residual']:.3g})"
        )


class Mesh:
    """A triangle mesh with its topology, measures and cached operators (``hodge::Surface``).

    ``Mesh(V, F, degenerate="error")``: ``V`` (n, 3) real, ``F`` (m, 3) integer, 0-based.
    ``degenerate``: "error" refuses zero-area faces (naming them), "drop" ignores them,
    "clamp" clamps their cotangents to +-1e5. Each operator is computed on first use, once;
    the methods return new SciPy / NumPy objects each time (the curvature's arrays are read-only
    views of the cache, see :class:`Curvature`). One Mesh may be used from several
    Python threads at once (the work runs without the GIL).

    Conventions: L positive semidefinite (libigl's cotmatrix = -L); L, the masses and the
    angle defects weak (integrated), M^-1 L, H and K pointwise. See ``help(hodge)``.
    """

    def __init__(self, V: Any, F: Any, degenerate: str = "error"):
        self._m = _hodge.Mesh(_V(V), _F(F), degenerate)

    @classmethod
    def load(cls, spec: PathLike, degenerate: str = "error") -> "Mesh":
        """A mesh file or a built-in surface name (``"torus:64x32"``), keeping its name: the
        curvature summary then carries the analytic errors of a built-in surface."""
        m = cls.__new__(cls)
        m._m = _hodge.Mesh.load(os.fspath(spec), degenerate)
        return m

    def __repr__(self) -> str:
        src = self._m.source()
        return (
            f"hodge.Mesh({self._m.n_vertices()} vertices, {self._m.n_faces()} faces"
            + (f", {src!r}" if src else "")
            + ")"
        )

    # --- data
    @property
    def V(self) -> np.ndarray:
        """Vertex positions, float64 (n, 3) (a copy)."""
        return self._m.vertices()

    @property
    def F(self) -> np.ndarray:
        """Triangles, int64 (m, 3) (a copy)."""
        return self._m.faces()

    def edges(self) -> np.ndarray:
        """Edges, int64 (E, 2), tail < head: the row order of d0 and column order of d1."""
        return self._m.edges()

    def set_positions(self, V: Any) -> None:
        """New positions (same shape, same connectivity): the measures and geometric
        operators are recomputed on next use; the topology, d0, d1 and the symbolic Cholesky
        analysis of L's pattern are kept. The mesh is unchanged if this raises."""
        self._m.set_positions(_V(V))

    def info(self) -> Dict[str, Any]:
        """The mesh report, with the keys of ``hodge info --json`` (vertices, faces, edges,
        euler_characteristic, genus, boundary_loops, non_manifold_edges, area, ...)."""
        return self._m.info()

    # --- operators (scipy.sparse.csc_array)
    def d0(self) -> scipy.sparse.csc_array:
        """d0 (E×V): -1 at each edge's tail (lower index), +1 at its head. Topological."""
        return _csc(self._m.d0())

    def d1(self) -> scipy.sparse.csc_array:
        """d1 (F×E): +-1 following each face's orientation; d1 @ d0 == 0. Topological."""
        return _csc(self._m.d1())

    def star0(self, mass: str = "mixed", inverse: bool = False) -> scipy.sparse.csc_array:
        """star0 (V×V diagonal) = M of kind ``mass``: pointwise 0-forms -> integrated dual
        2-forms. ``inverse=True``: 1/A_i (0 at unreferenced vertices); raises HodgeError
        naming a referenced vertex of zero mass."""
        return _csc(self._m.star0(mass, inverse))

    def star1(self, inverse: bool = False) -> scipy.sparse.csc_array:
        """star1 (E×E diagonal): cotan weights (cot a + cot b)/2, possibly zero or negative.
        ``inverse=True`` raises HodgeError naming an edge of zero weight."""
        return _csc(self._m.star1(inverse))

    def star2(self, inverse: bool = False) -> scipy.sparse.csc_array:
        """star2 (F×F diagonal): 1/A_f (integrated 2-forms -> pointwise); ``inverse``: A_f."""
        return _csc(self._m.star2(inverse))

    def laplacian(self) -> scipy.sparse.csc_array:
        """The cotan Laplacian L = d0.T star1 d0 (V×V): positive semidefinite, weak; L @ 1 = 0;
        libigl's cotmatrix is -L. Pointwise: M^-1 L."""
        return _csc(self._m.laplacian())

    def gradient(self) -> scipy.sparse.csc_array:
        """The gradient G (3F×V, pointwise): rows 3f, 3f+1, 3f+2 are the x, y, z of the
        gradient on face f of the piecewise-linear vertex function. G @ 1 = 0 and
        G.T @ A @ G = L with A the face areas repeated three times (:meth:`face_areas`);
        zero rows on degenerate faces."""
        return _csc(self._m.gradient())

    def divergence(self) -> scipy.sparse.csc_array:
        """The weak divergence D = -G.T A (V×3F, integrated against the hat functions):
        D @ G = -L (the divergence of a gradient is the weak Laplacian, L positive
        semidefinite). Per-face fields are laid out as in :meth:`gradient`."""
        return _csc(self._m.divergence())

    def curl(self) -> scipy.sparse.csc_array:
        """The weak curl C = G.T A J (V×3F), J the quarter turn n_f x in each face:
        (C X)_i = 1/2 sum_f e_i . X_f; C @ G = 0 at interior vertices."""
        return _csc(self._m.curl())

    def face_areas(self) -> np.ndarray:
        """Face areas A_f, float64 (F,) (0 on degenerate faces)."""
        return self._m.face_areas()

    def face_normals(self) -> np.ndarray:
        """Unit face normals, float64 (F, 3), right-hand rule on the corner order."""
        return self._m.face_normals()

    def geodesic(self, sources: Any, t_factor: float = 1.0, boundary: str = "neumann") -> np.ndarray:
        """Geodesic distance (V,) from the nearest of ``sources`` (vertex indices) by the heat
        method: (M + tL) u = delta (lumped M, weak unit heat), t = t_factor h^2 (h the mean
        edge length), X = -grad u/|grad u|, L phi = div X, shifted so the nearest source is
        at 0; inf on components without a source. ``boundary``: the heat step's condition on
        a surface with boundary, "neumann" (natural, as potpourri3d) or "averaged" (the mean of
        the Neumann and Dirichlet heat, Crane et al. 2013 §3.2: better near the boundary at
        larger t_factor; one more factorisation). The solver is cached on the Mesh per
        (t_factor, boundary): a further call costs two solves (three when averaged).
        Raises HodgeError for empty, out-of-range or repeated sources or an unknown boundary."""
        src = np.atleast_1d(np.asarray(sources))
        if src.ndim != 1 or (src.size and not np.issubdtype(src.dtype, np.integer)):
            raise HodgeError("sources must be a sequence of integer vertex indices")
        return self._m.geodesic([int(s) for s in src], float(t_factor), str(boundary))

    def mass(self, kind: Optional[str] = None, laplacian: str = "cotan") -> scipy.sparse.csc_array:
        """The diagonal mass M (V×V, weak) of ``kind``: "mixed" (libigl's VORONOI, the default
        with the cotan Laplacian), "barycentric" or "circumcentric"; ``"galerkin"`` gives
        :meth:`galerkin_mass`. ``laplacian`` "intrinsic-delaunay" or "robust": that kind on
        the Laplacian's intrinsic triangles (robust: half the tufted cover's), "barycentric"
        (robust-laplacian's M) by default; every kind sums to the (intrinsic) area, mixed is
        positive, circumcentric is the Voronoi cell area 1/4 sum_j w_ij l_ij^2."""
        if laplacian != "cotan":
            m = self.mass_diagonal(kind, laplacian)
            n = m.shape[0]
            return scipy.sparse.csc_array((m, np.arange(n), np.arange(n + 1)), shape=(n, n))
        kind = _mass_for(laplacian, kind)
        if kind in ("galerkin", "full"):
            return self.galerkin_mass()
        return _csc(self._m.star0(kind, False))

    def intrinsic_delaunay(self) -> Tuple[scipy.sparse.csc_array, scipy.sparse.csc_array, int]:
        """The Laplacian of the intrinsic Delaunay triangulation, its barycentric mass and the
        number of edge flips: ``(L, M, n_flips)``. Edges with two consistently oriented faces
        are flipped (on lengths, the metric is unchanged) until every such edge's weight is
        >= -1e-6; boundary and non-manifold edges stay. L is positive semidefinite and weak,
        M diagonal (a third of every intrinsic triangle's area per corner)."""
        L, M, n = self._m.intrinsic_delaunay()
        return _csc(L), _csc(M), n

    def galerkin_mass(self) -> scipy.sparse.csc_array:
        """The linear-FEM mass (V×V, weak): M_ij = sum A_f/12, M_ii = sum A_f/6; its row sums
        are the barycentric areas. igl.massmatrix(..., MASSMATRIX_TYPE_FULL)."""
        return _csc(self._m.galerkin_mass())

    def cotan_weights(self) -> np.ndarray:
        """The diagonal of star1 (length E)."""
        return self._m.cotan_weights()

    def mass_diagonal(self, kind: Optional[str] = None, laplacian: str = "cotan") -> np.ndarray:
        """The diagonal of M of ``kind`` (length n, weak); ``laplacian`` and the default kind
        as for :meth:`mass`."""
        if laplacian != "cotan":
            return self.laplacian_of(laplacian, kind)[1]
        return self._m.mass_diagonal(_mass_for(laplacian, kind))

    def angle_defects(self) -> np.ndarray:
        """Integrated angle defects (length n): 2 pi - sum of angles at interior vertices
        (igl.gaussian_curvature), pi - sum at boundary ones. Weak; sum = 2 pi chi."""
        return self._m.angle_defects()

    # --- curvature, Steiner
    def curvature(self, mass: str = "mixed") -> Curvature:
        """Curvature with the diagonal mass ``mass``: a :class:`Curvature` with NumPy arrays
        (HN, H, K, k1, k2, normals, angle_defect, area, boundary) and the scalars and
        diagnostics of ``hodge curvature --json`` (``.summary``). H > 0 on a sphere. Computed once
        per mass kind; the arrays other than HN, k1 and k2 are read-only views of that result (no
        copy)."""
        return Curvature(self._m.curvature(mass), self._m, mass)

    def steiner(
        self,
        eps: Optional[Sequence[float]] = None,
        samples: int = DEFAULT_SAMPLES,
        seed: int = 0,
    ) -> Dict[str, Any]:
        """The Steiner check (``hodge steiner --json``): predicted against measured
        coefficients of the parallel-body volume V(eps) = V + A eps + (sum psi|e|/2) eps^2 +
        (sum D / 3) eps^3. Needs a closed, oriented, manifold mesh. ``eps``: radii (default a
        log range up to the bounding-box diagonal); same seed, same result."""
        return self._m.steiner(None if eps is None else [float(e) for e in eps], int(samples), int(seed))

    # --- flows
    def smooth_steps(
        self,
        flow: str = "mcf",
        dt: float = 1e-3,
        steps: int = 10,
        mass: Optional[str] = None,
        explicit: bool = False,
        weights: Optional[str] = None,
        lambda_: float = 0.33,
        mu: float = -0.34,
        boundary: str = "fixed",
        degenerate: str = "stop",
        pin: Any = None,
        laplacian: str = "cotan",
    ) -> Iterator[Tuple[Dict[str, Any], np.ndarray]]:
        """A generator of ``(report, V)`` after each of ``steps`` steps of a smoothing flow
        (the mesh itself does not move; see :meth:`smooth` for the options). ``report`` has
        step, time, area, volume, max_displacement, solve_ms, degenerate_faces."""
        pins = [] if pin is None else _indices(pin, "pin")
        f = self._m.flow(
            flow, float(dt), _mass_for(laplacian, mass), bool(explicit), weights, float(lambda_), float(mu), boundary, degenerate, pins, laplacian
        )
        for _ in range(int(steps)):
            yield f.step()

    def smooth(
        self,
        flow: str = "mcf",
        dt: float = 1e-3,
        steps: int = 10,
        every: int = 0,
        mass: Optional[str] = None,
        explicit: bool = False,
        weights: Optional[str] = None,
        lambda_: float = 0.33,
        mu: float = -0.34,
        boundary: str = "fixed",
        degenerate: str = "stop",
        callback: Optional[Callable[[Dict[str, Any], np.ndarray], Any]] = None,
        pin: Any = None,
        laplacian: str = "cotan",
    ) -> Tuple[np.ndarray, list, list]:
        """Run a smoothing flow (``hodge smooth``) -> ``(V, frames, log)``.

        ``flow``: "mcf" (implicit mean curvature flow), "cmcf" (conformalized MCF), "laplacian"
        (implicit, or ``explicit=True``; ``weights`` "cotan" or "uniform") or "taubin"
        (``lambda_``, ``mu``; uniform weights unless ``weights``). ``dt`` is the time step,
        ``boundary`` "fixed" or "free", ``degenerate`` "stop" (raise on a collapsed triangle),
        "drop" (treat it as absent) or "clamp"; ``pin`` vertex indices that do not move. ``frames`` holds V (n, 3) after every ``every``-th step (none if 0), ``log``
        one report dict per step, ``V`` the final positions. ``callback(report, V)`` is called
        after each step; returning ``False`` stops the flow. The Mesh itself is not moved
        (use ``set_positions``). ``laplacian``: "cotan", "intrinsic-delaunay" or "robust" for
        the cotan-weighted flows (rebuilt from the positions at every step, with ``mass`` on its
        intrinsic triangles, barycentric by default).
        """
        frames, log = [], []
        V = self.V
        for report, V in self.smooth_steps(flow, dt, steps, mass, explicit, weights, lambda_, mu, boundary, degenerate, pin, laplacian):
            log.append(report)
            if every and report["step"] % every == 0:
                frames.append(V)
            if callback is not None and callback(report, V) is False:
                break
        return V, frames, log

    # --- spectra and solves
    def spectrum(self, k: int, mass: Optional[str] = None, laplacian: str = "cotan") -> Tuple[np.ndarray, np.ndarray]:
        """The ``k`` smallest eigenpairs of L phi = lambda M phi -> ``(eigenvalues (k,),
        eigenvectors (n, k))``, ascending, eigenvectors M-orthonormal (Phi.T M Phi = I).
        Eigenvalues are pointwise (1/length^2): l(l+1) on the unit sphere. ``laplacian``:
        "cotan", "intrinsic-delaunay" or "robust" (see :meth:`laplacian_of`); ``mass``
        defaults to "mixed" with cotan, "barycentric" otherwise."""
        return self._m.spectrum(int(k), _mass_for(laplacian, mass), laplacian)

    def laplacian_of(self, laplacian: str = "cotan", mass: Optional[str] = None) -> Tuple[scipy.sparse.csc_array, np.ndarray]:
        """L and the mass diagonal of a Laplacian kind -> ``(L (n, n) csc, mass (n,))``:
        "cotan" (the mesh's, with ``mass`` "mixed" by default), "intrinsic-delaunay" or
        "robust" (with the mass ``mass`` of their intrinsic triangles, "barycentric" by
        default; see :meth:`mass`)."""
        L, m = self._m.laplacian_of(laplacian, _mass_for(laplacian, mass))
        return _csc(L), m

    def screened_poisson(
        self, t: float, f: Any, mass: Optional[str] = None, fixed: Any = None, laplacian: str = "cotan"
    ) -> np.ndarray:
        """Solve (M + t L) u = M f (pointwise u - t Laplace u = f, one backward-Euler heat step
        of length t) for ``f`` of shape (n,) or (n, k); ``t > 0``. Reuses the symbolic
        factorisation of L's pattern kept by the Mesh.

        ``fixed=(idx, values)``: u = values on the vertices idx (values (B,) or (B, k)), the
        others solve (M + tL)_II u_I = (M f)_I - t L_IB u_B. ``laplacian``: "cotan",
        "intrinsic-delaunay" or "robust" (see :meth:`laplacian_of`)."""
        mass = _mass_for(laplacian, mass)
        if laplacian != "cotan":
            L, m = self.laplacian_of(laplacian, mass)
            return solve_screened_poisson(L, m, t, f, fixed)
        a, vec = _field(f, self._m.n_vertices())
        if fixed is None:
            u = self._m.screened_poisson(float(t), a, mass)
        else:
            idx, vals = _fixed(fixed, a.shape[1])
            u = self._m.screened_poisson_fixed(float(t), a, mass, idx, vals)
        return u[:, 0] if vec else u

    def poisson(self, f: Any, mass: Optional[str] = None, fixed: Any = None, laplacian: str = "cotan") -> np.ndarray:
        """Solve L u = M (f - mean f) with zero mass-weighted mean per component (pointwise
        -Laplace u = f - mean f, Neumann on a boundary) for ``f`` of shape (n,) or (n, k).

        ``fixed=(idx, values)``: u = values on the vertices idx (values (B,) or (B, k)) and
        L_II u_I = (M f)_I - L_IB u_B, with no mean condition (the values set the constant);
        every connected component needs a fixed vertex. ``laplacian`` as for
        :meth:`screened_poisson`."""
        mass = _mass_for(laplacian, mass)
        if laplacian != "cotan":
            L, m = self.laplacian_of(laplacian, mass)
            return solve_poisson(L, m, f, fixed)
        a, vec = _field(f, self._m.n_vertices())
        if fixed is None:
            u = self._m.poisson(a, mass)
        else:
            idx, vals = _fixed(fixed, a.shape[1])
            u = self._m.poisson_fixed(a, mass, idx, vals)
        return u[:, 0] if vec else u

    def harmonic(self, idx: Any, values: Any) -> np.ndarray:
        """Harmonic interpolation: u = values on the vertices idx, L_II u_I = -L_IB u_B
        elsewhere (the discrete Laplace equation). ``values`` (B,) or (B, k); returns (n,)
        or (n, k)."""
        v = np.asarray(values)
        k = 1 if v.ndim == 1 else v.shape[1]
        f = np.zeros((self._m.n_vertices(), k))
        u = self.poisson(f, fixed=(idx, values))
        return u[:, 0] if v.ndim == 1 else u
    # --- differential forms (1-forms: one value per edge, the integral tail -> head)
    def hodge_laplacian1(self, mass: str = "mixed") -> scipy.sparse.csc_array:
        """The weak Hodge Laplacian on 1-forms (E×E, symmetric):
        star1 d0 star0^-1 d0.T star1 + d1.T star2 d1, with star0 the diagonal mass ``mass``.
        Positive semidefinite where every cotan weight is positive (null space: the 2g
        harmonic 1-forms); indefinite where star1 has negative entries (obtuse triangles: see
        :meth:`weight_signs`; use a Delaunay mesh). Weak; pointwise is star1^-1 @ it."""
        return _csc(self._m.hodge_laplacian1(mass))

    def hodge_laplacian2(self) -> scipy.sparse.csc_array:
        """The weak Hodge Laplacian on 2-forms (F×F, symmetric): star2 d1 star1^-1 d1.T star2.
        Raises :class:`HodgeError` naming an edge of zero cotan weight (no star1^-1)."""
        return _csc(self._m.hodge_laplacian2())

    def weight_signs(self) -> Tuple[int, int, int]:
        """``(negative, zero, positive)``: the counts of cotan weights (star1 entries). Any
        negative or zero one makes the star1 inner product on 1-forms indefinite or degenerate."""
        return self._m.weight_signs()

    def _one_form(self, omega: Any) -> np.ndarray:
        a = np.asarray(omega)
        if a.ndim == 2:
            a = _array(a, "field", np.float64, 3)
            return self._m.integrate_face_field(a)
        if a.ndim != 1:
            raise HodgeError(f"omega: expected shape (E,) or (F, 3), got {a.shape}")
        return _array(a, "omega", np.float64, None)

    def integrate_face_field(self, field: Any) -> np.ndarray:
        """A per-face vector field (F, 3) as a 1-form (E,): along each edge, the mean of its
        faces' vectors dotted with the edge vector (head - tail)."""
        return self._m.integrate_face_field(_array(np.asarray(field), "field", np.float64, 3))

    def whitney_mass1(self) -> scipy.sparse.csc_array:
        """The Whitney (Galerkin) mass matrix of 1-forms M1 (E×E, symmetric positive definite
        on every mesh): the integral of W_e . W_e' over the Whitney forms; d0.T M1 d0 = L."""
        return _csc(self._m.whitney_mass1())

    def decompose(
        self, omega: Any, inner_product: str = "whitney"
    ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Hodge decomposition of a 1-form ``omega`` (E,), or of a per-face vector field (F, 3)
        integrated along the edges (:meth:`integrate_face_field`) ->
        ``(exact, coexact, harmonic, alpha, beta)``: omega = exact + coexact + harmonic with
        exact = d0 @ alpha (L alpha = d0.T M omega, alpha of zero mean per component),
        M coexact = d1.T beta (beta 0 at one face per closed component), harmonic closed and
        co-closed; the parts are M-orthogonal. ``inner_product`` "whitney" (default): M = the
        Whitney mass :meth:`whitney_mass1`, valid on every mesh; "diagonal": M = star1 (the
        cotan weights), which needs every weight non-zero and raises :class:`HodgeError` where
        negative ones make the face-side system indefinite."""
        return self._m.decompose(self._one_form(omega), inner_product)

    def harmonic_basis(self, inner_product: str = "whitney") -> np.ndarray:
        """A basis of the harmonic 1-forms (E, 2g) of a closed orientable mesh: the harmonic
        parts of the tree-cotree cocycles (closed, co-closed in ``inner_product``, "whitney"
        or "diagonal", which give the same forms; period 1 on their own generator loop, 0 on
        the others). Raises :class:`HodgeError` on a mesh with boundary."""
        return self._m.harmonic_basis(inner_product)

    def whitney(self, omega: Any) -> np.ndarray:
        """The Whitney interpolation of the 1-form ``omega`` (E,) at each face's barycentre
        (F, 3): (1/3) sum over the face's edges p->q of omega_pq (grad phi_q - grad phi_p).
        For omega = d0 u it is the gradient of the linear interpolant of u."""
        a = np.asarray(omega)
        if a.ndim != 1:
            raise HodgeError(f"omega: expected shape (E,), got {a.shape}")
        return self._m.whitney(_array(a, "omega", np.float64, None))

    # --- export
    def export(
        self,
        dir: PathLike,
        ops: Union[str, Sequence[str]] = "all",
        format: str = "npz",
        mass: Optional[str] = None,
        force: bool = False,
        compress: bool = False,
        laplacian: str = "cotan",
    ) -> Dict[str, Any]:
        """Write operators and fields into ``dir`` as ``hodge export`` does (``format`` "npz",
        "mtx" or "petsc"; ``ops`` "all" or names such as "L,M,d0" or a list) with a
        ``manifest.json``; returns the manifest. Existing files are an error unless
        ``force``; nothing is half-written. ``laplacian`` "intrinsic-delaunay" or "robust":
        L, M and star0 are that Laplacian's (``--laplacian``; M and star0 of ``mass`` on its
        intrinsic triangles, barycentric by default; M_idt and M_robust named are always the
        barycentric mass)."""
        if not isinstance(ops, str):
            ops = ",".join(ops)
        return self._m.export(os.fspath(dir), ops, format, _mass_for(laplacian, mass), bool(force), bool(compress), laplacian)
