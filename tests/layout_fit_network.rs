//! Regression tests of the 1D fitter on real network outputs: the bundled model's own `boundary` and `corner`
//! outputs on the labelled real panoramas of `../shared/data/layout`, committed in
//! `tests/data/layout_network_outputs/<stem>/` (`scripts/save_fitter_cases.sh` saves them again after the model
//! changes). Each is fitted and scored with the field's 3D IoU against its label, which stays in `../shared`.
//!
//! Unlike outputs rendered from labels (`layout_fit_real`), these carry the errors a real network makes: smooth
//! boundary wobbles and weak corner peaks where the room has none.

// Test code: the helpers outside `#[test]` functions panic on bad fixtures as the tests do.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use parse3d_core::npy::read_npy;
use parse3d_core::testdata::{repo_root, shared_data};
use parse3d_layout::fit::{Fit1dParams, fit_1d};
use parse3d_layout::formats::label_cor;
use parse3d_layout::metrics::iou::room_ious;

const W: usize = 1024;
const H: usize = 512;

/// The label folders of the sets, with the x scale of their labels (ZInD's are for 1023 columns).
const LABELS: [(&str, f64); 3] = [
    ("layout/panocontext/label_cor", 1.0),
    ("layout/matterportlayout/label_cor", 1.0),
    ("layout/zind/sample_tour_000/label_cor_layout_visible", 1024.0 / 1023.0),
];

/// One fitted case: its stem, 3D IoU, label and fitted wall counts, and the shortest fitted wall in metres.
struct Case {
    stem: String,
    iou: f64,
    gt_walls: usize,
    walls: usize,
    shortest_m: f64,
}

/// The label of `stem` in the shared data, scaled to `W` columns.
fn label(stem: &str) -> Option<Vec<[f64; 2]>> {
    for (sub, scale) in LABELS {
        let path = shared_data(sub)?.join(format!("{stem}.txt"));
        if path.exists() {
            let mut gt = label_cor::read(&path).unwrap();
            gt.iter_mut().for_each(|p| p[0] *= scale);
            return Some(gt);
        }
    }
    panic!("no label for the committed case {stem}");
}

fn cases() -> Option<Vec<Case>> {
    let dir: PathBuf = repo_root().join("tests/data/layout_network_outputs");
    // One folder per case (the README beside them is not one).
    let mut stems: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    stems.sort();
    assert!(stems.len() >= 20, "expected the 21 committed cases in {}", dir.display());
    let mut out = Vec::new();
    for stem in stems {
        let gt = label(&stem)?;
        let bon = read_npy(&dir.join(&stem).join("boundary.npy")).unwrap();
        let cor = read_npy(&dir.join(&stem).join("corner.npy")).unwrap();
        let fit = fit_1d(&bon.data, &cor.data, &Fit1dParams::default()).unwrap();
        let pred = fit.layout.to_corners(W, H).unwrap();
        let iou = 100.0 * room_ious(&pred, &gt, W, H).unwrap().iou3d;
        let shortest_m = fit.layout.wall_lengths_m().into_iter().fold(f64::INFINITY, f64::min);
        out.push(Case { stem, iou, gt_walls: gt.len() / 2, walls: fit.layout.wall_count(), shortest_m });
    }
    Some(out)
}

#[test]
fn real_network_outputs_keep_their_fit() {
    let Some(cases) = cases() else { return };
    for c in &cases {
        eprintln!(
            "{}: 3D IoU {:.1}, {} walls fitted as {}, shortest {:.2} m",
            c.stem, c.iou, c.gt_walls, c.walls, c.shortest_m
        );
    }
    let mean = cases.iter().map(|c| c.iou).sum::<f64>() / cases.len() as f64;
    let four = cases.iter().filter(|c| c.gt_walls == 4).collect::<Vec<_>>();
    let four_right = four.iter().filter(|c| c.walls == 4).count();
    let walls_right = cases.iter().filter(|c| c.walls == c.gt_walls).count();
    let short = cases.iter().filter(|c| c.shortest_m < 0.2).count();
    eprintln!(
        "mean 3D IoU {mean:.2} over {}; walls right {walls_right} of {}; 4-wall rooms fitted as 4: {four_right} of {}; \
         rooms with a wall under 20 cm: {short}",
        cases.len(),
        cases.len(),
        four.len()
    );
    // The fitter's figures on these outputs (BENCHMARKS.md, "1D fitter model selection (issue 16 item 3)"): 52.78,
    // walls right 10 of 21 (all 10 of them four-wall rooms, of 11), no wall under 20 cm; before the selection
    // weighed correlated residuals and let the cuboid compete: 50.96, 3 of 11, 5 rooms with a wall under 20 cm.
    // Most of the gap to the labels is the network's (boundaries that follow beds and sofas, rooms seen through
    // doors; the best cuboid of every room scores 52.0), so this guards the fitter against regressions rather than
    // measuring the model.
    assert!(mean >= 52.0, "mean 3D IoU {mean:.2} < 52 on the committed network outputs");
    assert!(four_right >= 9, "only {four_right} of the 4-wall rooms fitted with 4 walls");
    assert!(walls_right >= 9, "walls right in only {walls_right} of the rooms");
    assert!(short <= 1, "{short} rooms fitted with a wall shorter than 20 cm");
}
