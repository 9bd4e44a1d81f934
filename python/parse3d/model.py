"""Layout networks (ONNX, run by ONNX Runtime inside parse3d's Rust core).

``LayoutModel(path=None, contract=None, threads=None, ..., camera_height_m=1.6, mode="auto")`` loads a model
(``path=None``: the bundled one, embedded in the native module; ``PARSE3D_MODELS`` names a folder holding another
``layout-1d.onnx``), checks it against its contract (see MODELS.md) and runs the layout pipeline:
``predict(image)`` returns the fitted room as a ``parse3d.layout.Layout`` in the frame of the aligned panorama
(``layout.json``), carrying ``level`` (the room in the level frame of the input, ``layout_level.json``, the frame
of layout labels), ``aligned_from_input``, ``level_from_input``, ``aligned_from_level`` and the aligned panorama
(``image``; ``save_glb`` textures with it); ``predict_raw(image)`` returns the network outputs by contract role;
``predict_to_folder(image, folder)`` also writes the files ``parse3d layout`` writes for one image. Images are
``H x W x 3`` numpy arrays (``uint8``, or ``float32`` in [0, 1]) or file paths. The GIL is released while the
network runs. ``camera_height=`` is a deprecated alias of ``camera_height_m=``.

ONNX Runtime is loaded from ``ORT_DYLIB_PATH`` or ``PARSE3D_ORT_LIB``, else from the ``onnxruntime`` wheel
installed in the same environment (a dependency of parse3d: ``pip install "onnxruntime>=1.31"`` if it is missing;
this module points ``PARSE3D_ORT_LIB`` at it), else from the ``.venv`` of a parse3d checkout.
"""

import os
import pathlib

from ._deprecated import renamed_constructor_keyword
from ._native import infer as _infer


def _onnxruntime_library():
    """The shared library of the ``onnxruntime`` wheel installed beside parse3d, if any (found without importing
    it)."""
    import importlib.util

    spec = importlib.util.find_spec("onnxruntime")
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        libs = sorted((pathlib.Path(folder) / "capi").glob("libonnxruntime.so*"))
        if libs:
            return str(libs[-1].resolve())
    return None


if "ORT_DYLIB_PATH" not in os.environ and "PARSE3D_ORT_LIB" not in os.environ:
    _lib = _onnxruntime_library()
    if _lib:
        os.environ["PARSE3D_ORT_LIB"] = _lib

# ``camera_height`` was renamed ``camera_height_m``; the old keyword works, with a DeprecationWarning, for one release.
LayoutModel = renamed_constructor_keyword(_infer.LayoutModel, "camera_height", "camera_height_m")
LayoutModel.__module__ = __name__

#: ``output_names(paths)``: the output folder names ``parse3d layout`` gives ``paths`` (stems, ``-2``, ``-3``...).
output_names = _infer.output_names

__all__ = ["LayoutModel", "output_names"]
