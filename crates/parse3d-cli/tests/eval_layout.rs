//! CLI tests of `parse3d eval-layout`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

/// A cuboid's label_cor text: columns `xs`, ceiling row `c`, floor row `f`.
fn cuboid(xs: [f64; 4], c: f64, f: f64) -> String {
    xs.iter().map(|x| format!("{x} {c}\n{x} {f}\n")).collect()
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

#[test]
fn folders_are_matched_by_stem_and_reported_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let (pred, gt) = (dir.path().join("pred"), dir.path().join("gt"));
    std::fs::create_dir_all(&pred).unwrap();
    std::fs::create_dir_all(&gt).unwrap();
    write(&gt, "a.txt", &cuboid([100.0, 350.0, 600.0, 870.0], 150.0, 360.0));
    write(&gt, "b.txt", &cuboid([50.0, 300.0, 560.0, 800.0], 160.0, 350.0));
    write(&pred, "a.txt", &cuboid([100.0, 350.0, 600.0, 870.0], 150.0, 360.0));
    // HorizonNet JSON with an extra suffix in its name.
    let uv: Vec<String> = [50.0, 300.0, 560.0, 800.0]
        .iter()
        .flat_map(|x| [format!("[{}, {}]", x / 1024.0, 165.0 / 512.0), format!("[{}, {}]", x / 1024.0, 352.0 / 512.0)])
        .collect();
    write(&pred, "b.pred.json", &format!("{{\"z0\": 50, \"z1\": -60, \"uv\": [{}]}}", uv.join(",")));
    let out = bin().args(["eval-layout"]).arg(&pred).arg(&gt).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let files = v["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[0]["name"], "a");
    assert!((files[0]["iou3d"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    let b = files[1]["iou3d"].as_f64().unwrap();
    assert!(b > 50.0 && b < 100.0, "{b}");
    let mean = v["mean"]["iou3d"].as_f64().unwrap();
    assert!((mean - (100.0 + b) / 2.0).abs() < 1e-9);
    for k in ["iou2d", "corner_error", "pixel_error", "rmse", "delta1"] {
        assert!(v["mean"][k].is_number(), "{k}");
    }
}

#[test]
fn unreadable_files_are_reported_and_fail_at_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let (pred, gt) = (dir.path().join("pred"), dir.path().join("gt"));
    std::fs::create_dir_all(&pred).unwrap();
    std::fs::create_dir_all(&gt).unwrap();
    let good = cuboid([100.0, 350.0, 600.0, 870.0], 150.0, 360.0);
    write(&gt, "a.txt", &good);
    write(&gt, "b.txt", &good);
    write(&gt, "c.txt", &good);
    write(&pred, "a.txt", &good);
    write(&pred, "b.txt", "100 150\n100\n");
    write(&pred, "c.txt", "100 150\n100 360\n350 150\n350 NaN\n");
    let out = bin().args(["eval-layout"]).arg(&pred).arg(&gt).output().unwrap();
    // Some pairs scored, some not: exit status 3, one line per bad pair and one summary.
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 3, "{stderr}");
    assert!(stderr.contains("b.txt") && stderr.contains("line 2"), "{stderr}");
    assert!(stderr.contains("c.txt") && stderr.contains("not finite"), "{stderr}");
    // The good pair is still evaluated and printed.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().any(|l| l.starts_with("a ")), "{stdout}");
}

#[test]
fn too_few_walls_and_a_missing_file_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gt.txt", &cuboid([100.0, 350.0, 600.0, 870.0], 150.0, 360.0));
    write(dir.path(), "three.txt", "100 150\n100 360\n350 150\n350 360\n600 150\n600 360\n");
    let out =
        bin().args(["eval-layout"]).arg(dir.path().join("three.txt")).arg(dir.path().join("gt.txt")).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("at least 4 walls") && err.trim_end().lines().count() == 1, "{err}");
    let out =
        bin().args(["eval-layout", "/nonexistent-parse3d/a.txt"]).arg(dir.path().join("gt.txt")).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn usage_errors_exit_with_2_and_frames_are_kebab_case_values() {
    let out = bin().args(["eval-layout", "a.txt"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin().args(["eval-layout", "a.txt", "b.txt", "--gt-frame", "tilted"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("level, aligned"));
}
