"""Held-out synthetic depth maps and their ground-truth meshes for the 3D-PRNN figures of BENCHMARKS.md.

``python -m parse3d_train.prnn.heldout LIBRARY OUT_DIR [--seed 7]`` renders, for every model of a
``parse3d synth-library`` folder not used in training, 5 views as :mod:`.data` does (raw depth, ``float32`` ``.npy``,
0 = background, plus a 16-bit millimetre PNG of the first view for the CLI) and writes the model's every part in
the unit frame as ``gt_<name>.obj`` (the mesh the IoU at 30^3 and the surface distance score against).
``index.json`` lists ``{"name", "gt", "depths"}``; parse3d-infer's ``prnn_figures`` test reads it.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from . import data


def unit_parts(parts):
    """Every part as ``(centre, size, rotation)`` in the unit frame of :func:`data.shape_primitives`."""
    centres, sizes, rots, mid, scale = data.unit_frame(parts)
    return [((c - mid) / scale, s / scale, r) for c, s, r in zip(centres, sizes, rots)]


def write_obj(boxes, path: str) -> None:
    """Closed boxes, wound outward, as one OBJ."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    lines = []
    for k, (c, s, r) in enumerate(boxes):
        for v in signs:
            p = c + r @ (v * s / 2)
            lines.append(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}")
        for f in faces:
            lines.append("f " + " ".join(str(8 * k + i + 1) for i in f))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("library")
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)
    from PIL import Image

    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    index = []
    for name, parts in data.load_library(args.library):
        boxes = unit_parts(parts)
        gt = f"gt_{name}.obj"
        write_obj(boxes, os.path.join(args.out, gt))
        depths = []
        for v in range(data.VIEWS):
            az = np.radians(rng.uniform(-45, 45))
            el = np.radians(rng.uniform(-20, 20))
            d = data.render_depth(boxes, az, el)
            f = f"depth_{name}_{v}.npy"
            np.save(os.path.join(args.out, f), d)
            depths.append(f)
            if v == 0:
                mm = np.where(d > 0, np.round(d * 1000.0), 0).astype(np.uint16)
                Image.fromarray(mm).save(os.path.join(args.out, f"depth_{name}_0.png"))
        index.append({"name": name, "gt": gt, "depths": depths})
    with open(os.path.join(args.out, "index.json"), "w") as fh:
        json.dump(index, fh, indent=1)
    print(f"{len(index)} shapes -> {args.out}")


if __name__ == "__main__":
    main()
