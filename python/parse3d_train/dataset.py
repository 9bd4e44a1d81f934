"""Training pairs from parse3d's synthetic-room generator.

:func:`generate` calls ``parse3d synth-room`` (the CLI of this repository) once per seed, writing
``<seed>.png`` and ``<seed>.txt`` (label_cor) into a folder; :class:`SynthRooms` reads them back as tensors with
HorizonNet-style targets:

- ``boundary`` ``[2, W]``: for each column the ceiling and floor boundary of the room polygon, in radians,
  positive downward (CONVENTIONS.md, "HorizonNet bon"), obtained by casting the column's ray against the floor
  polygon recovered from the label_cor corners;
- ``corner`` ``[1, W]``: ``0.96 ** d`` with ``d`` the circular pixel distance to the nearest corner column, as
  HorizonNet's ``y_cor``.

Only numpy is needed to build the targets; :class:`SynthRooms` needs PyTorch.

:func:`build_cache` is the path the bundled model is trained on: it renders rooms through the ``parse3d`` wheel
(``parse3d.synth.room``) with random camera tilts, undoes each tilt with parse3d's own alignment
(``parse3d.pano.align``, exactly as ``parse3d layout`` does at inference), carries the ground-truth corners through
the estimated rotation, and stores area-downsampled panoramas with their targets in one ``.npz``.
"""

from __future__ import annotations

import math
import os
import subprocess
from typing import List, Optional, Sequence, Tuple

import numpy as np

CACHE_FACTOR = 4


def generate(out_dir: str, seeds: Sequence[int], parse3d: str = "parse3d", width: int = 1024,
             extra_args: Sequence[str] = ("--min-walls", "4", "--max-walls", "10")) -> List[str]:
    """Renders one synthetic room per seed with ``parse3d synth-room``; returns the panorama paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for seed in seeds:
        png = os.path.join(out_dir, f"{seed:06d}.png")
        txt = os.path.join(out_dir, f"{seed:06d}.txt")
        if not (os.path.exists(png) and os.path.exists(txt)):
            cmd = [parse3d, "synth-room", "--seed", str(seed), "--width", str(width), "-o", png, "--label", txt]
            subprocess.run(cmd + list(extra_args), check=True)
        paths.append(png)
    return paths


def read_label_cor(path: str) -> np.ndarray:
    """``[2N, 2]`` pixel corners (ceiling/floor alternating), as in the label_cor format."""
    pts = np.loadtxt(path, dtype=np.float64, ndmin=2)
    if pts.shape[1] != 2 or len(pts) < 8 or len(pts) % 2:
        raise ValueError(f"{path}: expected an even number (>= 8) of 'x y' lines, found shape {pts.shape}")
    return pts


def targets_from_corners(corners: np.ndarray, width: int, height: int) -> Tuple[np.ndarray, np.ndarray]:
    """HorizonNet targets ``(bon [2, W], cor [1, W])`` for label_cor ``corners`` on a ``width x height`` panorama."""
    lon = ((corners[:, 0] + 0.5) / width - 0.5) * 2 * math.pi
    lat = (0.5 - (corners[:, 1] + 0.5) / height) * math.pi
    floor_lat, floor_lon = lat[1::2], lon[1::2]
    ceil_lat = lat[0::2]
    if np.any(floor_lat >= 0) or np.any(ceil_lat <= 0):
        raise ValueError("ceiling corners must lie above and floor corners below the horizon")
    cam_h = 1.0
    dist = cam_h / np.tan(-floor_lat)
    xy = np.stack([dist * np.sin(floor_lon), dist * np.cos(floor_lon)], axis=1)
    ceil_z = float(np.median(dist * np.tan(ceil_lat)))
    cols = np.arange(width)
    col_lon = ((cols + 0.5) / width - 0.5) * 2 * math.pi
    rays = np.stack([np.sin(col_lon), np.cos(col_lon)], axis=1)
    a, b = xy, np.roll(xy, -1, axis=0)
    e = b - a
    # Ray t*r hits segment a + s*e: solve [r, -e] [t, s]^T = a.
    det = rays[:, None, 0] * (-e[None, :, 1]) - rays[:, None, 1] * (-e[None, :, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[None, :, 0] * (-e[None, :, 1]) - a[None, :, 1] * (-e[None, :, 0])) / det
        s = (rays[:, None, 0] * a[None, :, 1] - rays[:, None, 1] * a[None, :, 0]) / det
    hit = (np.abs(det) > 1e-12) & (t > 1e-9) & (s >= -1e-9) & (s <= 1 + 1e-9)
    t = np.where(hit, t, np.inf).min(axis=1)
    if not np.all(np.isfinite(t)):
        raise ValueError("the floor polygon does not enclose the camera")
    bon = np.stack([-np.arctan2(ceil_z, t), np.arctan2(cam_h, t)]).astype(np.float32)
    cx = corners[0::2, 0]
    d = np.abs(cols[:, None] - cx[None, :])
    d = np.minimum(d, width - d).min(axis=1)
    cor = (0.96 ** d).astype(np.float32)[None]
    return bon, cor


class SynthRooms:
    """A PyTorch dataset over a folder written by :func:`generate` (random horizontal rotations and flips as
    augmentation when ``augment``)."""

    def __init__(self, folder: str, augment: bool = True, seed: Optional[int] = None) -> None:
        self.items = sorted(
            os.path.join(folder, f[:-4]) for f in os.listdir(folder)
            if f.endswith(".png") and os.path.exists(os.path.join(folder, f[:-4] + ".txt"))
        )
        if not self.items:
            raise ValueError(f"{folder}: no <name>.png with <name>.txt pairs (run parse3d_train.dataset.generate)")
        self.augment = augment
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int):
        import torch
        from PIL import Image

        base = self.items[i]
        img = np.asarray(Image.open(base + ".png").convert("RGB"), dtype=np.float32) / 255.0
        h, w = img.shape[:2]
        bon, cor = targets_from_corners(read_label_cor(base + ".txt"), w, h)
        if self.augment:
            shift = int(self.rng.integers(w))
            img, bon, cor = np.roll(img, shift, axis=1), np.roll(bon, shift, axis=1), np.roll(cor, shift, axis=1)
            if self.rng.random() < 0.5:
                img, bon, cor = img[:, ::-1], bon[:, ::-1], cor[:, ::-1]
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1)))
        return x, torch.from_numpy(np.ascontiguousarray(bon)), torch.from_numpy(np.ascontiguousarray(cor))


def _area_downsample(img: np.ndarray, factor: int) -> np.ndarray:
    """Mean over ``factor x factor`` pixel blocks (``H x W x C`` uint8 -> uint8)."""
    h, w, c = img.shape
    blocks = img.reshape(h // factor, factor, w // factor, factor, c).astype(np.float32)
    return np.clip(blocks.mean(axis=(1, 3)) + 0.5, 0, 255).astype(np.uint8)


#: Wall counts of the training rooms and their weights: most real rooms are boxes or L-shapes, a few have many
#: walls (up to 16). Drawing uniformly over 4-12 walls, as the first bundled model did, taught it to expect corners
#: everywhere.
WALL_COUNTS = (4, 6, 8, 10, 12, 14, 16)
WALL_WEIGHTS = (0.40, 0.25, 0.14, 0.09, 0.06, 0.035, 0.025)


def _jpeg(img: np.ndarray, quality: int) -> np.ndarray:
    """``img`` (uint8 ``H x W x 3``) through a JPEG encode and decode at ``quality``."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="JPEG", quality=int(quality))
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB"))


