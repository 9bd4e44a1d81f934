"""Shape primitives: a point cloud parsed into oriented cuboids."""

from typing import Any

def fit(
    points: Any,
    max_primitives: int = 12,
    seed: int = 0,
    resolution: int = 40,
    symmetry: bool = True,
    fill_enclosed: bool = False,
    tighten_to_layers: bool = False,
) -> dict[str, Any]:
    """Parses ``points`` (N x 3 float32 or float64, metres) into at most ``max_primitives`` cuboids.

    ``resolution`` voxels span the longest side of the working grid; ``fill_enclosed`` counts the space a closed
    surface encloses as shape (for surface scans of closed objects); ``tighten_to_layers`` takes each face to the
    outermost filled layer of the points it explains, so boxes get their part's thickness (a higher IoU with both
    sides voxelised, a lower one by the seed's centre-inside protocol).

    Returns a dict with ``size`` (M x 3 full edge lengths), ``centre`` (M x 3), ``rotation``
    (M x 3 x 3 world_from_box), ``euler_zyx`` (M x 3 radians), ``points`` (M int64), ``mirror_of``
    (M int64, -1 for none), ``assignment`` (N int64, -1 for none) and ``coverage`` (float).
    The same points, options and seed give the same result. The GIL is released while it runs.

    Raises ValueError for an empty or one-point cloud, NaN coordinates or options out of range.
    """
    ...

def from_depth(
    depth: Any,
    camera: dict[str, Any] | None = None,
    encoder: str | None = None,
    step: str | None = None,
    bank: str | None = None,
    seed: int = 0,
    all_components: bool = False,
    max_steps: int = 33,
    nearest: bool = False,
) -> dict[str, Any]:
    """3D-PRNN's cuboids of one object's depth map (H x W float, metres, 0 = background).

    The cuboids are in the unit object frame (bounding-box centre at the origin, longest side 1, z up, front
    toward -y). ``camera`` (``fx``, ``fy``, ``cx``, ``cy`` in pixels) re-projects a pinhole depth map
    orthographically along the ray to the object, as the training views are rendered. ``encoder``/``step``
    (both or neither) and ``bank`` replace the shipped models, which are otherwise found as
    ``parse3d primitives-from-depth`` finds them (``PARSE3D_MODELS``, the current folder and the folders above).
    ``nearest`` returns the nearest training shape instead (the seed's baseline). Sampling is deterministic per
    ``seed``.

    Returns a dict with ``size`` (M x 3), ``centre`` (M x 3), ``rotation`` (M x 3 x 3 world_from_box),
    ``mirror_of`` (M int64, -1 for none), ``steps`` (int) and ``nearest_training_entry`` (-1 for none).
    The models are loaded on each call; the GIL is released while they run.

    Raises ValueError for a depth map with no foreground or of the wrong shape, a camera missing a number,
    and OSError when a model file or ONNX Runtime cannot be found.
    """
    ...
