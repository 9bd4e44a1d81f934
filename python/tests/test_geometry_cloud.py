"""Tests of the point-cloud functions of parse3d.geometry."""

import numpy as np
import pytest

from parse3d import geometry


def sphere(n, seed=0, radius=1.0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    return (radius * v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)


def brute_nearest(a, b):
    d = np.linalg.norm(a[:, None, :].astype(np.float64) - b[None, :, :], axis=2)
    return d.min(axis=1)


def test_chamfer_matches_brute_force_in_both_conventions():
    a, b = sphere(300, 1), sphere(250, 2) * 1.1
    da, db = brute_nearest(a, b), brute_nearest(b, a)
    assert geometry.chamfer(a, b) == pytest.approx(da.mean() + db.mean(), rel=1e-5)
    assert geometry.chamfer(a, b, squared=True) == pytest.approx((da**2).mean() + (db**2).mean(), rel=1e-5)
    assert geometry.chamfer(a.astype(np.float64), b) == pytest.approx(geometry.chamfer(a, b), rel=1e-6)


def test_emd_exact_is_optimal_and_approx_is_within_one_percent():
    a = sphere(200, 3)
    perm = np.random.default_rng(4).permutation(200)
    assert geometry.emd(a, a[perm]) == 0.0
    b = sphere(200, 5) + np.float32(0.05)
    exact = geometry.emd(a, b)
    approx = geometry.emd(a, b, exact=False)
    assert exact <= approx <= 1.01 * exact
    # The identity matching is one feasible matching, so it costs at least the optimum.
    assert exact <= np.linalg.norm(a - b, axis=1).mean() + 1e-9
    with pytest.raises(ValueError, match="EMD"):
        geometry.emd(a, b[:10])


def test_fscore_known_answer_and_bad_tau():
    a = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], dtype=np.float32)
    b = a + np.array([0, 0.5, 0], dtype=np.float32) * (np.arange(4)[:, None] < 2)
    assert geometry.fscore(a, b, 0.25) == pytest.approx(0.5)
    assert geometry.fscore(a, b, 1.0) == 1.0
    for tau in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="tau"):
            geometry.fscore(a, b, tau)


def test_estimate_normals_on_a_sphere_face_the_viewpoint():
    pts = sphere(5000, 6)
    normals, scales = geometry.estimate_normals(pts, k=8)
    assert normals.shape == (5000, 3) and normals.dtype == np.float32 and scales.shape == (5000,)
    cos = -(normals * pts).sum(axis=1)
    assert np.median(cos) > 0.99
    outward, _ = geometry.estimate_normals(pts, viewpoint=(0.0, 0.0, 100.0))
    top = pts[:, 2] > 0.5
    assert (outward[top, 2] > 0).all()


def test_icp_recovers_a_rigid_motion():
    rng = np.random.default_rng(7)
    dst = rng.uniform(-1, 1, size=(4000, 3)).astype(np.float32)
    dst[:, 2] = 0.2 * np.sin(3 * dst[:, 0]) * np.cos(2 * dst[:, 1])
    c, s = np.cos(0.03), np.sin(0.03)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    src = ((dst - np.array([0.02, -0.01, 0.01])) @ rot).astype(np.float32)  # src = R^T (dst - t)
    for mode in ("point-to-point", "point-to-plane"):
        fit = geometry.icp(src, dst, mode=mode, max_distance=0.2, max_iterations=100)
        t = fit.dst_from_src
        assert t.shape == (4, 4) and t.dtype == np.float64
        np.testing.assert_allclose(t[:3, :3], rot, atol=2e-3)
        np.testing.assert_allclose(t[:3, 3], [0.02, -0.01, 0.01], atol=2e-3)
        assert fit.inlier_rmse < 0.01 and fit.fitness == 1.0 and fit.correspondences == len(src)
        assert 1 <= fit.iterations <= 100
    # Open3D's criteria in Open3D's meaning (absolute changes) stop no later than the relative defaults.
    strict = geometry.icp(src, dst, max_distance=0.2, max_iterations=100)
    loose = geometry.icp(src, dst, max_distance=0.2, max_iterations=100, relative_fitness=0.0, relative_rmse=0.0,
                         absolute_fitness=1e-3, absolute_rmse=1e-4)
    assert 1 <= loose.iterations < strict.iterations
    with pytest.raises(ValueError, match="absolute rmse"):
        geometry.icp(src, dst, absolute_rmse=-1.0)
    with pytest.raises(ValueError, match="mode"):
        geometry.icp(src, dst, mode="nope")
    with pytest.raises(ValueError, match="correspondences"):
        geometry.icp(src + np.float32(10), dst)


