//! Runs the committed ONNX fixtures (built by `python/parse3d_train/fixtures.py`)
//! through ONNX Runtime: contract checks, and outputs equal to Python
//! onnxruntime's.
//!
//! ONNX Runtime comes from ORT_DYLIB_PATH (scripts/test.sh sets it) or a
//! `.venv` with the onnxruntime wheel. When neither exists the tests print a
//! skip message, except under CI=true, where they fail.

mod common;

use common::{fixture, have_runtime};

use parse3d_core::Image;
use parse3d_core::npy::read_npy;
use parse3d_infer::InferError;
use parse3d_infer::contract::{self, Activation, ContractKind, Overrides};
use parse3d_infer::pipeline::LayoutModel;
use parse3d_infer::session::{Model, SessionOptions};

/// The fixture script's known input: `((7c + 3h + 5w) mod 256) / 255`, planar.
fn known_input(c: usize, h: usize, w: usize) -> Vec<f32> {
    let mut v = Vec::with_capacity(c * h * w);
    for ci in 0..c {
        for hi in 0..h {
            for wi in 0..w {
                v.push(((7 * ci + 3 * hi + 5 * wi) % 256) as f32 / 255.0);
            }
        }
    }
    v
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn layout1d_outputs_equal_python_onnxruntime() {
    if !have_runtime() {
        return;
    }
    let mut model = Model::load(&fixture("layout1d.onnx"), &SessionOptions::default()).unwrap();
    let x = known_input(3, 512, 1024);
    let out = model.run(&[("image", &[1, 3, 512, 1024], &x)]).unwrap();
    for t in &out {
        let expected = read_npy(&fixture(&format!("layout1d.expected_{}.npy", t.name))).unwrap();
        assert_eq!(t.shape, expected.shape, "{}", t.name);
        let d = max_abs_diff(&t.data, &expected.data);
        assert!(d <= 1e-5, "{}: max |diff| = {d}", t.name);
    }
}

#[test]
fn layout2d_outputs_equal_python_onnxruntime() {
    if !have_runtime() {
        return;
    }
    let mut model =
        Model::load(&fixture("layout2d.onnx"), &SessionOptions { threads: Some(1), ..Default::default() }).unwrap();
    let x = known_input(6, 512, 1024);
    let out = model.run(&[("image", &[1, 6, 512, 1024], &x)]).unwrap();
    for t in &out {
        let c = t.shape[1];
        let row0: Vec<f32> = (0..c).flat_map(|k| t.data[k * 512 * 1024..k * 512 * 1024 + 1024].to_vec()).collect();
        let col0: Vec<f32> = (0..c)
            .flat_map(|k| (0..512).map(move |y| (k, y)))
            .map(|(k, y)| t.data[k * 512 * 1024 + y * 1024])
            .collect();
        for (part, got) in [("row0", row0), ("col0", col0)] {
            let e = read_npy(&fixture(&format!("layout2d.expected_{}_{part}.npy", t.name))).unwrap();
            let d = max_abs_diff(&got, &e.data);
            assert!(d <= 1e-5, "{} {part}: max |diff| = {d}", t.name);
        }
    }
}

#[test]
fn declared_contracts_resolve_from_metadata() {
    if !have_runtime() {
        return;
    }
    for (name, kind, act) in [
        ("layout1d.onnx", ContractKind::Layout1d, Activation::Logits),
        ("layout2d.onnx", ContractKind::Layout2d, Activation::Probabilities),
        ("perspective.onnx", ContractKind::LayoutPerspective, Activation::Probabilities),
    ] {
        let model = Model::load(&fixture(name), &SessionOptions::default()).unwrap();
        let b = contract::resolve(model.info(), &Overrides::default()).unwrap();
        assert_eq!((b.kind, b.activation), (kind, act), "{name}");
        assert_eq!(b.contract_source, contract::Source::Metadata);
    }
}

#[test]
fn foreign_export_binds_with_names_alone() {
    if !have_runtime() {
        return;
    }
    let model = Model::load(&fixture("horizonnet_export.onnx"), &SessionOptions::default()).unwrap();
    let info = model.info();
    assert!(info.metadata.is_empty());
    assert_eq!(info.inputs[0].shape_string(), "[batch, 3, 512, 1024]");
    let ov = Overrides { contract: Some(ContractKind::Layout1d), ..Default::default() };
    let b = contract::resolve(info, &ov).unwrap();
    assert_eq!(b.input, "input");
    assert_eq!(b.output("boundary").unwrap().name, "bon");
    assert_eq!(b.output("corner").unwrap().name, "cor");
    assert_eq!(b.input_shape, [1, 3, 512, 1024]);
}

#[test]
fn wrong_shape_is_refused_naming_both_shapes() {
    if !have_runtime() {
        return;
    }
    let err =
        LayoutModel::load(&fixture("wrong_shape.onnx"), &SessionOptions::default(), &Overrides::default()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, InferError::ContractMismatch { .. }), "{msg}");
    assert!(msg.contains("wrong_shape.onnx") && msg.contains("layout-1d"), "{msg}");
    assert!(msg.contains("expected shape [1, 3, 512, 1024]") && msg.contains("found [1, 3, 256, 512]"), "{msg}");
}

