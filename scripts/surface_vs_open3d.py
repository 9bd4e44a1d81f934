"""Open3D's screened Poisson (depth 8) on the inputs `parse3d-surface`'s real-data test dumps, and the Chamfer
distance of every reconstruction there to the true surface, all measured the same way.

    PARSE3D_SURFACE_DUMP=/tmp/surf cargo test --release -p parse3d-surface --test real_data -- --nocapture
    python scripts/surface_vs_open3d.py /tmp/surf

Chamfer: 100k points sampled uniformly on each mesh (Open3D's sampler, seed fixed), the sum of the two
directional mean nearest-neighbour distances to the dumped true-surface samples (parse3d's `chamfer().l2`).
Open3D gets parse3d's oriented normals (kNN-6, MST orientation), so only the reconstruction is compared.
"""

import sys
import time
from pathlib import Path

import numpy as np
import open3d as o3d


def chamfer(mesh: o3d.geometry.TriangleMesh, truth: o3d.geometry.PointCloud) -> float:
    o3d.utility.random.seed(9)
    pts = mesh.sample_points_uniformly(100_000)
    a = np.asarray(pts.compute_point_cloud_distance(truth)).mean()
    b = np.asarray(truth.compute_point_cloud_distance(pts)).mean()
    return float(a + b)


def main(dump: Path) -> None:
    for name in ["bunny", "chair"]:
        cloud = o3d.io.read_point_cloud(str(dump / f"{name}_input.ply"))
        truth = o3d.io.read_point_cloud(str(dump / f"{name}_truth.ply"))
        assert cloud.has_normals(), "the dump must carry normals"
        t = time.perf_counter()
        mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(cloud, depth=8)
        secs = time.perf_counter() - t
        print(f"{name} open3d poisson depth 8: {secs:.3f} s, {len(mesh.triangles)} triangles, Chamfer {chamfer(mesh, truth):.3e}")
        for label in ["fssr", "poisson7"]:
            path = dump / f"{name}_{label}.ply"
            if path.exists():
                ours = o3d.io.read_triangle_mesh(str(path))
                print(f"{name} parse3d {label}: {len(ours.triangles)} triangles, Chamfer {chamfer(ours, truth):.3e}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
