"""Panorama projections (implemented in Rust): pixel/ray maps, rotation,
perspective views and cubemaps of equirectangular panoramas, and Manhattan
alignment (``align``: vanishing points, aligned panorama, line map).

Images are numpy arrays ``H x W x C`` (or ``H x W``) of ``uint8`` or
``float32``. Frames, pixel centres and angle signs: see CONVENTIONS.md
("Panorama (equirectangular) frame", "Perspective views of a panorama",
"Cubemaps").
"""

from ._native import pano as _pano

__all__ = [name for name in dir(_pano) if not name.startswith("_")]
globals().update({name: getattr(_pano, name) for name in __all__})