def test_voxelize_a_cube_and_iou_with_a_shifted_copy():
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)
    f = np.array(
        [[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
         [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]],
        dtype=np.int64,
    )
    solid = geometry.voxelize(v, f, 16)
    surface = geometry.voxelize(v, f, 16, solid=False)
    assert solid.shape == (16, 16, 16) and solid.dtype == np.bool_
    assert solid.all() and surface.sum() == 16**3 - 14**3
    shifted = np.zeros_like(solid)
    shifted[1:] = solid[:-1]
    assert geometry.voxel_iou(solid, shifted) == pytest.approx(15 / 16)
    with pytest.raises(ValueError):
        geometry.voxel_iou(solid, solid[:8])
    with pytest.raises(ValueError):
        geometry.voxelize(v, f + 100, 16)


def test_bad_point_arrays_raise_value_error():
    good = sphere(10)
    for bad in (np.zeros((5, 2), np.float32), np.zeros((0, 3), np.float32), np.zeros(3, np.float32)):
        with pytest.raises(ValueError):
            geometry.chamfer(bad, good)
    nan = good.copy()
    nan[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        geometry.chamfer(nan, good)
    with pytest.raises(ValueError):
        geometry.chamfer([[0, 0, 0]], good)


def test_icp_starts_from_init_and_reports_the_fitness():
    rng = np.random.default_rng(3)
    dst = rng.uniform(-1, 1, size=(3000, 3)).astype(np.float32)
    dst[:, 2] = 0.3 * np.sin(2 * dst[:, 0])
    # A shift of 0.5 m is ten times max_distance: from the identity ICP stops far from it, from init it converges.
    src = (dst - np.array([0.5, 0.0, 0.0])).astype(np.float32)
    assert abs(geometry.icp(src, dst, max_distance=0.05).dst_from_src[0, 3] - 0.5) > 0.1
    init = np.eye(4)
    init[0, 3] = 0.48
    fit = geometry.icp(src, dst, max_distance=0.05, init=init)
    np.testing.assert_allclose(fit.dst_from_src[:3, 3], [0.5, 0.0, 0.0], atol=1e-3)
    assert fit.fitness > 0.99
    # Half the source moved far away: only the other half finds a correspondence.
    far = src.copy()
    far[: len(far) // 2] += np.float32(5.0)
    half = geometry.icp(far, dst, max_distance=0.05, init=fit.dst_from_src)
    assert half.fitness == pytest.approx(0.5, abs=0.01)
    assert "fitness=" in repr(half)
    with pytest.raises(ValueError, match="init"):
        geometry.icp(src, dst, init=np.eye(3))


def test_points_from_files_and_save_cloud(tmp_path):
    pts = np.random.default_rng(0).random((50, 3), dtype=np.float32)
    normals = np.tile(np.array([[0, 0, 1]], np.float32), (50, 1))
    for name in ("c.ply", "c.xyz"):
        geometry.save_cloud(tmp_path / name, pts, normals)
        assert geometry.chamfer(str(tmp_path / name), pts) == pytest.approx(0.0, abs=1e-5)
        assert geometry.chamfer(tmp_path / name, pts + np.float32(0.1)) > 0.1
    with pytest.raises(ValueError):
        geometry.save_cloud(tmp_path / "c.obj", pts)
    with pytest.raises(ValueError):
        geometry.save_cloud(tmp_path / "c.ply", pts, normals[:3])
    with pytest.raises(OSError):
        geometry.chamfer(tmp_path / "missing.ply", pts)
