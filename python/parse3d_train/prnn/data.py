"""Ground-truth 3D-PRNN sequences and depth maps from procedural furniture.

A shape is the cuboid parts of one ``parts.json`` (``parse3d synth-library``), in the furniture model frame
(CONVENTIONS.md: z up, front toward -y). It is normalised into the unit frame (bounding-box centre at the origin,
longest side 1). Parts with a mirror partner across x = 0 keep only their x >= 0 copy and carry the symmetry flag
(the seed trains on one side of symmetric shapes); the largest ``MAX_PRIMITIVES`` by volume are kept and sorted by
height (centre z, bottom first).

Each primitive gives 3 steps, one per axis j = x, y, z, of 6 values (the fields of the seed's t7 sequences):
``(size_j, centre_j, rotation, rotation_axis_is_j, symmetric, end)``; ``end`` is 1 on the last step of the shape.
Sizes and centres are standardised per axis with the training set's mean and std (the bank's ``norm``).

Depth maps are orthographic renders (ray/box intersection) from 5 views, elevation in [-20, 20] degrees and
azimuth within 45 degrees of the front, then :func:`normalise_depth`, which ``parse3d_primitives::prnn::depth``
mirrors exactly: crop to the foreground's bounding square (10 % margin), nearest-neighbour resample to 64 x 64,
foreground depth mapped to [0.2, 1] (nearest 1), background 0.
"""

from __future__ import annotations

import json
import os
from typing import Dict, List, Sequence, Tuple

import numpy as np

MAX_PRIMITIVES = 11
SIZE = 64
VIEWS = 5
STEP_VALUES = 6
MIRROR_TOL = 1e-3


def rotation_axis_angle(rot: np.ndarray) -> Tuple[int, float]:
    """The dominant axis (0, 1, 2) and angle (radians) of a box rotation; axis 0 and angle 0 for identity."""
    angle = float(np.arccos(np.clip((np.trace(rot) - 1.0) / 2.0, -1.0, 1.0)))
    if angle < 1e-6:
        return 0, 0.0
    v = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    axis = int(np.argmax(np.abs(v)))
    return axis, angle if v[axis] >= 0 else -angle


def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """The rotation by ``angle`` about coordinate axis ``axis``."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def unit_frame(parts: Sequence[dict]):
    """The parts' ``(centres, sizes, rotations)`` and the unit frame of the model: the centre ``mid`` of the
    parts' bounding box and its longest side ``scale`` (unit-frame point = (point - mid) / scale)."""
    centres = np.array([p["centre"] for p in parts], float)
    sizes = np.array([p["size"] for p in parts], float)
    rots = [np.array(p["rotation"], float) for p in parts]
    corners = []
    for c, s, r in zip(centres, sizes, rots):
        half = np.abs(r) @ (s / 2)
        corners += [c - half, c + half]
    corners = np.array(corners)
    lo, hi = corners.min(0), corners.max(0)
    return centres, sizes, rots, (lo + hi) / 2, float((hi - lo).max())


def shape_primitives(parts: Sequence[dict], frame: Sequence[dict] = (), mirror_tol: float = MIRROR_TOL) -> List[dict]:
    """Normalised, de-mirrored, height-sorted primitives of one furniture model (see the module docs), in the unit
    frame of ``frame`` (the model's parts, when ``parts`` are the parser's cuboids of it) or of ``parts`` itself;
    two cuboids are mirror partners when they agree within ``mirror_tol`` (unit-frame units)."""
    centres, sizes, rots, mid, scale = unit_frame(parts)
    if frame:
        _, _, _, mid, scale = unit_frame(frame)
    prims = []
    used = np.zeros(len(parts), bool)
    for i in range(len(parts)):
        if used[i]:
            continue
        c = (centres[i] - mid) / scale
        s = sizes[i] / scale
        partner = None
        for j in range(len(parts)):
            if j != i and not used[j]:
                cj = (centres[j] - mid) / scale
                if np.allclose(cj * [-1, 1, 1], c, atol=mirror_tol) and np.allclose(sizes[j] / scale, s, atol=mirror_tol):
                    partner = j
                    break
        used[i] = True
        sym = False
        if partner is not None and abs(c[0]) > mirror_tol:
            used[partner] = True
            sym = True
            if c[0] < 0:
                c = (centres[partner] - mid) / scale
                rots[i] = rots[partner]
        axis, angle = rotation_axis_angle(rots[i])
        prims.append({"size": s, "centre": c, "axis": axis, "angle": angle, "sym": sym})
    prims.sort(key=lambda p: -float(np.prod(p["size"])))
    prims = prims[:MAX_PRIMITIVES]
    prims.sort(key=lambda p: float(p["centre"][2]))
    return prims


