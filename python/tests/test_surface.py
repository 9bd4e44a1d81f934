"""``parse3d.geometry.reconstruct_surface``, ``smooth_mesh`` and ``refine_cloud`` on a sampled sphere."""

import numpy as np
import pytest

from parse3d import geometry


def _sphere(n, seed=0, noise=0.0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return (p + noise * rng.normal(size=p.shape)).astype(np.float32)


@pytest.mark.parametrize("method", ["fssr", "poisson"])
def test_a_sampled_sphere_reconstructs_close_to_the_unit_sphere(method):
    vertices, faces, closed = geometry.reconstruct_surface(_sphere(6000), method=method)
    assert faces.shape[1] == 3 and len(faces) > 500
    radius = np.linalg.norm(vertices, axis=1)
    assert abs(np.median(radius) - 1.0) < 0.05, np.median(radius)
    if method == "fssr":
        assert closed


def test_curvature_flow_smooths_a_noisy_surface_and_refinement_resamples_it():
    vertices, faces, _ = geometry.reconstruct_surface(_sphere(6000, noise=0.01))
    rough = np.std(np.linalg.norm(vertices, axis=1))
    smooth = geometry.smooth_mesh(vertices, faces)
    assert smooth.shape == vertices.shape
    assert np.std(np.linalg.norm(smooth, axis=1)) < rough
    points, normals, v, f = geometry.refine_cloud(_sphere(4096, noise=0.01), n=2466)
    assert points.shape == (2466, 3) and normals.shape == (2466, 3) and len(f) > 0
    assert np.abs(np.linalg.norm(points, axis=1) - 1.0).mean() < 0.05


def test_bad_clouds_are_value_errors():
    with pytest.raises(ValueError):
        geometry.reconstruct_surface(_sphere(5))
    bad = _sphere(100)
    bad[3, 1] = np.nan
    with pytest.raises(ValueError):
        geometry.reconstruct_surface(bad)
    line = np.stack([np.linspace(0, 1, 50)] * 3, axis=1).astype(np.float32)
    with pytest.raises(ValueError):
        geometry.reconstruct_surface(line)
