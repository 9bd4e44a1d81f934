"""The bundled region classifier (contract ``region-class``, MODELS.md): crops, training data, training, export.

``python -m parse3d_train.region_class OUT_DIR --parse3d PATH`` renders synthetic scenes with ``parse3d synth-scene``
(training seeds ``--train-seeds``, held-out seeds ``--test-seeds``, disjoint), cuts the crops of the contract out of
them into ``OUT_DIR/train.npz`` and ``OUT_DIR/test.npz`` (object crops from the ground-truth instance masks, labelled
by the class mask; non-object crops from the layout and from mixed boxes), trains :class:`RegionNet` with
cross-entropy within ``--minutes`` of wall clock (AdamW, cosine learning rate over the budget), and writes
``last.pt`` after every epoch (``--resume`` continues a stopped run within the same budget), ``history.json``,
``eval.json`` (held-out accuracy per class) and ``region-class.onnx`` (the contract's metadata included).

The crop (:func:`crop`) is the contract's, the one ``parse3d_scene::classify::region_crop`` builds in Rust: the
region's bounding box grown by :data:`MARGIN` on each side and made square about its centre (aspect kept), sampled
at :data:`SIZE` x :data:`SIZE` by the nearest pixel, six channels: RGB in [0, 1], depth / 10 (metres), height above
the floor / 3 (metres), the region mask; every channel 0 outside the image, depth and height 0 where depth is
missing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import tempfile
import time
from typing import Dict, List, Sequence, Tuple

import numpy as np

SIZE = 64
MARGIN = 0.1
CHANNELS = 6
DEPTH_SCALE = 10.0
HEIGHT_SCALE = 3.0
CLASSES = ["chair", "table", "desk", "sofa", "bed", "cabinet", "shelf", "nightstand"]
NON_OBJECT = len(CLASSES)
#: ``classes.png`` index of the first object class (0 none, 1 floor, 2 ceiling, 3 wall: CONVENTIONS.md).
FIRST_OBJECT_CLASS = 4
MIN_PIXELS = 150
METADATA = {
    "parse3d.contract": "region-class",
    "parse3d.classes": ",".join(CLASSES),
    "parse3d.input": "crop",
    "parse3d.outputs": "logits=logits",
}


def height_map(depth_m: np.ndarray, camera: Dict) -> np.ndarray:
    """Height above the floor (metres, world z) of every pixel's point; 0 where depth is missing."""
    h, w = depth_m.shape
    ii, jj = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    z = depth_m.astype(np.float64)
    x = (ii - camera["cx"]) / camera["fx"] * z
    y = (jj - camera["cy"]) / camera["fy"] * z
    m = np.asarray(camera["world_from_camera"], dtype=np.float64)
    height = m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3]
    return np.where(z > 0, height, 0.0).astype(np.float32)


def crop_box(mask: np.ndarray) -> Tuple[float, float, float]:
    """``(origin x, origin y, side)`` of the square crop of a region mask (pixel-edge coordinates)."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    x0, x1 = float(cols[0]), float(cols[-1] + 1)
    y0, y1 = float(rows[0]), float(rows[-1] + 1)
    side = max(x1 - x0, y1 - y0) * (1.0 + 2.0 * MARGIN)
    return (x0 + x1) / 2.0 - side / 2.0, (y0 + y1) / 2.0 - side / 2.0, side


def crop(rgb: np.ndarray, depth_m: np.ndarray, height: np.ndarray, mask: np.ndarray, size: int = SIZE) -> np.ndarray:
    """The contract's ``[6, size, size]`` crop of one region (module docs)."""
    ox, oy, side = crop_box(mask)
    h, w = mask.shape
    t = (np.arange(size, dtype=np.float64) + 0.5) * (side / size)
    px = np.floor(ox + t).astype(np.int64)
    py = np.floor(oy + t).astype(np.int64)
    inside = ((py >= 0) & (py < h))[:, None] & ((px >= 0) & (px < w))[None, :]
    yy = np.clip(py, 0, h - 1)[:, None]
    xx = np.clip(px, 0, w - 1)[None, :]
    d = depth_m[yy, xx]
    valid = d > 0
    out = np.zeros((CHANNELS, size, size), dtype=np.float32)
    for c in range(3):
        out[c] = rgb[yy, xx, c] / np.float32(255.0)
    out[3] = np.where(valid, d / np.float32(DEPTH_SCALE), 0.0)
    out[4] = np.where(valid, height[yy, xx] / np.float32(HEIGHT_SCALE), 0.0)
    out[5] = mask[yy, xx].astype(np.float32)
    out *= inside[None].astype(np.float32)
    return out


