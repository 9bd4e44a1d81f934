//! Real-data regression tests of the layout metrics, formats and conversions
//! (`parse3d_layout`).
//!
//! Data: `shared_data("layout")`. The headline check evaluates HorizonNet's
//! published PanoContext test predictions
//! (`panocontext/horizonnet_pred_test`, HorizonNet JSON) against the 53
//! ground-truth label_cor files (`panocontext/test_label_cor`) and compares
//! the means with the figures HorizonNet's own `eval_general.py` (shapely
//! 2.2) gives for them; see the test for how self-intersecting predictions
//! are treated.

use std::path::Path;

use parse3d_core::testdata::shared_data;
use parse3d_layout::formats::{label_cor, panoannotator};
use parse3d_layout::metrics::MetricsSummary;
use parse3d_layout::metrics::files::{evaluate_files, pair_files};
use parse3d_layout::{Layout, evaluate};

const W: usize = 1024;
const H: usize = 512;

fn sorted_txt(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> =
        std::fs::read_dir(dir).map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    v.retain(|p: &std::path::PathBuf| p.extension().is_some_and(|e| e == "txt"));
    v.sort();
    v
}

#[test]
fn horizonnet_panocontext_predictions_match_the_published_figures() {
    let (Some(pred), Some(gt)) =
        (shared_data("layout/panocontext/horizonnet_pred_test"), shared_data("layout/panocontext/test_label_cor"))
    else {
        return;
    };
    let pairing = pair_files(&pred, &gt).unwrap();
    assert_eq!(pairing.pairs.len(), 53, "missing: {:?}", pairing.missing_predictions);
    let results: Vec<_> = pairing.pairs.iter().map(|(_, p, g)| evaluate_files(p, g, W, H).unwrap()).collect();
    let m = MetricsSummary::mean(&results).unwrap();
    eprintln!(
        "PanoContext HorizonNet: 3D IoU {:.2}, 2D IoU {:.2}, RMSE {:.4}, delta1 {:.4}, CE {:?}, PE {:.2}",
        100.0 * m.iou3d,
        100.0 * m.iou2d,
        m.rmse_m,
        m.delta1,
        m.corner_error.map(|c| 100.0 * c),
        100.0 * m.pixel_error
    );
    assert_eq!(m.count, 53);
    // Depth metrics: eval_general.py's figures over all 53 files.
    assert!((m.rmse_m - 0.267).abs() < 0.005, "RMSE {}", m.rmse_m);
    assert!((m.delta1 - 0.949).abs() < 0.005, "delta1 {}", m.delta1);

    // IoUs. Four of the predictions cross themselves; on those, shapely's
    // result is undefined (eval_general.py's 75.88 / 78.87 include one IoU of
    // 149 % and three zeros from caught exceptions). On the 49 simple
    // predictions, eval_general.py gives 3D 79.08 and 2D 82.26; over all 53
    // with the invalid polygons repaired by shapely's make_valid (the point
    // set they enclose, parse3d's definition) it gives 78.27 and 81.32.
    let crossing: Vec<_> = results.iter().filter(|r| r.pred_self_intersecting).collect();
    assert_eq!(crossing.len(), 4);
    assert!(results.iter().all(|r| !r.gt_self_intersecting && r.iou2d <= 1.0 && r.iou3d <= r.iou2d + 1e-12));
    let simple: Vec<_> = results.iter().filter(|r| !r.pred_self_intersecting).copied().collect();
    let s = MetricsSummary::mean(&simple).unwrap();
    assert!((100.0 * s.iou3d - 79.08).abs() < 0.1, "3D IoU (simple) {}", 100.0 * s.iou3d);
    assert!((100.0 * s.iou2d - 82.26).abs() < 0.1, "2D IoU (simple) {}", 100.0 * s.iou2d);
    assert!((100.0 * m.iou3d - 78.27).abs() < 0.1, "3D IoU {}", 100.0 * m.iou3d);
    assert!((100.0 * m.iou2d - 81.32).abs() < 0.1, "2D IoU {}", 100.0 * m.iou2d);
}

#[test]
fn ground_truth_round_trips_through_layouts() {
    // Every real ground-truth file: label_cor -> Layout -> corners keeps the
    // floor corners, and the layout scores (near) perfectly against the file.
    let mut checked = 0;
    for sub in ["layout/panocontext/test_label_cor", "layout/matterportlayout/label_cor_test"] {
        let Some(dir) = shared_data(sub) else { return };
        for path in sorted_txt(&dir).into_iter().take(60) {
            let c = label_cor::read(&path).unwrap();
            let room = Layout::from_corners(&c, W, H, 1.6).unwrap();
            assert!(room.is_simple(), "{}", path.display());
            let back = room.to_corners(W, H).unwrap();
            for (a, b) in back.chunks_exact(2).zip(c.chunks_exact(2)) {
                let dx = (a[1][0] - b[1][0]).rem_euclid(W as f64);
                assert!(dx.min(W as f64 - dx) < 1e-6 && (a[1][1] - b[1][1]).abs() < 1e-6, "{}", path.display());
            }
            let m = evaluate(&back, &c, W, H).unwrap();
            assert!((m.iou2d - 1.0).abs() < 1e-9, "{}: {}", path.display(), m.iou2d);
            // The ceiling is refitted to one height, so 3D IoU is close to but not exactly 1.
            assert!(m.iou3d > 0.95 && m.delta1 > 0.95, "{}: {:?}", path.display(), m);
            checked += 1;
        }
    }
    assert!(checked > 50);
}

#[test]
fn panoannotator_and_label_cor_agree_on_the_same_panorama() {
    // The same PanoContext panorama annotated twice, independently: a cuboid
    // label_cor and an 8-corner PanoAnnotator JSON.
    let Some(dir) = shared_data("layout/panocontext/label_cor") else { return };
    let json = panoannotator::read(&dir.join("pano_aaztihqxgckbtu.panoannotator.json")).unwrap();
    assert_eq!(json.wall_count(), 8);
    assert!(json.is_simple() && json.is_manhattan(2f64.to_radians()));
    let c = label_cor::read(&dir.join("pano_aaztihqxgckbtu.txt")).unwrap();
    let from_json = json.to_corners(W, H).unwrap();
    let m = evaluate(&from_json, &c, W, H).unwrap();
    assert!(m.iou2d > 0.7, "{m:?}");
}

#[test]
fn matterportlayout_json_labels_are_valid_rooms() {
    let Some(dir) = shared_data("layout/matterportlayout/panoannotator_json") else { return };
    let mut paths: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    assert!(!paths.is_empty());
    for p in paths {
        let room = panoannotator::read(&p).unwrap();
        assert!(room.wall_count() >= 4 && room.is_simple(), "{}", p.display());
        assert!(room.is_manhattan(2f64.to_radians()), "{}", p.display());
        let h = room.room_height_m();
        assert!((1.5..6.0).contains(&h), "{}: {h}", p.display());
        // Wall lengths add up to the perimeter and the area is positive.
        assert!((room.wall_lengths_m().iter().sum::<f64>() - room.perimeter_m()).abs() < 1e-9);
        assert!(room.floor_area_m2() > 1.0);
    }
}
