"""Meshes, depth rendering, point clouds and 3D metrics (implemented in Rust).

Frames and units: see CONVENTIONS.md ("Pinhole camera", "Meshes").
"""

from ._native import geometry as _geometry

__all__ = [name for name in dir(_geometry) if not name.startswith("_")]
globals().update({name: getattr(_geometry, name) for name in __all__})
