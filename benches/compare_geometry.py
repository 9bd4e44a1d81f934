"""Peer comparison of parse3d's geometry (point clouds, metrics, voxels) against
Open3D, SciPy and point-cloud-utils on identical inputs, in one run.

Usage (from the repository root, with the parse3d wheel importable):

    python benches/compare_geometry.py [--quick]

Missing peers are installed from PyPI with pip. Open3D needs the system
library libusb-1.0 on Debian 12 (`apt-get install -y libusb-1.0-0`); the script
tries that when running as root and otherwise says what to run.

Every case prints the peer's median time, parse3d's median time, the ratio
peer / parse3d (above 1 means parse3d is faster) and an accuracy comparison.
Other engineers add their cases (rendering, Poisson sampling) to CASES.
"""

from __future__ import annotations

import argparse
import ctypes.util
import importlib
import importlib.util
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("PARSE3D_SHARED_DATA", REPO.parent / "shared" / "data"))

PEERS = {"open3d": "open3d", "scipy": "scipy", "trimesh": "trimesh", "point_cloud_utils": "point-cloud-utils"}


def ensure_peers() -> None:
    """Installs missing peers from PyPI; makes sure Open3D's libusb is present."""
    missing = [pkg for mod, pkg in PEERS.items() if importlib.util.find_spec(mod) is None]
    if missing:
        print(f"installing from PyPI: {' '.join(missing)}", flush=True)
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", *missing])
    if ctypes.util.find_library("usb-1.0") is None:
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            print("installing libusb-1.0-0 (needed by open3d) with apt-get", flush=True)
            subprocess.call(["apt-get", "install", "-y", "-q", "libusb-1.0-0"], stdout=subprocess.DEVNULL)
        else:
            sys.exit("open3d needs libusb-1.0: run `sudo apt-get install -y libusb-1.0-0` and retry")


def median_time(fn, repeat: int) -> tuple[float, object]:
    """Median wall time of `repeat` calls after one warm-up call, and the last result."""
    result = fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def report(name: str, peer: str, t_peer: float, t_ours: float, accuracy: str) -> None:
    print(f"{name:<32} {peer:<18} {t_peer * 1e3:>10.2f} ms {t_ours * 1e3:>10.2f} ms {t_peer / t_ours:>8.2f}x  {accuracy}")


def wavy_sphere(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Points on a bumpy closed surface and their exact normals."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # r(d) = 1 + 0.1 sin(3x) cos(4z); normal = grad(|p| - r(p/|p|)) evaluated numerically.
    def f(p):
        u = p / np.linalg.norm(p, axis=1, keepdims=True)
        return np.linalg.norm(p, axis=1) - (1 + 0.1 * np.sin(3 * u[:, 0]) * np.cos(4 * u[:, 2]))
    r = 1 + 0.1 * np.sin(3 * d[:, 0]) * np.cos(4 * d[:, 2])
    p = d * r[:, None]
    h = 1e-5
    g = np.stack([(f(p + h * e) - f(p - h * e)) / (2 * h) for e in np.eye(3)], axis=1)
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    return p.astype(np.float32), g


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = np.abs((a * b).sum(axis=1)) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))


def case_normals(p3d, repeat):
    import open3d as o3d

    pts, truth = wavy_sphere(100_000, 1)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts.astype(np.float64)))

    def peer():
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=6))
        return np.asarray(pcd.normals)

    t_peer, n_peer = median_time(peer, repeat)
    t_ours, (n_ours, _) = median_time(lambda: p3d.geometry.estimate_normals(pts, k=6), repeat)
    acc = f"median angle error: open3d {np.median(angle_deg(n_peer, truth)):.3f} deg, parse3d {np.median(angle_deg(n_ours, truth)):.3f} deg"
    report("normals kNN-6, 100k", "open3d", t_peer, t_ours, acc)


def rigid_pair(n: int, seed: int):
    dst, _ = wavy_sphere(n, seed)
    src_base, _ = wavy_sphere(n, seed + 1)
    c, s = np.cos(0.05), np.sin(0.05)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    t = np.array([0.02, -0.01, 0.01])
    src = ((src_base - t) @ rot).astype(np.float32)  # dst = R src + t
    gt = np.eye(4)
    gt[:3, :3], gt[:3, 3] = rot, t
    return src, dst, gt


