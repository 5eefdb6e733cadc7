"""Type stubs of hodge (see help(hodge) for the conventions)."""

import os
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt
import scipy.sparse

PathLike = Union[str, "os.PathLike[str]"]
ArrayLike = npt.ArrayLike

__version__: str
CONVENTION: str
DEFAULT_SAMPLES: int

class HodgeError(ValueError): ...

def read(path: PathLike) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def builtin(spec: str) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def write(
    path: PathLike, V: ArrayLike, F: ArrayLike, fields: Optional[Dict[str, ArrayLike]] = None
) -> None: ...
def cotan_laplacian(V: ArrayLike, F: ArrayLike, degenerate: str = "error") -> scipy.sparse.csc_array: ...
def geodesic(
    V: ArrayLike,
    F: ArrayLike,
    sources: ArrayLike,
    t_factor: float = 1.0,
    degenerate: str = "error",
    boundary: str = "neumann",
) -> npt.NDArray[np.float64]: ...
def mass(
    V: ArrayLike, F: ArrayLike, kind: str = "mixed", degenerate: str = "error"
) -> scipy.sparse.csc_array: ...
def solve_poisson(
    L: Any, M: Any, f: ArrayLike, fixed: Optional[Tuple[ArrayLike, ArrayLike]] = None
) -> npt.NDArray[np.float64]: ...
def solve_screened_poisson(
    L: Any, M: Any, t: float, f: ArrayLike, fixed: Optional[Tuple[ArrayLike, ArrayLike]] = None
) -> npt.NDArray[np.float64]: ...

class Curvature:
    HN: npt.NDArray[np.float64]
    H: npt.NDArray[np.float64]
    K: npt.NDArray[np.float64]
    k1: npt.NDArray[np.float64]
    k2: npt.NDArray[np.float64]
    normals: npt.NDArray[np.float64]
    angle_defect: npt.NDArray[np.float64]
    area: npt.NDArray[np.float64]
    boundary: npt.NDArray[np.bool_]
    @property
    def summary(self) -> Dict[str, Any]: ...
    source: str
    mass: str
    vertices: int
    faces: int
    edges: int
    euler_characteristic: int
    total_angle_defect: float
    total_geodesic_curvature: float
    gauss_bonnet_residual: float
    total_mean_curvature: float
    interior_vertices: int
    mean_curvature: Optional[Dict[str, float]]
    gaussian_curvature: Optional[Dict[str, float]]
    analytic_error: Optional[Dict[str, float]]
    degenerate_policy: str
    degenerate_faces: int
    negative_cotan_weights: int
    obtuse_triangles: int
    negative_circumcentric_areas: int
    non_delaunay_edges: int
    unreferenced_vertices: int
    zero_mass_vertices: int
    boundary_vertices: int
    vertices_h2_below_k: int
    inward_components_flipped: int
    def __init__(self, arrays: Dict[str, Any], native: Any = ..., mass: str = ...) -> None: ...

Frame = Tuple[Dict[str, Any], npt.NDArray[np.float64]]

def robust_laplacian(
    V: ArrayLike, F: ArrayLike, mollify_factor: float = 1e-5
) -> Tuple[scipy.sparse.csc_array, scipy.sparse.csc_array, int]: ...

