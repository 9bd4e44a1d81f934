"""Type stubs of parse3d.layout.

A default written ``...`` is a named constant of the native module: ``camera_height_m`` defaults to
``DEFAULT_CAMERA_HEIGHT_M`` (1.6 m, CONVENTIONS.md "Units"), ``ceiling_z_m`` to 1.2 m (a 2.8 m room), a panorama
size ``pano_hw`` to ``(512, 1024)``. Sizes are ``(height, width)`` everywhere.
"""

import os
from typing import Any

import numpy as np
import numpy.typing as npt

# Network outputs: float32, or float64 (rounded to float32).
_Floats = npt.NDArray[np.float32] | npt.NDArray[np.float64]
# A panorama or output size, (height, width).
_HW = tuple[int, int]

class Layout:
    """A room: floor polygon ``floor_xy_m`` (N x 2, metres, label_cor column
    order), the floor ``camera_height_m`` below the camera and the ceiling
    ``ceiling_z_m`` above it (CONVENTIONS.md, "Room layout frame"); defaults 1.6 m and 1.2 m.

    A layout from ``LayoutModel.predict`` is in the frame of the aligned panorama (``layout.json``) and carries its
    frames: ``level`` (the room in the level frame of the input, ``layout_level.json``, the frame of layout labels),
    the rotations between the frames, and the panorama it was fitted on (``image``, ``pano_hw``)."""

    def __init__(self, floor_xy_m: npt.ArrayLike, camera_height_m: float = ..., ceiling_z_m: float = ...) -> None: ...
    @staticmethod
    def from_corners(corners_px: npt.ArrayLike, pano_hw: _HW = ..., camera_height_m: float = ...) -> Layout:
        """The layout of label_cor corners (2N x 2 pixels of a ``pano_hw`` panorama, ceiling then floor corner)."""
    @staticmethod
    def from_file(path: str | os.PathLike[str], pano_hw: _HW = ..., camera_height_m: float = ...) -> Layout:
        """Reads a label_cor ``.txt`` or a layout ``.json`` (HorizonNet, PanoAnnotator, parse3d)."""
    @property
    def aligned_from_input(self) -> npt.NDArray[np.float64]:
        """3 x 3 rotation of the alignment before the fit (``r_aligned = R @ r_input``); identity without one."""
    @property
    def level_from_input(self) -> npt.NDArray[np.float64]:
        """3 x 3 smallest rotation taking the input's up direction to vertical (CONVENTIONS.md, "Level frame")."""
    @property
    def aligned_from_level(self) -> npt.NDArray[np.float64]:
        """3 x 3 pure yaw about the vertical, from ``level`` to this layout."""
    @property
    def level(self) -> Layout:
        """The same room in the level frame of the input, with ``pano_hw`` but no frames of its own (itself for a
        layout without frames)."""
    @property
    def image(self) -> npt.NDArray[np.uint8] | None:
        """The (aligned) H x W x 3 panorama the layout was fitted on, or None."""
    @property
    def pano_hw(self) -> tuple[int, int] | None:
        """``(height, width)`` of the panorama the layout was fitted on, or None."""
    @property
    def floor_xy_m(self) -> npt.NDArray[np.float64]:
        """Floor-plan corners, N x 2, metres."""
    @property
    def camera_height_m(self) -> float:
        """Camera height above the floor, metres."""
    @property
    def ceiling_z_m(self) -> float:
        """Ceiling height above the camera, metres."""
    @property
    def room_height_m(self) -> float:
        """Floor-to-ceiling height, metres."""
    @property
    def wall_lengths_m(self) -> npt.NDArray[np.float64]:
        """Length of wall k (corner k to corner k + 1), metres."""
    @property
    def floor_area_m2(self) -> float:
        """Floor area, square metres."""
    @property
    def wall_count(self) -> int:
        """Number of walls (= corners)."""
    def corners(self, pano_hw: _HW | None = None) -> npt.NDArray[np.float64]:
        """label_cor corners (2N x 2 pixels) of the room seen from its camera in a ``pano_hw`` panorama
        (default: the one it was fitted on, else (512, 1024))."""
    def to_json(self, pano_hw: _HW | None = None) -> str:
        """parse3d's metric layout JSON, with HorizonNet's ``uv``, ``z0``, ``z1`` (``pano_hw`` as ``corners``)."""
    def save_json(self, path: str | os.PathLike[str], pano_hw: _HW | None = None) -> None:
        """Writes ``to_json`` atomically."""
    def save_glb(self, path: str | os.PathLike[str], texture: npt.NDArray[np.uint8] | None = None) -> None:
        """Writes the room mesh as glb, textured with an H x W x 3 uint8 panorama when given, else with the
        panorama it was fitted on."""
    def save_obj(self, path: str | os.PathLike[str]) -> None:
        """Writes the room mesh as OBJ (with panorama UVs)."""
    def depth_map(self, out_hw: _HW) -> npt.NDArray[np.float32]:
        """``out_hw`` ray-length depth (metres) of the room seen from its camera."""
    def label_map(self, out_hw: _HW) -> npt.NDArray[np.uint8]:
        """``out_hw`` surface labels: 0 ceiling, 1 wall, 2 floor."""