def raw_sequence(prims: Sequence[dict]) -> np.ndarray:
    """``[3 * n, 6]`` unstandardised steps of a primitive list (module docs)."""
    rows = []
    for k, p in enumerate(prims):
        for j in range(3):
            end = 1.0 if (k == len(prims) - 1 and j == 2) else 0.0
            rows.append([p["size"][j], p["centre"][j], p["angle"], 1.0 if p["axis"] == j and p["angle"] != 0 else 0.0,
                         1.0 if p["sym"] else 0.0, end])
    return np.array(rows, np.float32)


def boxes_of(prims: Sequence[dict], mirrored: bool = True) -> List[Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(centre, size, rotation)`` of every primitive, with the mirror copies of symmetric ones."""
    out = []
    for p in prims:
        r = axis_rotation(p["axis"], p["angle"])
        out.append((np.asarray(p["centre"]), np.asarray(p["size"]), r))
        if mirrored and p["sym"]:
            m = np.diag([-1.0, 1.0, 1.0])
            out.append((np.asarray(p["centre"]) * [-1, 1, 1], np.asarray(p["size"]), m @ r @ m))
    return out


def render_depth(boxes, azimuth: float, elevation: float, res: int = 128) -> np.ndarray:
    """Orthographic depth (distance along the view ray, 0 = background) of boxes seen from a direction."""
    # Camera looks toward the origin from direction d (azimuth 0 = from the front, -y).
    ca, sa, ce, se = np.cos(azimuth), np.sin(azimuth), np.cos(elevation), np.sin(elevation)
    d = -np.array([sa * ce, -ca * ce, se])  # view direction (from camera to the object)
    right = np.array([ca, sa, 0.0])
    up = np.cross(right, d)
    u = (np.arange(res) + 0.5) / res * 1.8 - 0.9
    uu, vv = np.meshgrid(u, -u)
    origins = uu[..., None] * right + vv[..., None] * up - 2.0 * d
    o = origins.reshape(-1, 3)
    best = np.full(len(o), np.inf)
    for c, s, r in boxes:
        lo_o = (o - c) @ r
        dd = d @ r
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-s / 2 - lo_o) / dd
            t2 = (s / 2 - lo_o) / dd
        tmin = np.nanmax(np.minimum(t1, t2), axis=1)
        tmax = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (tmax >= tmin) & (tmax > 0)
        best = np.where(hit & (tmin < best), tmin, best)
    depth = np.where(np.isfinite(best), best, 0.0)
    return depth.reshape(res, res).astype(np.float32)


def normalise_depth(depth: np.ndarray, size: int = SIZE) -> np.ndarray:
    """The encoder input of a depth map (module docs); raises ValueError when nothing is in the foreground."""
    fg = depth > 0
    if not fg.any():
        raise ValueError("depth map has no foreground")
    rows, cols = np.nonzero(fg)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    side = max(r1 - r0, c1 - c0) * 1.1
    cr, cc = (r0 + r1) / 2, (c0 + c1) / 2
    idx = (np.arange(size) + 0.5) / size * side - side / 2
    ri = np.floor(cr + idx).astype(int)
    ci = np.floor(cc + idx).astype(int)
    h, w = depth.shape
    okr, okc = (ri >= 0) & (ri < h), (ci >= 0) & (ci < w)
    out = np.zeros((size, size), np.float32)
    sub = depth[np.clip(ri, 0, h - 1)][:, np.clip(ci, 0, w - 1)] * okr[:, None] * okc[None, :]
    vals = depth[fg]
    dmin, dmax = float(vals.min()), float(vals.max())
    span = max(dmax - dmin, 1e-6)
    out = np.where(sub > 0, 1.0 - 0.8 * (sub - dmin) / span, 0.0).astype(np.float32)
    return out


def load_library(root: str, suffix: str = ".parts.json") -> List[Tuple[str, list]]:
    """Every ``*{suffix}`` under ``root`` as ``(name, parts)``, sorted by name."""
    found = []
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(suffix):
                with open(os.path.join(dirpath, f)) as fh:
                    found.append((f[: -len(suffix)], json.load(fh)["parts"]))
    return sorted(found)


#: Mirror tolerance for the parser's cuboids (unit-frame units): about one voxel of its 40-voxel grid, where the
#: detected symmetry plane lies.
PARSED_MIRROR_TOL = 0.025


def build(root: str, seed: int = 0, sequences: str = "parts") -> Dict[str, object]:
    """Sequences, depth maps (``[N * VIEWS, 64, 64]``) and names of the library at ``root``. The depth maps render
    the model's parts; the sequences are the parts (``sequences="parts"``) or the parser's cuboids of them
    (``"parser"``: the ``*.parsed.json`` that :mod:`.parsed` writes, in the parts' unit frame)."""
    if sequences not in ("parts", "parser"):
        raise ValueError(f"sequences: expected 'parts' or 'parser', found {sequences!r}")
    rng = np.random.default_rng(seed)
    parsed = dict(load_library(root, ".parsed.json")) if sequences == "parser" else {}
    names, seqs, prims_all, depths, owner = [], [], [], [], []
    for name, parts in load_library(root):
        if sequences == "parser":
            if name not in parsed:
                raise FileNotFoundError(f"{root}: no {name}.parsed.json (run python -m parse3d_train.prnn.parsed)")
            prims = shape_primitives(parsed[name], frame=parts, mirror_tol=PARSED_MIRROR_TOL)
        else:
            prims = shape_primitives(parts)
        names.append(name)
        prims_all.append(prims)
        seqs.append(raw_sequence(prims))
        boxes = boxes_of(prims)
        for _ in range(VIEWS):
            az = np.radians(rng.uniform(-45, 45))
            el = np.radians(rng.uniform(-20, 20))
            depths.append(normalise_depth(render_depth(boxes, az, el)))
            owner.append(len(names) - 1)
    return {"names": names, "prims": prims_all, "seqs": seqs, "depths": np.stack(depths), "owner": np.array(owner)}


def norm_of(seqs: Sequence[np.ndarray]) -> Dict[str, list]:
    """Per-axis mean and std of sizes and centres (the bank's ``norm``)."""
    allr = np.concatenate(seqs)
    axis = np.tile(np.arange(3), len(allr) // 3)
    out = {"size_mean": [], "size_std": [], "centre_mean": [], "centre_std": []}
    for j in range(3):
        rows = allr[axis == j]
        out["size_mean"].append(float(rows[:, 0].mean()))
        out["size_std"].append(float(rows[:, 0].std() + 1e-6))
        out["centre_mean"].append(float(rows[:, 1].mean()))
        out["centre_std"].append(float(rows[:, 1].std() + 1e-6))
    return out


def standardise(seq: np.ndarray, norm: Dict[str, list]) -> np.ndarray:
    """A raw sequence with sizes and centres standardised per axis."""
    out = seq.copy()
    axis = np.tile(np.arange(3), len(seq) // 3)
    out[:, 0] = (seq[:, 0] - np.array(norm["size_mean"])[axis]) / np.array(norm["size_std"])[axis]
    out[:, 1] = (seq[:, 1] - np.array(norm["centre_mean"])[axis]) / np.array(norm["centre_std"])[axis]
    return out
