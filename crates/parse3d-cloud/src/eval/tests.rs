use parse3d_core::CoreError;
use parse3d_core::Image;

use super::silhouette::{SilhouetteIou, silhouette_iou};
use super::*;
use crate::testutil::box_surface;

fn shifted(points: &[[f32; 3]], t: [f32; 3]) -> Vec<[f32; 3]> {
    points.iter().map(|p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]]).collect()
}

#[test]
fn identical_clouds_score_zero_under_both_protocols() {
    for protocol in [Protocol::Pixel2Mesh, Protocol::Pix3d] {
        let gt = box_surface(protocol.points(), 3);
        let s = evaluate(&gt, &gt, protocol, 7).unwrap();
        assert_eq!((s.chamfer, s.emd, s.points), (0.0, 0.0, protocol.points()), "{protocol:?}");
    }
}

#[test]
fn a_shifted_copy_is_zero_after_pix3d_alignment_but_not_under_pixel2mesh() {
    let gt = box_surface(PIX3D_POINTS, 4);
    let pred = shifted(&gt, [0.3, -0.1, 0.05]);
    let pix3d = evaluate(&pred, &gt, Protocol::Pix3d, 1).unwrap();
    // Only f32 rounding of the shift and the normalisation is left.
    assert!(pix3d.chamfer < 1e-5 && pix3d.emd < 1e-5, "{pix3d:?}");
    let gt = box_surface(PIXEL2MESH_POINTS, 4);
    let pred = shifted(&gt, [0.3, -0.1, 0.05]);
    let p2m = evaluate(&pred, &gt, Protocol::Pixel2Mesh, 1).unwrap();
    // Every point moves by |t| = 0.32; the optimal matching cannot do better than the shift on this box.
    assert!(p2m.emd > 0.2 && p2m.chamfer > 1e-3, "{p2m:?}");
}

#[test]
fn a_scaled_copy_is_zero_under_pix3d_normalisation() {
    let gt = box_surface(PIX3D_POINTS, 5);
    let pred: Vec<[f32; 3]> = gt.iter().map(|p| [p[0] * 2.5 + 1.0, p[1] * 2.5, p[2] * 2.5 - 3.0]).collect();
    let s = evaluate(&pred, &gt, Protocol::Pix3d, 0).unwrap();
    assert!(s.chamfer < 1e-5 && s.emd < 1e-5, "{s:?}");
    assert!(evaluate(&pred, &gt, Protocol::Pixel2Mesh, 0).unwrap().chamfer > 0.1);
}

#[test]
fn translation_icp_recovers_an_offset_that_normalisation_leaves() {
    // Clouds of the unit box that are offset (as when a stray point moves one box centre): ICP removes the offset.
    let gt = box_surface(PIX3D_POINTS, 6);
    let gt_n = normalise_unit_box("gt", &gt).unwrap().points;
    let pred = shifted(&gt_n, [0.08, 0.0, -0.05]);
    let (aligned, t) = align_translation(&pred, &gt_n).unwrap();
    assert!((t[0] + 0.08).abs() < 0.01 && (t[2] - 0.05).abs() < 0.01, "{t:?}");
    let before = chamfer(&pred, &gt_n).unwrap().l2;
    let after = chamfer(&aligned, &gt_n).unwrap().l2;
    assert!(after < 0.2 * before, "{before} -> {after}");
}

/// `n / 2` copies of `a` followed by `n / 2` copies of `b`: a two-point case at the protocol's size, so no
/// resampling changes the weights.
fn two_points(a: [f32; 3], b: [f32; 3], n: usize) -> Vec<[f32; 3]> {
    (0..n).map(|i| if i < n / 2 { a } else { b }).collect()
}

