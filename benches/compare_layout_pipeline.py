"""Times ``parse3d layout`` against the same job written in Python, in one run, on the same panoramas and model.

Usage: python benches/compare_layout_pipeline.py [--model M.onnx] [--parse3d PATH] [--images N] [--repeat K]

The Python pipeline is what users run today around a HorizonNet-style network: PIL decode and resize, numpy
pre-processing, onnxruntime inference, and HorizonNet's post-processing steps re-implemented here in numpy
(boundary rows, floor height from a fixed ceiling at z0 = 50, corner peaks by a wrapped maximum filter with
r = 0.05 W / 2, one Manhattan wall per pair of peaks fitted on the ceiling boundary, perpendicular walls
alternating, a cuboid fallback when the floor polygon self-intersects), then the HorizonNet JSON written to disk.
Neither side aligns (``--no-align``; the inputs are rendered level): HorizonNet's own alignment takes 18-30 s a
panorama and would swamp the comparison. Inputs are parse3d synthetic rooms, walls along the axes, written as PNG.

Prints the whole-process median for one panorama (process start to written files) and the throughput over a
folder of N panoramas for both, and their ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


# ---------------------------------------------------------------------------------------------------------------
# The Python pipeline (runs as `python compare_layout_pipeline.py --python-pipeline MODEL OUT IMAGE...`).

def _peaks(signal, r, min_v):
    from scipy.ndimage import maximum_filter

    m = maximum_filter(signal, size=2 * r + 1, mode="wrap")
    return np.where((signal == m) & (signal >= min_v))[0]


def _floor_z(ceil_rows, floor_rows, h, z0):
    v_c = -((ceil_rows + 0.5) / h - 0.5) * np.pi
    v_f = -((floor_rows + 0.5) / h - 0.5) * np.pi
    dist = z0 / np.tan(v_c)
    return float(np.median(dist * np.tan(v_f)))


def _fit_walls(xs, ceil_rows, w, h, z0):
    """One wall per pair of consecutive peaks: x = c or y = c, on the ceiling boundary, alternating types."""
    cols = np.arange(w)
    lon = ((cols + 0.5) / w - 0.5) * 2 * np.pi
    lat = -((ceil_rows + 0.5) / h - 0.5) * np.pi
    dist = z0 / np.tan(lat)
    px, py = dist * np.sin(lon), dist * np.cos(lon)
    walls = []
    for k in range(len(xs)):
        a, b = xs[k], xs[(k + 1) % len(xs)]
        seg = np.arange(a, b + 1) if b > a else np.concatenate([np.arange(a, w), np.arange(0, b + 1)])
        sx, sy = px[seg], py[seg]
        cx, cy = np.median(sx), np.median(sy)
        ex, ey = np.abs(sx - cx).mean(), np.abs(sy - cy).mean()
        walls.append([0, cx, ex, ey] if ex < ey else [1, cy, ey, ex])
    for k in range(len(walls)):
        nxt = walls[(k + 1) % len(walls)]
        if walls[k][0] == nxt[0]:
            # Flip the wall whose other type costs least.
            flip = walls[k] if walls[k][3] - walls[k][2] < nxt[3] - nxt[2] else nxt
            seg_k = walls.index(flip)
            a, b = xs[seg_k], xs[(seg_k + 1) % len(xs)]
            seg = np.arange(a, b + 1) if b > a else np.concatenate([np.arange(a, w), np.arange(0, b + 1)])
            t = 1 - flip[0]
            val = np.median(px[seg] if t == 0 else py[seg])
            flip[:] = [t, val, flip[3], flip[2]]
    return walls


def _corners(walls):
    pts = []
    for k in range(len(walls)):
        a, b = walls[k - 1], walls[k]
        if a[0] == b[0]:
            return None
        x = a[1] if a[0] == 0 else b[1]
        y = a[1] if a[0] == 1 else b[1]
        pts.append((x, y))
    return np.asarray(pts)


def _simple(poly):
    n = len(poly)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            p1, p2, q1, q2 = poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]
            if cross(p1, p2, q1) * cross(p1, p2, q2) < 0 and cross(q1, q2, p1) * cross(q1, q2, p2) < 0:
                return False
    return True


def postprocess(bon, cor, h, w):
    """HorizonNet-style post-processing: ``(uv [[u, v], ...], z0, z1)``."""
    rows = (bon / np.pi + 0.5) * h - 0.5
    rows[0] = np.clip(rows[0], 1, h / 2 - 1)
    rows[1] = np.clip(rows[1], h / 2 + 1, h - 2)
    z0 = 50.0
    z1 = _floor_z(rows[0], rows[1], h, z0)
    r = int(round(w * 0.05 / 2))
    xs = _peaks(cor, r, 0.05)
    pts = None
    if len(xs) >= 4:
        walls = _fit_walls(xs, rows[0], w, h, z0)
        pts = _corners(walls)
        if pts is not None and not _simple(pts):
            pts = None
    if pts is None:
        xs = np.sort(np.argsort(-cor)[:4]) if len(xs) < 4 else np.sort(xs[np.argsort(-cor[xs])[:4]])
        walls = _fit_walls(xs, rows[0], w, h, z0)
        pts = _corners(walls)
        if pts is None:
            return [], z0, z1
    uv = []
    for x, y in pts:
        lon = np.arctan2(x, y)
        d = np.hypot(x, y)
        u = (lon / (2 * np.pi) + 0.5)
        uv.append([u, 0.5 - np.arctan2(z0, d) / np.pi])
        uv.append([u, 0.5 - np.arctan2(z1, d) / np.pi])
    return [[float(a), float(b)] for a, b in uv], z0, z1


def python_pipeline(model, out_dir, images):
    """Decode, resize, infer, post-process and write ``OUT/<stem>.json`` for each image."""
    import onnxruntime as ort
    from PIL import Image

    sess = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
    name = sess.get_inputs()[0].name
    os.makedirs(out_dir, exist_ok=True)
    for path in images:
        img = Image.open(path).convert("RGB").resize((1024, 512), Image.BILINEAR)
        x = (np.asarray(img, dtype=np.float32) / 255.0).transpose(2, 0, 1)[None]
        bon, cor = sess.run(None, {name: np.ascontiguousarray(x)})
        cor = 1.0 / (1.0 + np.exp(-cor[0, 0]))
        uv, z0, z1 = postprocess(bon[0].astype(np.float64), cor, 512, 1024)
        stem = os.path.splitext(os.path.basename(path))[0]
        with open(os.path.join(out_dir, stem + ".json"), "w") as f:
            json.dump({"z0": z0, "z1": z1, "uv": uv}, f)


# ---------------------------------------------------------------------------------------------------------------
# The comparison.

def _time(cmd, env):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _ensure(module, package):
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", package])


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--python-pipeline":
        python_pipeline(sys.argv[2], sys.argv[3], sys.argv[4:])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=os.path.join(ROOT, "assets", "models", "layout-1d.onnx"))
    ap.add_argument("--parse3d", default=os.path.join(ROOT, "target", "release", "parse3d"))
    ap.add_argument("--images", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    for module, package in (("scipy", "scipy"), ("PIL", "pillow"), ("onnxruntime", "onnxruntime")):
        _ensure(module, package)
    from PIL import Image

    from parse3d import synth

    env = dict(os.environ)
    work = tempfile.mkdtemp(prefix="parse3d_pipeline_")
    img_dir = os.path.join(work, "images")
    os.makedirs(img_dir)
    for k in range(args.images):
        room = synth.room(500_000 + k, width=1024, random_yaw=False)
        Image.fromarray(room["image"]).save(os.path.join(img_dir, f"room_{k:02d}.png"))
    images = sorted(os.path.join(img_dir, f) for f in os.listdir(img_dir))
    ours = lambda imgs, out: [args.parse3d, "layout", *imgs, "--model", args.model, "--no-align", "-o", out]
    theirs = lambda imgs, out: [sys.executable, os.path.abspath(__file__), "--python-pipeline", args.model, out, *imgs]
    rows = []
    for label, make in (("parse3d layout", ours), ("python pipeline", theirs)):
        one = statistics.median(_time(make(images[:1], os.path.join(work, "one")), env) for _ in range(args.repeat))
        many = statistics.median(_time(make(images, os.path.join(work, "many")), env) for _ in range(2))
        rows.append((label, one, len(images) / many))
    print(f"model {args.model}, {len(images)} synthetic 1024x512 panoramas, median of {args.repeat} (one) / 2 (folder)")
    for label, one, tput in rows:
        print(f"{label:16s} one panorama {one * 1e3:8.1f} ms   folder {tput:6.2f} panoramas/s")
    (_, o1, ot), (_, p1, pt) = rows
    print(f"ratio: one panorama {p1 / o1:.2f}x faster, folder throughput {ot / pt:.2f}x")


if __name__ == "__main__":
    main()
