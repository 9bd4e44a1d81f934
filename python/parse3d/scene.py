"""The complete 3D scene of one RGB-D frame (implemented in Rust).

``parse(color, depth, camera, regions=None, library=None)`` returns the
``scene.json`` of ``parse3d scene`` as a dict (camera, layout planes, objects
with ``world_from_model``) plus the rendered ``depth`` and ``instances``;
``parse_to_folder(color, depth, camera, out)`` reads a frame's files and
writes the folder ``parse3d scene`` writes. The
stages are ``fitting_cost`` (Eq. 4.1), ``align`` (the pose search of one
region) and ``compose`` (Eq. 4.5). Frames: CONVENTIONS.md ("RGB-D scene
frame", "Library model frame").
"""

from ._native import scene as _scene

__all__ = [name for name in dir(_scene) if not name.startswith("_")]
globals().update({name: getattr(_scene, name) for name in __all__})
