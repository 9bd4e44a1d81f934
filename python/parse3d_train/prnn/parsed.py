"""Ground-truth sequences from the cuboid parser, the seed's pipeline: each procedural model parsed by
``parse3d fit-primitives``, the parser of ``parse3d_primitives`` (Algorithm 6.2).

``python -m parse3d_train.prnn.parsed LIBRARY --parse3d BIN [--jobs 2]`` writes, next to every ``NAME.parts.json``
of a ``parse3d synth-library`` folder, ``NAME.parsed.json``: ``{"parts": [...]}`` with the parser's cuboids
(``centre``, ``size``, ``rotation``, in the model frame of the parts). The input of each parse is the model's parts
written as closed boxes (``NAME.boxes.obj``, the solid the depth maps of :mod:`.data` render), so parser and depth see
the same shape. The parts are the exact answer, so the run also prints the parser's check on the library: the
primitive count against the part count, and the 30³ IoU of the parse (``parse3d eval-primitives``).

Each cuboid is written in a canonical form first (:func:`canonical_box`): the same box, with its axes relabelled so
that its rotation is the smallest one, and snapped to the identity within ``SNAP_DEGREES``. The parser's boxes of
axis-aligned parts come out turned by a fraction of a degree about arbitrary axes, or by a right angle with two sizes
swapped; unsnapped, the step model's rotation-axis labels of such boxes are noise.
``train --sequences parser`` then trains on these instead of the parts.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import data
from .heldout import write_obj


SNAP_DEGREES = 2.0
"""Rotations of a canonical box within this angle of the identity are snapped to it (the parser's residual turn of
an axis-aligned part is a fraction of a degree; the generator's own turned parts are not near it)."""


def canonical_box(centre, size, rotation, snap_degrees: float = SNAP_DEGREES):
    """The same box as ``(centre, size, rotation)`` (world_from_box, columns the box axes) with its axes permuted
    and their signs chosen so that the rotation is nearest the identity, and snapped to it within ``snap_degrees``.
    Returns ``(centre, size, rotation)`` as lists."""
    r = np.asarray(rotation, float)
    s = np.asarray(size, float)
    # World axis k takes the box axis most aligned with it (a greedy assignment, largest alignment first).
    order = sorted(((abs(r[k, j]), k, j) for k in range(3) for j in range(3)), reverse=True)
    take, used_k, used_j = {}, set(), set()
    for _, k, j in order:
        if k not in used_k and j not in used_j:
            take[k] = j
            used_k.add(k)
            used_j.add(j)
    cols = [take[k] for k in range(3)]
    q = r[:, cols] * np.sign([r[k, cols[k]] or 1.0 for k in range(3)])
    if np.linalg.det(q) < 0:
        # A reflection: flip the least aligned axis back (the box is the same either way).
        k = int(np.argmin([abs(q[i, i]) for i in range(3)]))
        q[:, k] = -q[:, k]
    angle = np.degrees(np.arccos(np.clip((np.trace(q) - 1.0) / 2.0, -1.0, 1.0)))
    if angle < snap_degrees:
        q = np.eye(3)
    return list(map(float, centre)), [float(s[j]) for j in cols], q.tolist()


def model_boxes(parts):
    """The parts as ``(centre, size, rotation)`` in the model frame."""
    return [(np.array(p["centre"], float), np.array(p["size"], float), np.array(p["rotation"], float)) for p in parts]


def parse_one(parse3d: str, name: str, parts: list, folder: str) -> dict:
    """Parses one model's boxes; writes ``NAME.parsed.json`` and returns the check's figures."""
    obj = os.path.join(folder, name + ".boxes.obj")
    write_obj(model_boxes(parts), obj)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([parse3d, "fit-primitives", obj, "-o", tmp], check=True, capture_output=True)
        with open(os.path.join(tmp, "primitives.json")) as fh:
            prims = json.load(fh)["primitives"]
        ev = subprocess.run([parse3d, "eval-primitives", os.path.join(tmp, "primitives.json"), obj, "--json"],
                            check=True, capture_output=True, text=True)
    boxes = [canonical_box(p["centre"], p["size"], p["rotation"]) for p in prims]
    out = {"parts": [{"centre": c, "size": sz, "rotation": r} for c, sz, r in boxes]}
    tmp_path = os.path.join(folder, name + ".parsed.json.tmp")
    with open(tmp_path, "w") as fh:
        json.dump(out, fh)
    os.replace(tmp_path, os.path.join(folder, name + ".parsed.json"))
    return {"name": name, "parts": len(parts), "primitives": len(prims), "iou": json.loads(ev.stdout)["iou_30"]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("library")
    ap.add_argument("--parse3d", required=True)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    todo = []
    for dirpath, _, files in os.walk(args.library):
        for f in sorted(files):
            if f.endswith(".parts.json"):
                with open(os.path.join(dirpath, f)) as fh:
                    todo.append((f[: -len(".parts.json")], json.load(fh)["parts"], dirpath))
    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(lambda t: parse_one(args.parse3d, *t), sorted(todo)))
    within = sum(abs(r["primitives"] - r["parts"]) <= 1 for r in rows)
    kept = [min(r["parts"], data.MAX_PRIMITIVES) for r in rows]
    print(json.dumps({
        "models": len(rows),
        "mean_iou": round(float(np.mean([r["iou"] for r in rows])), 4),
        "part_count_within_1": within,
        "mean_parts": round(float(np.mean([r["parts"] for r in rows])), 2),
        "mean_parts_kept": round(float(np.mean(kept)), 2),
        "mean_primitives": round(float(np.mean([r["primitives"] for r in rows])), 2),
    }))


if __name__ == "__main__":
    main()
