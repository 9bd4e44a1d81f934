"""Layout networks (ONNX, run by ONNX Runtime inside parse3d's Rust core).

``LayoutModel(path=None, contract=None, threads=None)`` loads a model, checks it against its contract (see
MODELS.md) and runs the layout pipeline: ``predict(image)`` returns the fitted room as a dict in parse3d's layout
JSON (metric floor polygon in the room layout frame of CONVENTIONS.md, heights, HorizonNet ``z0``/``z1``/``uv``
for the aligned panorama); ``predict_raw(image)`` returns the network outputs by contract role. Images are
``H x W x 3`` numpy arrays (``uint8``, or ``float32`` in [0, 1]) or file paths. The GIL is released while the
network runs.

ONNX Runtime is loaded from ``ORT_DYLIB_PATH`` or ``PARSE3D_ORT_LIB``, else from the ``onnxruntime`` wheel of
a ``.venv`` (``pip install "onnxruntime>=1.31"``).
"""

from ._native import infer as _infer

LayoutModel = _infer.LayoutModel

__all__ = ["LayoutModel"]
