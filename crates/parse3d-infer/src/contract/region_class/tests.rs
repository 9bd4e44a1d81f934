use super::*;
use crate::contract::test_models::{info, t};

const META: &[(&str, &str)] = &[("parse3d.contract", "region-class"), ("parse3d.classes", "chair, table,bed")];

#[test]
fn a_model_with_the_contract_io_binds() {
    let m = info(vec![t("crop", &[1, 6, 64, 64])], vec![t("logits", &[1, 4])], META);
    let b = check(&m).unwrap();
    assert_eq!(b.classes, ["chair", "table", "bed"]);
    assert_eq!((b.input.as_str(), b.output.as_str()), ("crop", "logits"));
    // Numeric names from torch.onnx.export, symbolic batch and size: the only input and output.
    let m = info(vec![t("input.1", &[-1, 6, -1, -1])], vec![t("93", &[-1, 4])], META);
    assert_eq!(check(&m).unwrap().output, "93");
    // Names from the metadata win.
    let mut meta = META.to_vec();
    meta.extend([("parse3d.input", "x"), ("parse3d.outputs", "logits=scores")]);
    let m = info(vec![t("x", &[1, 6, 64, 64])], vec![t("logits", &[1, 4]), t("scores", &[1, 4])], &meta);
    assert_eq!(check(&m).unwrap().output, "scores");
}

fn detail(e: InferError) -> String {
    match e {
        InferError::ContractMismatch { contract, detail, .. } => {
            assert_eq!(contract, "region-class");
            detail
        }
        other => panic!("expected a contract mismatch, got {other}"),
    }
}

#[test]
fn shapes_names_and_metadata_that_do_not_fit_are_refused() {
    let out = || vec![t("logits", &[1, 4])];
    // Five channels, another crop size, a class count that is not C + 1.
    let d = detail(check(&info(vec![t("crop", &[1, 5, 64, 64])], out(), META)).unwrap_err());
    assert!(d.contains("[1, 6, 64, 64]") && d.contains("[1, 5, 64, 64]"), "{d}");
    assert!(check(&info(vec![t("crop", &[1, 6, 32, 32])], out(), META)).is_err());
    let d = detail(check(&info(vec![t("crop", &[1, 6, 64, 64])], vec![t("logits", &[1, 3])], META)).unwrap_err());
    assert!(d.contains("[1, 4]") && d.contains("3 classes"), "{d}");
    // No class names; another contract declared; a named output that does not exist.
    let m = info(vec![t("crop", &[1, 6, 64, 64])], out(), &[("parse3d.contract", "region-class")]);
    assert!(detail(check(&m).unwrap_err()).contains("parse3d.classes"));
    let m = info(vec![t("crop", &[1, 6, 64, 64])], out(), &[("parse3d.contract", "layout-1d"), META[1]]);
    assert!(detail(check(&m).unwrap_err()).contains("layout-1d"));
    let mut meta = META.to_vec();
    meta.push(("parse3d.outputs", "logits=nope"));
    assert!(detail(check(&info(vec![t("crop", &[1, 6, 64, 64])], out(), &meta)).unwrap_err()).contains("nope"));
    // Two outputs and neither is named logits.
    let two = vec![t("a", &[1, 4]), t("b", &[1, 4])];
    assert!(check(&info(vec![t("crop", &[1, 6, 64, 64])], two, META)).is_err());
    // A non-float input.
    let mut i = t("crop", &[1, 6, 64, 64]);
    i.dtype = "uint8".into();
    assert!(detail(check(&info(vec![i], out(), META)).unwrap_err()).contains("float32"));
}

#[test]
fn class_lists_are_checked() {
    let one = |v: &str| info(vec![], vec![], &[("parse3d.classes", v)]);
    assert_eq!(classes(&one(" chair ,bed")).unwrap(), ["chair", "bed"]);
    assert!(matches!(classes(&one("chair,,bed")), Err(InferError::BadOption { .. })));
    assert!(matches!(classes(&one("chair,chair")), Err(InferError::BadOption { .. })));
}