def icp_rows(p3d, repeat, name: str, src: np.ndarray, dst: np.ndarray, max_d: float, error, fixed: int = 0,
             absolute: bool = False) -> None:
    """Times Open3D's and parse3d's point-to-point and point-to-plane ICP of `src` onto `dst` from the identity
    (30 iterations at most, the same criteria), and reports `error(T)` of each final `dst_from_src`.

    By default the criteria have the same numbers but not the same meaning: Open3D stops when fitness and RMSE
    change by less than them in absolute terms, parse3d (its defaults) when they change by less than them relative
    to their values. With `absolute`, parse3d gets them as its absolute tolerances, Open3D's meaning. With
    `fixed` > 0 both sides run exactly `fixed` updates instead (Open3D with zero tolerances, parse3d capped below
    the iteration at which its own criteria stop it), so the work compared is the same."""
    import open3d as o3d

    reg = o3d.pipelines.registration
    s = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src.astype(np.float64)))
    d = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(dst.astype(np.float64)))
    iters = fixed or 30
    tol = 0.0 if fixed else 1e-6
    criteria = reg.ICPConvergenceCriteria(relative_fitness=tol, relative_rmse=tol, max_iteration=iters)
    for mode, est in (
        ("point_to_point", reg.TransformationEstimationPointToPoint()),
        ("point_to_plane", reg.TransformationEstimationPointToPlane()),
    ):
        def peer():
            # Like for like: both start from bare points, so the peer estimates its target normals too
            # (kNN-6, as parse3d) when the mode needs them.
            target = d
            if mode == "point_to_plane":
                target = o3d.geometry.PointCloud(d.points)
                target.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=6))
            return reg.registration_icp(s, target, max_d, np.eye(4), est, criteria)

        t_peer, r_peer = median_time(peer, repeat)
        tolerances = {}
        if absolute:
            tolerances = dict(relative_fitness=0.0, relative_rmse=0.0, absolute_fitness=tol, absolute_rmse=tol)
        t_ours, ours = median_time(
            lambda: p3d.geometry.icp(src, dst, mode=mode.replace("_", "-"), max_distance=max_d, max_iterations=iters,
                                     **tolerances),
            repeat,
        )
        if fixed and ours.iterations != fixed:
            print(f"ICP {mode}, {name}: parse3d converged after {ours.iterations} < {fixed} iterations; row skipped")
            continue
        acc = (f"final rmse: open3d {r_peer.inlier_rmse:.5f}, parse3d {ours.inlier_rmse:.5f}; fitness: open3d "
               f"{r_peer.fitness:.4f}, parse3d {ours.fitness:.4f}; "
               f"{error(np.asarray(r_peer.transformation), ours.dst_from_src)}")
        note = " (both times include the target normals)" if mode == "point_to_plane" else ""
        label = f"ICP {mode}, {name}" + (f", {fixed} it." if fixed else "") + (", Open3D's criteria" if absolute else "")
        acc += f"; updates: parse3d {ours.iterations}"
        report(label, "open3d", t_peer, t_ours, acc + note)


def case_icp(p3d, repeat):
    src, dst, gt = rigid_pair(10_000, 2)

    def error(t_peer, t_ours):
        return (f"max |T - T_true|: open3d {np.abs(t_peer - gt).max():.2e}, "
                f"parse3d {np.abs(t_ours - gt).max():.2e}")

    icp_rows(p3d, repeat, "10k", src, dst, 0.1, error)


def redwood_cloud(o3d, frame: int, stride: int = 2) -> np.ndarray:
    """Camera-frame points of Redwood living room 1 depth frame `frame`, every `stride`-th pixel (metres)."""
    depth = np.asarray(o3d.io.read_image(str(SHARED / "rgbd" / "redwood_livingroom1" / "depth" / f"{frame:05d}.png")))
    v, u = np.mgrid[0 : depth.shape[0] : stride, 0 : depth.shape[1] : stride]
    z = depth[::stride, ::stride].astype(np.float64) / 1000.0
    keep = z > 0
    fx = fy = 525.0
    cx, cy = 319.5, 239.5
    x = (u[keep] - cx) * z[keep] / fx
    y = (v[keep] - cy) * z[keep] / fy
    return np.stack([x, y, z[keep]], axis=1).astype(np.float32)


def redwood_relative_pose(a: int, b: int) -> np.ndarray:
    """`cam_a_from_cam_b` from Redwood's ground-truth trajectory (world_from_camera per frame)."""
    rows = (SHARED / "rgbd" / "redwood_livingroom1" / "trajectory.log").read_text().split("\n")
    poses = {}
    for i in range(0, len(rows) - 4, 5):
        frame = int(rows[i].split()[0])
        poses[frame] = np.array([[float(x) for x in rows[i + 1 + r].split()] for r in range(4)])
    return np.linalg.inv(poses[a]) @ poses[b]


