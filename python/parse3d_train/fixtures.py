"""Builds the tiny ONNX fixtures of ``crates/parse3d-infer/tests/fixtures`` and their expected outputs.

The fixtures are small hand-written graphs (a few kilobytes each) that have the inputs and outputs of parse3d's
model contracts (see MODELS.md). They are committed, so the Rust tests never need Python; run this script again
only to change them::

    python -m parse3d_train.fixtures [OUT_DIR]

Needs the ``onnx`` package (``pip install onnx``); with ``onnxruntime`` installed it also writes the outputs
Python's onnxruntime gives for a known input (``*.expected_<output>.npy``), which the Rust tests compare against.
The known input is ``x[0, c, h, w] = ((7c + 3h + 5w) mod 256) / 255``; ``known_input`` below and the Rust tests
build it the same way.
"""

from __future__ import annotations

import os
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 18
IR_VERSION = 8


def known_input(channels: int, height: int, width: int) -> np.ndarray:
    """The deterministic test input ``[1, C, H, W]`` described in the module docs."""
    c = np.arange(channels).reshape(-1, 1, 1)
    h = np.arange(height).reshape(1, -1, 1)
    w = np.arange(width).reshape(1, 1, -1)
    return (((7 * c + 3 * h + 5 * w) % 256) / 255.0).astype(np.float32)[None]


def _weights(name: str, shape: Sequence[int], seed: int) -> onnx.TensorProto:
    rng = np.random.default_rng(seed)
    return numpy_helper.from_array((rng.standard_normal(shape) * 0.5).astype(np.float32), name)


def _const(name: str, values, dtype=np.int64) -> onnx.TensorProto:
    return numpy_helper.from_array(np.asarray(values, dtype=dtype), name)


def _model(nodes, inputs, outputs, inits, metadata: Optional[Dict[str, str]], name: str) -> onnx.ModelProto:
    graph = helper.make_graph(nodes, name, inputs, outputs, initializer=inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="parse3d_train")
    model.ir_version = IR_VERSION
    if metadata:
        helper.set_model_props(model, metadata)
    onnx.checker.check_model(model)
    return model


def layout_1d(
    input_name: str = "image",
    bon_name: str = "boundary",
    cor_name: str = "corner",
    height: int = 512,
    width: int = 1024,
    batch="1",
    metadata: Optional[Dict[str, str]] = None,
) -> onnx.ModelProto:
    """A layout-1d model: mean over rows, a width-5 conv, boundaries squashed into the ceiling/floor ranges."""
    batch_dim = int(batch) if str(batch).isdigit() else batch
    x = helper.make_tensor_value_info(input_name, TensorProto.FLOAT, [batch_dim, 3, height, width])
    bon = helper.make_tensor_value_info(bon_name, TensorProto.FLOAT, [batch_dim, 2, width])
    cor = helper.make_tensor_value_info(cor_name, TensorProto.FLOAT, [batch_dim, 1, width])
    inits = [
        _weights("w1", [3, 3, 1, 5], 1),
        _weights("b1", [3], 2),
        _const("axes_h", [2]),
        _const("split", [2, 1]),
        _const("scale", np.array([-0.6, 0.6], np.float32).reshape(1, 2, 1), np.float32),
        _const("offset", np.array([-0.25, 0.25], np.float32).reshape(1, 2, 1), np.float32),
    ]
    nodes = [
        helper.make_node("ReduceMean", [input_name, "axes_h"], ["col"], keepdims=1),
        helper.make_node("Conv", ["col", "w1", "b1"], ["feat"], pads=[0, 2, 0, 2]),
        helper.make_node("Squeeze", ["feat", "axes_h"], ["feat1d"]),
        helper.make_node("Split", ["feat1d", "split"], ["bon_raw", cor_name], axis=1),
        helper.make_node("Sigmoid", ["bon_raw"], ["bon_sig"]),
        helper.make_node("Mul", ["bon_sig", "scale"], ["bon_scaled"]),
        helper.make_node("Add", ["bon_scaled", "offset"], [bon_name]),
    ]
    return _model(nodes, [x], [bon, cor], inits, metadata, "layout_1d_fixture")


