//! Criterion benches of parse3d-cloud's hot paths: kd-tree search, normals,
//! ICP, Chamfer, EMD (exact and approximate), voxelisation and the object evaluation protocols.

// Bench setup and measured calls unwrap: a failure there is a broken bench, not user input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use parse3d_cloud::emd::{emd_approx, emd_exact};
use parse3d_cloud::eval::{Protocol, evaluate};
use parse3d_cloud::icp::{IcpMode, IcpParams, IcpTarget};
use parse3d_cloud::kdtree::KdTree;
use parse3d_cloud::metrics::chamfer;
use parse3d_cloud::normals::{NormalParams, estimate_normals};
use parse3d_cloud::voxel::{GridSpec, voxelize};
use parse3d_core::TriMesh;

/// A deterministic 64-bit LCG, so the benches need no random-number crate.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// `n` points on a wavy closed surface (a sphere with bumps), radius about 1.
fn surface_cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = Lcg(seed);
    (0..n)
        .map(|_| {
            let z = 2.0 * rng.next() - 1.0;
            let t = std::f32::consts::TAU * rng.next();
            let s = (1.0 - z * z).sqrt();
            let r = 1.0 + 0.1 * (3.0 * t).sin() * (4.0 * z).cos();
            [r * s * t.cos(), r * s * t.sin(), r * z]
        })
        .collect()
}