class Mesh:
    def __init__(self, V: ArrayLike, F: ArrayLike, degenerate: str = "error") -> None: ...
    @classmethod
    def load(cls, spec: PathLike, degenerate: str = "error") -> "Mesh": ...
    @property
    def V(self) -> npt.NDArray[np.float64]: ...
    @property
    def F(self) -> npt.NDArray[np.int64]: ...
    def edges(self) -> npt.NDArray[np.int64]: ...
    def set_positions(self, V: ArrayLike) -> None: ...
    def info(self) -> Dict[str, Any]: ...
    def d0(self) -> scipy.sparse.csc_array: ...
    def d1(self) -> scipy.sparse.csc_array: ...
    def star0(self, mass: str = "mixed", inverse: bool = False) -> scipy.sparse.csc_array: ...
    def star1(self, inverse: bool = False) -> scipy.sparse.csc_array: ...
    def star2(self, inverse: bool = False) -> scipy.sparse.csc_array: ...
    def laplacian(self) -> scipy.sparse.csc_array: ...
    def gradient(self) -> scipy.sparse.csc_array: ...
    def divergence(self) -> scipy.sparse.csc_array: ...
    def curl(self) -> scipy.sparse.csc_array: ...
    def face_areas(self) -> npt.NDArray[np.float64]: ...
    def face_normals(self) -> npt.NDArray[np.float64]: ...
    def geodesic(
        self, sources: ArrayLike, t_factor: float = 1.0, boundary: str = "neumann"
    ) -> npt.NDArray[np.float64]: ...
    def intrinsic_delaunay(self) -> Tuple[scipy.sparse.csc_array, scipy.sparse.csc_array, int]: ...
    def mass(self, kind: Optional[str] = None, laplacian: str = "cotan") -> scipy.sparse.csc_array: ...
    def galerkin_mass(self) -> scipy.sparse.csc_array: ...
    def cotan_weights(self) -> npt.NDArray[np.float64]: ...
    def mass_diagonal(
        self, kind: Optional[str] = None, laplacian: str = "cotan"
    ) -> npt.NDArray[np.float64]: ...
    def angle_defects(self) -> npt.NDArray[np.float64]: ...
    def curvature(self, mass: str = "mixed") -> Curvature: ...
    def steiner(
        self, eps: Optional[Sequence[float]] = None, samples: int = ..., seed: int = 0
    ) -> Dict[str, Any]: ...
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
        pin: Optional[ArrayLike] = None,
        laplacian: str = "cotan",
    ) -> Iterator[Frame]: ...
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
        callback: Optional[Callable[[Dict[str, Any], npt.NDArray[np.float64]], Any]] = None,
        pin: Optional[ArrayLike] = None,
        laplacian: str = "cotan",
    ) -> Tuple[npt.NDArray[np.float64], List[npt.NDArray[np.float64]], List[Dict[str, Any]]]: ...
    def spectrum(
        self, k: int, mass: Optional[str] = None, laplacian: str = "cotan"
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def laplacian_of(
        self, laplacian: str = "cotan", mass: Optional[str] = None
    ) -> Tuple[scipy.sparse.csc_array, npt.NDArray[np.float64]]: ...
    def screened_poisson(
        self,
        t: float,
        f: ArrayLike,
        mass: Optional[str] = None,
        fixed: Optional[Tuple[ArrayLike, ArrayLike]] = None,
        laplacian: str = "cotan",
    ) -> npt.NDArray[np.float64]: ...
    def poisson(
        self,
        f: ArrayLike,
        mass: Optional[str] = None,
        fixed: Optional[Tuple[ArrayLike, ArrayLike]] = None,
        laplacian: str = "cotan",
    ) -> npt.NDArray[np.float64]: ...
    def harmonic(self, idx: ArrayLike, values: ArrayLike) -> npt.NDArray[np.float64]: ...
    def hodge_laplacian1(self, mass: str = "mixed") -> scipy.sparse.csc_array: ...
    def hodge_laplacian2(self) -> scipy.sparse.csc_array: ...
    def weight_signs(self) -> Tuple[int, int, int]: ...
    def integrate_face_field(self, field: ArrayLike) -> npt.NDArray[np.float64]: ...
    def whitney_mass1(self) -> scipy.sparse.csc_array: ...
    def decompose(self, omega: ArrayLike, inner_product: str = ...) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def harmonic_basis(self, inner_product: str = ...) -> npt.NDArray[np.float64]: ...
    def whitney(self, omega: ArrayLike) -> npt.NDArray[np.float64]: ...
    def export(
        self,
        dir: PathLike,
        ops: Union[str, Sequence[str]] = "all",
        format: str = "npz",
        mass: Optional[str] = None,
        force: bool = False,
        compress: bool = False,
        laplacian: str = "cotan",
    ) -> Dict[str, Any]: ...
