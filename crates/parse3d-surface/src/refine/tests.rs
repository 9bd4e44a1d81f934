use super::*;
use crate::testutil::{jitter, sphere, sphere_error};
use parse3d_cloud::CloudError;

#[test]
fn refining_a_noisy_sphere_gives_even_points_closer_to_it() {
    let raw = jitter(&sphere(4096, [0.0; 3], 1.0, 21), 0.01, 22);
    let r = refine_cloud(&raw, &RefineParams::default()).unwrap();
    assert_eq!((r.points.len(), r.normals.len()), (2466, 2466));
    assert!(r.surface.closed);
    let (before, _) = sphere_error(&raw, [0.0; 3], 1.0);
    let (after, _) = sphere_error(&r.points, [0.0; 3], 1.0);
    assert!(after < 0.6 * before, "{before} -> {after}");
    // Even: nearest-neighbour distances vary much less than in the raw cloud.
    let spread = |p: &[[f32; 3]]| {
        let tree = parse3d_cloud::KdTree::new(p).unwrap();
        let d: Vec<f32> = tree.knn_batch(p, 2).unwrap().dist2.chunks(2).map(|c| c[1].sqrt()).collect();
        let m = d.iter().sum::<f32>() / d.len() as f32;
        (d.iter().map(|v| (v - m).powi(2)).sum::<f32>() / d.len() as f32).sqrt() / m
    };
    assert!(spread(&r.points) < 0.5 * spread(&raw), "{} vs {}", spread(&r.points), spread(&raw));
}

#[test]
fn bad_clouds_are_typed_errors_and_a_plane_is_flagged_open() {
    let p = RefineParams::default();
    let few = sphere(9, [0.0; 3], 1.0, 1);
    assert!(matches!(refine_cloud(&few, &p), Err(SurfaceError::Cloud(CloudError::TooFewPoints { needed: 10, .. }))));
    let mut nan = sphere(100, [0.0; 3], 1.0, 1);
    nan[3][0] = f32::NAN;
    assert!(matches!(refine_cloud(&nan, &p), Err(SurfaceError::Core(parse3d_core::CoreError::NonFinite { .. }))));
    let line: Vec<[f32; 3]> = (0..100).map(|i| [0.01 * i as f32, 0.0, 1.0]).collect();
    assert!(matches!(reconstruct(&line, &p.reconstruct), Err(SurfaceError::Collinear { .. })));
    let plane: Vec<[f32; 3]> = (0..2500).map(|i| [0.02 * (i % 50) as f32, 0.02 * (i / 50) as f32, 0.3]).collect();
    let s = reconstruct(&plane, &p.reconstruct).unwrap();
    assert!(s.planar && !s.closed);
    // Flat but for the open rim, which curls within about 2σ of the last samples.
    let flat = s.mesh.positions.iter().filter(|q| (q[2] - 0.3).abs() < 0.005).count();
    assert!(flat as f64 > 0.9 * s.mesh.positions.len() as f64, "{flat} of {}", s.mesh.positions.len());
    assert!(s.mesh.positions.iter().all(|q| (q[2] - 0.3).abs() < 0.1));
    assert!(refine_cloud(&sphere(100, [0.0; 3], 1.0, 1), &RefineParams { points: 0, ..p }).is_err());
}

#[test]
fn refining_noisy_samples_with_outliers_lowers_emd_and_chamfer() {
    use parse3d_core::mesh::sampling::sample_surface;
    use rand::{Rng, SeedableRng};
    let cuboid = parse3d_core::TriMesh::cuboid([0.0, 0.0, 0.0], [0.6, 0.4, 0.3]);
    let ball = crate::testutil::sphere_grid(48, 0.4).contour(0.0);
    for (name, m) in [("box", cuboid), ("sphere", ball)] {
        let clean = sample_surface(&m, 4096, 1).unwrap().points;
        let (lo, hi) = parse3d_core::geometry::vec3::bounds_f32(&clean);
        let diag = ((0..3).map(|d| (hi[d] - lo[d]).powi(2)).sum::<f64>()).sqrt() as f32;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        // Gaussian noise of 1 % of the diagonal, 5 % uniform outliers in the bounding box.
        let raw: Vec<[f32; 3]> = jitter(&clean, 0.01 * diag, 2)
            .into_iter()
            .map(|p| {
                if rng.random_bool(0.05) { [0, 1, 2].map(|d| rng.random_range(lo[d] as f32..hi[d] as f32)) } else { p }
            })
            .collect();
        let truth = sample_surface(&m, 2466, 5).unwrap().points;
        let r = refine_cloud(&raw, &RefineParams::default()).unwrap();
        assert!(r.surface.closed, "{name}");
        let emd = |p: &[[f32; 3]]| parse3d_cloud::emd::emd_approx(p, &truth, 0.01).unwrap().mean_distance;
        let cd = |p: &[[f32; 3]]| parse3d_cloud::metrics::chamfer(p, &truth).unwrap().l2;
        let (e0, e1) = (emd(&raw[..2466]), emd(&r.points));
        let (c0, c1) = (cd(&raw[..2466]), cd(&r.points));
        assert!(e1 < 0.85 * e0, "{name}: EMD {e0} -> {e1}");
        assert!(c1 < c0, "{name}: Chamfer {c0} -> {c1}");
    }
}