#[test]
fn hand_computed_two_point_case() {
    // pred (0,0,0), (1,0,0); gt (0,0.1,0), (1,0,0): nearest distances pred->gt 0.1, 0; gt->pred 0.1, 0.
    let n = PIXEL2MESH_POINTS;
    let pred = two_points([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], n);
    let gt = two_points([0.0, 0.1, 0.0], [1.0, 0.0, 0.0], n);
    let p2m = evaluate(&pred, &gt, Protocol::Pixel2Mesh, 0).unwrap();
    // Squared: (0.01 + 0)/2 each way; EMD: half the points matched at 0.1, half at 0.
    assert!((p2m.chamfer - 0.01).abs() < 1e-6 && (p2m.pred_to_gt - 0.005).abs() < 1e-6, "{p2m:?}");
    assert!((p2m.emd - 0.05).abs() < 1e-6, "{p2m:?}");
    // Pix3D: both boxes have largest side 1 (along x), centres (0.5, 0, 0) and (0.5, 0.05, 0). Centred, pred is
    // (±0.5, 0, 0) and gt (−0.5, 0.05, 0), (0.5, −0.05, 0); the offsets of the pairs cancel, so ICP stays put
    // and every distance is 0.05: Chamfer 0.05 + 0.05 (Euclidean), EMD 0.05.
    let n = PIX3D_POINTS;
    let pred = two_points([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], n);
    let gt = two_points([0.0, 0.1, 0.0], [1.0, 0.0, 0.0], n);
    let pix3d = evaluate(&pred, &gt, Protocol::Pix3d, 0).unwrap();
    assert!((pix3d.chamfer - 0.1).abs() < 1e-6 && (pix3d.emd - 0.05).abs() < 1e-6, "{pix3d:?}");
    assert!(pix3d.icp_translation.iter().all(|t| t.abs() < 1e-7), "{pix3d:?}");
}

#[test]
fn resampling_is_deterministic_and_spreads_points() {
    let dense = box_surface(20_000, 8);
    let a = resample("c", &dense, 500, 11).unwrap();
    assert_eq!(a, resample("c", &dense, 500, 11).unwrap());
    assert_ne!(a, resample("c", &dense, 500, 12).unwrap());
    assert_eq!(a.len(), 500);
    // Farthest-point samples cover the cloud better than its first 500 points in random order do.
    let random: Vec<[f32; 3]> = dense[..500].to_vec();
    let fps_cover = chamfer(&dense, &a).unwrap().a_to_b;
    let rnd_cover = chamfer(&dense, &random).unwrap().a_to_b;
    assert!(fps_cover < rnd_cover, "{fps_cover} vs {rnd_cover}");
    let small = box_surface(10, 1);
    let padded = resample("c", &small, 25, 3).unwrap();
    assert_eq!(&padded[..10], &small[..]);
    assert!(padded[10..].iter().all(|p| small.contains(p)));
}

#[test]
fn parallel_and_sequential_farthest_point_sampling_agree() {
    let dense = box_surface(150_000, 9);
    let seq = resample::farthest_point_indices_with(&dense, 40, 17, usize::MAX);
    let par = resample::farthest_point_indices_with(&dense, 40, 17, 0);
    assert_eq!(seq, par);
    assert_eq!(seq.len(), 40);
}

#[test]
fn normalisation_puts_the_longest_side_on_unit_length() {
    let pts = [[1.0, 2.0, 3.0], [5.0, 3.0, 3.5]];
    let n = normalise_unit_box("c", &pts).unwrap();
    assert_eq!((n.centre, n.side), ([3.0, 2.5, 3.25], 4.0));
    assert_eq!(n.points, vec![[-0.5, -0.125, -0.0625], [0.5, 0.125, 0.0625]]);
}

#[test]
fn bad_clouds_are_typed_errors() {
    let ok = box_surface(50, 1);
    assert!(matches!(evaluate(&[], &ok, Protocol::Pix3d, 0), Err(CloudError::TooFewPoints { .. })));
    let nan = [[f32::NAN, 0.0, 0.0]];
    assert!(matches!(evaluate(&ok, &nan, Protocol::Pixel2Mesh, 0), Err(CloudError::Core(CoreError::NonFinite { .. }))));
    let point = [[1.0f32, 1.0, 1.0]; 3];
    let err = evaluate(&point, &ok, Protocol::Pix3d, 0).unwrap_err();
    assert!(matches!(err, CloudError::Core(CoreError::Degenerate { .. })), "{err}");
    assert!("chamfer".parse::<Protocol>().is_err());
    assert_eq!("pix3d".parse::<Protocol>().unwrap(), Protocol::Pix3d);
}

