use super::super::test_models::{info, t};
use super::*;

fn step_info(hidden: i64, meta: &[(&str, &str)]) -> ModelInfo {
    let s = [3, 1, hidden];
    info(
        vec![t("prev", &[1, 9]), t("feature", &[1, 32]), t("h", &s), t("c", &s)],
        vec![
            t("pi", &[1, 20]),
            t("mu", &[1, 20, 2]),
            t("sigma", &[1, 20, 2]),
            t("rho", &[1, 20]),
            t("stop", &[1, 1]),
            t("rotation_axis", &[1, 1]),
            t("rotation", &[1, 1]),
            t("symmetry", &[1, 1]),
            t("h_out", &s),
            t("c_out", &s),
        ],
        meta,
    )
}

fn raw_step(hidden: usize) -> Vec<OutputTensor> {
    let o = |name: &str, shape: &[usize], v: f32| OutputTensor {
        name: name.into(),
        shape: shape.to_vec(),
        data: vec![v; shape.iter().product()],
    };
    vec![
        o("pi", &[1, 20], 0.05),
        o("mu", &[1, 20, 2], -0.3),
        o("sigma", &[1, 20, 2], 0.2),
        o("rho", &[1, 20], 0.1),
        o("stop", &[1, 1], 0.9),
        o("rotation_axis", &[1, 1], 0.1),
        o("rotation", &[1, 1], -0.4),
        o("symmetry", &[1, 1], 0.7),
        o("h_out", &[3, 1, hidden], 0.5),
        o("c_out", &[3, 1, hidden], -0.5),
    ]
}

#[test]
fn hidden_size_from_metadata_then_shape_then_default() {
    assert_eq!(check_step(&step_info(256, &[(HIDDEN_KEY, "256")])).unwrap().hidden, 256);
    assert_eq!(check_step(&step_info(128, &[])).unwrap().hidden, 128);
    assert_eq!(check_step(&step_info(-1, &[])).unwrap().hidden, DEFAULT_HIDDEN);
    let e = check_step(&step_info(128, &[(HIDDEN_KEY, "256")])).unwrap_err().to_string();
    assert!(e.contains("input \"h\"") && e.contains("[3, 1, 256]") && e.contains("[3, 1, 128]"), "{e}");
    assert!(matches!(check_step(&step_info(8, &[(HIDDEN_KEY, "zero")])), Err(InferError::BadOption { .. })));
}

#[test]
fn missing_or_misshapen_tensors_are_named() {
    let mut m = step_info(8, &[]);
    m.outputs.retain(|t| t.name != "stop");
    let e = check_step(&m).unwrap_err().to_string();
    assert!(e.contains("expected an output named \"stop\""), "{e}");
    let mut m = step_info(8, &[]);
    m.outputs[1] = t("mu", &[1, 20, 3]);
    let e = check_step(&m).unwrap_err().to_string();
    assert!(e.contains("output \"mu\"") && e.contains("[1, 20, 2]"), "{e}");
    let m = step_info(8, &[(meta::CONTRACT, "prnn-encoder")]);
    assert!(matches!(check_step(&m), Err(InferError::ContractMismatch { .. })));
    let enc = info(vec![t("depth", &[1, 1, 64, 64])], vec![t("feature", &[1, 32])], &[]);
    assert_eq!(check_encoder(&enc).unwrap().contract, ENCODER);
    let enc = info(vec![t("depth", &[1, 1, 32, 32])], vec![t("feature", &[1, 32])], &[]);
    assert!(check_encoder(&enc).unwrap_err().to_string().contains("[1, 1, 64, 64]"));
}

#[test]
fn run_time_outputs_are_checked() {
    let b = check_step(&step_info(4, &[])).unwrap();
    let s = finish_step(Path::new("m.onnx"), &b, raw_step(4)).unwrap();
    assert_eq!(s.flags, [0.9, 0.1, -0.4, 0.7]);
    assert_eq!((s.pi.len(), s.mu.len(), s.h.len()), (20, 40, 12));
    let cases: [(usize, f32, &str); 4] =
        [(0, 0.5, "sums to"), (2, -0.1, "expected > 0"), (3, 1.0, "(-1, 1)"), (4, 1.5, "outside [0, 1]")];
    for (i, v, want) in cases {
        let mut raw = raw_step(4);
        raw[i].data[0] = v;
        let e = finish_step(Path::new("m.onnx"), &b, raw).unwrap_err();
        assert!(matches!(e, InferError::BadOutput { .. }) && e.to_string().contains(want), "{e}");
    }
    let mut raw = raw_step(4);
    raw[8].shape = vec![3, 1, 5];
    assert!(finish_step(Path::new("m.onnx"), &b, raw).unwrap_err().to_string().contains("expected shape [3, 1, 4]"));
    let mut raw = raw_step(4);
    raw[1].data[7] = f32::NAN;
    assert!(finish_step(Path::new("m.onnx"), &b, raw).unwrap_err().to_string().contains("non-finite"));
}
