"""Tests of parse3d.synth: determinism, shapes, ground-truth consistency, errors."""

import numpy as np
import pytest

import parse3d
from parse3d import synth


def test_room_is_deterministic_and_shaped():
    a = synth.room(3, width=128, min_walls=6, max_walls=6, max_tilt_deg=5.0, supersample=False)
    b = synth.room(3, width=128, min_walls=6, max_walls=6, max_tilt_deg=5.0, supersample=False)
    assert a["image"].shape == (64, 128, 3) and a["image"].dtype == np.uint8
    assert np.array_equal(a["image"], b["image"])
    assert a["corners"].shape == (12, 2)
    assert a["floor_xy_m"].shape == (6, 2)
    assert len(a["occluded"]) == 6
    assert 0.0 <= a["tilt_deg"] <= 5.0
    c = synth.room(4, width=128, supersample=False)
    assert not np.array_equal(a["image"], c["image"])


def test_rotation_is_orthonormal_and_corners_share_columns():
    r = synth.room(5, width=256, max_tilt_deg=10.0, min_tilt_deg=10.0)
    rot = r["aligned_from_input"]
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(rot), 1.0)
    lvl = r["level_from_input"]
    assert np.isclose(np.degrees(np.arccos(lvl[2, 2])), 10.0, atol=1e-9)
    corners = r["corners"]
    assert np.array_equal(corners[0::2, 0], corners[1::2, 0])
    assert np.all(corners[0::2, 1] < 64) and np.all(corners[1::2, 1] > 64)


def test_distance_map_sees_the_floor_below():
    r = synth.room(6, width=64, supersample=False, distance=True)
    d = r["distance_m"]
    assert d.shape == (32, 64) and d.dtype == np.float32
    # The bottom row looks almost straight down at the floor.
    assert np.allclose(d[-1], r["camera_height_m"], rtol=0.01)


@pytest.mark.parametrize(
    "kwargs",
    [dict(width=101), dict(min_walls=5), dict(min_walls=8, max_walls=6), dict(max_tilt_deg=90.0), dict(furniture=99)],
)
def test_bad_options_raise_value_error(kwargs):
    with pytest.raises(ValueError):
        synth.room(0, **kwargs)


def test_exported_from_package():
    assert parse3d.synth.room is synth.room


def test_realistic_look_keeps_the_layout_and_changes_the_picture():
    plain = synth.room(5, width=256, furniture=6)
    real = synth.room(5, width=256, furniture=6, realistic=True)
    np.testing.assert_array_equal(plain["corners"], real["corners"])
    assert plain["camera_height_m"] == real["camera_height_m"]
    assert not np.array_equal(plain["image"], real["image"])
    np.testing.assert_array_equal(real["image"], synth.room(5, width=256, furniture=6, realistic=True)["image"])