def layout_2d(metadata: Optional[Dict[str, str]] = None, height: int = 512, width: int = 1024) -> onnx.ModelProto:
    """A layout-2d model: a 3x3 conv from 6 channels to 4, sigmoid, split into edges (3) and corners (1)."""
    x = helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 6, height, width])
    edges = helper.make_tensor_value_info("edges", TensorProto.FLOAT, [1, 3, height, width])
    corners = helper.make_tensor_value_info("corners", TensorProto.FLOAT, [1, 1, height, width])
    inits = [_weights("w", [4, 6, 3, 3], 3), _weights("b", [4], 4), _const("split", [3, 1])]
    nodes = [
        helper.make_node("Conv", ["image", "w", "b"], ["feat"], pads=[1, 1, 1, 1]),
        helper.make_node("Sigmoid", ["feat"], ["prob"]),
        helper.make_node("Split", ["prob", "split"], ["edges", "corners"], axis=1),
    ]
    return _model(nodes, [x], [edges, corners], inits, metadata, "layout_2d_fixture")


def layout_perspective(metadata: Optional[Dict[str, str]] = None) -> onnx.ModelProto:
    """A layout-perspective model with symbolic H and W: edges, 8 keypoint maps, 11 room-type probabilities."""
    x = helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "H", "W"])
    edges = helper.make_tensor_value_info("edges", TensorProto.FLOAT, [1, 3, "H", "W"])
    keypoints = helper.make_tensor_value_info("keypoints", TensorProto.FLOAT, [1, 8, "H", "W"])
    room = helper.make_tensor_value_info("room_type", TensorProto.FLOAT, [1, 11])
    inits = [
        _weights("w", [11, 3, 3, 3], 5),
        _weights("b", [11], 6),
        _weights("fc", [11, 11], 7),
        _const("split", [3, 8]),
        _const("axes_hw", [2, 3]),
    ]
    nodes = [
        helper.make_node("Conv", ["image", "w", "b"], ["feat"], pads=[1, 1, 1, 1]),
        helper.make_node("Sigmoid", ["feat"], ["prob"]),
        helper.make_node("Split", ["prob", "split"], ["edges", "keypoints"], axis=1),
        helper.make_node("ReduceMean", ["feat", "axes_hw"], ["pooled"], keepdims=0),
        helper.make_node("MatMul", ["pooled", "fc"], ["room_scores"]),
        helper.make_node("Softmax", ["room_scores"], ["room_type"], axis=1),
    ]
    return _model(nodes, [x], [edges, keypoints, room], inits, metadata, "layout_perspective_fixture")


LAYOUT_1D_META = {
    "parse3d.contract": "layout-1d",
    "parse3d.input": "image",
    "parse3d.outputs": "boundary=boundary,corner=corner",
    "parse3d.corner_output": "logits",
}


REGION_CLASS_META = {"parse3d.contract": "region-class", "parse3d.classes": "chair,table,bed"}


def region_class(metadata: Optional[Dict[str, str]] = None, classes: int = 3, broken: str = "") -> onnx.ModelProto:
    """Contract ``region-class``: crop ``[1, 6, 64, 64]`` -> mean per channel -> linear -> logits ``[1, classes + 1]``.

    ``broken="nan"`` takes the logarithm of a negative number (NaN logits at run time); ``broken="batch2"``
    concatenates the logits with themselves (a ``[2, C + 1]`` output behind a symbolic batch declaration).
    """
    n = classes + 1
    nodes = [
        helper.make_node("ReduceMean", ["crop", "axes"], ["pooled"], keepdims=0),
        helper.make_node("MatMul", ["pooled", "w"], ["mm"]),
        helper.make_node("Add", ["mm", "b"], ["logits" if not broken else "raw"]),
    ]
    inits = [_const("axes", [2, 3]), _weights("w", [6, n], 31), _weights("b", [n], 32)]
    if broken == "nan":
        nodes += [helper.make_node("Sub", ["raw", "big"], ["neg"]), helper.make_node("Log", ["neg"], ["logits"])]
        inits.append(numpy_helper.from_array(np.asarray([1000.0], dtype=np.float32), "big"))
    elif broken == "batch2":
        nodes.append(helper.make_node("Concat", ["raw", "raw"], ["logits"], axis=0))
    inputs = [helper.make_tensor_value_info("crop", TensorProto.FLOAT, [1, 6, 64, 64])]
    outputs = [helper.make_tensor_value_info("logits", TensorProto.FLOAT, ["batch" if broken else 1, n])]
    return _model(nodes, inputs, outputs, inits, metadata, "region_class")


