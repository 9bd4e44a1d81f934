"""Checks that networks exported straight from other projects' PyTorch code run through parse3d unchanged.

``python -m parse3d_train.check_foreign [--parse3d PATH] [--out DIR]`` (needs ``torch``, ``onnx`` and the
``parse3d`` wheel):

1. exports the HorizonNet-like and LayoutNet-like stand-ins of :mod:`parse3d_train.standin` as foreign code would
   (no parse3d metadata, PyTorch's default output names);
2. feeds the same panorama (a parse3d synthetic room) to PyTorch and to ``parse3d.LayoutModel.predict_raw`` with
   the contract given by option only, and prints the largest absolute difference of every output (heat maps
   compared as probabilities, since parse3d applies the sigmoid to declared logits);
3. runs ``parse3d layout IMAGE --model it.onnx --contract ... --logits|--probabilities`` and checks that a valid ``layout.json`` (at least 4
   walls, ``z0 > 0 > z1``) comes out.

Exits non-zero when a difference exceeds ``--tol`` (1e-4) or a layout is missing or invalid.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile


def main(argv=None) -> int:
    """Command-line entry point; see the module docstring."""
    import numpy as np
    import torch
    from PIL import Image

    import parse3d
    from parse3d import pano, synth

    from .standin import build_horizonnet_like, build_layoutnet_like

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parse3d", default="parse3d", help="the parse3d executable")
    ap.add_argument("--out", default=None, help="folder for the exports and layouts (default: a temporary one)")
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=7, help="synthetic room used as the input panorama")
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="parse3d_foreign_")
    os.makedirs(out, exist_ok=True)

    room = synth.room(args.seed, width=1024)
    img = room["image"]
    img_path = os.path.join(out, "room.png")
    Image.fromarray(img).save(img_path)
    x_rgb = torch.from_numpy(img.astype(np.float32).transpose(2, 0, 1)[None] / 255.0)
    line_map = pano.align(img, line_map=True)[3].astype(np.float32)
    if line_map.max() > 1.0:
        line_map = line_map / 255.0
    x_6 = torch.cat([x_rgb, torch.from_numpy(line_map.transpose(2, 0, 1)[None].copy())], dim=1)

    torch.manual_seed(0)
    cases = [
        ("horizonnet_standin.onnx", build_horizonnet_like(), x_rgb, "input", "layout-1d", ["--logits"],
         {"boundary": lambda o: o[0], "corner": lambda o: torch.sigmoid(o[1])}),
        ("layoutnet_standin.onnx", build_layoutnet_like(), x_6, "x", "layout-2d", ["--probabilities"],
         {"edges": lambda o: o[0], "corners": lambda o: o[1]}),
    ]
    failed = False
    print(f"parse3d {getattr(parse3d, '__version__', '?')}, torch {torch.__version__}, input {args.seed}")
    for name, module, x, in_name, contract, flags, roles in cases:
        module.eval()
        path = os.path.join(out, name)
        torch.onnx.export(module, (torch.rand_like(x),), path, input_names=[in_name], opset_version=17, dynamo=False)
        with torch.no_grad():
            ref = module(x)
        model = parse3d.LayoutModel(path, contract=contract, logits="--logits" in flags, align=False)
        got = model.predict_raw(img, line_map=line_map if contract == "layout-2d" else None)
        for role, pick in roles.items():
            want = pick(ref).numpy()
            have = np.asarray(got[role]).reshape(want.shape)
            diff = float(np.abs(have - want).max())
            ok = diff <= args.tol
            failed |= not ok
            print(f"{name:26s} {role:9s} shape {list(want.shape)}  max |parse3d - torch| = {diff:.2e}  "
                  f"{'ok' if ok else 'FAIL'}")
        run_dir = os.path.join(out, "layout_" + contract)
        cmd = [args.parse3d, "layout", img_path, "--model", path, "--contract", contract, *flags, "-o", run_dir]
        subprocess.run(cmd, check=True)
        with open(os.path.join(run_dir, "room", "layout.json")) as f:
            lay = json.load(f)
        walls = len(lay["uv"]) // 2
        valid = walls >= 4 and lay["z0"] > 0 > lay["z1"]
        failed |= not valid
        print(f"{name:26s} parse3d layout --contract {contract}: {walls} walls, z0 {lay['z0']:.3f}, "
              f"z1 {lay['z1']:.3f} (HorizonNet scale: ceiling at 50)  {'ok' if valid else 'FAIL'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