def write_crop_fixture(path: str) -> None:
    """Writes the crop of a fixed small frame (``parse3d-scene``'s test compares its own crop with it).

    A 40 x 30 frame, camera ``fx = fy = 50``, ``cx = 19.5``, ``cy = 14.5``, level at 1.5 m looking along +y; colour
    ``(x, 2y, 7)``, depth ``1 + x / 40`` m, missing in column 5; the region is columns 3-14 of rows 8-23, 16 x 16.
    """
    h, w = 30, 40
    yy, xx = np.mgrid[0:h, 0:w]
    rgb = np.stack([xx, 2 * yy, np.full_like(xx, 7)], axis=-1).astype(np.uint8)
    depth = (1.0 + xx / 40.0).astype(np.float32)
    depth[:, 5] = 0.0
    camera = {"fx": 50.0, "fy": 50.0, "cx": 19.5, "cy": 14.5,
              "world_from_camera": [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 1.5], [0, 0, 0, 1]]}
    mask = np.zeros((h, w), dtype=bool)
    mask[8:24, 3:15] = True
    np.save(path, crop(rgb, depth, height_map(depth, camera), mask, size=16))


def _read_png(path: str) -> np.ndarray:
    from PIL import Image

    return np.array(Image.open(path))


def scene_crops(folder: str, rng: np.random.Generator) -> Tuple[List[np.ndarray], List[int]]:
    """Crops and labels of one ``parse3d synth-scene`` folder (object, fragment, layout and mixed crops)."""
    with open(os.path.join(folder, "camera.json")) as f:
        camera = json.load(f)
    rgb = _read_png(os.path.join(folder, "color.png"))[..., :3]
    depth = _read_png(os.path.join(folder, "depth.png")).astype(np.float32) / 1000.0
    inst = _read_png(os.path.join(folder, "instances.png")).astype(np.int64)
    cls = _read_png(os.path.join(folder, "classes.png")).astype(np.int64)
    height = height_map(depth, camera)
    crops: List[np.ndarray] = []
    labels: List[int] = []

    def add(mask: np.ndarray, label: int) -> None:
        if mask.sum() >= MIN_PIXELS:
            crops.append(crop(rgb, depth, height, mask))
            labels.append(label)

    for k in np.unique(inst):
        if k == 0:
            continue
        mask = inst == k
        c = int(np.bincount(cls[mask]).argmax()) - FIRST_OBJECT_CLASS
        if not 0 <= c < len(CLASSES):
            continue
        add(mask, c)
        # A fragment (what automatic regions often give): the part inside a random box covering 60-100 % per side.
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        bh, bw = rows[-1] + 1 - rows[0], cols[-1] + 1 - cols[0]
        fh, fw = int(bh * rng.uniform(0.6, 1.0)), int(bw * rng.uniform(0.6, 1.0))
        r0 = rows[0] + int(rng.integers(0, bh - fh + 1))
        c0 = cols[0] + int(rng.integers(0, bw - fw + 1))
        frag = np.zeros_like(mask)
        frag[r0:r0 + fh, c0:c0 + fw] = mask[r0:r0 + fh, c0:c0 + fw]
        if frag.sum() >= 0.5 * mask.sum():
            add(frag, c)
    h, w = inst.shape
    for trial in range(6):
        bh, bw = int(rng.integers(30, 260)), int(rng.integers(30, 260))
        r0, c0 = int(rng.integers(0, h - bh)), int(rng.integers(0, w - bw))
        box = np.zeros_like(inst, dtype=bool)
        box[r0:r0 + bh, c0:c0 + bw] = True
        if trial < 4:
            # Layout: one layout class's pixels in the box, no object pixel.
            layout_class = int(rng.integers(1, 4))
            add(box & (inst == 0) & (cls == layout_class), NON_OBJECT)
        else:
            # Mixed: everything in the box, kept only when no single object holds half of it.
            ids = inst[box]
            if np.bincount(ids).max(initial=0) < 0.5 * ids.size or (ids == 0).mean() > 0.5:
                add(box, NON_OBJECT)
    return crops, labels