def case_icp_real(p3d, repeat):
    """ICP of two real Redwood depth frames (4 onto 0, stride 2, about 67k points each), from identity."""
    import open3d as o3d

    if not (SHARED / "rgbd" / "redwood_livingroom1").is_dir():
        print("ICP on Redwood frames: skipped, ../shared/data/rgbd/redwood_livingroom1 is absent")
        return
    src, dst = redwood_cloud(o3d, 4), redwood_cloud(o3d, 0)
    gt = redwood_relative_pose(0, 4)

    def error(t_peer, t_ours):
        e = [np.linalg.norm(t[:3, 3] - gt[:3, 3]) * 1e3 for t in (t_peer, t_ours)]
        return (f"translation error vs ground truth: open3d {e[0]:.1f} mm, parse3d {e[1]:.1f} mm "
                f"({len(src)} -> {len(dst)} points)")

    icp_rows(p3d, repeat, "Redwood 4->0", src, dst, 0.05, error)
    # The same tolerances in Open3D's meaning (absolute changes) on both sides.
    icp_rows(p3d, repeat, "Redwood 4->0", src, dst, 0.05, error, absolute=True)
    # Open3D's own criteria stop its point-to-plane run after 12 updates here: the same 12 on both sides.
    icp_rows(p3d, repeat, "Redwood 4->0", src, dst, 0.05, error, fixed=12)


def case_chamfer(p3d, repeat):
    import open3d as o3d

    a, _ = wavy_sphere(100_000, 3)
    b, _ = wavy_sphere(100_000, 4)
    pa = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(a.astype(np.float64)))
    pb = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(b.astype(np.float64)))

    def peer():
        return np.asarray(pa.compute_point_cloud_distance(pb)).mean() + np.asarray(pb.compute_point_cloud_distance(pa)).mean()

    t_peer, c_peer = median_time(peer, repeat)
    t_ours, c_ours = median_time(lambda: p3d.geometry.chamfer(a, b), repeat)
    report("Chamfer-L2, 100k per side", "open3d", t_peer, t_ours, f"relative difference {abs(c_ours - c_peer) / c_peer:.2e}")


