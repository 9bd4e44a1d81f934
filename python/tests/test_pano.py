"""Tests of parse3d.pano (panorama projections)."""

import numpy as np
import pytest

from parse3d import pano


def smooth_pano(h=128, w=256):
    j, i = np.mgrid[0:h, 0:w]
    lon = ((i + 0.5) / w - 0.5) * 2 * np.pi
    lat = (0.5 - (j + 0.5) / h) * np.pi
    x, y, z = np.cos(lat) * np.sin(lon), np.cos(lat) * np.cos(lon), np.sin(lat)
    return np.stack([0.5 + 0.4 * x, 0.5 + 0.3 * y * z, 0.5 + 0.4 * z], -1).astype(np.float32)


def column_pano(h=128, w=256):
    return np.tile(np.arange(w, dtype=np.float32), (h, 1))


def test_e2p_yaw_90_centre_is_column_three_quarters():
    img = column_pano()
    view = pano.e2p(img, 90.0, 90.0, 0.0, (65, 65))
    assert view.shape == (65, 65) and view.dtype == np.float32
    assert abs(view[32, 32] - (0.75 * 256 - 0.5)) < 1e-3
    assert view[32, 40] > view[32, 32]


def test_e2p_keeps_dtype_and_channels():
    img = (smooth_pano() * 255).astype(np.uint8)
    view = pano.e2p(img, 70.0, -30.0, 10.0, (40, 60), roll_deg=15.0)
    assert view.shape == (40, 60, 3) and view.dtype == np.uint8


def test_p2e_round_trip_on_covered_pixels():
    img = smooth_pano()
    view = pano.e2p(img, 80.0, 20.0, -15.0, (96, 96))
    back, mask = pano.p2e(view, 80.0, 20.0, -15.0, (128, 256))
    assert mask.shape == (128, 256) and mask.dtype == np.uint8
    covered = mask == 255
    assert covered.sum() > 1000 and (~covered).sum() > 1000
    assert np.abs(back[covered] - img[covered]).mean() < 3e-3
    assert np.all(back[~covered] == 0)


def test_rotate_and_back():
    img = smooth_pano()
    c, s = np.cos(0.7), np.sin(0.7)
    r = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    turned = pano.rotate(img, r)
    back = pano.rotate(turned, r.T)
    assert np.abs(turned - img).mean() > 0.05
    assert np.abs(back[2:-2] - img[2:-2]).mean() < 2e-3
    np.testing.assert_allclose(pano.rotate(img, np.eye(3)), img, atol=1e-4)
    img8 = (img * 255).astype(np.uint8)
    assert np.array_equal(pano.rotate(img8, [[1, 0, 0], [0, 1, 0], [0, 0, 1]]), img8)


def test_cubemap_round_trip():
    img = smooth_pano()
    faces = pano.e2c(img, 64)
    assert len(faces) == 6 and all(f.shape == (64, 64, 3) for f in faces)
    # Up looks at the zenith (z = +1), where channel 2 is largest.
    assert faces[4][32, 32, 2] > 0.89 and faces[5][32, 32, 2] < 0.11
    back = pano.c2e(faces, (128, 256))
    assert np.abs(back - img).mean() < 2e-3


def test_coordinate_maps():
    w, h = 1024, 512
    px = np.array([[767.5, 255.5], [511.5, 255.5], [10.0, -0.5]])
    rays = pano.px_to_ray(px, (h, w))
    np.testing.assert_allclose(rays[0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rays[1], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rays[2][2], 1.0, atol=1e-12)
    np.testing.assert_allclose(pano.ray_to_px(rays[:2] * 3.0, (h, w)), px[:2], atol=1e-9)
    ll = pano.px_to_lonlat(px, (h, w))
    np.testing.assert_allclose(ll[0], [np.pi / 2, 0.0], atol=1e-12)
    np.testing.assert_allclose(pano.lonlat_to_px(ll, (h, w)), px, atol=1e-9)


def test_bad_input_raises_value_error():
    good = smooth_pano()
    with pytest.raises(ValueError, match="2:1"):
        pano.e2p(good[:, :200], 90.0, 0.0, 0.0, (32, 32))
    with pytest.raises(ValueError):
        pano.e2p(good, 180.0, 0.0, 0.0, (32, 32))
    with pytest.raises(ValueError):
        pano.e2p(good, 0.0, 0.0, 0.0, (32, 32))
    with pytest.raises(ValueError):
        pano.e2p(good, 90.0, 0.0, 0.0, (0, 32))
    nan = good.copy()
    nan[3, 4, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        pano.rotate(nan, np.eye(3))
    with pytest.raises(ValueError):
        pano.rotate(good, np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError):
        pano.rotate(good, np.eye(4))
    with pytest.raises(ValueError):
        pano.e2p(good.astype(np.float64), 90.0, 0.0, 0.0, (32, 32))
    with pytest.raises(ValueError):
        pano.e2p(np.zeros((2, 4, 3, 1), np.float32), 90.0, 0.0, 0.0, (32, 32))
    with pytest.raises(ValueError):
        pano.c2e(pano.e2c(good, 8)[:5], (64, 128))
    with pytest.raises(ValueError):
        pano.px_to_ray(np.zeros((3, 3)), (32, 64))


def test_images_may_be_given_as_files(tmp_path):
    from parse3d import io

    img = (smooth_pano() * 255).astype(np.uint8)
    path = tmp_path / "p.png"
    io.write_image(path, img)
    view = pano.e2p(img, 90.0, 10.0, 0.0, (32, 48))
    np.testing.assert_array_equal(pano.e2p(str(path), 90.0, 10.0, 0.0, (32, 48)), view)
    np.testing.assert_array_equal(pano.rotate(path, np.eye(3)), pano.rotate(img, np.eye(3)))
    assert [f.shape for f in pano.e2c(path, 8)] == [(8, 8, 3)] * 6
    with pytest.raises(OSError):
        pano.e2p(tmp_path / "missing.png", 90.0, 0.0, 0.0, (32, 32))