def aligned_room(seed: int, max_tilt_deg: float = 10.0, width: int = 1024, realistic: bool = True):
    """One synthetic room, tilted, then aligned by parse3d: ``(aligned image, label_cor corners in it)``.

    With ``realistic`` (the default) the room has parse3d's realistic look (procedural furniture, open doorways,
    wall finishes, camera exposure and vignetting), a wall count drawn from :data:`WALL_COUNTS`, and half of the
    panoramas go through JPEG (quality 50-95) before alignment, as users' photos do. Returns ``None`` when no floor
    plan of the drawn wall count was found or parse3d's alignment finds no vanishing directions (such rooms are
    skipped and counted)."""
    from parse3d import pano, synth

    rng = np.random.default_rng(seed)
    if realistic:
        walls = int(rng.choice(WALL_COUNTS, p=np.asarray(WALL_WEIGHTS) / sum(WALL_WEIGHTS)))
        options = dict(min_walls=walls, max_walls=walls, furniture=int(rng.integers(0, 9)), supersample=False,
                       realistic=True)
    else:
        options = dict(min_walls=4, max_walls=12, furniture=int(rng.integers(0, 7)))
    try:
        room = synth.room(seed, width=width, max_tilt_deg=max_tilt_deg, noise=float(rng.uniform(0.0, 0.04)),
                          **options)
    except ValueError:
        return None
    image = room["image"]
    if realistic and rng.random() < 0.5:
        image = _jpeg(image, int(rng.integers(50, 96)))
    try:
        aligned, aligned_from_input, _ = pano.align(image)
    except ValueError:
        return None
    h = width // 2
    level_rays = pano.px_to_ray(np.asarray(room["corners"], dtype=np.float64), (h, width))
    input_rays = level_rays @ np.asarray(room["level_from_input"])  # rows: L^T r
    aligned_rays = input_rays @ np.asarray(aligned_from_input).T  # rows: R r
    return aligned, pano.ray_to_px(aligned_rays, (h, width))


