"""Trains 3D-PRNN on CPU within a wall-clock budget, resumably, and exports both ONNX models and the feature bank.

``python -m parse3d_train.prnn.train LIBRARY OUT [--test-library DIR] [--minutes 40] [--hidden 256]
[--sequences parts|parser]``

LIBRARY is a ``parse3d synth-library`` folder. Losses (the seed's Eq. 6.9-6.12): the negative log-likelihood of
each step's standardised (size, centre) under the K = 20 bivariate Gaussian mixture (6.9-6.10), binary cross-entropy
of the end token (6.11), and for the rotation the binary cross-entropy of the rotation axis plus the squared error
of the angle on the step that carries it (6.12); the symmetry flag adds one more binary cross-entropy.
``OUT/checkpoint.pt`` is written every epoch; a run with the same OUT resumes from it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import time

import numpy as np
import torch
import torch.nn.functional as F

from . import data
from .model import COMPONENTS, FEATURE, LAYERS, PREV, STEP_INPUTS, STEP_OUTPUTS, Encoder, StepModel


def inputs_targets(seq: np.ndarray):
    """Teacher-forcing inputs ``[T, 9]`` (previous step, zeros first, then this step's axis one-hot) and targets."""
    t = len(seq)
    prev = np.zeros((t, PREV), np.float32)
    prev[1:, :6] = seq[:-1]
    prev[np.arange(t), 6 + np.arange(t) % 3] = 1.0
    return prev, seq


def batch(seqs, idx):
    """Padded ``prev``, ``target`` and ``mask`` for the sequences ``idx``."""
    t = max(len(seqs[i]) for i in idx)
    prev = np.zeros((len(idx), t, PREV), np.float32)
    tgt = np.zeros((len(idx), t, 6), np.float32)
    mask = np.zeros((len(idx), t), np.float32)
    for b, i in enumerate(idx):
        p, s = inputs_targets(seqs[i])
        prev[b, : len(s)], tgt[b, : len(s)], mask[b, : len(s)] = p, s, 1.0
    return torch.from_numpy(prev), torch.from_numpy(tgt), torch.from_numpy(mask)


def losses(step: StepModel, prev, feature, tgt, mask):
    """The per-term mean losses (module docs)."""
    pi_logits, mu, log_sigma, rho, f = step.sequence(prev, feature)
    x = tgt[..., None, 0:2]
    z = (x - mu) / torch.exp(log_sigma)
    one_m = 1 - rho ** 2
    quad = (z[..., 0] ** 2 + z[..., 1] ** 2 - 2 * rho * z[..., 0] * z[..., 1]) / one_m
    log_n = -quad / 2 - math.log(2 * math.pi) - log_sigma.sum(-1) - 0.5 * torch.log(one_m)
    nll = -torch.logsumexp(torch.log_softmax(pi_logits, -1) + log_n, -1)
    n = mask.sum()
    mdn = (nll * mask).sum() / n
    bce = lambda logit, y: (F.binary_cross_entropy_with_logits(logit, y, reduction="none") * mask).sum() / n
    stop = bce(f[..., 0], tgt[..., 5])
    axis = bce(f[..., 1], tgt[..., 3])
    sym = bce(f[..., 3], tgt[..., 4])
    rot_mask = mask * tgt[..., 3]
    rot = ((f[..., 2] - tgt[..., 2]) ** 2 * rot_mask).sum() / rot_mask.sum().clamp(min=1.0)
    return {"mdn": mdn, "stop": stop, "axis": axis, "rotation": rot, "symmetry": sym}


def export(encoder: Encoder, step: StepModel, out: str) -> None:
    """Writes ``OUT/prnn-encoder.onnx`` and ``OUT/prnn-step.onnx`` with the contract metadata."""
    from ..export import add_metadata

    encoder.eval()
    step.eval()
    enc_path, step_path = os.path.join(out, "prnn-encoder.onnx"), os.path.join(out, "prnn-step.onnx")
    torch.onnx.export(encoder, (torch.rand(1, 1, 64, 64),), enc_path, input_names=["depth"],
                      output_names=["feature"], opset_version=17, dynamo=False)
    add_metadata(enc_path, {"parse3d.contract": "prnn-encoder"})
    h = torch.zeros(LAYERS, 1, step.hidden)
    torch.onnx.export(step, (torch.zeros(1, PREV), torch.zeros(1, FEATURE), h, h.clone()), step_path,
                      input_names=STEP_INPUTS, output_names=STEP_OUTPUTS, opset_version=17, dynamo=False)
    add_metadata(step_path, {"parse3d.contract": "prnn-step", "parse3d.hidden": str(step.hidden),
                             "parse3d.layers": str(LAYERS), "parse3d.components": str(COMPONENTS)})


def write_bank(encoder: Encoder, d, seqs_std, norm, path: str) -> None:
    """The feature bank: one entry per training depth map (its feature and its shape's standardised sequence)."""
    encoder.eval()
    with torch.no_grad():
        feats = encoder(torch.from_numpy(d["depths"][:, None])).numpy()
    bank = {
        "norm": norm,
        "features": [[round(float(v), 5) for v in f] for f in feats],
        "shape": [int(o) for o in d["owner"]],
        "sequences": [[[round(float(v), 5) for v in row] for row in s] for s in seqs_std],
    }
    with open(path, "w") as fh:
        json.dump(bank, fh, separators=(",", ":"))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("library")
    ap.add_argument("out")
    ap.add_argument("--minutes", type=float, default=40.0)
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sequences", choices=["parts", "parser"], default="parts",
                    help="ground-truth sequences: the models' parts, or the parser's cuboids (prnn.parsed)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    start = time.time()
    cache = os.path.join(args.out, "data.pkl" if args.sequences == "parts" else "data-parser.pkl")
    if os.path.exists(cache):
        with open(cache, "rb") as fh:
            d = pickle.load(fh)
    else:
        d = data.build(args.library, seed=args.seed, sequences=args.sequences)
        with open(cache, "wb") as fh:
            pickle.dump(d, fh)
    norm = data.norm_of(d["seqs"])
    seqs = [data.standardise(s, norm) for s in d["seqs"]]
    print(f"{len(seqs)} shapes, {len(d['depths'])} depth maps, built in {time.time() - start:.0f} s", flush=True)
    encoder, step = Encoder(), StepModel(args.hidden)
    params = list(encoder.parameters()) + list(step.parameters())
    opt = torch.optim.Adam(params, lr=1e-3)
    ckpt = os.path.join(args.out, "checkpoint.pt")
    epoch, log = 0, []
    if os.path.exists(ckpt):
        state = torch.load(ckpt, map_location="cpu")
        encoder.load_state_dict(state["encoder"])
        step.load_state_dict(state["step"])
        opt.load_state_dict(state["opt"])
        epoch, log = state["epoch"], state["log"]
        print(f"resumed at epoch {epoch}", flush=True)
    rng = np.random.default_rng(args.seed + epoch)
    depths = torch.from_numpy(d["depths"][:, None])
    owner = d["owner"]
    budget = args.minutes * 60
    while time.time() - start < budget:
        order = rng.permutation(len(depths))
        sums = {}
        encoder.train()
        step.train()
        for b0 in range(0, len(order), args.batch):
            if time.time() - start > budget:
                break
            idx = order[b0 : b0 + args.batch]
            prev, tgt, mask = batch(seqs, owner[idx])
            feat = encoder(depths[idx])
            terms = losses(step, prev, feat, tgt, mask)
            loss = sum(terms.values())
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, 5.0)
            opt.step()
            for k, v in terms.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach()) * len(idx)
        epoch += 1
        entry = {"epoch": epoch, "elapsed_s": round(time.time() - start), **{k: v / len(order) for k, v in sums.items()}}
        log.append(entry)
        print(json.dumps(entry), flush=True)
        torch.save({"encoder": encoder.state_dict(), "step": step.state_dict(), "opt": opt.state_dict(),
                    "epoch": epoch, "log": log}, ckpt)
    export(encoder, step, args.out)
    write_bank(encoder, d, seqs, norm, os.path.join(args.out, "prnn-bank.json"))
    with open(os.path.join(args.out, "train_log.json"), "w") as fh:
        json.dump({"hidden": args.hidden, "shapes": len(seqs), "depth_maps": len(depths), "log": log}, fh, indent=1)
    print("exported", args.out, flush=True)


if __name__ == "__main__":
    main()
