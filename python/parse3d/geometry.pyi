"""Type stubs of parse3d.geometry."""

import os

import numpy as np
import numpy.typing as npt

# Points: an N x 3 float32 or float64 array, or a point file (.ply, .xyz, .txt, .pts, or a mesh file's vertices).
_Points = npt.ArrayLike | str | os.PathLike[str]
# A mesh: vertices (N x 3 floats) with faces (M x 3 integers), or a mesh file path with faces=None.
_Vertices = npt.ArrayLike | str | os.PathLike[str]
_Faces = npt.ArrayLike | None

# --- Point clouds and 3D metrics (parse3d-cloud). Points: N x 3 float32 or float64, or a point file.

def chamfer(a: _Points, b: _Points, squared: bool = False) -> float:
    """Chamfer distance: mean_a d(a, B) + mean_b d(b, A) (Euclidean), or the
    sum of the two mean squared distances when ``squared``."""

def emd(a: _Points, b: _Points, exact: bool = True) -> float:
    """Earth mover's distance (mean matched distance) of clouds of equal size;
    exact, or an auction certified within 1% above the exact value."""

def fscore(a: _Points, b: _Points, tau: float) -> float:
    """F-score of prediction ``a`` against reference ``b`` at distance ``tau`` > 0."""

def estimate_normals(
    points: _Points, k: int = 6, viewpoint: tuple[float, float, float] | None = None
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """(normals N x 3, scales N): kNN plane-fit normals facing ``viewpoint``
    (default the origin) and the mean distance to the two nearest points."""

class IcpResult:
    """The result of ``icp``, as Open3D's ``RegistrationResult``."""

    @property
    def dst_from_src(self) -> npt.NDArray[np.float64]:
        """The rigid 4 x 4 pose taking ``src`` onto ``dst``."""
    @property
    def fitness(self) -> float:
        """Fraction of source points with a correspondence within ``max_distance`` (Open3D's ``fitness``)."""
    @property
    def inlier_rmse(self) -> float:
        """RMSE of those correspondences, metres."""
    @property
    def correspondences(self) -> int:
        """Number of correspondences at the final pose."""
    @property
    def iterations(self) -> int:
        """Iterations run."""

def icp(
    src: _Points,
    dst: _Points,
    mode: str = "point-to-point",
    max_distance: float = 0.05,
    max_iterations: int = 30,
    init: npt.NDArray[np.float64] | None = None,
    relative_fitness: float | None = None,
    relative_rmse: float | None = None,
    absolute_fitness: float | None = None,
    absolute_rmse: float | None = None,
) -> IcpResult:
    """Rigid ICP from the 4 x 4 ``init`` pose (identity when omitted). ``mode``: "point-to-point",
    "point-to-plane", "translation" or "translation-yaw" (a turn about z and a translation).

    It stops when the fitness and the RMSE both change by less than ``relative_fitness`` and ``relative_rmse``
    of themselves (1e-6 each when omitted), or, when either absolute tolerance is set, by at most
    ``absolute_fitness`` and ``absolute_rmse`` (metres; off when omitted): Open3D's ``ICPConvergenceCriteria``
    values mean the absolute ones."""

def save_cloud(path: str | os.PathLike[str], points: _Points, normals: npt.ArrayLike | None = None) -> None:
    """Writes points (and normals) as binary PLY (``.ply``) or XYZ text (``.xyz``, ``.txt``, ``.pts``)."""

def voxelize(
    vertices: _Vertices, faces: _Faces, resolution: int, solid: bool = True
) -> npt.NDArray[np.bool_]:
    """Occupancy (resolution, resolution, resolution) indexed [x, y, z] over
    the cube around the mesh bounds: surface voxels, plus the interior if ``solid``."""

def voxel_iou(a: npt.NDArray[np.bool_], b: npt.NDArray[np.bool_]) -> float:
    """Intersection over union of two boolean arrays of equal shape."""

# --- Meshes and depth rendering (parse3d-core mesh, parse3d-scene). Vertices: N x 3 float32 or
# float64 (metres); faces: M x 3 int32, int64 or uint32. Frames: CONVENTIONS.md ("Pinhole camera", "Meshes").

def load_mesh(path: str | os.PathLike[str]) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64]]:
    """(vertices N x 3, faces M x 3) of an .obj, .gltf, .glb, .ply or .off file (glTF mapped
    from y-up to z-up); degenerate triangles are dropped. OSError if unreadable, ValueError if malformed."""

def sample_surface(vertices: _Vertices, faces: _Faces, n: int, seed: int = 0) -> npt.NDArray[np.float32]:
    """``n`` x 3 points uniformly distributed over the surface (area-weighted), deterministic per ``seed``."""

def sample_poisson_disk(
    vertices: _Vertices, faces: _Faces, n: int, seed: int = 0, init_factor: int = 5
) -> npt.NDArray[np.float32]:
    """``n`` x 3 evenly spaced surface points: sample elimination (Yuksel 2015) of
    ``init_factor * n`` uniform candidates; deterministic per ``seed``."""

def render_depth(
    vertices: _Vertices,
    faces: _Faces,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    out_hw: tuple[int, int],
    world_from_camera: npt.NDArray[np.float64] | None = None,
) -> npt.NDArray[np.float32]:
    """``out_hw`` = (height, width) camera-frame depth z in metres (0 where nothing is hit) of the mesh
    (world coordinates) seen by an OpenCV pinhole camera with rigid 4 x 4 pose ``world_from_camera``."""

def save_mesh(path: str | os.PathLike[str], vertices: _Vertices, faces: _Faces = None) -> None:
    """Writes a mesh as ``.obj``, binary ``.ply`` or ``.glb`` (by the extension of ``path``)."""

def save_depth(path: str | os.PathLike[str], depth: npt.NDArray[np.float32] | npt.NDArray[np.float64]) -> None:
    """Writes an H x W depth map in metres: ``.png`` as 16-bit millimetres (0 = none), ``.npy`` as float32 metres."""

def reconstruct_surface(
    points: npt.ArrayLike, method: str = "fssr", poisson_depth: int = 7
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64], bool]:
    """The surface through a cloud: kNN-6 normals and scales, the FSSR-like implicit surface (``"fssr"``) or
    screened Poisson (``"poisson"``, grid depth ``poisson_depth``), cleaned. Returns ``(vertices, faces,
    closed)``; ``closed`` is False for an open surface (coplanar input cannot give a closed one). Raises
    ValueError for fewer than 10 points, NaN, or collinear points."""

def smooth_mesh(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, iterations: int = 5, time_step: float = 0.3
) -> npt.NDArray[np.float32]:
    """Vertices after ``iterations`` implicit curvature-flow steps (Desbrun et al. 1999, cotangent Laplacian,
    step ``time_step`` x the squared mean edge length, volume kept for closed meshes)."""

def refine_cloud(
    points: npt.ArrayLike, n: int = 2466, method: str = "fssr", seed: int = 0
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.int64]]:
    """The seed's refinement (outlier filter, normals, surface, cleaning, curvature flow, ``n`` Poisson-disk
    samples). Returns ``(points, normals, vertices, faces)``."""