def build(parse3d: str, seeds: Sequence[int], path: str) -> None:
    """Renders the scenes ``seeds`` and writes their crops to ``path`` (``x`` float16, ``y`` int64, ``seed``)."""
    xs: List[np.ndarray] = []
    ys: List[int] = []
    ss: List[int] = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, s in enumerate(seeds):
            folder = os.path.join(tmp, "scene")
            subprocess.run([parse3d, "synth-scene", "--seed", str(s), "-o", folder], check=True,
                           stdout=subprocess.DEVNULL)
            c, l = scene_crops(folder, np.random.default_rng(s))
            xs += [a.astype(np.float16) for a in c]
            ys += l
            ss += [s] * len(l)
            if i % 50 == 0:
                print(f"{path}: scene {i + 1}/{len(seeds)}, {len(ys)} crops", flush=True)
    np.savez(path + ".tmp.npz", x=np.stack(xs), y=np.asarray(ys), seed=np.asarray(ss))
    os.replace(path + ".tmp.npz", path)


def region_net():
    """The classifier: four stride-2 conv blocks, global average pooling, a linear layer to ``C + 1`` logits."""
    import torch
    from torch import nn

    def block(i, o):
        return nn.Sequential(nn.Conv2d(i, o, 3, stride=2, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU(),
                             nn.Conv2d(o, o, 3, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU())

    class RegionNet(nn.Module):
        def __init__(self):
            super().__init__()
            self.features = nn.Sequential(block(CHANNELS, 16), block(16, 32), block(32, 64), block(64, 96))
            self.head = nn.Linear(96, len(CLASSES) + 1)

        def forward(self, x):
            return self.head(torch.mean(self.features(x), dim=(2, 3)))

    return RegionNet()


def accuracy(model, x: np.ndarray, y: np.ndarray) -> Dict:
    """Overall and per-class accuracy (with counts) of ``model`` on crops ``x`` with labels ``y``."""
    import torch

    model.eval()
    pred = []
    with torch.no_grad():
        for i in range(0, len(x), 256):
            pred.append(model(torch.from_numpy(x[i:i + 256].astype(np.float32))).argmax(1).numpy())
    p = np.concatenate(pred)
    names = CLASSES + ["non-object"]
    per = {n: {"n": int((y == k).sum()), "accuracy": float((p[y == k] == k).mean()) if (y == k).any() else None}
           for k, n in enumerate(names)}
    confusion = np.zeros((len(names), len(names)), dtype=np.int64)
    np.add.at(confusion, (y, p), 1)
    return {"accuracy": float((p == y).mean()), "n": int(len(y)), "per_class": per,
            "confusion": confusion.tolist(), "labels": names}


def export(model, path: str) -> None:
    """Exports ``model`` (``[1, 6, 64, 64]`` -> ``[1, 9]``) to ``path`` with the contract metadata."""
    import torch

    from .export import add_metadata

    model.eval()
    torch.onnx.export(model, (torch.rand(1, CHANNELS, SIZE, SIZE),), path, input_names=["crop"],
                      output_names=["logits"], opset_version=17, dynamo=False)
    add_metadata(path, METADATA)


def train(out: str, minutes: float, resume: bool, batch: int = 64, lr: float = 2e-3) -> None:
    """Trains on ``out/train.npz`` within ``minutes`` (module docs), evaluates on ``out/test.npz``, exports."""
    import torch
    from torch.nn import functional as F

    torch.set_num_threads(1)
    torch.manual_seed(0)
    tr = np.load(os.path.join(out, "train.npz"))
    te = np.load(os.path.join(out, "test.npz"))
    x, y = tr["x"], tr["y"]
    model = region_net()
    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=1e-4)
    spent, epoch, history = 0.0, 0, []
    last = os.path.join(out, "last.pt")
    if resume and os.path.exists(last):
        state = torch.load(last, weights_only=False)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        spent, epoch, history = state["spent"], state["epoch"], state["history"]
    budget = minutes * 60.0
    # Balance: each class weighted by the inverse square root of its frequency.
    counts = np.bincount(y, minlength=len(CLASSES) + 1).astype(np.float64)
    weight = torch.tensor((counts.sum() / np.maximum(counts, 1)) ** 0.5, dtype=torch.float32)
    weight = weight / weight.mean()
    rng = np.random.default_rng(epoch)
    batch = max(1, min(batch, len(x)))
    while spent < budget:
        start = time.time()
        model.train()
        order = rng.permutation(len(x))
        total, n = 0.0, 0
        for i in range(0, len(order) - batch + 1, batch):
            g = min(spent + time.time() - start, budget) / budget
            for p in opt.param_groups:
                p["lr"] = lr * 0.5 * (1.0 + math.cos(math.pi * g))
            idx = order[i:i + batch]
            xb = torch.from_numpy(x[idx].astype(np.float32))
            flip = torch.from_numpy(rng.random(len(idx)) < 0.5)
            xb[flip] = xb[flip].flip(3)
            loss = F.cross_entropy(model(xb), torch.from_numpy(y[idx]), weight=weight, label_smoothing=0.05)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(idx)
            n += len(idx)
        spent += time.time() - start
        epoch += 1
        acc = accuracy(model, te["x"], te["y"])["accuracy"]
        history.append({"epoch": epoch, "loss": total / max(n, 1), "test_accuracy": acc, "minutes": spent / 60.0})
        print(json.dumps(history[-1]), flush=True)
        torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "spent": spent, "epoch": epoch,
                    "history": history}, last + ".tmp")
        os.replace(last + ".tmp", last)
    with open(os.path.join(out, "history.json"), "w") as f:
        json.dump(history, f, indent=1)
    result = accuracy(model, te["x"], te["y"])
    result.update({"train_crops": int(len(y)), "epochs": epoch, "minutes": spent / 60.0})
    with open(os.path.join(out, "eval.json"), "w") as f:
        json.dump(result, f, indent=1)
    export(model, os.path.join(out, "region-class.onnx"))


def _seeds(text: str) -> List[int]:
    a, b = text.split("..")
    return list(range(int(a), int(b)))


def main(argv=None) -> None:
    """Command line: module docs."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--parse3d", required=True, help="the parse3d program (synth-scene)")
    ap.add_argument("--train-seeds", default="100000..100500", help="A..B: scene seeds A to B-1")
    ap.add_argument("--test-seeds", default="300000..300050")
    ap.add_argument("--minutes", type=float, default=25.0)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for name, seeds in (("test.npz", args.test_seeds), ("train.npz", args.train_seeds)):
        path = os.path.join(args.out, name)
        if not os.path.exists(path):
            build(args.parse3d, _seeds(seeds), path)
    train(args.out, args.minutes, args.resume)


if __name__ == "__main__":
    main()