fn mask(w: usize, h: usize, inside: impl Fn(usize, usize) -> bool) -> Image<f32> {
    let data = (0..w * h).map(|i| if inside(i % w, i / w) { 1.0 } else { 0.0 }).collect();
    Image::from_vec(w, h, 1, data).unwrap()
}

#[test]
fn silhouette_iou_known_answers() {
    // GT: columns 0..8 of a 10 x 4 image (32 px); visible: columns 0..4 (16 px); occluded: columns 4..8.
    let gt = mask(10, 4, |x, _| x < 8);
    let vis = mask(10, 4, |x, _| x < 4);
    // The visible mask as prediction: full 16/32, visible 1, occluded 0.
    let s = silhouette_iou(&vis, &gt, &vis).unwrap();
    assert_eq!(s, SilhouetteIou { full: 0.5, visible: Some(1.0), occluded: Some(0.0) });
    // Columns 0..6: full 24/32; occluded: pred 4..6 (8 px) vs gt 4..8 (16 px) = 0.5.
    let s = silhouette_iou(&mask(10, 4, |x, _| x < 6), &gt, &vis).unwrap();
    assert_eq!(s, SilhouetteIou { full: 0.75, visible: Some(1.0), occluded: Some(0.5) });
    // Probabilities: 0.5 is inside, 0.49 outside.
    let mut p = mask(10, 4, |x, _| x < 8);
    p.data_mut()[0] = 0.49;
    p.data_mut()[1] = 0.5;
    let s = silhouette_iou(&p, &gt, &vis).unwrap();
    assert_eq!(s.full, 31.0 / 32.0);
    // Nothing occluded and nothing predicted there: the occluded IoU is undefined.
    let s = silhouette_iou(&gt, &gt, &gt).unwrap();
    assert_eq!((s.full, s.visible, s.occluded), (1.0, Some(1.0), None));
}

#[test]
fn silhouette_bad_masks_are_typed_errors() {
    let gt = mask(10, 4, |x, _| x < 8);
    let other = mask(9, 4, |x, _| x < 8);
    let err = silhouette_iou(&other, &gt, &gt).unwrap_err();
    assert!(matches!(err, CloudError::SizeMismatch { .. }) && err.to_string().contains("predicted mask"), "{err}");
    assert!(matches!(silhouette_iou(&gt, &gt, &other), Err(CloudError::SizeMismatch { .. })));
    let rgb = Image::from_vec(10, 4, 3, vec![0.0f32; 120]).unwrap();
    assert!(matches!(silhouette_iou(&rgb, &gt, &gt), Err(CloudError::SizeMismatch { .. })));
    let empty = mask(10, 4, |_, _| false);
    let err = silhouette_iou(&gt, &empty, &gt).unwrap_err();
    assert!(matches!(err, CloudError::Core(CoreError::Degenerate { .. })), "{err}");
    let mut nan = gt.clone();
    nan.data_mut()[3] = f32::NAN;
    assert!(matches!(silhouette_iou(&nan, &gt, &gt), Err(CloudError::Core(CoreError::NonFinite { .. }))));
}

