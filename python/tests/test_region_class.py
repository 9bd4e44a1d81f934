"""The training crops of the region classifier (numpy only, no torch): the crop parse3d-scene's test compares with."""

import pathlib

import numpy as np

from parse3d_train.region_class import CHANNELS, MARGIN, crop, crop_box, height_map, write_crop_fixture

FIXTURE = pathlib.Path(__file__).resolve().parents[2] / "crates" / "parse3d-scene" / "src" / "classify" / "python_crop.npy"


def test_the_committed_crop_fixture_is_what_the_script_builds(tmp_path):
    out = tmp_path / "crop.npy"
    write_crop_fixture(str(out))
    np.testing.assert_array_equal(np.load(out), np.load(FIXTURE))


def test_crop_box_is_square_and_grown():
    mask = np.zeros((30, 40), dtype=bool)
    mask[3:7, 2:12] = True
    ox, oy, side = crop_box(mask)
    assert side == 10 * (1 + 2 * MARGIN)
    assert (ox + side / 2, oy + side / 2) == (7.0, 5.0)


def test_crop_channels():
    h, w = 30, 40
    rgb = np.full((h, w, 3), 255, dtype=np.uint8)
    depth = np.full((h, w), 2.0, dtype=np.float32)
    depth[:, :20] = 0.0
    camera = {"fx": 50.0, "fy": 50.0, "cx": 19.5, "cy": 14.5,
              "world_from_camera": [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 1.5], [0, 0, 0, 1]]}
    height = height_map(depth, camera)
    assert height[0, 30] > 1.5 > height[29, 30]
    assert height[0, 0] == 0.0
    mask = np.zeros((h, w), dtype=bool)
    mask[10:20, 15:25] = True
    c = crop(rgb, depth, height, mask, size=8)
    assert c.shape == (CHANNELS, 8, 8)
    assert np.all(c[:3] == 1.0)
    assert np.all((c[3] == 0.0) == (c[4] == 0.0))
    assert set(np.unique(c[5])) == {0.0, 1.0}
