"""Synthetic Manhattan rooms rendered to equirectangular panoramas."""

from typing import Any

def room(
    seed: int,
    width: int = 1024,
    min_walls: int = 4,
    max_walls: int = 12,
    min_tilt_deg: float = 0.0,
    max_tilt_deg: float = 0.0,
    random_yaw: bool = True,
    furniture: int = 3,
    supersample: bool = True,
    noise: float = 0.012,
    distance: bool = False,
    realistic: bool = False,
) -> dict[str, Any]:
    """Generates synthetic room ``seed`` (the same seed and options give the same arrays).

    Returns a dict with ``image`` (H x W x 3 uint8, the possibly tilted panorama, H = W / 2),
    ``corners`` (2N x 2 float64 label_cor points of the untilted panorama, ceiling then floor point
    per corner, HorizonNet order), ``aligned_from_input`` and ``level_from_input`` (3 x 3 float64,
    ``r_aligned = R @ r_input``), ``floor_xy_m`` (N x 2 float64, metres, camera at the origin),
    ``occluded`` (N bools), ``camera_height_m``, ``ceiling_z_m``, ``room_yaw_deg``, ``tilt_deg``
    (floats) and, when ``distance`` is true, ``distance_m`` (H x W float32 ray lengths in metres).

    ``realistic`` turns on the realistic look for training data: procedural furniture of eight
    classes (against walls and standing free), up to two open doorways showing the space behind
    them, plaster and wallpaper, and random exposure, white balance and vignetting. The layout
    ground truth of a seed is the same with and without it.

    Raises ValueError when an option is out of range (odd or tiny width, odd or out-of-range
    wall counts, tilt outside [0, 45] degrees, more than 8 furniture boxes, noise outside [0, 0.2]).
    """
    ...
