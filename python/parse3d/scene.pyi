"""The complete 3D scene of one RGB-D frame, and its stages."""

import os
from typing import Any

import numpy as np
import numpy.typing as npt

def parse(
    color: npt.NDArray[np.uint8],
    depth: npt.NDArray[np.floating[Any]],
    camera: dict[str, Any],
    regions: npt.NDArray[np.integer[Any]] | None = None,
    library: str | None = None,
    library_units: str = "any",
    library_up: str = "z",
    model: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Parses one RGB-D frame into layout planes and aligned CAD models.

    ``color`` is H x W x 3 uint8, ``depth`` H x W float metres (0 = none), ``camera`` a dict with
    ``fx``, ``fy``, ``cx``, ``cy`` and an optional 4 x 4 ``world_from_camera`` (the scene frame: z up,
    floor at z = 0; estimated from the depth when absent). ``regions`` are H x W instance ids
    (0 = none; None: automatic region proposals); ``library`` a folder ``DIR/<class>/<name>.obj``
    (None: procedural furniture, 3 per class), ``library_units`` "m" (keep each model's size) or
    "any", ``library_up`` "z" or "y". ``model`` is a region classifier, the path of a ``region-class``
    ONNX model (``assets/models/region-class.onnx`` is bundled; ``parse3d scene --model``): candidates
    are then scored by Eq. 4.4 and only its most probable classes are aligned, and each object gains
    ``p_class`` and ``p_background``; None scores by Eq. 4.1 alone over every class.

    Returns the ``scene.json`` of ``parse3d scene`` as a dict (``camera``, ``layout``, ``objects``
    with ``class``, ``model``, ``scale``, ``world_from_model``, ``region``, ``cost``, ``score``;
    ``energy``, ``seconds``) plus ``depth`` (H x W float32, the rendered scene) and ``instances``
    (H x W uint16, k = object k). Raises ValueError for bad input, OSError for unreadable files.
    """
    ...

def parse_to_folder(
    color: str | os.PathLike[str],
    depth: str | os.PathLike[str],
    camera: str | os.PathLike[str],
    out: str | os.PathLike[str],
    regions: str | os.PathLike[str] | None = None,
    depth_format: str = "mm",
    library: str | os.PathLike[str] | None = None,
    library_units: str = "any",
    library_up: str = "z",
    model: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Parses the RGB-D frame of the files ``color``, ``depth`` and ``camera`` and writes its folder
    ``out`` exactly as ``parse3d scene`` does (``scene.json``, ``scene.glb``, ``depth.png``,
    ``instances.png``, ``overlay.png``, the procedural models in ``library/``), whole or not at all.

    ``regions`` is an instance mask file (0 = none; None: automatic region proposals);
    ``depth_format`` that of ``parse3d scene --depth-format`` (``mm``, ``nyu``, ``sun``, ``tum``,
    ``npy``, ``scale:<metres>``); ``model`` is :func:`parse`'s region classifier (``parse3d scene
    --model``). Returns the frame's record of ``parse3d scene --json`` (``name``,
    ``output``, ``objects``, ``classes``, ``regions_aligned``, ``regions``,
    ``explained_fraction``, ``times_s``). Raises ValueError for bad input, OSError for unreadable
    files.
    """
    ...

def fitting_cost(
    depth: npt.NDArray[np.floating[Any]],
    mask: npt.NDArray[Any],
    camera: dict[str, Any],
    vertices: npt.NDArray[np.floating[Any]] | str | os.PathLike[str],
    faces: npt.NDArray[np.integer[Any]] | None,
    world_from_model: npt.NDArray[np.float64],
    weights: str = "run_time",
) -> dict[str, float]:
    """Eq. 4.1 of a mesh (``vertices`` and ``faces``, or a mesh file and ``faces=None``) placed by
    ``world_from_model`` against the region ``mask`` (non-zero = inside): a dict of ``depth``,
    ``missing``, ``occlusion`` and ``total``. ``weights`` is
    "run_time" (1.0, 0.6, 0.9) or "annotation" (1.0, 0.9, 0.5). Raises ValueError for bad input."""
    ...

def align(
    depth: npt.NDArray[np.floating[Any]],
    mask: npt.NDArray[Any],
    camera: dict[str, Any],
    library: str | None = None,
    library_units: str = "any",
    library_up: str = "z",
    keep: int = 5,
) -> list[dict[str, Any]]:
    """Aligns the library's models to the region ``mask`` of ``depth`` and returns the ``keep``
    best, best first: dicts of ``class``, ``model_name``, ``yaw_deg``, ``scale``,
    ``world_from_model`` (4 x 4 rows, maps the model file's vertices to the world) and ``cost``.
    Raises ValueError for bad input, OSError for an unreadable library."""
    ...

def compose(
    depth: npt.NDArray[np.floating[Any]],
    camera: dict[str, Any],
    regions: npt.NDArray[np.integer[Any]],
    candidates: list[dict[str, Any]],
) -> dict[str, Any]:
    """Chooses among ``candidates`` (dicts of ``region``, an id of ``regions``, ``vertices``,
    ``faces`` and a 4 x 4 world-frame ``world_from_model``) and the layout proposals of ``depth``
    the scene that best explains the depth (Eq. 4.5). Returns ``selected`` (candidate indices),
    ``layout`` (the chosen planes: ``kind``, ``normal``, ``offset``), ``energy`` and
    ``start_energy``. Raises ValueError for bad input."""
    ...
