use super::*;
use crate::testutil::{sphere, sphere_error};
use crate::{ReconstructParams, orient_points, reconstruct};
use parse3d_core::mesh::sampling::sample_surface;

#[test]
fn a_sampled_sphere_reconstructs_closed_and_close() {
    let c = [0.5, -0.2, 1.0];
    let pts = sphere(6000, c, 1.0, 3);
    let s = reconstruct(&pts, &ReconstructParams::default()).unwrap();
    assert!(s.closed && !s.planar, "{:?}", s.cleaning);
    let (mean, max) = sphere_error(&s.mesh.positions, c, 1.0);
    // Grid cells are 0.75 σ ≈ 0.04 here; the surface wobbles over gaps of the random sample.
    assert!(mean < 0.01 && max < 0.08, "mean {mean}, max {max}");
    let vol = parse3d_core::mesh::transform::signed_volume(&s.mesh);
    assert!((vol / (4.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 0.05, "{vol}");
}

#[test]
fn a_sampled_box_reconstructs_closed_with_a_small_chamfer() {
    let truth = TriMesh::cuboid([0.0, 0.0, 0.0], [1.0, 0.6, 0.4]);
    let pts = sample_surface(&truth, 20_000, 1).unwrap().points;
    let s = reconstruct(&pts, &ReconstructParams::default()).unwrap();
    assert!(s.closed);
    let a = sample_surface(&s.mesh, 20_000, 2).unwrap().points;
    let b = sample_surface(&truth, 20_000, 3).unwrap().points;
    let ch = parse3d_cloud::metrics::chamfer(&a, &b).unwrap();
    // Two independent sample sets of the true surface are this far apart already (the sampling floor).
    let floor = parse3d_cloud::metrics::chamfer(&sample_surface(&truth, 20_000, 4).unwrap().points, &b).unwrap();
    assert!(ch.l2 < 1.3 * floor.l2, "{} vs the floor {}", ch.l2, floor.l2);
}

#[test]
fn a_missing_cap_stays_open_rather_than_hallucinated() {
    let pts: Vec<[f32; 3]> = sphere(6000, [0.0; 3], 1.0, 4).into_iter().filter(|p| p[2] < 0.6).collect();
    let s = reconstruct(&pts, &ReconstructParams::default()).unwrap();
    assert!(!s.closed);
    // The open rim runs past the last samples by at most about 2σ (σ ≈ 0.06 here); the cap is not invented.
    let top = s.mesh.positions.iter().map(|p| p[2]).fold(f32::MIN, f32::max);
    assert!(top < 0.8, "{top}");
}

#[test]
fn bad_parameters_are_errors() {
    let o = orient_points(&sphere(500, [0.0; 3], 1.0, 5), 6).unwrap();
    for p in [
        FssrParams { scale_factor: 0.0, ..Default::default() },
        FssrParams { grid_factor: f64::NAN, ..Default::default() },
        FssrParams { confidence_threshold: -1.0, ..Default::default() },
        FssrParams { grid_factor: 1e-9, ..Default::default() },
    ] {
        assert!(matches!(reconstruct_fssr(&o, &p), Err(SurfaceError::Core(_))), "{p:?}");
    }
    let e = reconstruct_fssr(&o, &FssrParams { confidence_threshold: 1e9, ..Default::default() });
    assert!(matches!(e, Err(SurfaceError::EmptySurface { .. })));
}
