//! The 3D-PRNN figures of BENCHMARKS.md: held-out synthetic depth maps
//! (`python -m parse3d_train.prnn.heldout`), the shipped models
//! (`assets/models/prnn-*`), 3D IoU at 30³ and the surface-to-surface
//! distance of 3D-PRNN and of the nearest-neighbour baseline (the seed's
//! Tables 6.1–6.2), and the time of one depth map.
//!
//! `#[ignore]`d (it needs the held-out folder): run it with
//! `PARSE3D_PRNN_EVAL=DIR cargo test --release -p parse3d-infer --test prnn_figures -- --ignored --nocapture`;
//! `PARSE3D_PRNN_MODELS=DIR` scores the `prnn-*` files of another folder (a
//! training run's `OUT_DIR`) instead of the shipped ones.

// Helpers shared by the tests below unwrap like the tests do.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::time::Instant;

use parse3d_core::Image;
use parse3d_core::mesh::load_mesh;
use parse3d_core::npy::read_npy;
use parse3d_infer::prnn::{PrnnGenerator, PrnnPaths};
use parse3d_infer::session::SessionOptions;
use parse3d_primitives::metrics;
use parse3d_primitives::prnn::{Components, GenerateParams, nearest_neighbour};

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

#[test]
#[ignore = "needs PARSE3D_PRNN_EVAL (python -m parse3d_train.prnn.heldout) and the shipped models"]
fn figures_prnn_heldout() {
    let dir = PathBuf::from(std::env::var("PARSE3D_PRNN_EVAL").expect("set PARSE3D_PRNN_EVAL"));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let models = std::env::var_os("PARSE3D_PRNN_MODELS").map_or_else(|| root.join("assets/models"), PathBuf::from);
    let paths = PrnnPaths {
        encoder: models.join("prnn-encoder.onnx"),
        step: models.join("prnn-step.onnx"),
        bank: models.join("prnn-bank.json"),
    };
    let mut g = PrnnGenerator::load(&paths, &SessionOptions { threads: Some(1), ..Default::default() }).unwrap();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    let mut rows: Vec<(String, [f64; 6])> = Vec::new();
    let mut times = Vec::new();
    for entry in index.as_array().unwrap() {
        let mesh = load_mesh(&dir.join(entry["gt"].as_str().unwrap())).unwrap();
        for d in entry["depths"].as_array().unwrap() {
            let a = read_npy(&dir.join(d.as_str().unwrap())).unwrap();
            let depth = Image::from_vec(a.shape[1], a.shape[0], 1, a.data).unwrap();
            let t = Instant::now();
            let top2 = g.from_depth(&depth, &GenerateParams::default()).unwrap();
            times.push(t.elapsed().as_secs_f64());
            let all =
                g.from_depth(&depth, &GenerateParams { components: Components::All, ..Default::default() }).unwrap();
            let feature = g.feature(&depth).unwrap();
            let nn = nearest_neighbour(&feature, &g.bank).unwrap();
            let score = |c: &[parse3d_core::geometry::Cuboid]| {
                (metrics::iou(c, &mesh).unwrap(), metrics::surface_to_surface(c, &mesh).unwrap().normalised)
            };
            let (i2, s2) = score(&top2.cuboids);
            let (ia, sa) = score(&all.cuboids);
            let (inn, snn) = score(&nn.cuboids);
            rows.push((entry["name"].as_str().unwrap().to_string(), [i2, s2, ia, sa, inn, snn]));
        }
    }
    let classes = ["bed", "cabinet", "chair", "desk", "nightstand", "shelf", "sofa", "table"];
    println!("| class | maps | IoU 3D-PRNN top-2 | IoU all | IoU NN | surf. dist. top-2 | all | NN |");
    for class in classes.iter().copied().chain(std::iter::once("all")) {
        let sel: Vec<&[f64; 6]> =
            rows.iter().filter(|(n, _)| class == "all" || n.starts_with(class)).map(|(_, v)| v).collect();
        let col = |k: usize| mean(&sel.iter().map(|v| v[k]).collect::<Vec<_>>());
        println!(
            "| {class} | {} | {:.3} | {:.3} | {:.3} | {:.4} | {:.4} | {:.4} |",
            sel.len(),
            col(0),
            col(2),
            col(4),
            col(1),
            col(3),
            col(5)
        );
    }
    times.sort_by(f64::total_cmp);
    println!(
        "time per depth map (encoder + loop, 1 thread): median {:.1} ms, max {:.1} ms over {}",
        1e3 * times[times.len() / 2],
        1e3 * times[times.len() - 1],
        times.len()
    );
}
