//! Surface reconstruction and refinement (`parse3d-surface`): FSSR and screened Poisson on 10k and 100k
//! samples of the Stanford bunny (when the shared data is present, else of a synthetic box), and the seed's
//! refinement of 4096 points to 2466. Run: `cargo bench -p parse3d-benches --bench surface`.

// Bench code: fixtures are built with unwrap/expect, as in tests.
#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use parse3d_core::TriMesh;
use parse3d_core::mesh::load_mesh;
use parse3d_core::mesh::sampling::sample_surface;
use parse3d_core::testdata::shared_data;
use parse3d_surface::{Method, ReconstructParams, RefineParams, reconstruct, refine_cloud};

fn shape() -> (&'static str, TriMesh) {
    match shared_data("meshes") {
        Some(dir) => ("bunny", load_mesh(&dir.join("stanford_bunny_trimesh.ply")).expect("bunny")),
        None => ("box", TriMesh::cuboid([0.0; 3], [0.6, 0.4, 0.3])),
    }
}

fn bench_surface(c: &mut Criterion) {
    let (name, mesh) = shape();
    let mut g = c.benchmark_group("surface");
    g.sample_size(10);
    for n in [10_000, 100_000] {
        let pts = sample_surface(&mesh, n, 1).expect("samples").points;
        for (label, method) in [("fssr", Method::Fssr), ("poisson7", Method::Poisson)] {
            let params = ReconstructParams { method, ..Default::default() };
            g.bench_with_input(BenchmarkId::new(format!("{name}_{label}"), n), &pts, |b, pts| {
                b.iter(|| reconstruct(pts, &params).expect("surface"))
            });
        }
    }
    let pts = sample_surface(&mesh, 4096, 2).expect("samples").points;
    g.bench_function(format!("{name}_refine_4096_to_2466"), |b| {
        b.iter(|| refine_cloud(&pts, &RefineParams::default()).expect("refined"))
    });
    g.finish();
}

criterion_group!(benches, bench_surface);
criterion_main!(benches);
