"""Tests of parse3d.pano.align (Manhattan alignment of panoramas)."""

import threading

import numpy as np
import pytest

from parse3d import pano


def box_room(h=256, w=512, yaw_deg=20.0):
    """A box room seen from inside, walls turned by ``yaw_deg``: faces shaded
    apart and a 0.5 m grid drawn on them, so lines run along all three axes."""
    j, i = np.mgrid[0:h, 0:w]
    lon = ((i + 0.5) / w - 0.5) * 2 * np.pi
    lat = (0.5 - (j + 0.5) / h) * np.pi
    d = np.stack([np.cos(lat) * np.sin(lon), np.cos(lat) * np.cos(lon), np.sin(lat)], -1)
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    room_from_cam = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    d = d @ room_from_cam.T
    lo, hi = np.array([-2.1, -3.3, -1.6]), np.array([2.7, 2.9, 1.3])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d > 0, hi / d, lo / d)
    axis = np.argmin(t, -1)
    tmin = np.min(t, -1)
    p = d * tmin[..., None]
    shade = np.array([90.0, 150.0, 200.0])[axis] + np.where(np.take_along_axis(d, axis[..., None], -1)[..., 0] > 0, 30, 0)
    grid = np.zeros((h, w), bool)
    for k in range(3):
        frac = np.abs(p[..., k] * 2 - np.round(p[..., k] * 2))
        grid |= (frac < 0.03) & (axis != k)
    img = np.where(grid, 30.0, shade)
    return np.repeat(img[..., None], 3, -1).astype(np.uint8)


def tilt(deg, axis):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = np.radians(deg)
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k


def angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(abs(np.dot(a, b)) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def test_recovers_the_up_of_a_tilted_room():
    room = box_room()
    t = tilt(12.0, [1.0, 0.4, 0.0])
    tilted = pano.rotate(room, t)
    aligned, rotation, vps = pano.align(tilted)
    assert aligned.shape == tilted.shape and aligned.dtype == np.uint8
    assert rotation.shape == (3, 3) and vps.shape == (3, 3)
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(rotation) > 0
    # The true up of the tilted room is t @ z; the vertical VP is it, pointing up.
    assert angle_deg(vps[0], t @ [0.0, 0.0, 1.0]) < 0.5
    assert vps[0][2] > 0
    # R maps the vanishing points to +z, +x, +y.
    assert np.allclose(rotation @ vps[0], [0, 0, 1], atol=1e-9)
    assert np.allclose(rotation @ vps[1], [1, 0, 0], atol=1e-9)
    assert np.allclose(rotation @ vps[2], [0, 1, 0], atol=1e-9)
    # The room's x axis, seen from the untilted camera, is the first row of
    # room_from_cam (yaw 20°); after alignment it must be parallel to x or y.
    c, s = np.cos(np.radians(20.0)), np.sin(np.radians(20.0))
    wall = rotation @ t @ np.array([c, s, 0.0])
    assert min(angle_deg(wall, [1, 0, 0]), angle_deg(wall, [0, 1, 0])) < 1.0


def test_line_map_and_determinism():
    room = box_room(yaw_deg=0.0)
    a1 = pano.align(room, seed=5, line_map=True)
    a2 = pano.align(room, seed=5, line_map=True)
    assert len(a1) == 4
    line_map = a1[3]
    assert line_map.shape == (256, 512, 3) and line_map.dtype == np.uint8
    for ch in range(3):
        assert (line_map[..., ch] == 255).any(), f"channel {ch} is empty"
    for x, y in zip(a1, a2):
        np.testing.assert_array_equal(x, y)
    # An aligned room stays put: the rotation is (nearly) the identity.
    assert np.degrees(np.arccos((np.trace(a1[1]) - 1) / 2)) < 1.0


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="2:1"):
        pano.align(np.zeros((100, 100, 3), np.uint8))
    with pytest.raises(ValueError, match="no vanishing directions"):
        pano.align(np.zeros((128, 256, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        pano.align(np.zeros((128, 256, 3), np.float32))
    with pytest.raises(ValueError):
        pano.align(np.zeros((0, 0, 3), np.uint8))
    with pytest.raises(ValueError):
        pano.align(np.zeros((4, 8, 3, 2), np.uint8))


def test_concurrent_calls_agree():
    """align releases the GIL; calls from two threads run and agree."""
    room = box_room()
    results = []
    threads = [threading.Thread(target=lambda: results.append(pano.align(room)[1])) for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(results) == 2
    np.testing.assert_array_equal(results[0], results[1])


def test_align_takes_an_image_file(tmp_path):
    from parse3d import io

    room = box_room(yaw_deg=0.0)
    io.write_image(tmp_path / "room.png", room)
    by_path = pano.align(tmp_path / "room.png", seed=5)
    for x, y in zip(by_path, pano.align(room, seed=5)):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(OSError):
        pano.align(tmp_path / "missing.png")