def region_class_fixtures() -> Dict[str, onnx.ModelProto]:
    """The ``region-class`` fixtures by file name."""
    return {
        # The reference model: three classes, contract and class names in metadata.
        "region_class.onnx": region_class(metadata=REGION_CLASS_META),
        # Four class names for three classes: refused at load, both counts named.
        "region_class_wrong_classes.onnx": region_class(
            metadata={**REGION_CLASS_META, "parse3d.classes": "chair,table,bed,sofa"}),
        # Fits the contract as declared, but its logits are NaN at run time; declares a symbolic batch but gives
        # [2, 4], which ONNX Runtime infers at load.
        "region_class_nan.onnx": region_class(metadata=REGION_CLASS_META, broken="nan"),
        "region_class_batch2.onnx": region_class(metadata=REGION_CLASS_META, broken="batch2"),
    }


def fixtures() -> Dict[str, onnx.ModelProto]:
    """Every fixture by file name."""
    return {
        # The reference layout-1d model, contract fully declared in metadata.
        "layout1d.onnx": layout_1d(metadata=LAYOUT_1D_META),
        # As HorizonNet's torch.onnx.export writes it: input 'input', outputs 'bon'/'cor', symbolic batch,
        # no parse3d metadata at all.
        "horizonnet_export.onnx": layout_1d(input_name="input", bon_name="bon", cor_name="cor", batch="batch"),
        # Declares layout-1d but takes a 256x512 image: must be refused with both shapes named.
        "wrong_shape.onnx": layout_1d(height=256, width=512, metadata=LAYOUT_1D_META),
        # Declares an input name the graph does not have.
        "wrong_input_name.onnx": layout_1d(input_name="pixels", metadata=LAYOUT_1D_META),
        # Declares its corner output as probabilities although it emits logits (values outside [0, 1]).
        "false_probabilities.onnx": layout_1d(metadata={**LAYOUT_1D_META, "parse3d.corner_output": "probabilities"}),
        "layout2d.onnx": layout_2d(
            metadata={"parse3d.contract": "layout-2d", "parse3d.corner_output": "probabilities"}
        ),
        "perspective.onnx": layout_perspective(
            metadata={"parse3d.contract": "layout-perspective", "parse3d.corner_output": "probabilities"}
        ),
        **region_class_fixtures(),
    }


def write(out_dir: str) -> List[str]:
    """Writes every fixture (and, when onnxruntime is importable, expected outputs) into ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for name, model in fixtures().items():
        path = os.path.join(out_dir, name)
        onnx.save(model, path)
        written.append(path)
    try:
        import onnxruntime as ort
    except ImportError:
        print("onnxruntime not installed: expected outputs not written", file=sys.stderr)
        return written
    for name in ["layout1d.onnx", "layout2d.onnx", "region_class.onnx"]:
        path = os.path.join(out_dir, name)
        sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        inp = sess.get_inputs()[0]
        x = known_input(inp.shape[1], inp.shape[2], inp.shape[3])
        outs = sess.run(None, {inp.name: x})
        for meta, value in zip(sess.get_outputs(), outs):
            if name == "layout2d.onnx":
                # Keep the committed file small: the first row and the first column of every map.
                for part, sl in [("row0", value[0, :, 0, :]), ("col0", value[0, :, :, 0])]:
                    npy = os.path.join(out_dir, f"{name[:-5]}.expected_{meta.name}_{part}.npy")
                    np.save(npy, np.ascontiguousarray(sl))
                    written.append(npy)
            else:
                npy = os.path.join(out_dir, f"{name[:-5]}.expected_{meta.name}.npy")
                np.save(npy, value)
                written.append(npy)
    return written


def main(argv: Optional[Sequence[str]] = None) -> None:
    """Command-line entry point: ``python -m parse3d_train.fixtures [OUT_DIR]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    here = os.path.dirname(os.path.abspath(__file__))
    default = os.path.join(here, "..", "..", "crates", "parse3d-infer", "tests", "fixtures")
    out = args[0] if args else os.path.normpath(default)
    for path in write(out):
        print(path)


if __name__ == "__main__":
    main()
