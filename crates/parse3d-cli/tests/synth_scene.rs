//! End-to-end tests of `parse3d synth-scene`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use parse3d_core::image::{load_gray16, load_rgb8};
use parse3d_scene::render::PinholeView;

fn parse3d(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_parse3d")).args(args).output().unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const FILES: [&str; 7] =
    ["color.png", "depth.png", "depth_clean.png", "instances.png", "classes.png", "camera.json", "scene.json"];

#[test]
fn writes_a_complete_scene_folder_deterministically() {
    let tmp = tempfile::tempdir().unwrap();
    let dirs = ["a", "b"].map(|d| tmp.path().join(d));
    for dir in &dirs {
        let o = parse3d(&["synth-scene", "--seed", "5", "--objects", "4-6", "-o", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("seed 5") && out.contains("objects"), "{out}");
    }
    for f in FILES {
        let (a, b) = (std::fs::read(dirs[0].join(f)).unwrap(), std::fs::read(dirs[1].join(f)).unwrap());
        assert!(!a.is_empty() && a == b, "{f} differs between runs");
    }
    let dir = &dirs[0];
    let color = load_rgb8(&dir.join("color.png")).unwrap();
    assert_eq!((color.width(), color.height()), (640, 480));
    let (noisy, clean) =
        (load_gray16(&dir.join("depth.png")).unwrap(), load_gray16(&dir.join("depth_clean.png")).unwrap());
    assert!(clean.data().iter().all(|&d| d > 0));
    let missing = noisy.data().iter().filter(|&&d| d == 0).count();
    assert!(missing > 0 && missing < noisy.data().len() / 4, "{missing} missing");
    assert_ne!(noisy.data(), clean.data());
    let view = PinholeView::read_json(&dir.join("camera.json")).unwrap();
    assert!((view.camera.fx - 525.0).abs() <= 5.0 && view.camera.width == 640);
    let scene = json(&dir.join("scene.json"));
    let objects = scene["objects"].as_array().unwrap();
    assert!((4..=6).contains(&objects.len()), "{}", objects.len());
    for o in objects {
        let model = dir.join(o["model"].as_str().unwrap());
        assert!(model.is_file() && model.with_extension("parts.json").is_file(), "{}", model.display());
        assert_eq!(o["world_from_model"].as_array().unwrap().len(), 4);
    }
    let ids = load_gray16(&dir.join("instances.png")).unwrap();
    assert!(ids.data().iter().all(|&i| (i as usize) <= objects.len()));
    assert_eq!(scene["classes"][1], "floor");
}

#[test]
fn count_writes_one_folder_per_seed_with_progress() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("many");
    let o = parse3d(&["synth-scene", "--seed", "10", "--count", "2", "--no-noise", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("[1/2]") && text.contains("[2/2]"), "{text}");
    for seed in ["10", "11"] {
        let dir = out.join(seed);
        assert!(FILES.iter().all(|f| dir.join(f).is_file()), "{}", dir.display());
        assert_eq!(json(&dir.join("scene.json"))["seed"].as_u64().unwrap().to_string(), seed);
        // Without noise the measured depth is the clean one.
        assert_eq!(std::fs::read(dir.join("depth.png")).unwrap(), std::fs::read(dir.join("depth_clean.png")).unwrap());
    }
    let again = tmp.path().join("again");
    let o = parse3d(&[
        "synth-scene",
        "--seed",
        "10",
        "--count",
        "2",
        "--no-noise",
        "-o",
        again.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["done"].as_u64(), Some(2), "{v}");
    let first = json(&out.join("10").join("scene.json"));
    assert_eq!(v["scenes"][0]["seed"], first["seed"], "{v}");
    assert_eq!(v["scenes"][1]["output"], again.join("11").display().to_string(), "{v}");
}

#[test]
fn a_library_with_a_bad_mesh_warns_and_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    // The models a generated scene wrote make a library (z up, metres, with parts.json).
    let first = tmp.path().join("first");
    assert!(parse3d(&["synth-scene", "--seed", "3", "-o", first.to_str().unwrap()]).status.success());
    let lib = first.join("library");
    let class = std::fs::read_dir(&lib).unwrap().next().unwrap().unwrap().path();
    std::fs::write(class.join("broken.off"), "OFF\n3 1 0\n0 0 0\n").unwrap();
    let dir = tmp.path().join("scene");
    let o = parse3d(&["synth-scene", "--library", lib.to_str().unwrap(), "-o", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("warning") && err.contains("broken.off"), "{err}");
    let scene = json(&dir.join("scene.json"));
    let lib = std::fs::canonicalize(&lib).unwrap();
    for o in scene["objects"].as_array().unwrap() {
        assert!(Path::new(o["model"].as_str().unwrap()).starts_with(&lib), "{o}");
    }
}

#[test]
fn bad_input_fails_with_one_line_and_no_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("x");
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let d = dir.to_str().unwrap();
    for args in [
        vec!["synth-scene", "--objects", "9-2", "-o", d],
        vec!["synth-scene", "--objects", "30", "-o", d],
        vec!["synth-scene", "--library", empty.to_str().unwrap(), "-o", d],
        vec!["synth-scene", "--library", "/nonexistent-parse3d-lib", "-o", d],
    ] {
        let o = parse3d(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("parse3d: error:") && err.trim_end().lines().count() == 1, "{args:?}: {err}");
        assert!(!dir.exists(), "{args:?} left a folder");
    }
    let o = parse3d(&["synth-scene", "--objects", "many", "-o", d]);
    assert!(!o.status.success() && !dir.exists());
}
