//! End-to-end tests of `parse3d align`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use nalgebra::{Matrix3, Vector3};
use parse3d_core::image::{load_rgb8, save_png};
use parse3d_pano::synth::{SynthOptions, generate};

fn parse3d(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_parse3d")).args(args).output().unwrap()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Fails with exit 1 and a single `parse3d: error:` line naming `needle`.
fn assert_one_line_error(out: &std::process::Output, needle: &str) {
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("parse3d: error:"), "{err}");
    assert!(err.contains(needle), "{err} should mention {needle}");
}

#[test]
fn aligns_a_tilted_room_and_writes_all_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let opts = SynthOptions { width: 512, min_tilt_deg: 8.0, max_tilt_deg: 12.0, ..SynthOptions::default() };
    let room = generate(3, &opts).unwrap();
    let input = dir.path().join("in.png");
    save_png(&room.image, &input).unwrap();
    let (out, lines, json) = (dir.path().join("out.png"), dir.path().join("lines.png"), dir.path().join("a.json"));
    let res = parse3d(&["align", p(&input), "-o", p(&out), "--lines", p(&lines), "--record", p(&json)]);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));

    let aligned = load_rgb8(&out).unwrap();
    assert_eq!((aligned.width(), aligned.height()), (512, 256));
    let map = load_rgb8(&lines).unwrap();
    assert_eq!((map.width(), map.height()), (512, 256));
    for c in 0..3 {
        assert!(map.data().chunks_exact(3).any(|px| px[c] == 255), "line map channel {c} is empty");
    }

    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows: Vec<Vec<f64>> = serde_json::from_value(doc["rotation"].clone()).unwrap();
    let r = Matrix3::from_fn(|i, j| rows[i][j]);
    assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-9);
    let vps: Vec<[f64; 3]> = serde_json::from_value(doc["vanishing_points"].clone()).unwrap();
    assert_eq!(vps.len(), 3);
    // R maps the vertical vanishing point to +z, and it matches the true up.
    let up = Vector3::from(vps[0]);
    assert!((r * up - Vector3::z()).norm() < 1e-9);
    let true_up = room.level_from_input.inverse() * Vector3::z();
    assert!(up.dot(&true_up).acos().to_degrees() < 0.5);
    // The record names the rotation by its documented key, and levels the input as the generator tilted it.
    assert_eq!(doc["aligned_from_input"], doc["rotation"]);
    let rows: Vec<Vec<f64>> = serde_json::from_value(doc["level_from_input"].clone()).unwrap();
    let level = Matrix3::from_fn(|i, j| rows[i][j]);
    let off = level * room.level_from_input.matrix().transpose();
    assert!(
        ((off.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees() < 0.5,
        "{level} vs {}",
        room.level_from_input
    );
    assert!((doc["tilt_deg"].as_f64().unwrap() - room.tilt_rad.to_degrees()).abs() < 0.5, "{doc}");
    assert!(doc["segments"].as_u64().unwrap() > 20);
    // --json is a flag: the same record on stdout.
    let res = parse3d(&["align", p(&input), "-o", p(&out), "--json"]);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(printed["aligned_from_input"], doc["aligned_from_input"]);
}

#[test]
fn bad_inputs_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");

    let missing = dir.path().join("missing.png");
    assert_one_line_error(&parse3d(&["align", p(&missing), "-o", p(&out)]), "missing.png");

    let junk = dir.path().join("junk.jpg");
    std::fs::write(&junk, b"this is not an image").unwrap();
    assert_one_line_error(&parse3d(&["align", p(&junk), "-o", p(&out)]), "junk.jpg");

    let room = generate(1, &SynthOptions { width: 128, ..SynthOptions::default() }).unwrap();
    let good = dir.path().join("good.png");
    save_png(&room.image, &good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.path().join("truncated.png");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert_one_line_error(&parse3d(&["align", p(&truncated), "-o", p(&out)]), "truncated.png");

    let square = dir.path().join("square.png");
    save_png(&parse3d_core::Image::from_vec(64, 64, 3, vec![7u8; 64 * 64 * 3]).unwrap(), &square).unwrap();
    assert_one_line_error(&parse3d(&["align", p(&square), "-o", p(&out)]), "2:1");

    let flat = dir.path().join("flat.png");
    save_png(&parse3d_core::Image::from_vec(256, 128, 3, vec![0u8; 256 * 128 * 3]).unwrap(), &flat).unwrap();
    assert_one_line_error(&parse3d(&["align", p(&flat), "-o", p(&out)]), "no vanishing directions found");

    assert_one_line_error(&parse3d(&["align", p(&good), "-o", p(&dir.path().join("out.jpg"))]), "PNG");
    assert!(!out.exists(), "no output is written on failure");
}