def _cache_item(args):
    seed, max_tilt_deg, width, factor, realistic = args
    out = aligned_room(seed, max_tilt_deg, width, realistic)
    if out is None:
        return None
    aligned, corners = out
    try:
        bon, cor = targets_from_corners(corners, width, width // 2)
    except ValueError:
        return None
    return _area_downsample(aligned, factor), bon, cor


def build_cache(path: str, seeds: Sequence[int], max_tilt_deg: float = 10.0, width: int = 1024,
                factor: int = CACHE_FACTOR, processes: int = 2, realistic: bool = True) -> int:
    """Writes ``path`` (``.npz``: ``images`` ``[N, H/f, W/f, 3]`` uint8, ``bon`` ``[N, 2, W]``, ``cor``
    ``[N, 1, W]``, ``seeds``) for the rooms of ``seeds`` (see :func:`aligned_room`); returns how many rooms were
    skipped."""
    from multiprocessing import Pool

    jobs = [(int(s), max_tilt_deg, width, factor, realistic) for s in seeds]
    with Pool(processes) as pool:
        results = pool.map(_cache_item, jobs, chunksize=8)
    kept = [(s, r) for s, r in zip(seeds, results) if r is not None]
    if not kept:
        raise ValueError("no usable room: every alignment failed")
    np.savez(path, images=np.stack([r[0] for _, r in kept]), bon=np.stack([r[1] for _, r in kept]),
             cor=np.stack([r[2] for _, r in kept]), seeds=np.asarray([s for s, _ in kept], dtype=np.int64))
    return len(results) - len(kept)


class CachedRooms:
    """A PyTorch dataset over a cache written by :func:`build_cache`, with HorizonNet's augmentations (random
    horizontal rotation and flip) plus a random mix of photometric changes for robustness to real cameras:
    exposure, contrast, gamma, white balance, saturation, blur, JPEG artefacts and noise."""

    def __init__(self, path: str, indices: Optional[Sequence[int]] = None, augment: bool = True,
                 seed: int = 0, mixed: bool = True) -> None:
        data = np.load(path)
        self.images, self.bon, self.cor = data["images"], data["bon"], data["cor"]
        self.indices = np.arange(len(self.images)) if indices is None else np.asarray(indices)
        self.augment = augment
        self.mixed = mixed
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, i: int):
        import torch

        k = self.indices[i]
        img = self.images[k].astype(np.float32) / 255.0
        bon, cor = self.bon[k], self.cor[k]
        if self.augment:
            rng = self.rng
            factor = bon.shape[1] // img.shape[1]
            shift = int(rng.integers(img.shape[1]))
            img, bon, cor = np.roll(img, shift, axis=1), np.roll(bon, shift * factor, 1), np.roll(cor, shift * factor, 1)
            if rng.random() < 0.5:
                img, bon, cor = img[:, ::-1], bon[:, ::-1], cor[:, ::-1]
            img = _photometric(img, rng, self.mixed)
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1)))
        return x, torch.from_numpy(np.ascontiguousarray(bon)), torch.from_numpy(np.ascontiguousarray(cor))


def _photometric(img: np.ndarray, rng: np.random.Generator, mixed: bool = True) -> np.ndarray:
    """A random mix of camera-like changes of ``img`` (float ``H x W x 3`` in [0, 1]), each applied or not; without
    ``mixed`` only exposure, white balance, contrast, gamma and noise (the shipped model's augmentation)."""
    if mixed and rng.random() < 0.3:
        # Blur: a 3-tap box along both axes (wrapping in width, as the panorama does).
        img = (np.roll(img, 1, axis=1) + img + np.roll(img, -1, axis=1)) / 3.0
        img = np.concatenate([img[:1], (img[:-2] + img[1:-1] + img[2:]) / 3.0, img[-1:]], axis=0)
    gain = rng.uniform(0.6, 1.4) * rng.uniform(0.85, 1.15, size=3)
    mean = img.mean()
    img = (img - mean) * rng.uniform(0.7, 1.3) + mean
    img = np.clip(img * gain, 0.0, 1.0) ** rng.uniform(0.7, 1.4)
    if mixed and rng.random() < 0.4:
        grey = img.mean(axis=2, keepdims=True)
        img = grey + (img - grey) * rng.uniform(0.5, 1.4)
    if mixed and rng.random() < 0.3:
        img = _jpeg((np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8), int(rng.integers(50, 95))) / 255.0
    if rng.random() < 0.5:
        img = img + rng.normal(0.0, rng.uniform(0.0, 0.03), size=img.shape)
    return np.clip(img, 0.0, 1.0).astype(np.float32)
