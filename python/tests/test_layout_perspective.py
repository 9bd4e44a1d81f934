"""parse3d.layout perspective: fit_perspective, perspective_segmentation and evaluate_perspective (LSUN)."""

import numpy as np
import pytest

from parse3d import layout

W, H = 100, 80
# LSUN type 0: the front wall's corners (30, 20), (30, 60), (70, 60), (70, 20) and
# the rays from them to the border, in the type's keypoint order (channels 0-7).
TYPE0 = np.array(
    [[30.0, 20.0], [0.0, 5.0], [30.0, 60.0], [0.0, 79.0], [70.0, 60.0], [99.0, 70.0], [70.0, 20.0], [99.0, 0.0]]
)
FLOOR, FRONT, RIGHT, LEFT, CEILING = 1, 2, 3, 4, 5


def heads(points, room_type, sigma=2.0, channels=range(8)):
    """LayoutNet-style outputs: Gaussian keypoint maps, empty edges, one-hot-ish scores."""
    y, x = np.mgrid[0:H, 0:W]
    kp = np.zeros((8, H, W), np.float32)
    for ch, (px, py) in zip(channels, points):
        kp[ch] = np.exp(-((x - px) ** 2 + (y - py) ** 2) / (2 * sigma**2))
    scores = np.full(11, 0.01, np.float32)
    scores[room_type] = 0.9
    return np.zeros((3, H, W), np.float32), kp, scores


def test_fit_recovers_a_type0_layout():
    edges, kp, scores = heads(TYPE0, 0)
    fit = layout.fit_perspective(edges, kp, scores)
    assert fit["room_type"] == 0
    assert fit["room_type_score"] == pytest.approx(0.9)
    assert fit["keypoints"].shape == (8, 2) and fit["keypoints"].dtype == np.float64
    np.testing.assert_allclose(fit["keypoints"], TYPE0, atol=0.05)
    seg = fit["segmentation"]
    assert seg.shape == (H, W) and seg.dtype == np.uint8
    assert set(np.unique(seg)) == {FLOOR, FRONT, RIGHT, LEFT, CEILING}
    assert (seg == FRONT).sum() == 40 * 40
    assert seg[40, 50] == FRONT and seg[5, 50] == CEILING and seg[75, 50] == FLOOR
    assert seg[40, 5] == LEFT and seg[40, 95] == RIGHT
    np.testing.assert_array_equal(layout.perspective_segmentation(0, fit["keypoints"], (H, W)), seg)


def test_forced_room_type_reads_its_channels():
    # Type 9 (floor below the front wall) reads channels 2 and 4.
    edges, kp, scores = heads([[0.0, 50.0], [99.0, 60.0]], 0, channels=[2, 4])
    fit = layout.fit_perspective(edges, kp, scores, room_type=9)
    assert fit["room_type"] == 9
    np.testing.assert_allclose(fit["keypoints"], [[0.0, 50.0], [99.0, 60.0]], atol=0.05)
    seg = fit["segmentation"]
    assert seg[10, 50] == FRONT and seg[79, 50] == FLOOR


def test_evaluate_perspective():
    seg = layout.perspective_segmentation(0, TYPE0, (H, W))
    m = layout.evaluate_perspective(TYPE0, 0, seg, TYPE0, 0, seg)
    assert m == {"keypoint_error": 0.0, "pixel_error": 0.0, "semantic_pixel_error": 0.0, "same_type": True}
    # Relabelled surfaces: the toolkit's matched pixel error ignores label values.
    relabelled = np.where(seg == FRONT, CEILING, np.where(seg == CEILING, FRONT, seg)).astype(np.uint8)
    m = layout.evaluate_perspective(TYPE0, 0, relabelled, TYPE0, 0, seg)
    assert m["pixel_error"] == 0.0 and m["semantic_pixel_error"] > 10.0
    # Shifted keypoints: mean distance 3 px over the 128.06 px diagonal.
    m = layout.evaluate_perspective(TYPE0 + [0.0, 3.0], 0, seg, TYPE0, 0, seg)
    assert m["keypoint_error"] == pytest.approx(100 * 3 / np.hypot(W, H))
    # Another type: 2 keypoints against 8 costs 1/3 for each missing one.
    seg9 = layout.perspective_segmentation(9, [[0.0, 60.0], [99.0, 70.0]], (H, W))
    m = layout.evaluate_perspective([[0.0, 79.0], [99.0, 70.0]], 9, seg9, TYPE0, 0, seg)
    assert m["same_type"] is False
    assert m["keypoint_error"] == pytest.approx(100 * (0 / np.hypot(W, H) + 6 / 3) / 8)


def test_bad_input_raises_value_error():
    edges, kp, scores = heads(TYPE0, 0)
    with pytest.raises(ValueError, match="edges"):
        layout.fit_perspective(edges[:2], kp, scores)
    with pytest.raises(ValueError, match="keypoints"):
        layout.fit_perspective(edges, kp[:, :-1], scores)
    with pytest.raises(ValueError, match="room type scores"):
        layout.fit_perspective(edges, kp, scores[:10])
    bad = kp.copy()
    bad[3, 4, 5] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        layout.fit_perspective(edges, bad, scores)
    with pytest.raises(ValueError, match="no keypoint evidence for keypoint 0 of room type 0"):
        layout.fit_perspective(edges, np.zeros_like(kp), scores)
    with pytest.raises(ValueError, match="room type"):
        layout.fit_perspective(edges, kp, scores, room_type=11)
    with pytest.raises(ValueError):
        layout.fit_perspective(np.zeros((3, 0, 0), np.float32), np.zeros((8, 0, 0), np.float32), scores)
    seg = layout.perspective_segmentation(0, TYPE0, (H, W))
    with pytest.raises(ValueError, match="gt_segmentation"):
        layout.evaluate_perspective(TYPE0, 0, seg, TYPE0, 0, seg[None])
    with pytest.raises(ValueError):
        layout.evaluate_perspective(TYPE0, 0, seg[:10], TYPE0, 0, seg)
    with pytest.raises(ValueError):
        layout.perspective_segmentation(0, TYPE0[:3], (H, W))


def test_float64_maps_fit_like_float32_and_other_dtypes_are_value_errors():
    edges, kp, scores = heads(TYPE0, 0)
    fit32 = layout.fit_perspective(edges, kp, scores)
    fit64 = layout.fit_perspective(edges.astype(np.float64), kp.astype(np.float64), scores.astype(np.float64))
    assert fit64["room_type"] == fit32["room_type"]
    np.testing.assert_array_equal(fit64["keypoints"], fit32["keypoints"])
    np.testing.assert_array_equal(fit64["segmentation"], fit32["segmentation"])
    with pytest.raises(ValueError, match="keypoints: expected a numpy array of float32 or float64"):
        layout.fit_perspective(edges, kp.astype(np.int32), scores)
    with pytest.raises(ValueError, match="room type"):
        layout.fit_perspective(edges, kp, scores, room_type=-1)
    with pytest.raises(ValueError, match="room type"):
        layout.perspective_segmentation(-3, TYPE0, (H, W))
