//! End-to-end tests of `parse3d scene` on synthetic frames with their ground-truth regions.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[allow(dead_code)] // write_xyz serves the point-cloud tests.
mod common;

use std::path::Path;

use common::parse3d;
use parse3d_core::image::load_gray16;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn synth(dir: &Path, seed: &str, count: &str) {
    let o =
        parse3d(&["synth-scene", "--seed", seed, "--count", count, "--objects", "3-5", "-o", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn one_frame_gives_a_complete_scene_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let gt = tmp.path().join("gt");
    synth(&gt, "9610", "1");
    let f = gt.join("9610");
    let s = |n: &str| f.join(n).to_string_lossy().into_owned();
    let out = tmp.path().join("pred");
    let o = parse3d(&[
        "scene",
        &s("color.png"),
        &s("depth.png"),
        "--camera",
        &s("camera.json"),
        "--regions",
        &s("instances.png"),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8_lossy(&o.stdout);
    assert!(line.contains("objects") && line.contains("explained"), "{line}");
    for name in ["scene.json", "scene.glb", "depth.png", "instances.png", "overlay.png"] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let scene = json(&out.join("scene.json"));
    let objects = scene["objects"].as_array().unwrap();
    assert!(!objects.is_empty());
    let gt_ids: Vec<u64> =
        json(&f.join("scene.json"))["objects"].as_array().unwrap().iter().map(|o| o["id"].as_u64().unwrap()).collect();
    for o in objects {
        assert!(gt_ids.contains(&o["region"].as_u64().unwrap()), "{o}");
        assert!(out.join(o["model"].as_str().unwrap()).is_file(), "{o}");
        assert!(o["cost"]["total"].as_f64().unwrap() >= 0.0);
    }
    let instances = load_gray16(&out.join("instances.png")).unwrap();
    assert_eq!(instances.data().iter().copied().max().unwrap() as usize, objects.len());
    // eval-scene reads what scene writes.
    let e = parse3d(&["eval-scene", out.to_str().unwrap(), f.to_str().unwrap(), "--json"]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let v: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    let p = v["mean"]["pred"]["occupancy_eps"]["visible"]["precision"].as_f64().unwrap();
    assert!(p > 0.3, "{v}");
}

#[test]
fn a_folder_of_scenes_goes_on_past_a_bad_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let gt = tmp.path().join("gt");
    synth(&gt, "9620", "2");
    std::fs::write(gt.join("9621").join("depth.png"), b"not a png").unwrap();
    let out = tmp.path().join("pred");
    let o = parse3d(&["scene", gt.to_str().unwrap(), "--regions", "instances", "-o", out.to_str().unwrap(), "--json"]);
    // Partly failed: exit status 3, one line for the bad frame and one summary; the good frame in the JSON.
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("9621") && err.contains("1 of 2 frames failed"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 2, "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((v["done"].as_u64(), v["failed"].as_u64()), (Some(1), Some(1)), "{v}");
    assert_eq!(v["frames"][0]["name"], "9620", "{v}");
    assert!(v["frames"][0]["explained_fraction"].as_f64().is_some_and(|x| (0.0..=1.0).contains(&x)), "{v}");
    assert!(out.join("9620").join("scene.json").is_file());
    assert!(!out.join("9621").exists(), "no partial folder");
}

#[test]
fn bad_input_is_one_line_and_non_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let gt = tmp.path().join("gt");
    synth(&gt, "9630", "1");
    let f = gt.join("9630");
    let s = |n: &str| f.join(n).to_string_lossy().into_owned();
    let out = tmp.path().join("pred");
    let o_str = out.to_str().unwrap();
    let small = tmp.path().join("small.png");
    parse3d_core::image::save_png16(&parse3d_core::Image::new(10, 10, 1), &small).unwrap();
    let nan_cam = tmp.path().join("cam.json");
    std::fs::write(&nan_cam, r#"{"fx": 0, "fy": 525, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480}"#).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![s("color.png"), s("depth.png"), "--regions".into(), s("instances.png")], "--camera"),
        (
            vec![
                s("color.png"),
                small.to_string_lossy().into(),
                "--camera".into(),
                s("camera.json"),
                "--regions".into(),
                s("instances.png"),
            ],
            "depth",
        ),
        (
            vec![
                s("color.png"),
                s("depth.png"),
                "--camera".into(),
                s("camera.json"),
                "--regions".into(),
                small.to_string_lossy().into(),
            ],
            "region mask",
        ),
        (
            vec![
                s("color.png"),
                s("depth.png"),
                "--camera".into(),
                nan_cam.to_string_lossy().into(),
                "--regions".into(),
                s("instances.png"),
            ],
            "fx",
        ),
        (
            vec![
                s("color.png"),
                s("depth.png"),
                "--camera".into(),
                s("camera.json"),
                "--regions".into(),
                s("instances.png"),
                "--library".into(),
                tmp.path().join("none").to_string_lossy().into(),
            ],
            "none",
        ),
    ];
    for (args, expect) in cases {
        let mut all: Vec<&str> = vec!["scene"];
        all.extend(args.iter().map(String::as_str));
        all.extend(["-o", o_str]);
        let o = parse3d(&all);
        assert!(!o.status.success(), "{all:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(expect), "{all:?}: {err}");
        assert!(!out.exists(), "{all:?} left {}", out.display());
    }
}