#[test]
fn files_pair_by_key_and_meshes_are_sampled() {
    let dir = tempfile::tempdir().unwrap();
    let (p, g) = (dir.path().join("p"), dir.path().join("g"));
    std::fs::create_dir_all(&p).unwrap();
    std::fs::create_dir_all(&g).unwrap();
    for (d, names) in [(&p, ["a.pred.xyz", "b.xyz", "notes.md"]), (&g, ["a.xyz", "c.xyz", "b.ply"])] {
        for n in names {
            std::fs::write(d.join(n), "0 0 0\n").unwrap();
        }
    }
    let pairing = files::pair_by_key(&p, &g, &files::CLOUD_EXTENSIONS).unwrap();
    let keys: Vec<&str> = pairing.pairs.iter().map(|(k, _, _)| k.as_str()).collect();
    assert_eq!(keys, ["a", "b"]);
    assert_eq!(pairing.missing_predictions, ["c"]);
    assert!(files::pair_by_key(&p, &g.join("a.xyz"), &["xyz"]).is_err());
    let mesh = parse3d_core::mesh::TriMesh::cuboid([0.0; 3], [1.0, 2.0, 0.5]);
    let path = dir.path().join("box.obj");
    parse3d_core::mesh::save_mesh(&mesh, &path).unwrap();
    let pts = files::load_eval_cloud(&path, 300, 0).unwrap();
    assert_eq!(pts.len(), 300);
    assert!(pts.iter().all(|q| q[1] >= -1e-6 && q[1] <= 2.0 + 1e-6));
}

/// Times each protocol at its point count (run with `--ignored --nocapture`; the figures of BENCHMARKS.md).
#[test]
#[ignore = "timing, not a check"]
fn time_protocols() {
    for protocol in [Protocol::Pixel2Mesh, Protocol::Pix3d] {
        let n = protocol.points();
        let gt = box_surface(n, 21);
        let pred: Vec<[f32; 3]> = box_surface(n, 22).iter().map(|p| [p[0] + 0.02, p[1], p[2] - 0.01]).collect();
        let mut times = Vec::new();
        for _ in 0..5 {
            let t = std::time::Instant::now();
            std::hint::black_box(evaluate(&pred, &gt, protocol, 0).unwrap());
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let dense = box_surface(20 * n, 23);
        let t = std::time::Instant::now();
        std::hint::black_box(resample("dense", &dense, n, 0).unwrap());
        let fps_ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{}: {n} points, median of 5 {:.1} ms (min {:.1}); farthest-point resampling from {} points {fps_ms:.1} ms",
            protocol.name(),
            times[2],
            times[0],
            20 * n
        );
    }
}

#[test]
fn real_bunny_against_noisy_copies() {
    let Some(path) = parse3d_core::testdata::shared_data("meshes/stanford_bunny_trimesh.ply") else { return };
    let mesh = parse3d_core::mesh::load_mesh(&path).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f32>().sqrt();
    let sample = |m: &parse3d_core::mesh::TriMesh, n: usize| {
        parse3d_core::mesh::sampling::sample_poisson_disk(m, n, 0).unwrap().points
    };
    let gt_dense = sample(&mesh, 20_000);
    let mut last = [0.0f64; 4];
    for (step, sigma) in [0.0025f32, 0.01].into_iter().enumerate() {
        // Vertices moved by a seeded uniform offset of up to sigma of the diagonal per axis.
        let noisy_mesh = {
            let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(9);
            let mut m = mesh.clone();
            for p in &mut m.positions {
                for v in p.iter_mut() {
                    *v += sigma * diag * rand::Rng::random_range(&mut rng, -1.0f32..1.0);
                }
            }
            m
        };
        let pred = sample(&noisy_mesh, 20_000);
        let p2m = evaluate(&pred, &gt_dense, Protocol::Pixel2Mesh, 0).unwrap();
        let pix3d = evaluate(&pred, &gt_dense, Protocol::Pix3d, 0).unwrap();
        eprintln!("bunny, noise {sigma} of the diagonal: pixel2mesh {p2m:?}; pix3d {pix3d:?}");
        let now = [p2m.chamfer, p2m.emd, pix3d.chamfer, pix3d.emd];
        assert!(now.iter().all(|v| *v > 0.0 && v.is_finite()), "{now:?}");
        if step == 1 {
            assert!(now.iter().zip(&last).all(|(b, a)| b > a), "more noise, larger distances: {last:?} -> {now:?}");
        }
        last = now;
    }
    // The EMD stays below 5 % of the size: of the diagonal (Pixel2Mesh, metres) and of the unit box side (Pix3D).
    assert!(last[1] < 0.05 * diag as f64 && last[3] < 0.05, "{last:?}");
}