fn uv_sphere(rings: usize, segments: usize) -> TriMesh {
    let mut positions = vec![[0.0, 0.0, 1.0]];
    for i in 1..rings {
        let phi = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let th = std::f32::consts::TAU * j as f32 / segments as f32;
            positions.push([phi.sin() * th.cos(), phi.sin() * th.sin(), phi.cos()]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let last = positions.len() as u32 - 1;
    let ring = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let mut tris = Vec::new();
    for j in 0..segments {
        tris.push([0, ring(1, j), ring(1, j + 1)]);
        tris.push([last, ring(rings - 1, j + 1), ring(rings - 1, j)]);
        for i in 1..rings - 1 {
            tris.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            tris.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    TriMesh::new(positions, tris).expect("valid sphere")
}

fn rotated(points: &[[f32; 3]], angle: f32, t: [f32; 3]) -> Vec<[f32; 3]> {
    let (s, c) = angle.sin_cos();
    points.iter().map(|p| [c * p[0] - s * p[1] + t[0], s * p[0] + c * p[1] + t[1], p[2] + t[2]]).collect()
}

fn bench_search_and_normals(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/normals_k6");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for n in [10_000, 100_000, 1_000_000] {
        let pts = surface_cloud(n, 1);
        g.bench_with_input(BenchmarkId::from_parameter(n), &pts, |b, pts| {
            b.iter(|| estimate_normals(black_box(pts), &NormalParams::default()).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("cloud/kdtree");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let pts = surface_cloud(100_000, 2);
    g.bench_function("build_100k", |b| b.iter(|| KdTree::new(black_box(&pts)).unwrap()));
    let tree = KdTree::new(&pts).unwrap();
    let queries = surface_cloud(100_000, 3);
    g.bench_function("knn6_100k", |b| b.iter(|| tree.knn_batch(black_box(&queries), 6).unwrap()));
    g.bench_function("nearest_100k", |b| b.iter(|| tree.nearest_batch(black_box(&queries)).unwrap()));
    g.finish();
}

fn bench_icp(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/icp_10k");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let dst = surface_cloud(10_000, 4);
    let src = rotated(&surface_cloud(10_000, 5), 0.05, [0.02, -0.01, 0.01]);
    let target = IcpTarget::with_estimated_normals(&dst, &NormalParams::default()).unwrap();
    for (name, mode) in [("point_to_point", IcpMode::PointToPoint), ("point_to_plane", IcpMode::PointToPlane)] {
        let params = IcpParams { mode, max_correspondence_distance: 0.1, max_iterations: 30, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| target.align(black_box(&src), &params).unwrap()));
    }
    g.finish();
    bench_icp_redwood(c);
}

/// Camera-frame points of Redwood living room 1 depth frame `frame`, every second pixel (as
/// `benches/compare_geometry.py --case icp_real` makes them for Open3D), or `None` without the real data.
fn redwood_cloud(frame: usize) -> Option<Vec<[f32; 3]>> {
    use parse3d_scene::rgbd::{DepthEncoding, backproject, read_depth};
    let dir = parse3d_core::testdata::shared_data("rgbd/redwood_livingroom1/depth")?;
    let depth = read_depth(&dir.join(format!("{frame:05}.png")), DepthEncoding::Millimetres).unwrap();
    let camera = parse3d_core::Pinhole::new(525.0, 525.0, 319.5, 239.5, depth.width(), depth.height()).unwrap();
    let cloud = backproject(&depth, &camera).unwrap();
    let pts = (0..depth.height())
        .step_by(2)
        .flat_map(|v| (0..depth.width()).step_by(2).map(move |u| (u, v)))
        .map(|(u, v)| <[f32; 3]>::try_from(cloud.pixel(u, v)).unwrap())
        .filter(|p| p[2].is_finite())
        .collect();
    Some(pts)
}

/// ICP of two real depth frames, about 67k points each, from the identity (BENCHMARKS.md, "ICP on real
/// frames"); the target's normals are estimated once, outside the timing.
fn bench_icp_redwood(c: &mut Criterion) {
    let (Some(src), Some(dst)) = (redwood_cloud(4), redwood_cloud(0)) else { return };
    let mut g = c.benchmark_group("cloud/icp_redwood_4_to_0");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    let target = IcpTarget::with_estimated_normals(&dst, &NormalParams::default()).unwrap();
    for (name, mode) in [("point_to_point", IcpMode::PointToPoint), ("point_to_plane", IcpMode::PointToPlane)] {
        let params = IcpParams { mode, max_correspondence_distance: 0.05, max_iterations: 30, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| target.align(black_box(&src), &params).unwrap()));
    }
    g.finish();
}

fn bench_chamfer(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/chamfer");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for n in [10_000, 100_000, 1_000_000] {
        let a = surface_cloud(n, 6);
        let b = surface_cloud(n, 7);
        g.bench_with_input(BenchmarkId::from_parameter(n), &(a, b), |bch, (a, b)| {
            bch.iter(|| chamfer(black_box(a), black_box(b)).unwrap())
        });
    }
    g.finish();
}

fn bench_emd(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/emd");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in [1024, 2466] {
        let a = surface_cloud(n, 8);
        let b = rotated(&surface_cloud(n, 9), 0.3, [0.1, 0.0, 0.0]);
        g.bench_with_input(BenchmarkId::new("exact", n), &(a.clone(), b.clone()), |bch, (a, b)| {
            bch.iter(|| emd_exact(black_box(a), black_box(b)).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("approx_1pct", n), &(a, b), |bch, (a, b)| {
            bch.iter(|| emd_approx(black_box(a), black_box(b), 0.01).unwrap())
        });
    }
    g.finish();
}

fn bench_eval(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/eval");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for (name, protocol) in [("pixel2mesh_2466", Protocol::Pixel2Mesh), ("pix3d_1024", Protocol::Pix3d)] {
        let n = protocol.points();
        let a = surface_cloud(n, 10);
        let b = rotated(&surface_cloud(n, 11), 0.2, [0.05, 0.0, 0.0]);
        g.bench_function(name, |bch| bch.iter(|| evaluate(black_box(&a), black_box(&b), protocol, 0).unwrap()));
    }
    g.finish();
}

fn bench_voxelize(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloud/voxelize_128");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let mesh = parse3d_core::testdata::shared_data("meshes")
        .and_then(|d| parse3d_core::mesh::load_mesh(&d.join("stanford_bunny_trimesh.ply")).ok())
        .unwrap_or_else(|| uv_sphere(90, 180));
    let spec = GridSpec::around_mesh(&mesh, 128).unwrap();
    g.bench_function("surface", |b| b.iter(|| voxelize(black_box(&mesh), &spec, false).unwrap()));
    g.bench_function("solid", |b| b.iter(|| voxelize(black_box(&mesh), &spec, true).unwrap()));
    g.finish();
}

criterion_group!(benches, bench_search_and_normals, bench_icp, bench_chamfer, bench_emd, bench_eval, bench_voxelize);
criterion_main!(benches);