def evaluate(
    pred: Layout | str | os.PathLike[str] | npt.ArrayLike,
    gt: Layout | str | os.PathLike[str] | npt.ArrayLike,
    pano_hw: _HW = ...,
    gt_frame: str = "level",
) -> dict[str, float | bool | None]:
    """Layout metrics like ``parse3d eval-layout --json``: iou3d, iou2d,
    corner_error (None when corner counts differ), pixel_error in percent;
    rmse (metres); delta1; pred_self_intersecting, gt_self_intersecting.
    Each side is a ``Layout``, a corner file or label_cor corners; a predicted
    layout is compared in its level frame (``gt_frame="aligned"``: the aligned one)."""

def fit_1d(bon: _Floats, cor: _Floats, mode: str = "auto", camera_height_m: float = ...) -> Layout:
    """Fits a Manhattan room to HorizonNet ``bon`` (2 x W or the network's 1 x 2 x W) and ``cor`` (W, 1 x W or
    1 x 1 x W); ``camera_height_m`` (default 1.6) sets the scale. A batch of more than one is a ValueError.
    ``camera_height=`` is a deprecated alias (DeprecationWarning)."""

def fit_2d(edges: _Floats, corners: _Floats, mode: str = "auto", camera_height_m: float = ...) -> Layout:
    """Fits a Manhattan room to LayoutNet ``edges`` (3 x H x W or 1 x 3 x H x W) and ``corners`` (H x W,
    1 x H x W or 1 x 1 x H x W); ``camera_height_m`` (default 1.6) sets the scale. ``camera_height=`` is a
    deprecated alias (DeprecationWarning)."""

def fit_perspective(
    edges: _Floats,
    keypoints: _Floats,
    room_type_scores: _Floats,
    room_type: int | None = None,
) -> dict[str, Any]:
    """Fits an LSUN room layout to LayoutNet's perspective head: ``edges``
    (3 x H x W: ceiling-wall, wall-wall, floor-wall), ``keypoints``
    (8 x H x W) and ``room_type_scores`` (11); ``room_type`` (0-10) forces
    the type. Returns ``room_type`` (int), ``keypoints`` (K x 2 float64
    pixels, integers at pixel centres), ``segmentation`` (H x W uint8:
    1 floor, 2 front wall, 3 right wall, 4 left wall, 5 ceiling) and
    ``room_type_score`` (float). See CONVENTIONS.md, "Perspective room layout"."""

def perspective_segmentation(room_type: int, keypoints: npt.ArrayLike, out_hw: _HW) -> npt.NDArray[np.uint8]:
    """The ``out_hw`` uint8 surface labels (as ``fit_perspective``) of an
    LSUN layout given by its room type and K x 2 keypoints."""

def evaluate_perspective(
    pred_keypoints: npt.ArrayLike,
    pred_type: int,
    pred_segmentation: npt.NDArray[np.uint8],
    gt_keypoints: npt.ArrayLike,
    gt_type: int,
    gt_segmentation: npt.NDArray[np.uint8],
) -> dict[str, float | bool]:
    """LSUN metrics in percent: keypoint_error (optimal keypoint matching over
    the image diagonal, 1/3 per unmatched keypoint), pixel_error (best
    one-to-one label matching), semantic_pixel_error (labels as they are);
    and same_type (bool)."""
