"""Accuracy of a layout-1d model, measured by ``parse3d eval-layout``, for the model card.

``python -m parse3d_train.evaluate --model M.onnx [--parse3d PATH] [--synthetic N] [--real LAYOUT_DIR] [--flip-tta]
--out DIR``

- **Held-out synthetic rooms**: seeds from 1,000,000 on (training uses 0..N), tilted by up to 10°, rendered by
  ``parse3d.synth.room``; ``parse3d layout`` aligns them itself, and the ground-truth corners are carried into its
  ``aligned.png`` frame through the rotation in its ``align.json``.
- **Real panoramas** with ground truth under ``LAYOUT_DIR`` (the ``layout`` folder of the shared data: PanoContext,
  MatterportLayout, ZInD). These datasets ship aligned panoramas, so they run with ``--no-align`` and the labels
  apply as they are (ZInD's converted labels scale x by W − 1; they are rescaled to W).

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


def _collect_predictions(layout_out, pred_dir, stems):
    os.makedirs(pred_dir, exist_ok=True)
    found = 0
    for stem in stems:
        src = os.path.join(layout_out, stem, "layout.json")
        if os.path.exists(src):
            shutil.copy(src, os.path.join(pred_dir, stem + ".json"))
            found += 1
    return found


def _eval(parse3d, pred_dir, gt_dir):
    out = subprocess.run([parse3d, "eval-layout", pred_dir, gt_dir, "--json"], check=True, capture_output=True,
                         text=True)
    return json.loads(out.stdout)


def synthetic(parse3d, model, out, n, extra=()):
    """Held-out synthetic rooms: ``eval-layout`` JSON plus the count of rooms without a layout."""
    import numpy as np
    from PIL import Image

    from parse3d import pano, synth

    img_dir, gt_dir = os.path.join(out, "synthetic", "images"), os.path.join(out, "synthetic", "gt")
    os.makedirs(img_dir, exist_ok=True)
    os.makedirs(gt_dir, exist_ok=True)
    rooms = {}
    for seed in range(1_000_000, 1_000_000 + n):
        rng = np.random.default_rng(seed)
        room = synth.room(seed, width=1024, min_walls=4, max_walls=12, max_tilt_deg=10.0,
                          furniture=int(rng.integers(0, 7)))
        stem = f"synth_{seed}"
        Image.fromarray(room["image"]).save(os.path.join(img_dir, stem + ".png"))
        rooms[stem] = room
    layout_out = os.path.join(out, "synthetic", "layout")
    _run_layout(parse3d, model, img_dir, layout_out, extra=list(extra))
    for stem, room in rooms.items():
        align_path = os.path.join(layout_out, stem, "align.json")
        if not os.path.exists(align_path):
            continue
        with open(align_path) as f:
            rotation = np.asarray(json.load(f)["rotation"], dtype=np.float64)
        rays = pano.px_to_ray(np.asarray(room["corners"], dtype=np.float64), (512, 1024))
        rays = rays @ np.asarray(room["level_from_input"]) @ rotation.T
        np.savetxt(os.path.join(gt_dir, stem + ".txt"), pano.ray_to_px(rays, (512, 1024)), fmt="%.3f")
    pred_dir = os.path.join(out, "synthetic", "pred")
    found = _collect_predictions(layout_out, pred_dir, rooms)
    result = _eval(parse3d, pred_dir, gt_dir)
    result["missing"] = len(rooms) - found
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
    _run_layout(parse3d, model, img_dir, layout_out, extra=["--no-align", *extra])
    pred_dir = os.path.join(out, "real", "pred")
    found = _collect_predictions(layout_out, pred_dir, stems)
    result = _eval(parse3d, pred_dir, gt_dir)
    result["missing"] = len(stems) - found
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
    args = ap.parse_args(argv)
    extra = ["--flip-tta"] if args.flip_tta else []
    os.makedirs(args.out, exist_ok=True)
    summary = {"model": os.path.abspath(args.model), "flip_tta": args.flip_tta}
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
