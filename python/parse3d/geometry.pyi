"""Type stubs of parse3d.geometry."""

import os

import numpy as np
import numpy.typing as npt

# --- Point clouds and 3D metrics (parse3d-cloud). Points: N x 3 float32 or float64.

def chamfer(a: npt.ArrayLike, b: npt.ArrayLike, squared: bool = False) -> float:
    """Chamfer distance: mean_a d(a, B) + mean_b d(b, A) (Euclidean), or the
    sum of the two mean squared distances when ``squared``."""

def emd(a: npt.ArrayLike, b: npt.ArrayLike, exact: bool = True) -> float:
    """Earth mover's distance (mean matched distance) of clouds of equal size;
    exact, or an auction certified within 1% above the exact value."""

def fscore(a: npt.ArrayLike, b: npt.ArrayLike, tau: float) -> float:
    """F-score of prediction ``a`` against reference ``b`` at distance ``tau`` > 0."""

def estimate_normals(
    points: npt.ArrayLike, k: int = 6, viewpoint: tuple[float, float, float] | None = None
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """(normals N x 3, scales N): kNN plane-fit normals facing ``viewpoint``
    (default the origin) and the mean distance to the two nearest points."""

def icp(
    src: npt.ArrayLike,
    dst: npt.ArrayLike,
    mode: str = "point_to_point",
    max_distance: float = 0.05,
    max_iterations: int = 30,
) -> tuple[npt.NDArray[np.float64], float]:
    """(dst_from_src 4 x 4, final RMSE). ``mode``: "point_to_point",
    "point_to_plane" or "translation"."""

def voxelize(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, resolution: int, solid: bool = True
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

def sample_surface(vertices: npt.ArrayLike, faces: npt.ArrayLike, n: int, seed: int = 0) -> npt.NDArray[np.float32]:
    """``n`` x 3 points uniformly distributed over the surface (area-weighted), deterministic per ``seed``."""

def sample_poisson_disk(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, n: int, seed: int = 0, init_factor: int = 5
) -> npt.NDArray[np.float32]:
    """``n`` x 3 evenly spaced surface points: sample elimination (Yuksel 2015) of
    ``init_factor * n`` uniform candidates; deterministic per ``seed``."""

def render_depth(
    vertices: npt.ArrayLike,
    faces: npt.ArrayLike,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    world_from_camera: npt.NDArray[np.float64] | None = None,
) -> npt.NDArray[np.float32]:
    """height x width camera-frame depth z in metres (0 where nothing is hit) of the mesh
    (world coordinates) seen by an OpenCV pinhole camera with rigid 4 x 4 pose ``world_from_camera``."""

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
