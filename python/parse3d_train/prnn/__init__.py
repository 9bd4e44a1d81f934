"""3D-PRNN (Zou et al., ICCV 2017; the seed's chapter 6) trained on CPU from parse3d's procedural furniture.

- :mod:`.data`: ground-truth cuboid sequences from furniture parts (sorted by height, one side of symmetric shapes,
  3 steps per primitive) and 64 x 64 depth maps from 5 views within 20 degrees of the equator;
- :mod:`.model`: the depth encoder (``prnn-encoder``) and the 3-layer LSTM step model with its mixture-density head
  (``prnn-step``), MODELS.md;
- :mod:`.train`: the losses of Eq. 6.9-6.12, a wall-clock budget with resumable checkpoints, the ONNX export with
  the contract metadata and the feature bank (``prnn-bank.json``);
- :mod:`.parsed`: the sequences of the seed's pipeline, every model parsed by ``parse3d fit-primitives``.
"""
