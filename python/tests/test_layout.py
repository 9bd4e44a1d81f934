"""parse3d.layout: the metric Layout, its files, maps and meshes, metrics and fitters."""

import doctest
import inspect
import json
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

import parse3d
from parse3d import layout

SHARED = Path(os.environ.get("PARSE3D_SHARED_DATA", Path(__file__).resolve().parents[3] / "shared" / "data"))

# A 5 m x 4 m box room, camera off-centre (CONVENTIONS.md, "Room layout frame").
X0, X1, Y0, Y1 = -2.0, 3.0, -1.5, 2.5
CAMERA_H, CEILING_Z = 1.6, 1.2


def box_floor():
    # label_cor order = increasing panorama column = increasing longitude atan2(x, y).
    pts = np.array([[X0, Y0], [X0, Y1], [X1, Y1], [X1, Y0]])
    return pts[np.argsort(np.arctan2(pts[:, 0], pts[:, 1]))]


def box_layout():
    return layout.Layout(box_floor(), camera_height_m=CAMERA_H, ceiling_z_m=CEILING_Z)


def box_signals(w):
    """HorizonNet bon (2 x W) and cor (W) of the box room, computed in numpy."""
    lon = ((np.arange(w) + 0.5) / w - 0.5) * 2 * np.pi
    dx, dy = np.sin(lon), np.cos(lon)
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, X1 / dx, np.where(dx < 0, X0 / dx, np.inf))
        ty = np.where(dy > 0, Y1 / dy, np.where(dy < 0, Y0 / dy, np.inf))
    r = np.minimum(tx, ty)
    # bon: v = -lat, positive downward (CONVENTIONS.md, "HorizonNet bon").
    bon = np.stack([-np.arctan2(CEILING_Z, r), np.arctan2(CAMERA_H, r)]).astype(np.float32)
    floor = box_floor()
    corner_px = (np.arctan2(floor[:, 0], floor[:, 1]) / (2 * np.pi) + 0.5) * w - 0.5
    d = np.abs(np.arange(w)[:, None] - corner_px[None, :])
    d = np.minimum(d, w - d).min(axis=1)
    cor = (0.96**d).astype(np.float32)
    return bon, cor


def test_properties_of_a_box():
    room = box_layout()
    assert room.wall_count == 4
    assert room.floor_area_m2 == pytest.approx(20.0)
    assert room.room_height_m == pytest.approx(2.8)
    assert room.camera_height_m == CAMERA_H and room.ceiling_z_m == CEILING_Z
    assert sorted(room.wall_lengths_m) == pytest.approx([4.0, 4.0, 5.0, 5.0])
    assert room.floor_xy_m.shape == (4, 2) and room.floor_xy_m.dtype == np.float64
    assert "walls=4" in repr(room)
    assert isinstance(parse3d.layout.Layout, type)


def test_corners_round_trip():
    room = box_layout()
    corners = room.corners((512, 1024))
    assert corners.shape == (8, 2)
    # Ceiling corners above the horizon, floor corners below, in column order.
    assert (corners[0::2, 1] < 255.5).all() and (corners[1::2, 1] > 255.5).all()
    back = layout.Layout.from_corners(corners, (512, 1024), camera_height_m=CAMERA_H)
    np.testing.assert_allclose(back.floor_xy_m, room.floor_xy_m, atol=1e-9)
    assert back.ceiling_z_m == pytest.approx(CEILING_Z, abs=1e-9)
    np.testing.assert_allclose(back.corners((512, 1024)), corners, atol=1e-9)
    # The camera height sets the scale only.
    scaled = layout.Layout.from_corners(corners, (512, 1024), camera_height_m=2 * CAMERA_H)
    assert scaled.floor_area_m2 == pytest.approx(4 * room.floor_area_m2)


def test_evaluate_self_and_shifted():
    room = box_layout()
    m = layout.evaluate(room, room)
    assert m["iou3d"] == pytest.approx(100.0) and m["iou2d"] == pytest.approx(100.0)
    assert m["corner_error"] == pytest.approx(0.0, abs=1e-9) and m["pixel_error"] == pytest.approx(0.0, abs=1e-9)
    assert m["rmse"] == pytest.approx(0.0, abs=1e-6) and m["delta1"] == pytest.approx(1.0)
    assert m["pred_self_intersecting"] is False and m["gt_self_intersecting"] is False
    # Arrays and Layouts are interchangeable.
    assert layout.evaluate(room.corners(), room)["iou2d"] == pytest.approx(100.0)
    # The wall at x = 3 moved to x = 2.4: the floor plans' IoU is 17.6 / 20.
    floor = box_floor()
    floor[:, 0] = np.where(floor[:, 0] > 0, 2.4, floor[:, 0])
    smaller = layout.Layout(floor, CAMERA_H, CEILING_Z)
    assert layout.evaluate(smaller, room)["iou2d"] == pytest.approx(88.0, abs=0.5)


