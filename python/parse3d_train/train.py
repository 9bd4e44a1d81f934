"""Training loop of the bundled layout-1d network on synthetic rooms, within a fixed wall-clock budget.

``python -m parse3d_train.train OUT_DIR --rooms 3600 --minutes 100`` renders ``--rooms`` synthetic rooms through the
``parse3d`` wheel into ``OUT_DIR/cache.npz`` (realistic look, tilted, then aligned by parse3d:
:func:`parse3d_train.dataset.build_cache`), trains :class:`~parse3d_train.model.CompactHorizonNet` on them with
HorizonNet's losses (L1 on the boundary, binary cross-entropy on the corner targets) and AdamW, its learning rate on
a cosine of the elapsed fraction of the budget, and writes ``last.pt`` (after every epoch, with the optimiser state
and the training time spent, so that ``--resume`` continues a stopped run within the same budget), ``best.pt``
(lowest validation loss on held-out synthetic rooms), ``history.json`` (losses per epoch) and ``layout-1d.onnx``
(the best checkpoint, exported with the contract metadata).

With ``--real LAYOUT_DIR --parse3d PATH`` every epoch also exports the current weights and measures them on the real
panoramas through ``parse3d layout`` and ``parse3d eval-layout`` (:func:`parse3d_train.evaluate.real`), for the
model card's curve. The checkpoint is never chosen by that figure: the real panoramas are a test set.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time


def losses(model, batch):
    """``(total, boundary L1, corner BCE)`` of one batch of downsampled panoramas."""
    from torch.nn import functional as F

    x, bon, cor = batch
    pred_bon, pred_cor = model.forward_low(x)
    l_bon = F.l1_loss(pred_bon, bon)
    l_cor = F.binary_cross_entropy_with_logits(pred_cor, cor)
    return l_bon + l_cor, l_bon, l_cor


def evaluate(model, loader):
    """Mean ``(total, boundary, corner)`` losses over ``loader``."""
    import torch

    model.eval()
    sums, n = [0.0, 0.0, 0.0], 0
    with torch.no_grad():
        for batch in loader:
            for i, v in enumerate(losses(model, batch)):
                sums[i] += float(v) * len(batch[0])
            n += len(batch[0])
    model.train()
    return [s / max(n, 1) for s in sums]


def real_scores(model, out_dir, layout_dir, parse3d):
    """The mean 3D IoU and walls-right share of ``model`` on the real panoramas (for the curve; never for choosing)."""
    from .evaluate import real
    from .export import export_layout_1d

    path = os.path.join(out_dir, "epoch.onnx")
    export_layout_1d(model, path)
    model.train()
    res = real(parse3d, path, os.path.join(out_dir, "epoch_eval"), layout_dir)
    files = res["files"]
    right = sum(f.get("corner_error") is not None for f in files)
    mean = res.get("mean") or {}
    return {"real_iou3d": mean.get("iou3d"), "real_walls_right": right / max(len(files), 1),
            "real_missing": res["missing"]}


def main(argv=None) -> None:
    """Command-line entry point; see the module docstring."""
    import numpy as np
    import torch
    from torch.utils.data import DataLoader

    from .dataset import CachedRooms, build_cache
    from .export import export_layout_1d
    from .model import CompactHorizonNet, parameter_count

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out")
    ap.add_argument("--rooms", type=int, default=3600, help="synthetic rooms to render (seeds 0..N-1)")
    ap.add_argument("--max-tilt-deg", type=float, default=10.0)
    ap.add_argument("--look", choices=("realistic", "basic"), default="realistic",
                    help="the synthetic rooms' look: realistic (procedural furniture, doorways, finishes, camera "
                         "effects, real-room wall counts, JPEG) or basic (boxes, 4-12 walls; the shipped model's data)")
    ap.add_argument("--minutes", type=float, default=100.0, help="wall-clock training budget")
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--val-fraction", type=float, default=0.05)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--resume", action="store_true", help="continue from OUT_DIR/last.pt within the same budget")
    ap.add_argument("--real", default=None, help="the shared data's layout folder: measure every epoch on it")
    ap.add_argument("--parse3d", default="parse3d", help="the parse3d CLI used for --real")
    args = ap.parse_args(argv)

    os.makedirs(args.out, exist_ok=True)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    cache = os.path.join(args.out, "cache.npz")
    t0 = time.time()
    if not os.path.exists(cache):
        skipped = build_cache(cache, range(args.rooms), max_tilt_deg=args.max_tilt_deg,
                              realistic=args.look == "realistic")
        print(f"rendered {args.rooms} rooms in {time.time() - t0:.0f} s ({skipped} skipped: alignment failed)")
    n = len(np.load(cache)["seeds"])
    perm = np.random.default_rng(0).permutation(n)
    n_val = max(1, int(n * args.val_fraction))
    train_set = CachedRooms(cache, perm[n_val:], augment=True, seed=args.seed, mixed=args.look == "realistic")
    val_set = CachedRooms(cache, perm[:n_val], augment=False)
    train = DataLoader(train_set, batch_size=args.batch, shuffle=True, drop_last=True)
    val = DataLoader(val_set, batch_size=16)
    model = CompactHorizonNet()
    print(f"{parameter_count(model) / 1e6:.2f} M parameters, {len(train_set)} train / {n_val} val rooms")
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    budget_s = args.minutes * 60.0
    history, best, step, epoch, spent_s = [], float("inf"), 0, 0, 0.0
    last_path = os.path.join(args.out, "last.pt")
    if args.resume and os.path.exists(last_path):
        state = torch.load(last_path, map_location="cpu")
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        step, epoch, spent_s = state["steps"], state["epoch"], state["spent_s"]
        with open(os.path.join(args.out, "history.json")) as f:
            history = json.load(f)
        best = min(r["val_loss"] for r in history)
        print(f"resumed at epoch {epoch}, step {step}, {spent_s / 60:.1f} of {args.minutes:.0f} minutes spent")
    start = time.time() - spent_s
    done = False
    while not done:
        epoch += 1
        run = [0.0, 0.0, 0.0]
        seen = 0
        for batch in train:
            frac = (time.time() - start) / budget_s
            if frac >= 1.0:
                done = True
                break
            warm = min(1.0, (step + 1) / 200)
            for g in opt.param_groups:
                g["lr"] = args.lr * warm * 0.5 * (1.0 + math.cos(math.pi * frac))
            total, l_bon, l_cor = losses(model, batch)
            opt.zero_grad()
            total.backward()
            opt.step()
            step += 1
            seen += 1
            for i, v in enumerate((total, l_bon, l_cor)):
                run[i] += float(v)
        if seen == 0:
            break
        v_total, v_bon, v_cor = evaluate(model, val)
        spent_s = time.time() - start
        rec = {"epoch": epoch, "steps": step, "minutes": spent_s / 60.0,
               "train_loss": run[0] / seen, "train_boundary_l1": run[1] / seen, "train_corner_bce": run[2] / seen,
               "val_loss": v_total, "val_boundary_l1": v_bon, "val_corner_bce": v_cor}
        if args.real:
            rec.update(real_scores(model, args.out, args.real, args.parse3d))
        history.append(rec)
        print(json.dumps(rec), flush=True)
        state = {"model": model.state_dict(), **rec}
        if v_total < best:
            best = v_total
            torch.save(state, os.path.join(args.out, "best.pt"))
        tmp = last_path + ".tmp"
        torch.save({**state, "optimizer": opt.state_dict(), "spent_s": spent_s}, tmp)
        os.replace(tmp, last_path)
        # Time spent measuring the real panoramas does not count against the training budget.
        start = time.time() - spent_s
        with open(os.path.join(args.out, "history.json"), "w") as f:
            json.dump(history, f, indent=1)
    model.load_state_dict(torch.load(os.path.join(args.out, "best.pt"), map_location="cpu")["model"])
    export_layout_1d(model.cpu(), os.path.join(args.out, "layout-1d.onnx"))
    print(os.path.join(args.out, "layout-1d.onnx"))


if __name__ == "__main__":
    main()
