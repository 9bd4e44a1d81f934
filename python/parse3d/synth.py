"""Synthetic Manhattan rooms rendered to equirectangular panoramas with exact
ground truth (implemented in Rust, deterministic per seed).

``room(seed, ...)`` returns a dict with the panorama (``image``), its
``label_cor`` corners in the untilted panorama (``corners``), the rotation
``aligned_from_input`` and the rest of the ground truth. Frames: see
CONVENTIONS.md ("Panorama (equirectangular) frame", "Room layout frame") and
the ``parse3d_pano::synth`` docs.
"""

from ._native import synth as _synth

__all__ = [name for name in dir(_synth) if not name.startswith("_")]
globals().update({name: getattr(_synth, name) for name in __all__})
