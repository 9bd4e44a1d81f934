"""The training data of the bundled model: labels carried through parse3d's own alignment (numpy only, no torch)."""

import math

import numpy as np

from parse3d_train.dataset import aligned_room, targets_from_corners


def _wall_angles_deg(corners, w=1024, h=512):
    floor = corners[1::2]
    lon = ((floor[:, 0] + 0.5) / w - 0.5) * 2 * math.pi
    lat = (0.5 - (floor[:, 1] + 0.5) / h) * math.pi
    dist = 1.0 / np.tan(-lat)
    xy = np.stack([dist * np.sin(lon), dist * np.cos(lon)], axis=1)
    d = np.roll(xy, -1, axis=0) - xy
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 90.0
    return np.minimum(ang, 90.0 - ang), np.hypot(d[:, 0], d[:, 1])


def test_labels_follow_the_alignment_of_a_tilted_room():
    # A tilted, yawed synthetic room: after parse3d's alignment its walls lie along the axes, so the carried
    # ground-truth corners must give axis-parallel walls (a transposed or missing rotation would not).
    for seed in (3, 11):
        out = aligned_room(seed, max_tilt_deg=10.0)
        assert out is not None
        aligned, corners = out
        assert aligned.shape == (512, 1024, 3) and aligned.dtype == np.uint8
        off, length = _wall_angles_deg(corners)
        assert np.all(off[length > 0.3] < 1.0), off
        bon, cor = targets_from_corners(corners, 1024, 512)
        assert bon.shape == (2, 1024) and cor.shape == (1, 1024)
        assert np.all(bon[0] < 0) and np.all(bon[1] > 0)
        assert float(cor.max()) > 0.97 and float(cor.min()) > 0.0  # 0.96 ** (distance to a corner column)
