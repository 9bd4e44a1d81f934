//! The 3D-PRNN fixtures (`python -m parse3d_train.prnn.fixtures`, closed-form
//! graphs) through ONNX Runtime: contract checks at load and run time, and
//! the whole depth-to-cuboids loop. Skips without ONNX Runtime, except under
//! CI=true.

// Helpers shared by the tests below unwrap like the tests do.
#![allow(clippy::unwrap_used)]

mod common;

use common::{fixture, have_runtime};

use parse3d_core::Image;
use parse3d_infer::InferError;
use parse3d_infer::prnn::{OrtEncoder, OrtStep, PrnnGenerator, PrnnPaths};
use parse3d_infer::session::{Model, SessionOptions};
use parse3d_primitives::PrimitivesError;
use parse3d_primitives::prnn::{DepthEncoder, GenerateParams, StepModel};

fn load(name: &str) -> Model {
    Model::load(&fixture(name), &SessionOptions::default()).unwrap()
}

#[test]
fn encoder_and_step_give_their_closed_forms() {
    if !have_runtime() {
        return;
    }
    let mut enc = OrtEncoder::new(load("prnn_encoder.onnx")).unwrap();
    let input: Vec<f32> = (0..64 * 64).map(|i| (i % 7) as f32 / 7.0).collect();
    let mean = input.iter().sum::<f32>() / input.len() as f32;
    let f = enc.encode(&input).unwrap();
    for (j, v) in f.iter().enumerate() {
        assert!((v - mean * (j + 1) as f32 / 32.0).abs() < 1e-5, "{j}: {v}");
    }
    let mut step = OrtStep::new(load("prnn_step.onnx")).unwrap();
    assert_eq!(step.binding().hidden, 4);
    let mut prev = [0.0f32; 9];
    prev[0] = 1.0;
    prev[1] = 0.5;
    prev[6] = 1.0;
    let p = step.step(&prev, &f).unwrap();
    assert!(p.mu.iter().all(|&m| (m - 0.5).abs() < 1e-6));
    let z: f32 = (0..20).map(|k| (0.1 * k as f32).exp()).sum();
    assert!((p.pi[19] - 1.9f32.exp() / z).abs() < 1e-5);
    assert!(p.stop < 0.01 && (p.rotation - 1.0).abs() < 1e-6 && (p.symmetry - 0.75).abs() < 1e-6);
    prev[6] = 0.0;
    prev[8] = 1.0;
    assert!(step.step(&prev, &f).unwrap().stop > 0.99);
}

#[test]
fn depth_to_cuboids_with_the_fixtures() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bank = r#"{"norm": {"size_mean": [0.3, 0.3, 0.3], "size_std": [0.1, 0.1, 0.1],
        "centre_mean": [0, 0, 0], "centre_std": [0.2, 0.2, 0.2]},
        "features": [[0.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]],
        "shape": [0], "sequences": [[[1, 1, 0, 0, 1, 0], [1, 1, 0, 0, 1, 0], [1, 1, 0, 0, 1, 1]]]}"#;
    std::fs::write(dir.path().join("prnn-bank.json"), bank).unwrap();
    let paths = PrnnPaths {
        encoder: fixture("prnn_encoder.onnx"),
        step: fixture("prnn_step.onnx"),
        bank: dir.path().join("prnn-bank.json"),
    };
    let mut g = PrnnGenerator::load(&paths, &SessionOptions::default()).unwrap();
    let mut depth = Image::<f32>::new(40, 30, 1);
    for y in 10..20 {
        for x in 5..30 {
            depth.data_mut()[y * 40 + x] = 2.0 + x as f32 * 0.01;
        }
    }
    let shape = g.from_depth(&depth, &GenerateParams::default()).unwrap();
    // The fixture stops after the first primitive; its symmetry (1 from the bank, then 0.75 twice) mirrors it.
    assert_eq!(shape.steps.len(), 3);
    assert_eq!(shape.cuboids.len(), 2);
    assert_eq!(shape.mirror_of, vec![None, Some(0)]);
    // The first step is the bank's: size 0.3 + 0.1 along x, centre 0.2.
    assert!((shape.cuboids[0].size[0] - 0.4).abs() < 1e-6 && (shape.cuboids[0].centre[0] - 0.2).abs() < 1e-6);
    let again = g.from_depth(&depth, &GenerateParams::default()).unwrap();
    assert_eq!(again, shape);
    shape.write(dir.path()).unwrap();
    assert!(dir.path().join("primitives.glb").exists());
    let e = g.from_depth(&Image::<f32>::new(40, 30, 1), &GenerateParams::default()).unwrap_err();
    assert!(matches!(e, InferError::Primitives(PrimitivesError::BadInput { .. })), "{e}");
    assert!(e.to_string().contains("no foreground"), "{e}");
}

#[test]
fn step_models_that_do_not_fit_are_refused() {
    if !have_runtime() {
        return;
    }
    let e = OrtStep::new(load("prnn_step_wrong_mu.onnx")).unwrap_err();
    assert!(matches!(e, InferError::ContractMismatch { .. }), "{e}");
    assert!(e.to_string().contains("output \"mu\"") && e.to_string().contains("[1, 20, 2]"), "{e}");
    let mut step = OrtStep::new(load("prnn_step_raw_pi.onnx")).unwrap();
    let mut prev = [0.0f32; 9];
    prev[0] = 1.0;
    let e = step.step(&prev, &[0.0; 32]).unwrap_err();
    assert!(matches!(e, InferError::BadOutput { ref output, .. } if output == "pi"), "{e}");
    // An encoder is not a step model.
    assert!(matches!(OrtStep::new(load("prnn_encoder.onnx")), Err(InferError::ContractMismatch { .. })));
}