#[test]
fn wrong_input_name_is_refused_naming_both_names() {
    if !have_runtime() {
        return;
    }
    let err = LayoutModel::load(&fixture("wrong_input_name.onnx"), &SessionOptions::default(), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("\"image\"") && err.contains("pixels"), "{err}");
    // The override maps it.
    let ov = Overrides { input: Some("pixels".into()), ..Default::default() };
    assert!(LayoutModel::load(&fixture("wrong_input_name.onnx"), &SessionOptions::default(), &ov).is_ok());
}

#[test]
fn false_probability_declaration_is_caught_at_run_time() {
    if !have_runtime() {
        return;
    }
    let path = fixture("false_probabilities.onnx");
    let mut m = LayoutModel::load(&path, &SessionOptions::default(), &Overrides::default()).unwrap();
    let img = Image::from_vec(64, 32, 3, vec![0.5f32; 64 * 32 * 3]).unwrap();
    let err = m.predict(&img, None, false).unwrap_err().to_string();
    assert!(err.contains("outside [0, 1]") && err.contains("logits"), "{err}");
    let ov = Overrides { activation: Some(Activation::Logits), ..Default::default() };
    let mut m = LayoutModel::load(&path, &SessionOptions::default(), &ov).unwrap();
    let p = m.predict(&img, None, false).unwrap();
    assert!(p.outputs.get("corner").unwrap().iter().all(|v| (0.0..=1.0).contains(v)));
}

#[test]
fn truncated_and_empty_models_are_errors() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(fixture("layout1d.onnx")).unwrap();
    let p = dir.path().join("truncated.onnx");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let err = Model::load(&p, &SessionOptions::default()).unwrap_err();
    assert!(matches!(err, InferError::ModelLoad { .. }), "{err}");
    assert!(err.to_string().contains("truncated.onnx"), "{err}");
    std::fs::write(&p, b"").unwrap();
    assert!(matches!(Model::load(&p, &SessionOptions::default()), Err(InferError::ModelLoad { .. })));
    std::fs::write(&p, b"definitely not protobuf \xff\xfe").unwrap();
    assert!(Model::load(&p, &SessionOptions::default()).is_err());
    let missing = Model::load(&dir.path().join("missing.onnx"), &SessionOptions::default()).unwrap_err();
    assert!(matches!(missing, InferError::Core(parse3d_core::CoreError::Io { .. })), "{missing}");
}

#[test]
fn flip_tta_of_a_symmetric_input_matches_the_plain_run() {
    if !have_runtime() {
        return;
    }
    let mut m =
        LayoutModel::load(&fixture("layout1d.onnx"), &SessionOptions::default(), &Overrides::default()).unwrap();
    // A left-right symmetric panorama: the mirrored run sees the same image.
    let (w, h) = (1024, 512);
    let mut data = vec![0f32; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let d = (x as f32 + 0.5 - w as f32 / 2.0).abs() / w as f32;
            for c in 0..3 {
                data[(y * w + x) * 3 + c] = (d * (c + 1) as f32 + y as f32 / h as f32 * 0.3).fract();
            }
        }
    }
    let img = Image::from_vec(w, h, 3, data).unwrap();
    let plain = m.predict(&img, None, false).unwrap();
    let tta = m.predict(&img, None, true).unwrap();
    // The fixture's width-5 conv is not mirror-symmetric, so the averaged
    // output differs from the plain one, but it must equal the mean of the
    // plain output and its own mirror.
    let bon = plain.outputs.get("boundary").unwrap();
    let tta_bon = tta.outputs.get("boundary").unwrap();
    for row in 0..2 {
        for x in 0..w {
            let want = 0.5 * (bon[row * w + x] + bon[row * w + (w - 1 - x)]);
            assert!((tta_bon[row * w + x] - want).abs() < 1e-5);
        }
    }
    assert_eq!(plain.raw, tta.raw);
}

#[test]
fn perspective_model_runs_at_its_own_size_and_refuses_flip() {
    if !have_runtime() {
        return;
    }
    let mut m =
        LayoutModel::load(&fixture("perspective.onnx"), &SessionOptions::default(), &Overrides::default()).unwrap();
    assert_eq!(m.binding().input_shape, [1, 3, 512, 512]);
    let img = Image::from_vec(640, 480, 3, vec![0.25f32; 640 * 480 * 3]).unwrap();
    let p = m.predict(&img, None, false).unwrap();
    assert_eq!(p.outputs.shape("keypoints").unwrap(), &[1, 8, 512, 512]);
    let room = p.outputs.get("room_type").unwrap();
    assert_eq!(room.len(), 11);
    assert!((room.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    assert!(m.predict(&img, None, true).is_err());
}

#[test]
fn layout2d_needs_its_line_map() {
    if !have_runtime() {
        return;
    }
    let mut m =
        LayoutModel::load(&fixture("layout2d.onnx"), &SessionOptions::default(), &Overrides::default()).unwrap();
    let img = Image::from_vec(256, 128, 3, vec![0.5f32; 256 * 128 * 3]).unwrap();
    assert!(matches!(m.predict(&img, None, false), Err(InferError::Unavailable { .. })));
    let map = Image::from_vec(256, 128, 3, vec![0.0f32; 256 * 128 * 3]).unwrap();
    let p = m.predict(&img, Some(&map), false).unwrap();
    assert_eq!(p.outputs.shape("edges").unwrap(), &[1, 3, 512, 1024]);
}
