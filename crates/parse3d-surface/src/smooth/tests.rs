use super::*;
use crate::testutil::{jitter, sphere_error};
use proptest::prelude::*;

/// The unit sphere contoured from its exact signed distance (vertices within 1e-3 of it).
fn sphere_mesh() -> TriMesh {
    crate::testutil::sphere_grid(32, 1.0).contour(0.0)
}

#[test]
fn curvature_flow_reduces_noise_on_a_noisy_sphere() {
    let clean = sphere_mesh();
    let x: Vec<[f64; 3]> = clean.positions.iter().map(|p| p.map(f64::from)).collect();
    let edge = mean_edge_length(&x, &clean.triangles) as f32;
    let noisy = TriMesh { positions: jitter(&clean.positions, 0.3 * edge, 12), ..clean.clone() };
    let (before, _) = sphere_error(&noisy.positions, [0.0; 3], 1.0);
    let smoothed = smooth_mesh(&noisy, &SmoothParams::default()).unwrap();
    let (after, _) = sphere_error(&smoothed.positions, [0.0; 3], 1.0);
    assert_eq!(smoothed.triangles, noisy.triangles);
    assert!(after < 0.5 * before, "mean distance to the sphere {before} -> {after}");
    let (clean_err, _) = sphere_error(&clean.positions, [0.0; 3], 1.0);
    assert!(clean_err < 0.1 * before);
    let kept = smooth_mesh(&clean, &SmoothParams::default()).unwrap();
    let (kept_err, _) = sphere_error(&kept.positions, [0.0; 3], 1.0);
    assert!(
        kept_err < 0.3 * before,
        "with volume preservation a smooth sphere barely moves: {clean_err} -> {kept_err}"
    );
    let free =
        smooth_mesh(&clean, &SmoothParams { preserve_volume: false, time_step: 4.0, ..Default::default() }).unwrap();
    let (free_err, _) = sphere_error(&free.positions, [0.0; 3], 1.0);
    assert!(free_err > kept_err, "curvature flow alone shrinks a sphere: {free_err} vs {kept_err}");
}

#[test]
fn zero_iterations_is_the_identity_and_bad_parameters_are_errors() {
    let m = sphere_mesh();
    let same = smooth_mesh(&m, &SmoothParams { iterations: 0, ..Default::default() }).unwrap();
    assert_eq!(same.positions, m.positions);
    assert!(smooth_mesh(&m, &SmoothParams { time_step: 0.0, ..Default::default() }).is_err());
    assert!(smooth_mesh(&m, &SmoothParams { tolerance: f64::NAN, ..Default::default() }).is_err());
    let bad = TriMesh { positions: m.positions.clone(), triangles: vec![[0, 1, u32::MAX]], normals: None, uvs: None };
    assert!(smooth_mesh(&bad, &SmoothParams::default()).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    #[test]
    fn smoothing_commutes_with_translation(t in prop::array::uniform3(-5.0f32..5.0)) {
        static MESH: std::sync::OnceLock<TriMesh> = std::sync::OnceLock::new();
        let m = MESH.get_or_init(|| {
            let m = sphere_mesh();
            TriMesh { positions: jitter(&m.positions, 0.01, 13), ..m }
        });
        let moved = TriMesh { positions: m.positions.iter().map(|p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]]).collect(), ..m.clone() };
        let a = smooth_mesh(m, &SmoothParams::default()).unwrap();
        let b = smooth_mesh(&moved, &SmoothParams::default()).unwrap();
        for (p, q) in a.positions.iter().zip(&b.positions) {
            for d in 0..3 {
                prop_assert!((p[d] + t[d] - q[d]).abs() < 1e-3, "{p:?} + {t:?} vs {q:?}");
            }
        }
    }
}

#[test]
fn the_default_tolerance_moves_vertices_by_a_small_fraction_of_an_edge() {
    let clean = sphere_mesh();
    let x: Vec<[f64; 3]> = clean.positions.iter().map(|p| p.map(f64::from)).collect();
    let edge = mean_edge_length(&x, &clean.triangles);
    let noisy = TriMesh { positions: jitter(&clean.positions, 0.3 * edge as f32, 21), ..clean };
    let loose = smooth_mesh(&noisy, &SmoothParams::default()).unwrap();
    let tight =
        smooth_mesh(&noisy, &SmoothParams { tolerance: 1e-9, max_cg_iterations: 5000, ..Default::default() }).unwrap();
    let worst = loose.positions.iter().zip(&tight.positions).map(|(a, b)| dist(a.map(f64::from), b.map(f64::from)));
    let worst = worst.fold(0.0, f64::max);
    assert!(worst < 0.01 * edge, "default vs tight tolerance: {worst} apart, edge {edge}");
}

#[test]
fn a_flat_sheet_stays_flat_and_its_solves_converge() {
    // A 20 x 20 grid of squares in z = 0, each split in two: the z column of every right side is zero.
    let n = 21u32;
    let positions = (0..n * n).map(|i| [(i % n) as f32 * 0.1, (i / n) as f32 * 0.1, 0.0]).collect();
    let triangles = (0..n - 1)
        .flat_map(|y| (0..n - 1).map(move |x| (x, y)))
        .flat_map(|(x, y)| {
            let v = y * n + x;
            [[v, v + 1, v + n + 1], [v, v + n + 1, v + n]]
        })
        .collect();
    let sheet = TriMesh { positions, triangles, normals: None, uvs: None };
    let smoothed = smooth_mesh(&sheet, &SmoothParams::default()).unwrap();
    assert!(smoothed.positions.iter().all(|p| p[2] == 0.0));
    let moved = smoothed.positions.iter().zip(&sheet.positions).filter(|(a, b)| a != b).count();
    assert!(moved > 0, "the sheet's boundary vertices move under the flow");
}
