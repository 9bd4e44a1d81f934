"""Tests of parse3d.primitives: cuboids of two slabs, determinism, errors."""

import pathlib

import numpy as np
import pytest

from parse3d import primitives


def _slabs():
    g = np.arange(30) * 0.02
    seat = np.stack(np.meshgrid(g, g, np.arange(3) * 0.02, indexing="ij"), -1).reshape(-1, 3)
    back = np.stack(np.meshgrid(g, 0.6 + np.arange(3) * 0.02, g, indexing="ij"), -1).reshape(-1, 3)
    return np.concatenate([seat, back]).astype(np.float32)


def test_fit_explains_the_slabs_and_is_deterministic():
    pts = _slabs()
    a = primitives.fit(pts, seed=3)
    b = primitives.fit(pts.astype(np.float64), seed=3)
    m = a["size"].shape[0]
    assert m >= 2 and a["centre"].shape == (m, 3) and a["rotation"].shape == (m, 3, 3)
    for r in a["rotation"]:
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert a["assignment"].shape == (len(pts),)
    assert a["coverage"] > 0.85
    assert np.array_equal(a["assignment"], b["assignment"])
    assert (a["assignment"] >= 0).sum() == a["points"].sum()


def test_tightening_to_layers_only_takes_faces_in():
    pts = _slabs()
    # Leg ends under the seat slab, within half a working voxel of it.
    legs = np.array([[x, y, -0.01] for x in (0.0, 0.58) for y in (0.0, 0.4)], np.float32)
    pts = np.concatenate([pts, legs])
    a = primitives.fit(pts, seed=3)
    b = primitives.fit(pts, seed=3, tighten_to_layers=True)
    assert a["size"].shape == b["size"].shape
    assert np.all(b["size"] <= a["size"] + 1e-9)
    assert b["size"].min() > 0.0


def test_bad_clouds_raise_value_error():
    with pytest.raises(ValueError):
        primitives.fit(np.zeros((0, 3), np.float32))
    with pytest.raises(ValueError):
        primitives.fit(np.zeros((1, 3), np.float32))
    with pytest.raises(ValueError):
        primitives.fit(np.array([[0, 0, 0], [np.nan, 0, 0]], np.float32))
    with pytest.raises(ValueError):
        primitives.fit(np.zeros((5, 2), np.float32))


MODELS = pathlib.Path(__file__).resolve().parents[2] / "assets" / "models"


def _box_depth():
    depth = np.zeros((60, 80), np.float32)
    depth[15:45, 10:70] = 1.5 + 0.001 * np.arange(10, 70)
    return depth


def test_from_depth_gives_cuboids_deterministically_and_the_nearest_baseline():
    enc, step = MODELS / "prnn-encoder.onnx", MODELS / "prnn-step.onnx"
    a = primitives.from_depth(_box_depth(), encoder=enc, step=step, seed=3)
    b = primitives.from_depth(_box_depth(), encoder=enc, step=step, seed=3)
    m = a["size"].shape[0]
    assert m >= 1 and a["centre"].shape == (m, 3) and a["rotation"].shape == (m, 3, 3)
    assert np.array_equal(a["size"], b["size"]) and np.array_equal(a["centre"], b["centre"])
    assert (a["size"] > 0).all() and a["steps"] >= 3
    near = primitives.from_depth(_box_depth(), encoder=enc, step=step, nearest=True)
    assert near["nearest_training_entry"] >= 0
    cam = {"fx": 60.0, "fy": 60.0, "cx": 39.5, "cy": 29.5}
    seen = primitives.from_depth(_box_depth(), camera=cam, encoder=enc, step=step)
    assert seen["size"].shape[0] >= 1


def test_from_depth_bad_inputs():
    enc, step = MODELS / "prnn-encoder.onnx", MODELS / "prnn-step.onnx"
    with pytest.raises(ValueError, match="no foreground"):
        primitives.from_depth(np.zeros((20, 20), np.float32), encoder=enc, step=step)
    with pytest.raises(ValueError, match="both"):
        primitives.from_depth(_box_depth(), encoder=enc)
    with pytest.raises(ValueError, match="fx"):
        primitives.from_depth(_box_depth(), camera={"fy": 1.0, "cx": 0.0, "cy": 0.0}, encoder=enc, step=step)
    with pytest.raises(OSError):
        primitives.from_depth(_box_depth(), encoder=MODELS / "missing.onnx", step=step)
