"""Times py360convert against parse3d.pano on the same inputs, in one run.

Usage: python benches/compare_py360.py [--repeat N]

Installs py360convert from PyPI (through this interpreter's pip) when it is
missing. Prints the median time of each and the ratio; the outputs are also
compared (py360convert's field of view spans the outer pixel centres, ours the
outer pixel edges, see CONVENTIONS.md; the script converts between the two).
"""

import argparse
import importlib
import math
import statistics
import subprocess
import sys
import time

import numpy as np


def ensure_py360convert():
    try:
        return importlib.import_module("py360convert")
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "py360convert"])
        return importlib.import_module("py360convert")


def median_s(fn, repeat):
    fn()  # warm caches (py360convert memoises its sampling grids; both get one warm-up)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def test_panorama(h=512, w=1024):
    rng = np.random.default_rng(0)
    j, i = np.mgrid[0:h, 0:w]
    base = (np.sin(i / 17.0) * np.cos(j / 11.0) * 100 + 128).astype(np.float32)
    noise = rng.integers(0, 40, size=(h, w, 3))
    return np.clip(base[..., None] + noise, 0, 255).astype(np.uint8)


def smooth_panorama(h=512, w=1024):
    """A float32 panorama that is a smooth function of the ray (see CONVENTIONS.md)."""
    j, i = np.mgrid[0:h, 0:w]
    lon = ((i + 0.5) / w - 0.5) * 2 * np.pi
    lat = (0.5 - (j + 0.5) / h) * np.pi
    x, y, z = np.cos(lat) * np.sin(lon), np.cos(lat) * np.cos(lon), np.sin(lat)
    return np.stack([0.5 + 0.4 * x, 0.5 + 0.4 * y, 0.5 + 0.4 * z], -1).astype(np.float32)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    py360 = ensure_py360convert()
    from parse3d import pano

    img = test_panorama()
    fov, yaw, pitch, roll, hw = 90.0, 30.0, -10.0, 5.0, (512, 512)
    fov_edge = math.degrees(2 * math.atan(math.tan(math.radians(fov) / 2) * hw[1] / (hw[1] - 1)))

    theirs = py360.e2p(img, fov, yaw, pitch, hw, in_rot_deg=roll)
    ours = pano.e2p(img, fov_edge, yaw, pitch, hw, roll_deg=roll)
    diff = np.abs(theirs.astype(np.int32) - ours.astype(np.int32))[2:-2, 2:-2]
    print(f"e2p outputs: mean |diff| = {diff.mean():.3f}, max = {diff.max()} (uint8 levels)")

    # Cube faces: same order and orientation (py360convert puts outer pixel centres on the cube edges,
    # so compare the inner part of each face, where that half-pixel scale difference is small).
    smooth = smooth_panorama()
    theirs_faces = py360.e2c(smooth, 256, cube_format="list")
    ours_faces = pano.e2c(smooth, 256)
    face_diff = max(float(np.abs(a - b)[64:-64, 64:-64].mean()) for a, b in zip(theirs_faces, ours_faces))
    print(f"e2c faces F R B L U D: worst per-face mean |diff| = {face_diff:.4f} (values in [0, 1])")

    rows = []
    t_py = median_s(lambda: py360.e2p(img, fov, yaw, pitch, hw, in_rot_deg=roll), args.repeat)
    t_us = median_s(lambda: pano.e2p(img, fov_edge, yaw, pitch, hw, roll_deg=roll), args.repeat)
    rows.append(("e2p 1024x512 -> 512x512 u8", t_py, t_us))
    t_py = median_s(lambda: py360.e2c(img, 256, cube_format="list"), args.repeat)
    t_us = median_s(lambda: pano.e2c(img, 256), args.repeat)
    rows.append(("e2c 1024x512 -> 6x256 u8", t_py, t_us))
    faces = pano.e2c(img, 256)
    t_py = median_s(lambda: py360.c2e(faces, 512, 1024, cube_format="list"), args.repeat)
    t_us = median_s(lambda: pano.c2e(faces, (512, 1024)), args.repeat)
    rows.append(("c2e 6x256 -> 1024x512 u8", t_py, t_us))

    print(f"py360convert {getattr(py360, '__version__', '?')}, median of {args.repeat}")
    for name, a, b in rows:
        print(f"{name:32s} py360convert {a * 1e3:8.2f} ms   parse3d {b * 1e3:7.2f} ms   ratio {a / b:6.1f}x")


if __name__ == "__main__":
    main()
