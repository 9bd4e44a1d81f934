"""The held-out figures of the object networks (BENCHMARKS.md, "Objects beyond occlusion").

``python -m parse3d_train.object.evaluate HELDOUT OUT_DIR --completion M.onnx [--completion-mask M1.onnx]
--cloud M.onnx [--cloud-rgb M3.onnx] [--pix3d DIR] [--parse3d BIN] [--clouds N]``

- **Silhouette completion**, on the held-out samples (scene seeds never trained on), as the scenes occlude them and
  again with a pasted occluder (another held-out sample's visible object, the training augmentation with a fixed
  seed): IoU x 100 of the full silhouette, of its visible part and of its occluded part (Table 5.4's columns; the
  occluded part is scored on the pixels outside the visible mask, over the samples whose occluded part has at least
  100 crop pixels), each the mean over samples, in the 224 x 224 crop; against the visible-mask baseline
  (prediction = visible mask). Each model is scored twice: its thresholded output, and that output's union with the
  visible mask, which is what the object chain keeps (``parse3d_object::chain``: a completion adds pixels, it never
  removes seen ones); the ``... + visible`` rows.
- **Real Pix3D masks** (``DIR/mask/<class>/*.png``) with pasted occluders (other Pix3D masks, scaled to 0.5-0.8 of the
  object's box and centred inside it; 8 per mask; 35-85 % of the object left visible): the mask-only model (Pix3D's
  images are not in the data), crop by the visible mask, full IoU per class against the visible baseline.
- **Point clouds** on the first ``N`` held-out samples: ``parse3d eval-cloud --protocol pixel2mesh`` and ``pix3d``
  (CD and EMD; ``parse3d_cloud::eval``) of the raw fine cloud, with the silhouette and without it (RGB-only
  variant), and of ``parse3d refine-cloud``'s refined cloud against the raw one.
- Inference time of each ONNX model (onnxruntime, 2 threads, mean of 20 runs after 3 warm-ups).

Writes ``OUT_DIR/figures.json`` and prints it.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import time

import numpy as np

from . import crop as ocrop
from .data import ObjectData, cut_and_paste


def _session(path: str, threads: int = 2):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    return ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])


def _run(sess, x: np.ndarray):
    return sess.run(None, {sess.get_inputs()[0].name: x[None].astype(np.float32)})


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    u = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / u) if u else 1.0


def completion_scores(pred: np.ndarray, vis: np.ndarray, gt: np.ndarray):
    """(full, visible-part, occluded-part or None) IoU of boolean crops."""
    occ_region = ~vis
    occ_gt = gt & occ_region
    occluded = _iou(pred & occ_region, occ_gt) if occ_gt.sum() >= 100 else None
    return _iou(pred, gt), _iou(pred & vis, gt & vis), occluded


def _summary(rows):
    full = [r[0] for r in rows]
    visp = [r[1] for r in rows]
    occ = [r[2] for r in rows if r[2] is not None]
    return {"full_iou": round(100 * float(np.mean(full)), 1), "visible_iou": round(100 * float(np.mean(visp)), 1),
            "occluded_iou": round(100 * float(np.mean(occ)), 1) if occ else None, "samples": len(rows),
            "occluded_samples": len(occ)}


def eval_completion(data: ObjectData, models: dict, pasted: bool, seed: int = 7, limit: int = 0):
    """Scores of each model and of the visible baseline on the held-out samples (module doc)."""
    rng = np.random.default_rng(seed)
    rows = {name: [] for name in list(models) + [m + " + visible" for m in models] + ["visible baseline"]}
    for k in range(min(limit, len(data)) if limit else len(data)):
        rgb = data.get(k, "rgb").astype(np.float32) / 255.0
        vis = data.get(k, "visible").astype(np.float32) / 255.0
        gt = data.get(k, "complete") >= 128
        if pasted:
            o = (k + 1 + int(rng.integers(len(data) - 1))) % len(data)
            rgb, vis = cut_and_paste(rng, rgb, vis, data.get(o, "rgb").astype(np.float32) / 255.0,
                                     data.get(o, "visible").astype(np.float32) / 255.0)
        visb = vis >= 0.5
        for name, (sess, channels) in models.items():
            x = np.concatenate([rgb, vis[None]], 0) if channels == 4 else vis[None]
            pred = _run(sess, x)[0][0, 0] >= 0.0
            rows[name].append(completion_scores(pred, visb, gt))
            rows[name + " + visible"].append(completion_scores(pred | visb, visb, gt))
        rows["visible baseline"].append(completion_scores(visb, visb, gt))
    return {name: _summary(r) for name, r in rows.items()}


def _load_mask(path: str) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("L"))


def _paste_occluder(rng, full: np.ndarray, occ: np.ndarray):
    """``full`` minus a scaled copy of occluder mask ``occ`` centred in ``full``'s box, or None after 50 tries."""
    from PIL import Image

    ys, xs = np.nonzero(full >= 128)
    side = max(ys.max() - ys.min() + 1, xs.max() - xs.min() + 1)
    oy, ox = np.nonzero(occ >= 128)
    occ = occ[oy.min():oy.max() + 1, ox.min():ox.max() + 1]
    h, w = full.shape
    for _ in range(50):
        k = rng.uniform(0.5, 0.8) * side / max(occ.shape)
        oh, ow = max(2, int(occ.shape[0] * k)), max(2, int(occ.shape[1] * k))
        o = np.asarray(Image.fromarray(occ).resize((ow, oh), Image.NEAREST)) >= 128
        cy, cx = int(rng.integers(ys.min(), ys.max() + 1)), int(rng.integers(xs.min(), xs.max() + 1))
        y0, x0 = cy - oh // 2, cx - ow // 2
        canvas = np.zeros((h, w), bool)
        ty0, tx0, ty1, tx1 = max(0, y0), max(0, x0), min(h, y0 + oh), min(w, x0 + ow)
        if ty1 <= ty0 or tx1 <= tx0:
            continue
        canvas[ty0:ty1, tx0:tx1] = o[ty0 - y0:ty1 - y0, tx0 - x0:tx1 - x0]
        vis = (full >= 128) & ~canvas
        frac = vis.sum() / (full >= 128).sum()
        if 0.35 <= frac <= 0.85:
            return np.where(vis, 255, 0).astype(np.uint8)
    return None


