"""Accuracy of a layout-1d model, measured by ``parse3d eval-layout``, for the model card.

``python -m parse3d_train.evaluate --model M.onnx [--parse3d PATH] [--synthetic N] [--real LAYOUT_DIR] [--flip-tta]
--out DIR``

Both sets run the default command, ``parse3d layout`` with its alignment, and are scored by ``parse3d eval-layout``
on its output folder, in the frame of the ground truth (the level frame of the input panorama, CONVENTIONS.md):

- **Held-out synthetic rooms**: seeds from 1,000,000 on (training uses 0..N), with the realistic look and the
  training wall counts, tilted by up to 10°, rendered by ``parse3d.synth.room``; their label_cor corners are in the
  level frame already.
- **Real panoramas** with ground truth under ``LAYOUT_DIR`` (the ``layout`` folder of the shared data: PanoContext,
  MatterportLayout, ZInD), labels as they are (ZInD's converted labels scale x by W − 1; they are rescaled to W).
  ``--no-align`` gives the figures without alignment.

Writes ``DIR/summary.json`` (the ``eval-layout --json`` output of each set) and prints the means.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys

REAL_SETS = [
    # (image folder, label folder, x scale of the labels)
    ("panocontext/img", "panocontext/label_cor", 1.0),
    ("matterportlayout/img", "matterportlayout/label_cor", 1.0),
    ("zind/sample_tour_000/img", "zind/sample_tour_000/label_cor_layout_visible", 1024.0 / 1023.0),
]


def _run_layout(parse3d, model, images_dir, out_dir, extra=()):
    images = sorted(os.path.join(images_dir, f) for f in os.listdir(images_dir))
    cmd = [parse3d, "layout", *images, "--model", model, "-o", out_dir, *extra]
    subprocess.run(cmd, check=False)


def _eval(parse3d, layout_out, gt_dir):
    out = subprocess.run([parse3d, "eval-layout", layout_out, gt_dir, "--json"], check=True, capture_output=True,
                         text=True)
    return json.loads(out.stdout)


def _missing(layout_out, stems):
    return sum(not os.path.exists(os.path.join(layout_out, stem, "layout.json")) for stem in stems)


def synthetic(parse3d, model, out, n, extra=()):
    """Held-out synthetic rooms: ``eval-layout`` JSON plus the count of rooms without a layout."""
    import numpy as np
    from PIL import Image

    from parse3d import synth

    from .dataset import WALL_COUNTS, WALL_WEIGHTS

    img_dir, gt_dir = os.path.join(out, "synthetic", "images"), os.path.join(out, "synthetic", "gt")
    os.makedirs(img_dir, exist_ok=True)
    os.makedirs(gt_dir, exist_ok=True)
    stems = []
    for seed in range(1_000_000, 1_000_000 + n):
        rng = np.random.default_rng(seed)
        walls = int(rng.choice(WALL_COUNTS, p=np.asarray(WALL_WEIGHTS) / sum(WALL_WEIGHTS)))
        try:
            room = synth.room(seed, width=1024, min_walls=walls, max_walls=walls, max_tilt_deg=10.0,
                              furniture=int(rng.integers(0, 9)), realistic=True)
        except ValueError:
            continue
        stem = f"synth_{seed}"
        Image.fromarray(room["image"]).save(os.path.join(img_dir, stem + ".png"))
        np.savetxt(os.path.join(gt_dir, stem + ".txt"), np.asarray(room["corners"]), fmt="%.3f")
        stems.append(stem)
    layout_out = os.path.join(out, "synthetic", "layout")
    _run_layout(parse3d, model, img_dir, layout_out, extra=list(extra))
    result = _eval(parse3d, layout_out, gt_dir)
    result["missing"] = _missing(layout_out, stems)
    return result


def real(parse3d, model, out, layout_dir, extra=()):
    """Real panoramas with ground truth: ``eval-layout`` JSON plus the count of panoramas without a layout."""
    import numpy as np

    img_dir, gt_dir = os.path.join(out, "real", "images"), os.path.join(out, "real", "gt")
    os.makedirs(img_dir, exist_ok=True)
    os.makedirs(gt_dir, exist_ok=True)
    stems = []
    for images, labels, x_scale in REAL_SETS:
        for name in sorted(os.listdir(os.path.join(layout_dir, images))):
            stem, ext = os.path.splitext(name)
            label = os.path.join(layout_dir, labels, stem + ".txt")
            if ext.lower() not in (".png", ".jpg", ".jpeg") or not os.path.exists(label):
                continue
            shutil.copy(os.path.join(layout_dir, images, name), os.path.join(img_dir, name))
            pts = np.loadtxt(label, ndmin=2)
            pts[:, 0] *= x_scale
            np.savetxt(os.path.join(gt_dir, stem + ".txt"), pts, fmt="%.3f")
            stems.append(stem)
    layout_out = os.path.join(out, "real", "layout")
    shutil.rmtree(layout_out, ignore_errors=True)
    _run_layout(parse3d, model, img_dir, layout_out, extra=list(extra))
    result = _eval(parse3d, layout_out, gt_dir)
    result["missing"] = _missing(layout_out, stems)
    return result


def main(argv=None) -> int:
    """Command-line entry point; see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--parse3d", default="parse3d")
    ap.add_argument("--synthetic", type=int, default=100, help="held-out synthetic rooms (0 to skip)")
    ap.add_argument("--real", default=None, help="the shared data's layout folder (skipped when absent)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--flip-tta", action="store_true", help="run parse3d layout with --flip-tta")
    ap.add_argument("--no-align", action="store_true", help="run parse3d layout with --no-align")
    args = ap.parse_args(argv)
    extra = (["--flip-tta"] if args.flip_tta else []) + (["--no-align"] if args.no_align else [])
    os.makedirs(args.out, exist_ok=True)
    summary = {"model": os.path.abspath(args.model), "flip_tta": args.flip_tta, "align": not args.no_align}
    if args.synthetic:
        summary["synthetic"] = synthetic(args.parse3d, args.model, args.out, args.synthetic, extra)
    if args.real and os.path.isdir(args.real):
        summary["real"] = real(args.parse3d, args.model, args.out, args.real, extra)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    for key in ("synthetic", "real"):
        if key in summary:
            res = summary[key]
            # Corner error is defined only where the corner counts agree (as in the field's scripts).
            right_count = sum(f.get("corner_error") is not None for f in res["files"])
            means = ", ".join(f"{k} {v:.3f}" for k, v in res["mean"].items() if isinstance(v, float))
            print(f"{key}: {len(res['files'])} rooms, {res['missing']} without a layout, corner count right in "
                  f"{right_count}; {means}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
