"""parse3d.io: images read and written through parse3d's own image loader."""

import numpy as np
import pytest

from parse3d import io

SAMPLE = __import__("pathlib").Path(__file__).resolve().parents[2] / "assets" / "samples" / "room.png"


def test_round_trip_of_every_layout(tmp_path):
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (6, 8, 3), dtype=np.uint8)
    io.write_image(tmp_path / "rgb.png", rgb)
    back = io.read_image(tmp_path / "rgb.png")
    assert back.shape == (6, 8, 3) and back.dtype == np.uint8
    np.testing.assert_array_equal(back, rgb)
    # Grey and RGBA files come back as RGB; float32 in [0, 1] is written as 8 bits.
    grey = rng.integers(0, 256, (6, 8), dtype=np.uint8)
    io.write_image(str(tmp_path / "grey.png"), grey)
    np.testing.assert_array_equal(io.read_image(tmp_path / "grey.png"), np.repeat(grey[..., None], 3, -1))
    rgba = rng.integers(0, 256, (6, 8, 4), dtype=np.uint8)
    io.write_image(tmp_path / "rgba.png", rgba)
    np.testing.assert_array_equal(io.read_image(tmp_path / "rgba.png"), rgba[..., :3])
    io.write_image(tmp_path / "f.png", rgb.astype(np.float32) / 255.0)
    np.testing.assert_array_equal(io.read_image(tmp_path / "f.png"), rgb)


def test_reads_the_bundled_sample():
    img = io.read_image(SAMPLE)
    assert img.shape == (512, 1024, 3) and img.dtype == np.uint8 and img.std() > 10


def test_bad_input(tmp_path):
    img = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(OSError):
        io.read_image(tmp_path / "missing.png")
    (tmp_path / "bad.png").write_bytes(b"not an image")
    with pytest.raises(ValueError, match="PNG or JPEG"):
        io.read_image(tmp_path / "bad.png")
    with pytest.raises(ValueError, match=".png"):
        io.write_image(tmp_path / "x.jpg", img)
    with pytest.raises(ValueError, match="shape"):
        io.write_image(tmp_path / "x.png", np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(ValueError, match="dtype"):
        io.write_image(tmp_path / "x.png", np.zeros((4, 4, 3), np.int32))
    with pytest.raises(ValueError, match="non-finite"):
        io.write_image(tmp_path / "x.png", np.full((4, 4, 3), np.nan, np.float32))
    with pytest.raises(OSError):
        io.write_image(tmp_path / "no" / "such" / "x.png", img)