def eval_pix3d(root: str, sess, trials: int = 8, seed: int = 11):
    """Full and occluded-part IoU per class of the mask-only model and of the visible baseline (module doc)."""
    paths = sorted(glob.glob(os.path.join(root, "mask", "*", "*.png")))
    masks = [(p.split(os.sep)[-2], _load_mask(p)) for p in paths]
    rng = np.random.default_rng(seed)
    per_class: dict = {}
    for i, (cls, full) in enumerate(masks):
        for t in range(trials):
            j = (i + 1 + int(rng.integers(len(masks) - 1))) % len(masks)
            vis = _paste_occluder(rng, full, masks[j][1])
            if vis is None:
                continue
            b = ocrop.crop_box(vis)
            vc = ocrop.crop_mask(vis, b)
            gt = ocrop.crop_mask(full, b) >= 0.5
            pred = _run(sess, vc[None])[0][0, 0] >= 0.0
            d = per_class.setdefault(cls, {"model": [], "model + visible": [], "visible baseline": []})
            d["model"].append(completion_scores(pred, vc >= 0.5, gt))
            d["model + visible"].append(completion_scores(pred | (vc >= 0.5), vc >= 0.5, gt))
            d["visible baseline"].append(completion_scores(vc >= 0.5, vc >= 0.5, gt))
    return {cls: {name: _summary(r) for name, r in d.items()} | {"masks": sum(1 for c, _ in masks if c == cls)}
            for cls, d in sorted(per_class.items())}


def _write_ply(path: str, pts: np.ndarray) -> None:
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(pts)}\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n")
        np.savetxt(f, pts, fmt="%.6f")


