"""parse3d.geometry mesh functions: loading, sampling and depth rendering."""

import os
from pathlib import Path

import numpy as np
import pytest

from parse3d import geometry

SHARED = Path(os.environ.get("PARSE3D_SHARED_DATA", Path(__file__).resolve().parents[3] / "shared" / "data"))


def wall(z=2.0, half=2.0):
    v = np.array([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], dtype=np.float32)
    f = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    return v, f


def test_render_depth_of_a_wall_and_pose():
    v, f = wall()
    d = geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32))
    assert d.shape == (24, 32) and d.dtype == np.float32
    np.testing.assert_allclose(d, 2.0, atol=1e-6)
    pose = np.eye(4)
    pose[2, 3] = 0.5
    np.testing.assert_allclose(geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32), pose), 1.5, atol=1e-6)
    # A camera turned away sees nothing.
    away = np.diag([1.0, -1.0, -1.0, 1.0])
    assert (geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32), away) == 0).all()


def test_render_matches_analytic_tilted_plane():
    # Plane z = 3 + 0.5 x: at pixel u the depth is 3 / (1 - 0.5 (u - cx) / fx).
    n = 40
    xs = np.linspace(-4, 4, n)
    gx, gy = np.meshgrid(xs, xs)
    v = np.stack([gx, gy, 3 + 0.5 * gx], axis=-1).reshape(-1, 3)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d_ = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    f = np.concatenate([np.stack([a, b, d_], -1).reshape(-1, 3), np.stack([a, d_, c], -1).reshape(-1, 3)])
    fx, cx = 60.0, 31.5
    depth = geometry.render_depth(v, f, fx, fx, cx, 23.5, (48, 64))
    u = np.arange(64)
    expected = 3.0 / (1.0 - 0.5 * (u - cx) / fx)
    np.testing.assert_allclose(depth[24], expected, rtol=1e-5)


def test_bad_input_raises_value_error():
    v, f = wall()
    with pytest.raises(ValueError):
        geometry.render_depth(v, f, -1.0, 50.0, 15.5, 11.5, (24, 32))
    with pytest.raises(ValueError):
        geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32), np.eye(3))
    with pytest.raises(ValueError):
        geometry.render_depth(v, np.array([[0, 1, 7]]), 50.0, 50.0, 15.5, 11.5, (24, 32))
    bad = v.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError):
        geometry.sample_surface(bad, f, 10)
    with pytest.raises(ValueError):
        geometry.sample_poisson_disk(v[:3], np.array([[0, 0, 1]]), 10)
    with pytest.raises(OSError):
        geometry.load_mesh("/nonexistent/mesh.obj")
    with pytest.raises(ValueError, match="faces"):
        geometry.sample_surface(v, None, 10)
    with pytest.raises(TypeError):
        geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, 32, 24)  # sizes are one (height, width) pair


def test_sampling_is_seeded_and_on_the_surface():
    v, f = wall(z=1.0)
    a = geometry.sample_surface(v, f, 1000, seed=3)
    assert a.shape == (1000, 3) and a.dtype == np.float32
    np.testing.assert_array_equal(a, geometry.sample_surface(v, f, 1000, seed=3))
    assert not np.array_equal(a, geometry.sample_surface(v, f, 1000, seed=4))
    np.testing.assert_allclose(a[:, 2], 1.0)
    p = geometry.sample_poisson_disk(v, f, 500, seed=1)
    assert p.shape == (500, 3)
    # Poisson-disk samples are spread more evenly: larger minimum spacing than uniform ones.
    def min_nn(x):
        d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
        np.fill_diagonal(d, np.inf)
        return d.min()
    assert min_nn(p) > 3 * min_nn(geometry.sample_surface(v, f, 500, seed=1))


def test_load_mesh_round_trip(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    v, f = geometry.load_mesh(path)
    assert v.shape == (4, 3) and f.shape == (2, 3) and f.dtype == np.int64
    (tmp_path / "bad.ply").write_bytes(b"not a ply")
    with pytest.raises(ValueError):
        geometry.load_mesh(tmp_path / "bad.ply")


@pytest.mark.skipif(not (SHARED / "meshes").exists(), reason="real data folder absent")
def test_real_bunny():
    v, f = geometry.load_mesh(SHARED / "meshes" / "stanford_bunny_trimesh.ply")
    assert v.shape == (8171, 3)
    s = geometry.sample_poisson_disk(v, f, 2000)
    assert s.shape == (2000, 3)
    assert (s.min(axis=0) >= v.min(axis=0) - 1e-6).all() and (s.max(axis=0) <= v.max(axis=0) + 1e-6).all()


def test_mesh_files_in_and_out(tmp_path):
    v, f = wall(z=2.0)
    for name in ("w.obj", "w.ply", "w.glb"):
        geometry.save_mesh(tmp_path / name, v, f)
        back_v, back_f = geometry.load_mesh(tmp_path / name)
        assert back_f.shape == (2, 3)
        # Every function taking a mesh takes its file too (faces=None).
        np.testing.assert_allclose(
            geometry.render_depth(str(tmp_path / name), None, 50.0, 50.0, 15.5, 11.5, (24, 32)),
            geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32)),
            atol=1e-6,
        )
        np.testing.assert_allclose(geometry.sample_surface(tmp_path / name, None, 100)[:, 2], 2.0, atol=1e-6)
    geometry.save_mesh(tmp_path / "copy.obj", tmp_path / "w.ply")
    assert geometry.load_mesh(tmp_path / "copy.obj")[1].shape == (2, 3)
    with pytest.raises(ValueError):
        geometry.save_mesh(tmp_path / "w.stl", v, f)
    with pytest.raises(ValueError):
        geometry.save_mesh(tmp_path / "bad.obj", v, np.array([[0, 1, 9]]))


def test_save_depth_png_is_millimetres_and_npy_is_metres(tmp_path):
    v, f = wall(z=2.0)
    depth = geometry.render_depth(v, f, 50.0, 50.0, 15.5, 11.5, (24, 32))
    geometry.save_depth(tmp_path / "d.npy", depth)
    np.testing.assert_array_equal(np.load(tmp_path / "d.npy"), depth)
    geometry.save_depth(tmp_path / "d.png", depth.astype(np.float64))
    raw = (tmp_path / "d.png").read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and raw[24] == 16 and raw[25] == 0  # 16-bit greyscale
    with pytest.raises(ValueError):
        geometry.save_depth(tmp_path / "d.tif", depth)
    with pytest.raises(ValueError):
        geometry.save_depth(tmp_path / "d.png", np.zeros((2, 2, 3), np.float32))