def test_fit_1d_recovers_a_box_room():
    bon, cor = box_signals(1024)
    for mode in ("auto", "cuboid", "general"):
        fit = layout.fit_1d(bon, cor, mode=mode, camera_height_m=CAMERA_H)
        assert isinstance(fit, layout.Layout)
        assert fit.wall_count == 4
        m = layout.evaluate(fit, box_layout())
        assert m["iou3d"] > 90.0, (mode, m)
        assert fit.floor_area_m2 == pytest.approx(20.0, rel=0.05)
    # cor given as 1 x W works too.
    assert layout.fit_1d(bon, cor[None, :]).wall_count == 4
    # float64 outputs (rounded to float32) give the same room; integer arrays are a ValueError.
    fit64 = layout.fit_1d(bon.astype(np.float64), cor.astype(np.float64))
    np.testing.assert_array_equal(fit64.floor_xy_m, layout.fit_1d(bon, cor).floor_xy_m)
    with pytest.raises(ValueError, match="bon: expected a numpy array of float32 or float64"):
        layout.fit_1d(bon.astype(np.int64), cor)


def test_fit_takes_the_networks_batched_outputs():
    bon, cor = box_signals(1024)
    plain = layout.fit_1d(bon, cor).floor_xy_m
    # The shapes LayoutModel.predict_raw returns: boundary [1, 2, W], corner [1, 1, W].
    np.testing.assert_array_equal(layout.fit_1d(bon[None], cor[None, None]).floor_xy_m, plain)
    np.testing.assert_array_equal(layout.fit_1d(bon[None], cor).floor_xy_m, plain)
    with pytest.raises(ValueError, match=r"bon: expected the outputs of one panorama .*\[2, 2, 1024\]"):
        layout.fit_1d(np.stack([bon, bon]), cor)
    with pytest.raises(ValueError, match=r"cor: .*\[3, 1, 1024\]"):
        layout.fit_1d(bon, np.stack([cor[None]] * 3))
    edges, corners = box_maps(64, 128)
    room = layout.fit_2d(edges, corners, mode="cuboid").floor_xy_m
    np.testing.assert_array_equal(layout.fit_2d(edges[None], corners[None, None], mode="cuboid").floor_xy_m, room)
    with pytest.raises(ValueError, match=r"edges: .*\[2, 3, 64, 128\]"):
        layout.fit_2d(np.stack([edges, edges]), corners)


def test_camera_height_is_a_deprecated_alias_of_camera_height_m():
    bon, cor = box_signals(1024)
    new = layout.fit_1d(bon, cor, camera_height_m=2 * CAMERA_H)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = layout.fit_1d(bon, cor, camera_height=2 * CAMERA_H)
    (w,) = caught
    assert w.category is DeprecationWarning and w.filename == __file__
    assert "'camera_height' is deprecated, use 'camera_height_m'" in str(w.message)
    assert old.camera_height_m == new.camera_height_m == 2 * CAMERA_H
    np.testing.assert_array_equal(old.floor_xy_m, new.floor_xy_m)
    # Positional calls are unaffected; both names at once is an error.
    assert layout.fit_1d(bon, cor, "auto", 2 * CAMERA_H).camera_height_m == 2 * CAMERA_H
    with pytest.raises(TypeError, match="both 'camera_height_m' and its deprecated alias 'camera_height'"):
        layout.fit_1d(bon, cor, camera_height=1.0, camera_height_m=1.0)
    # fit_2d passes the alias on too: the native check names the new keyword.
    edges, corners = np.zeros((3, 64, 128), np.float32), np.zeros((64, 128), np.float32)
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="camera_height_m"):
        layout.fit_2d(edges, corners, camera_height=-1.0)
    # The wrappers show the native signatures.
    for name in ("fit_1d", "fit_2d"):
        assert inspect.signature(getattr(layout, name)) == inspect.signature(getattr(parse3d._native.layout, name))


def box_maps(h, w):
    """LayoutNet-style (edges 3 x H x W, corners H x W) maps of the box room."""
    room = box_layout()
    labels = room.label_map((h, w))
    edges = np.zeros((3, h, w), np.float32)
    # Ceiling-wall and floor-wall boundaries from the label map's transitions.
    edges[1, 1:, :] = (labels[1:, :] != labels[:-1, :]) & (labels[:-1, :] == 0)
    edges[2, 1:, :] = (labels[1:, :] != labels[:-1, :]) & (labels[1:, :] == 2)
    corners = np.zeros((h, w), np.float32)
    for px, py in room.corners((h, w)):
        corners[int(round(py)) % h, int(round(px)) % w] = 1.0
    return edges, corners


