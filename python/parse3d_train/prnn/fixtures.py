"""Tiny hand-written ``prnn-encoder`` / ``prnn-step`` graphs for parse3d-infer's tests (committed bytes).

``python -m parse3d_train.prnn.fixtures [OUT_DIR]`` (default ``crates/parse3d-infer/tests/fixtures``) writes:

- ``prnn_encoder.onnx``: ``feature[j] = mean(depth) * (j + 1) / 32``;
- ``prnn_step.onnx`` (hidden 4): ``pi = softmax(0.1 k prev[0])``, ``mu = prev[1]`` everywhere, ``sigma = 0.1``,
  ``rho = 0``, ``stop = sigmoid(10 prev[8] - 5)`` (so it stops after one primitive), ``rotation_axis = 0.25``,
  ``rotation = prev[0]``, ``symmetry = 0.75``, ``h_out = h + 1``, ``c_out = c - 1``;
- ``prnn_step_wrong_mu.onnx``: declares ``mu [1, 20, 3]`` (refused at load);
- ``prnn_step_raw_pi.onnx``: emits ``pi`` without the softmax (refused at run time).

The Rust tests check these closed forms, so no expected-output files are needed.
"""

from __future__ import annotations

import os
import sys
from typing import Dict, Optional, Sequence

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from ..fixtures import _model

HIDDEN = 4


def _f(name: str, values) -> onnx.TensorProto:
    return numpy_helper.from_array(np.asarray(values, np.float32), name)


def encoder() -> onnx.ModelProto:
    """The encoder fixture (module docs)."""
    x = helper.make_tensor_value_info("depth", TensorProto.FLOAT, [1, 1, 64, 64])
    y = helper.make_tensor_value_info("feature", TensorProto.FLOAT, [1, 32])
    inits = [_f("scale", (np.arange(32) + 1).reshape(1, 32) / 32.0), numpy_helper.from_array(np.array([1, 2, 3], np.int64), "axes")]
    nodes = [
        helper.make_node("ReduceMean", ["depth", "axes"], ["m"], keepdims=0),
        helper.make_node("Mul", ["m", "scale"], ["feature"]),
    ]
    return _model(nodes, [x], [y], inits, {"parse3d.contract": "prnn-encoder"}, "prnn_encoder_fixture")


def step(mu_width: int = 2, softmax: bool = True, metadata: Optional[Dict[str, str]] = None) -> onnx.ModelProto:
    """The step fixture (module docs), or a broken variant."""
    s = [3, 1, HIDDEN]
    inputs = [
        helper.make_tensor_value_info("prev", TensorProto.FLOAT, [1, 9]),
        helper.make_tensor_value_info("feature", TensorProto.FLOAT, [1, 32]),
        helper.make_tensor_value_info("h", TensorProto.FLOAT, s),
        helper.make_tensor_value_info("c", TensorProto.FLOAT, s),
    ]
    shapes = {"pi": [1, 20], "mu": [1, 20, mu_width], "sigma": [1, 20, 2], "rho": [1, 20], "stop": [1, 1],
              "rotation_axis": [1, 1], "rotation": [1, 1], "symmetry": [1, 1], "h_out": s, "c_out": s}
    outputs = [helper.make_tensor_value_info(n, TensorProto.FLOAT, shp) for n, shp in shapes.items()]
    w_pi = np.zeros((9, 20), np.float32)
    w_pi[0] = 0.1 * np.arange(20)
    w_mu = np.zeros((9, 40), np.float32)
    w_mu[1] = 1.0
    w_stop = np.zeros((9, 1), np.float32)
    w_stop[8] = 10.0
    w_rot = np.zeros((9, 1), np.float32)
    w_rot[0] = 1.0
    inits = [
        _f("w_pi", w_pi), _f("w_mu", w_mu), _f("w_stop", w_stop), _f("w_rot", w_rot), _f("five", [[5.0]]),
        _f("zero", 0.0), _f("one", 1.0), _f("tenth", 0.1), _f("quarter", [[0.25]]), _f("threeq", [[0.75]]),
        numpy_helper.from_array(np.array([1, 20, 2], np.int64), "mu_shape"),
    ]
    pi_out = "pi_logits" if softmax else "pi"
    nodes = [
        helper.make_node("MatMul", ["prev", "w_pi"], [pi_out]),
        helper.make_node("MatMul", ["prev", "w_mu"], ["mu_flat"]),
        helper.make_node("Reshape", ["mu_flat", "mu_shape"], ["mu2"]),
        helper.make_node("Mul", ["mu2", "zero"], ["mu_zero"]),
        helper.make_node("Add", ["mu_zero", "tenth"], ["sigma"]),
        helper.make_node("MatMul", ["prev", "w_stop"], ["stop_raw"]),
        helper.make_node("Sub", ["stop_raw", "five"], ["stop_logit"]),
        helper.make_node("Sigmoid", ["stop_logit"], ["stop"]),
        helper.make_node("MatMul", ["prev", "w_rot"], ["rotation_raw"]),
        helper.make_node("Identity", ["quarter"], ["rotation_axis"]),
        helper.make_node("Identity", ["threeq"], ["symmetry"]),
        helper.make_node("Add", ["h", "one"], ["h_out"]),
        helper.make_node("Sub", ["c", "one"], ["c_out"]),
    ]
    if softmax:
        nodes.append(helper.make_node("Softmax", ["pi_logits"], ["pi"], axis=1))
    nodes.append(helper.make_node("Mul", ["pi", "zero"], ["rho"]))
    if mu_width == 2:
        nodes.append(helper.make_node("Identity", ["mu2"], ["mu"]))
    else:
        inits.append(_f("pad", np.zeros((1, 20, mu_width - 2), np.float32)))
        nodes.append(helper.make_node("Concat", ["mu2", "pad"], ["mu"], axis=2))
    # rotation = prev[0] + 0 * feature, so that the feature input is used.
    inits.append(_f("w_feat", np.zeros((32, 1), np.float32)))
    nodes.append(helper.make_node("MatMul", ["feature", "w_feat"], ["feat_zero"]))
    nodes.append(helper.make_node("Add", ["rotation_raw", "feat_zero"], ["rotation"]))
    meta = {"parse3d.contract": "prnn-step", "parse3d.hidden": str(HIDDEN)}
    meta.update(metadata or {})
    return _model(nodes, inputs, outputs, inits, meta, "prnn_step_fixture")


def write(out_dir: str) -> Sequence[str]:
    """Writes every fixture into ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    files = {
        "prnn_encoder.onnx": encoder(),
        "prnn_step.onnx": step(),
        "prnn_step_wrong_mu.onnx": step(mu_width=3),
        "prnn_step_raw_pi.onnx": step(softmax=False),
    }
    for name, model in files.items():
        onnx.save(model, os.path.join(out_dir, name))
    return [os.path.join(out_dir, n) for n in files]


def main(argv: Optional[Sequence[str]] = None) -> None:
    """``python -m parse3d_train.prnn.fixtures [OUT_DIR]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    here = os.path.dirname(os.path.abspath(__file__))
    out = args[0] if args else os.path.normpath(os.path.join(here, "..", "..", "..", "crates", "parse3d-infer", "tests", "fixtures"))
    for p in write(out):
        print(p)


if __name__ == "__main__":
    main()
