//! CLI tests of `parse3d fit-primitives` and `parse3d eval-primitives`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

use parse3d_core::TriMesh;
use parse3d_core::mesh::transform::merged;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

/// `parse3d fit-primitives IN -o OUT --max 6 --seed 2` with `extra` arguments, checked to succeed.
fn fit(input: &Path, out: &Path, extra: &[&str]) -> Output {
    let run = bin()
        .arg("fit-primitives")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(["--max", "6", "--seed", "2"])
        .args(extra)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    run
}

/// The primitives of `DIR/primitives.json`.
fn primitives(dir: &Path) -> Vec<serde_json::Value> {
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("primitives.json")).unwrap()).unwrap();
    doc["primitives"].as_array().unwrap().clone()
}

#[test]
fn an_l_shaped_mesh_is_fitted_written_and_scored() {
    let dir = tempfile::tempdir().unwrap();
    let seat = TriMesh::cuboid([0.0, 0.0, 0.4], [0.5, 0.5, 0.45]);
    let back = TriMesh::cuboid([0.0, 0.45, 0.45], [0.5, 0.5, 0.9]);
    let mesh = merged([&seat, &back]);
    let obj = dir.path().join("l.obj");
    parse3d_core::mesh::write_obj(&mesh, &obj).unwrap();
    let out = dir.path().join("out");
    let run = fit(&obj, &out, &["--json"]);
    for f in ["primitives.json", "primitives.glb", "assignment.npy"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let prims = primitives(&out);
    assert!(!prims.is_empty() && prims.len() <= 6);
    let printed: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(printed["primitives"].as_u64(), Some(prims.len() as u64), "{printed}");
    assert!(
        prims.iter().all(|p| p["size"].as_array().unwrap().len() == 3 && p["rotation"].as_array().unwrap().len() == 3)
    );
    let eval = bin().arg("eval-primitives").arg(out.join("primitives.json")).arg(&obj).arg("--json").output().unwrap();
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
    let score: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert!(score["iou_30"].as_f64().unwrap() > 0.3, "{score}");
    assert!(score["iou_30_voxelised"].as_f64().unwrap() > 0.3, "{score}");
    // Tightened to layers: the same boxes, none larger.
    let tight = dir.path().join("tight");
    fit(&obj, &tight, &["--tighten-to-layers"]);
    let layered = primitives(&tight);
    assert_eq!(layered.len(), prims.len());
    for (a, b) in prims.iter().zip(&layered) {
        let size = |p: &serde_json::Value, k: usize| p["size"][k].as_f64().unwrap();
        assert!((0..3).all(|k| size(b, k) <= size(a, k) + 1e-9), "{a} / {b}");
    }
}

#[test]
fn bad_inputs_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("one.xyz");
    std::fs::write(&xyz, "0 0 0\n").unwrap();
    let run = bin().arg("fit-primitives").arg(&xyz).arg("-o").arg(dir.path().join("o")).output().unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.trim_end().lines().count() == 1
            && err.starts_with("parse3d: error:")
            && err.contains("expected at least 2"),
        "{err}"
    );
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"boxes\": []}").unwrap();
    let run = bin().arg("eval-primitives").arg(&bad).arg(&xyz).output().unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("primitives.json"));
}
