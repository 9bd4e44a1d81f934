"""parse3d_train: training and ONNX export of parse3d's own layout networks.

Not part of the ``parse3d`` wheel's runtime: it needs PyTorch (``pip install "parse3d[train]"``, i.e. ``torch``
and ``onnx``), which parse3d itself never does. Modules:

- :mod:`parse3d_train.model`: the compact HorizonNet-style 1D network (model card in its docstring);
- :mod:`parse3d_train.dataset`: training pairs from parse3d's synthetic-room generator, tilted then aligned by parse3d;
- :mod:`parse3d_train.train`: the training loop (``python -m parse3d_train.train``);
- :mod:`parse3d_train.export`: ONNX export with the ``layout-1d`` contract in the metadata;
- :mod:`parse3d_train.evaluate`: accuracy of a model by ``parse3d eval-layout`` (synthetic and real panoramas);
- :mod:`parse3d_train.standin`: stand-ins with the I/O of HorizonNet's and LayoutNet's own exports;
- :mod:`parse3d_train.check_foreign`: those stand-ins through parse3d, compared with PyTorch;
- :mod:`parse3d_train.region_class`: the scene parser's region classifier (contract ``region-class``): crops of
  synthetic scenes, training, export (``python -m parse3d_train.region_class``);
- :mod:`parse3d_train.fixtures`: the tiny test models of ``crates/parse3d-infer/tests/fixtures`` (needs only ``onnx``).
"""

__all__ = ["check_foreign", "dataset", "evaluate", "export", "fixtures", "model", "region_class", "standin", "train"]
