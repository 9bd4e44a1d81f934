use super::*;
use crate::testutil::sphere;

#[test]
fn sphere_normals_point_outward() {
    let c = [3.0, -1.0, 2.0];
    let pts = sphere(5000, c, 0.5, 1);
    let o = orient_points(&pts, 6).unwrap();
    assert!(!o.planar);
    let outward = pts
        .iter()
        .zip(&o.normals)
        .filter(|(p, n)| (p[0] - c[0]) * n[0] + (p[1] - c[1]) * n[1] + (p[2] - c[2]) * n[2] > 0.0)
        .count();
    assert_eq!(outward, pts.len());
    assert!(o.scales.iter().all(|&s| s > 0.0 && s < 0.1));
}

#[test]
fn bad_clouds_are_typed_errors() {
    let pts = sphere(9, [0.0; 3], 1.0, 2);
    assert!(matches!(orient_points(&pts, 6), Err(SurfaceError::Cloud(parse3d_cloud::CloudError::TooFewPoints { .. }))));
    let mut pts = sphere(50, [0.0; 3], 1.0, 2);
    pts[7][2] = f32::NAN;
    assert!(matches!(orient_points(&pts, 6), Err(SurfaceError::Core(parse3d_core::CoreError::NonFinite { .. }))));
    let line: Vec<[f32; 3]> = (0..50).map(|i| [i as f32, 2.0 * i as f32, 0.5]).collect();
    assert!(matches!(orient_points(&line, 6), Err(SurfaceError::Collinear { .. })));
    let same = vec![[1.0f32; 3]; 20];
    assert!(matches!(orient_points(&same, 6), Err(SurfaceError::Collinear { .. })));
    let plane: Vec<[f32; 3]> = (0..100).map(|i| [(i % 10) as f32, (i / 10) as f32, 1.0]).collect();
    let o = orient_points(&plane, 6).unwrap();
    assert!(o.planar);
    let up = o.normals[0][2].signum();
    assert!(o.normals.iter().all(|n| (n[2] - up).abs() < 1e-5), "a plane's normals agree");
}
