//! End-to-end tests of `parse3d synth-room`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn parse3d(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_parse3d")).args(args).output().unwrap()
}

#[test]
fn writes_png_label_and_json_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    for run in ["a", "b"] {
        let o = parse3d(&[
            "synth-room",
            "--seed",
            "12",
            "--width",
            "128",
            "--walls",
            "6",
            "--tilt-deg",
            "8",
            "--min-tilt-deg",
            "6",
            "-o",
            &out(&format!("{run}.png")),
            "--label",
            &out(&format!("{run}.txt")),
            "--truth",
            &out(&format!("{run}.json")),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("6 walls"));
    }
    for ext in ["png", "txt", "json"] {
        let a = std::fs::read(out(&format!("a.{ext}"))).unwrap();
        let b = std::fs::read(out(&format!("b.{ext}"))).unwrap();
        assert!(!a.is_empty());
        assert_eq!(a, b, "{ext} differs between runs");
    }
    let img = parse3d_core::image::load_rgb8(std::path::Path::new(&out("a.png"))).unwrap();
    assert_eq!((img.width(), img.height()), (128, 64));
    let label = std::fs::read_to_string(out("a.txt")).unwrap();
    assert_eq!(label.lines().count(), 12);
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out("a.json")).unwrap()).unwrap();
    assert_eq!(meta["walls"], 6);
    let tilt = meta["tilt_deg"].as_f64().unwrap();
    assert!((6.0..=8.0).contains(&tilt), "{tilt}");
    // --json is a flag: the same ground truth on stdout.
    let o = parse3d(&[
        "synth-room",
        "--seed",
        "12",
        "--width",
        "128",
        "--walls",
        "6",
        "--tilt-deg",
        "8",
        "--min-tilt-deg",
        "6",
        "-o",
        &out("c.png"),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, meta);
}

#[test]
fn bad_options_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png").to_string_lossy().into_owned();
    for args in [
        vec!["synth-room", "--walls", "5", "-o", &png],
        vec!["synth-room", "--width", "101", "-o", &png],
        vec!["synth-room", "--walls", "10..6", "-o", &png],
        vec!["synth-room", "--tilt-deg", "90", "-o", &png],
    ] {
        let o = parse3d(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("parse3d: error:") && err.trim_end().lines().count() == 1, "{err}");
        assert!(!std::path::Path::new(&png).exists());
    }
    // An unwritable output is an error too.
    let o = parse3d(&["synth-room", "--width", "32", "-o", "/nonexistent-parse3d-dir/x.png"]);
    assert_eq!(o.status.code(), Some(1));
}