def _eval_cloud(parse3d: str, pred: str, gt: str, protocol: str):
    out = subprocess.run([parse3d, "eval-cloud", pred, gt, "--protocol", protocol, "--json"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)["mean"]


def eval_clouds(data: ObjectData, out: str, sess4, sess3, parse3d: str, n: int):
    """CD and EMD under both protocols, raw with and without the silhouette and refined (module doc)."""
    dirs = {k: os.path.join(out, k) for k in ("gt", "raw", "raw_rgb_only", "refined")}
    for d in dirs.values():
        os.makedirs(d, exist_ok=True)
    refine_s = []
    for k in range(min(n, len(data))):
        rgb = data.get(k, "rgb_full").astype(np.float32) / 255.0
        sil = data.get(k, "complete_full").astype(np.float32) / 255.0
        name = f"{k:04d}.ply"
        _write_ply(os.path.join(dirs["gt"], name), data.get(k, "fine"))
        _write_ply(os.path.join(dirs["raw"], name), _run(sess4, np.concatenate([rgb, sil[None]], 0))[1][0])
        if sess3 is not None:
            _write_ply(os.path.join(dirs["raw_rgb_only"], name), _run(sess3, rgb)[1][0])
        t = time.time()
        subprocess.run([parse3d, "refine-cloud", os.path.join(dirs["raw"], name), "-o",
                        os.path.join(dirs["refined"], name)], check=True, capture_output=True)
        refine_s.append(time.time() - t)
    res = {}
    for cond in ("raw", "raw_rgb_only", "refined"):
        if cond == "raw_rgb_only" and sess3 is None:
            continue
        res[cond] = {p: _eval_cloud(parse3d, dirs[cond], dirs["gt"], p) for p in ("pixel2mesh", "pix3d")}
    res["samples"] = min(n, len(data))
    res["refine_cloud_seconds_mean"] = round(float(np.mean(refine_s)), 3)
    return res


def timing(path: str) -> float:
    """Mean ms of one run on 2 threads."""
    sess = _session(path, 2)
    channels = sess.get_inputs()[0].shape[1]
    x = np.random.default_rng(0).random((channels, 224, 224)).astype(np.float32)
    for _ in range(3):
        _run(sess, x)
    t = time.time()
    for _ in range(20):
        _run(sess, x)
    return round((time.time() - t) / 20 * 1000, 1)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("heldout")
    ap.add_argument("out")
    ap.add_argument("--completion", required=True)
    ap.add_argument("--completion-mask")
    ap.add_argument("--cloud", required=True)
    ap.add_argument("--cloud-rgb")
    ap.add_argument("--pix3d")
    ap.add_argument("--parse3d", default="parse3d")
    ap.add_argument("--clouds", type=int, default=60)
    ap.add_argument("--limit", type=int, default=0, help="score only the first N held-out samples (0: all)")
    ap.add_argument("--skip-clouds", action="store_true")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    data = ObjectData(args.heldout)
    models = {"rgb+mask": (_session(args.completion), 4)}
    if args.completion_mask:
        models["mask only"] = (_session(args.completion_mask), 1)
    fig = {"heldout_samples": len(data),
           "completion_scene_occlusion": eval_completion(data, models, pasted=False, limit=args.limit),
           "completion_pasted_occluder": eval_completion(data, models, pasted=True, limit=args.limit)}
    if args.pix3d and args.completion_mask:
        fig["pix3d_pasted_occluder"] = eval_pix3d(args.pix3d, models["mask only"][0])
    if not args.skip_clouds:
        fig["clouds"] = eval_clouds(data, os.path.join(args.out, "clouds"), _session(args.cloud),
                                    _session(args.cloud_rgb) if args.cloud_rgb else None, args.parse3d, args.clouds)
    fig["inference_ms_2_threads"] = {"silhouette-completion": timing(args.completion),
                                     "point-cloud": timing(args.cloud)}
    with open(os.path.join(args.out, "figures.json"), "w") as f:
        json.dump(fig, f, indent=1)
    print(json.dumps(fig, indent=1))


if __name__ == "__main__":
    main()