def case_emd(p3d, repeat):
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial.distance import cdist

    for n in (1024, 2466):
        a, _ = wavy_sphere(n, 5)
        b, _ = wavy_sphere(n, 6)
        b = (b * np.float32(1.2) + np.float32(0.1)).astype(np.float32)

        def peer():
            c = cdist(a.astype(np.float64), b.astype(np.float64))
            r, col = linear_sum_assignment(c)
            return c[r, col].mean()

        # scipy takes over a second at 2466 points: fewer of its runs, while parse3d's get the full count (a median of
        # three is at the mercy of one slow run).
        t_peer, e_peer = median_time(peer, max(1, repeat // 2))
        t_exact, e_exact = median_time(lambda: p3d.geometry.emd(a, b), repeat)
        t_approx, e_approx = median_time(lambda: p3d.geometry.emd(a, b, exact=False), repeat)
        report(f"EMD exact, {n}", "scipy", t_peer, t_exact, f"relative error {abs(e_exact - e_peer) / e_peer:.2e}")
        report(f"EMD approx (1% bound), {n}", "scipy", t_peer, t_approx, f"relative error {(e_approx - e_peer) / e_peer:.2e}")


def load_bunny():
    import trimesh

    path = SHARED / "meshes" / "stanford_bunny_trimesh.ply"
    if path.exists():
        m = trimesh.load(path, process=False)
        return "bunny", np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
    m = trimesh.creation.icosphere(subdivisions=6)
    return "icosphere", np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)


def case_voxels(p3d, repeat):
    import point_cloud_utils as pcu

    name, v, f = load_bunny()
    n = 128
    lo, hi = v.min(axis=0), v.max(axis=0)
    side = (hi - lo).max() * (1 + 2e-6)
    origin = (lo + hi) / 2 - side / 2
    size = side / n
    vf = v.astype(np.float64)
    # point-cloud-utils' voxel_origin is the centre of voxel (0, 0, 0), not its corner.
    centre0 = origin + 0.5 * size
    t_peer, ijk = median_time(lambda: pcu.voxelize_triangle_mesh(vf, f.astype(np.int32), size, centre0), repeat)
    t_ours, ours = median_time(lambda: p3d.geometry.voxelize(v, f, n, solid=False), repeat)
    theirs = np.zeros((n, n, n), dtype=bool)
    ijk = np.asarray(ijk)
    keep = ((ijk >= 0) & (ijk < n)).all(axis=1)
    theirs[tuple(ijk[keep].T)] = True
    iou = p3d.geometry.voxel_iou(ours, theirs)
    # parse3d keeps every voxel a triangle overlaps (exact separating-axis test); report how the sets nest.
    only_peer, only_ours = int((theirs & ~ours).sum()), int((ours & ~theirs).sum())
    area = 0.5 * np.linalg.norm(np.cross(vf[f[:, 1]] - vf[f[:, 0]], vf[f[:, 2]] - vf[f[:, 0]]), axis=1).sum()
    report(f"surface voxels 128^3 ({name})", "point-cloud-utils", t_peer, t_ours,
           f"IoU {iou:.4f}: parse3d {ours.sum()} voxels, peer {theirs.sum()} ({only_peer} not in parse3d's, "
           f"{only_ours} of parse3d's missing); surface area / voxel face = {area / size ** 2:.0f}")


def bumpy_wall(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A bumpy wall of n x n quads (2 n^2 triangles) 3 m in front of the camera (as benches/benches/render.rs)."""
    u = np.linspace(0.0, 1.0, n + 1)
    gu, gv = np.meshgrid(u, u)
    x, y = 4.4 * (gu - 0.5), 3.4 * (gv - 0.5)
    v = np.stack([x, y, 3.0 + 0.2 * np.sin(7 * x) * np.cos(5 * y)], axis=-1).reshape(-1, 3).astype(np.float32)
    idx = np.arange((n + 1) * (n + 1)).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    f = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return v, f.astype(np.int64)


def case_render(p3d, repeat):
    import open3d as o3d

    fx, cx, cy, w, h = 525.0, 319.5, 239.5, 640, 480
    for label, n in (("10k", 71), ("100k", 224)):
        v, f = bumpy_wall(n)
        # Open3D casts pixel (u, v) through (u + 0.5, v + 0.5): its principal point is ours (OpenCV integer
        # pixel centres, CONVENTIONS.md) plus half a pixel.
        k = o3d.core.Tensor([[fx, 0, cx + 0.5], [0, fx, cy + 0.5], [0, 0, 1]], o3d.core.Dtype.Float64)
        pose = o3d.core.Tensor(np.eye(4), o3d.core.Dtype.Float64)

        def peer():
            scene = o3d.t.geometry.RaycastingScene()
            scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(f.astype(np.uint32)))
            rays = scene.create_rays_pinhole(k, pose, w, h)
            t_hit = scene.cast_rays(rays)["t_hit"].numpy()
            # Rays are not unit: t_hit is in units of the ray direction, whose z is 1, so t_hit is z.
            return np.where(np.isfinite(t_hit), t_hit, 0.0).astype(np.float32)

        t_peer, d_peer = median_time(peer, repeat)
        t_ours, d_ours = median_time(lambda: p3d.geometry.render_depth(v, f, fx, fx, cx, cy, (h, w)), repeat)
        both = (d_peer > 0) & (d_ours > 0)
        acc = (f"max |depth diff| on {both.sum()} pixels hit by both: {np.abs(d_peer - d_ours)[both].max():.2e} m; "
               f"{((d_peer > 0) != (d_ours > 0)).sum()} pixels hit by one only")
        report(f"depth render 640x480, {label} tris", "open3d raycast", t_peer, t_ours, acc + " (peer incl. BVH build)")


def case_poisson_disk(p3d, repeat):
    import open3d as o3d

    name, v, f = load_bunny()
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(f.astype(np.int32)))
    n = 10_000
    t_peer, pcd = median_time(lambda: mesh.sample_points_poisson_disk(n, init_factor=5), repeat)
    t_ours, pts = median_time(lambda: p3d.geometry.sample_poisson_disk(v, f, n, seed=1), repeat)

    def nn_spread(x):
        from scipy.spatial import cKDTree

        d, _ = cKDTree(x).query(x, k=2)
        d = d[:, 1]
        return d.mean(), d.std() / d.mean(), d.min()

    mp, cp, lp = nn_spread(np.asarray(pcd.points))
    mo, co, lo = nn_spread(pts.astype(np.float64))
    acc = (f"NN distance mean/CV/min: open3d {mp:.2e}/{cp:.3f}/{lp:.1e}, parse3d {mo:.2e}/{co:.3f}/{lo:.1e}")
    report(f"Poisson-disk 10k ({name})", "open3d", t_peer, t_ours, acc)


# Each case is `fn(p3d, repeat)` and prints its own rows with `report`.
CASES = [case_normals, case_icp, case_icp_real, case_chamfer, case_emd, case_voxels, case_render, case_poisson_disk]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--case", action="append", default=[], help="run only this case (e.g. icp_real); repeatable")
    args = ap.parse_args()
    ensure_peers()
    import open3d as o3d

    import parse3d as p3d

    repeat = 3 if args.quick else 7
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    print(f"machine: {cpu}, {os.cpu_count()} cores; open3d {o3d.__version__}, parse3d {p3d.__version__}")
    print(f"{'case':<32} {'peer':<18} {'peer':>13} {'parse3d':>13} {'ratio':>9}  accuracy")
    unknown = set(args.case) - {c.__name__.removeprefix("case_") for c in CASES}
    if unknown:
        sys.exit(f"unknown case(s) {sorted(unknown)}: expected some of {[c.__name__.removeprefix('case_') for c in CASES]}")
    for case in CASES:
        if not args.case or case.__name__.removeprefix("case_") in args.case:
            case(p3d, repeat)


if __name__ == "__main__":
    main()
