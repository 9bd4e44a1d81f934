//! Runs the `region-class` fixtures (built by `python/parse3d_train/fixtures.py`)
//! and the bundled region classifier through ONNX Runtime: checks at load and
//! at run time, logits equal to Python onnxruntime's.
//!
//! ONNX Runtime comes from ORT_DYLIB_PATH (scripts/test.sh sets it) or a
//! `.venv` with the onnxruntime wheel. When neither exists the tests print a
//! skip message, except under CI=true, where they fail.

mod common;

use common::{fixture, have_runtime};
use std::path::Path;

use parse3d_core::npy::read_npy;
use parse3d_infer::InferError;
use parse3d_infer::contract::region_class::{CHANNELS, CROP_SIZE, RegionClassModel};
use parse3d_infer::session::SessionOptions;

/// The fixture script's known input: `((7c + 3h + 5w) mod 256) / 255`, planar.
fn known_crop() -> Vec<f32> {
    let mut v = Vec::with_capacity(CHANNELS * CROP_SIZE * CROP_SIZE);
    for c in 0..CHANNELS {
        for h in 0..CROP_SIZE {
            for w in 0..CROP_SIZE {
                v.push(((7 * c + 3 * h + 5 * w) % 256) as f32 / 255.0);
            }
        }
    }
    v
}

fn options() -> SessionOptions {
    SessionOptions { threads: Some(1), ..Default::default() }
}

#[test]
fn logits_equal_python_onnxruntime_and_probabilities_sum_to_one() {
    if !have_runtime() {
        return;
    }
    let mut m = RegionClassModel::load(&fixture("region_class.onnx"), &options()).unwrap();
    assert_eq!(m.classes(), ["chair", "table", "bed"]);
    let logits = m.logits(&known_crop()).unwrap();
    let expected = read_npy(&fixture("region_class.expected_logits.npy")).unwrap();
    assert_eq!(expected.shape, [1, 4]);
    let d = logits.iter().zip(&expected.data).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(d <= 1e-5, "max |diff| = {d}");
    let p = m.probabilities(&known_crop()).unwrap();
    assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    let argmax = |v: &[f32]| (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
    assert_eq!(argmax(&p), argmax(&expected.data));
    // A crop of the wrong length is an error, not a panic.
    assert!(m.logits(&[0.0; 10]).is_err());
}

#[test]
fn models_that_do_not_fit_are_typed_errors() {
    if !have_runtime() {
        return;
    }
    // Four names for three classes; a [2, 4] output behind a symbolic batch (ONNX Runtime infers the 2).
    for (name, what) in [("region_class_wrong_classes.onnx", "[1, 5]"), ("region_class_batch2.onnx", "[2, 4]")] {
        match RegionClassModel::load(&fixture(name), &options()) {
            Err(InferError::ContractMismatch { detail, .. }) => assert!(detail.contains(what), "{name}: {detail}"),
            other => panic!("{name}: expected a contract mismatch, got {other:?}"),
        }
    }
    // Layout models are no region classifiers.
    assert!(RegionClassModel::load(&fixture("layout1d.onnx"), &options()).is_err());
    // Fits as declared, NaN at run time.
    let mut m = RegionClassModel::load(&fixture("region_class_nan.onnx"), &options()).unwrap();
    match m.probabilities(&known_crop()) {
        Err(InferError::BadOutput { detail, .. }) => assert!(detail.contains("finite"), "{detail}"),
        other => panic!("expected a bad output, got {other:?}"),
    }
}

#[test]
fn the_bundled_region_classifier_fits_its_contract() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/region-class.onnx");
    if !have_runtime() {
        return;
    }
    let mut m = RegionClassModel::load(&path, &options()).unwrap();
    assert_eq!(m.classes().len(), 8);
    let p = m.probabilities(&known_crop()).unwrap();
    assert_eq!(p.len(), 9);
    assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-4);
}
