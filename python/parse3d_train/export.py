"""ONNX export of a layout-1d network with parse3d's contract in the model metadata (MODELS.md).

``python -m parse3d_train.export CHECKPOINT OUT.onnx`` exports a :class:`~parse3d_train.model.CompactHorizonNet`
checkpoint written by :mod:`parse3d_train.train`; :func:`export_layout_1d` exports any module with the same I/O.
"""

from __future__ import annotations

import argparse
from typing import Dict, Optional

LAYOUT_1D_METADATA = {
    "parse3d.contract": "layout-1d",
    "parse3d.input": "image",
    "parse3d.outputs": "boundary=boundary,corner=corner",
    "parse3d.corner_output": "logits",
}


def add_metadata(path: str, metadata: Dict[str, str]) -> None:
    """Writes ``metadata`` into the ``metadata_props`` of the ONNX file at ``path`` (in place)."""
    import onnx
    from onnx import helper

    model = onnx.load(path)
    existing = {p.key: p.value for p in model.metadata_props}
    existing.update(metadata)
    del model.metadata_props[:]
    helper.set_model_props(model, existing)
    onnx.checker.check_model(model)
    onnx.save(model, path)


def export_layout_1d(module, path: str, opset: int = 17, metadata: Optional[Dict[str, str]] = None,
                     input_name: str = "image", output_names=("boundary", "corner")) -> None:
    """Exports ``module`` (``[1, 3, 512, 1024]`` -> ``([1, 2, 1024], [1, 1, 1024])``) to ``path``."""
    import torch

    module.eval()
    dummy = torch.rand(1, 3, 512, 1024)
    torch.onnx.export(module, (dummy,), path, input_names=[input_name], output_names=list(output_names),
                      opset_version=opset, dynamo=False)
    if metadata is None:
        metadata = LAYOUT_1D_METADATA
    if metadata:
        add_metadata(path, metadata)


def main(argv=None) -> None:
    """``python -m parse3d_train.export CHECKPOINT OUT.onnx``."""
    import torch

    from .model import CompactHorizonNet

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("checkpoint")
    ap.add_argument("output")
    ap.add_argument("--opset", type=int, default=17)
    args = ap.parse_args(argv)
    net = CompactHorizonNet()
    state = torch.load(args.checkpoint, map_location="cpu")
    net.load_state_dict(state["model"] if "model" in state else state)
    export_layout_1d(net, args.output, opset=args.opset)
    print(args.output)


if __name__ == "__main__":
    main()