def test_fit_2d_from_maps_built_from_the_box():
    h, w = 128, 256
    room = box_layout()
    edges, corners = box_maps(h, w)
    fit = layout.fit_2d(edges, corners, mode="cuboid", camera_height_m=CAMERA_H)
    assert fit.wall_count == 4
    assert layout.evaluate(fit, room, (h, w))["iou2d"] > 80.0


def test_maps_and_json():
    room = box_layout()
    depth = room.depth_map((64, 128))
    labels = room.label_map((64, 128))
    assert depth.shape == (64, 128) and depth.dtype == np.float32
    assert labels.shape == (64, 128) and labels.dtype == np.uint8
    assert (depth > 0).all() and np.isfinite(depth).all()
    assert labels[0].max() == 0 and labels[-1].min() == 2 and (labels == 1).any()
    # The nearest wall (y = -1.5, behind the camera at the image edges) is
    # 1.5 m away: the horizon rows' depth bottoms out there.
    horizon = depth[31:33]
    assert horizon.min() >= 1.5 - 1e-3 and horizon.min() == pytest.approx(1.5, abs=0.01)
    assert horizon[:, [0, -1]].max() == pytest.approx(1.5, abs=0.01)
    doc = json.loads(room.to_json())
    assert doc["floor_area_m2"] == pytest.approx(20.0)
    assert len(doc["uv"]) == 8 and doc["camera_height_m"] == CAMERA_H


def test_files(tmp_path):
    room = box_layout()
    p = tmp_path / "room.json"
    room.save_json(p)
    again = layout.Layout.from_file(p, camera_height_m=CAMERA_H)
    np.testing.assert_allclose(again.floor_xy_m, room.floor_xy_m, atol=1e-6)
    txt = tmp_path / "room.txt"
    np.savetxt(txt, room.corners(), fmt="%.6f")
    assert layout.Layout.from_file(txt).floor_area_m2 == pytest.approx(20.0, rel=1e-4)
    glb = tmp_path / "room.glb"
    room.save_glb(glb)
    assert glb.read_bytes()[:4] == b"glTF"
    tex = tmp_path / "tex.glb"
    room.save_glb(tex, np.full((32, 64, 3), 128, np.uint8))
    assert tex.read_bytes()[:4] == b"glTF" and tex.stat().st_size > glb.stat().st_size
    obj = tmp_path / "room.obj"
    room.save_obj(obj)
    assert b"\nf " in obj.read_bytes()


def test_bad_input_raises():
    with pytest.raises(ValueError):
        layout.Layout([[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(ValueError):
        layout.Layout([[0.0, 1.0], [1.0, np.nan], [1.0, 0.0]])
    with pytest.raises(ValueError):
        layout.Layout(np.zeros((4, 3)))
    with pytest.raises(ValueError):
        layout.Layout(box_floor(), camera_height_m=-1.0)
    with pytest.raises(ValueError):
        layout.Layout.from_corners(np.zeros((7, 2)))
    bon, cor = box_signals(256)
    with pytest.raises(ValueError):
        layout.fit_1d(bon[:1], cor)
    with pytest.raises(ValueError):
        layout.fit_1d(bon, cor[:-1])
    nan_bon = bon.copy()
    nan_bon[0, 3] = np.nan
    with pytest.raises(ValueError):
        layout.fit_1d(nan_bon, cor)
    with pytest.raises(ValueError):
        layout.fit_1d(bon, cor, mode="round")
    with pytest.raises(ValueError):
        layout.fit_2d(np.zeros((2, 64, 128), np.float32), np.zeros((64, 128), np.float32))
    with pytest.raises(ValueError):
        layout.evaluate(np.zeros((3, 2)), box_layout())
    with pytest.raises(ValueError):
        box_layout().save_glb("x.glb", np.zeros((8, 8), np.uint8))


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(OSError):
        layout.Layout.from_file(tmp_path / "missing.txt")
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    with pytest.raises(ValueError):
        layout.Layout.from_file(empty)
    with pytest.raises(OSError):
        box_layout().save_json(tmp_path / "no" / "such" / "dir" / "room.json")


def test_real_label_cor_files_survive_the_metric_round_trip():
    folder = SHARED / "layout" / "panocontext" / "test_label_cor"
    if not folder.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"shared data missing: {folder}")
        pytest.skip(f"shared data missing: {folder}")
    files = sorted(folder.glob("*.txt"))[:10]
    assert files
    for f in files:
        gt = np.loadtxt(f, ndmin=2)
        room = layout.Layout.from_file(f)
        assert room.wall_count == len(gt) // 2
        m = layout.evaluate(room, gt)
        # The floor corners are kept exactly; only the ceiling is averaged.
        assert m["iou2d"] > 99.0, (f.name, m)
        assert m["iou3d"] > 85.0, (f.name, m)


def test_module_doc_example_runs():
    result = doctest.testmod(layout)
    assert result.attempted > 0 and result.failed == 0
