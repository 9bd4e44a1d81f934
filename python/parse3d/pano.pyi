"""Type stubs of parse3d.pano. Every image argument is a numpy array or an image file path (PNG or JPEG, read as
``H x W x 3`` ``uint8``); sizes are ``(height, width)``."""

from os import PathLike
from typing import Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

_Image = Union[npt.NDArray[np.uint8], npt.NDArray[np.float32]]
_ImageLike = Union[npt.NDArray[np.uint8], npt.NDArray[np.float32], str, "PathLike[str]"]
_U8 = npt.NDArray[np.uint8]
_F64 = npt.NDArray[np.float64]

_Pano = Union[_U8, str, "PathLike[str]"]

@overload
def align(img: _Pano, seed: Optional[int] = None, line_map: Literal[False] = False) -> Tuple[_U8, _F64, _F64]: ...
@overload
def align(img: _Pano, seed: Optional[int], line_map: Literal[True]) -> Tuple[_U8, _F64, _F64, _U8]: ...
@overload
def align(img: _Pano, seed: Optional[int] = None, *, line_map: Literal[True]) -> Tuple[_U8, _F64, _F64, _U8]: ...
@overload
def align(
    img: _Pano, seed: Optional[int] = None, line_map: bool = False
) -> Union[Tuple[_U8, _F64, _F64], Tuple[_U8, _F64, _F64, _U8]]:
    """Manhattan alignment of a 2:1 ``uint8`` panorama (``H x W x 3`` or ``H x W``, or an image file).

    Returns ``(aligned, rotation, vanishing_points)``: the rotated panorama,
    the 3x3 ``aligned_from_input`` rotation (aligned ray = R @ input ray) and
    the three unit vanishing directions (rows, input frame; vertical first and
    pointing up, then the directions R maps to +x and +y). With
    ``line_map=True`` a fourth item is the ``H x W x 3`` Manhattan line map of
    the aligned panorama (channels: vertical, x, y). Raises ``ValueError`` for
    a non-2:1 image or one without vanishing directions (flat, dark)."""

def e2p(
    img: _ImageLike,
    fov_deg: float,
    yaw_deg: float,
    pitch_deg: float,
    out_hw: Tuple[int, int],
    roll_deg: float = 0.0,
) -> _Image:
    """Perspective view (horizontal ``fov_deg``; yaw/pitch/roll as py360convert's
    u_deg/v_deg/in_rot_deg) of a 2:1 panorama; same dtype as ``img``."""

def p2e(
    img: _ImageLike,
    fov_deg: float,
    yaw_deg: float,
    pitch_deg: float,
    out_hw: Tuple[int, int],
    roll_deg: float = 0.0,
) -> Tuple[_Image, npt.NDArray[np.uint8]]:
    """Pastes a perspective view into an ``out_hw`` panorama; returns
    ``(pano, mask)`` with ``mask`` 255 where the view covers the panorama."""

def rotate(img: _ImageLike, rotation: npt.NDArray[np.float64]) -> _Image:
    """Rotates a panorama by a 3x3 rotation ``aligned_from_input``."""

def e2c(img: _ImageLike, face_w: int) -> list[_Image]:
    """Six ``face_w x face_w`` cube faces in the order F, R, B, L, U, D."""

def c2e(faces: Sequence[_ImageLike], out_hw: Tuple[int, int]) -> _Image:
    """A panorama of ``out_hw`` from six cube faces (F, R, B, L, U, D)."""

def px_to_ray(px: npt.ArrayLike, pano_hw: Tuple[int, int]) -> npt.NDArray[np.float64]:
    """Unit rays (N x 3) of continuous pixels (N x 2; integers are centres)."""

def ray_to_px(rays: npt.ArrayLike, pano_hw: Tuple[int, int]) -> npt.NDArray[np.float64]:
    """Continuous pixels (N x 2) of rays (N x 3)."""

def px_to_lonlat(px: npt.ArrayLike, pano_hw: Tuple[int, int]) -> npt.NDArray[np.float64]:
    """Longitude and latitude in radians (N x 2) of continuous pixels (N x 2)."""

def lonlat_to_px(lonlat: npt.ArrayLike, pano_hw: Tuple[int, int]) -> npt.NDArray[np.float64]:
    """Continuous pixels (N x 2) of longitudes and latitudes in radians (N x 2)."""
