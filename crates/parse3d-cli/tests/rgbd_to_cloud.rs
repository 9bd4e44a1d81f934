//! `parse3d rgbd-to-cloud` end to end.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use parse3d_core::Image;
use parse3d_core::mesh::TriMesh;

fn parse3d() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

/// Runs `cmd -o PLY`, checks that it succeeds and reads the cloud it wrote.
fn run_to_ply(cmd: &mut Command, ply: &Path) -> TriMesh {
    let out = cmd.arg("-o").arg(ply).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    parse3d_core::mesh::read_ply(ply).unwrap().0
}

#[test]
fn synthetic_frame_to_coloured_ply() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (8, 6);
    // 2 m everywhere except one invalid pixel.
    let mut mm = vec![2000u16; w * h];
    mm[5] = 0;
    let depth = dir.path().join("d.png");
    parse3d_core::image::save_png16(&Image::from_vec(w, h, 1, mm).unwrap(), &depth).unwrap();
    let color = dir.path().join("c.png");
    parse3d_core::image::save_png(&Image::from_vec(w, h, 3, vec![200u8; w * h * 3]).unwrap(), &color).unwrap();
    let cam = dir.path().join("cam.json");
    std::fs::write(&cam, r#"{"fx": 10, "fy": 10, "cx": 3.5, "cy": 2.5, "width": 8, "height": 6}"#).unwrap();
    let mut cmd = parse3d();
    cmd.args(["rgbd-to-cloud"]).arg(&depth).args(["--encoding", "mm", "--camera"]).arg(&cam).arg("--color").arg(&color);
    let cloud = run_to_ply(&mut cmd, &dir.path().join("c.ply"));
    assert_eq!(cloud.positions.len(), w * h - 1);
    assert!(cloud.positions.iter().all(|p| p[2] == 2.0));
    // Pixel (0, 0) is at x = (0 - 3.5) * 2 / 10.
    assert!((cloud.positions[0][0] + 0.7).abs() < 1e-6);
    let out = cmd.arg("--json").output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["points"].as_u64(), Some((w * h - 1) as u64), "{v}");
}

#[test]
fn bad_input_fails_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("d.png");
    parse3d_core::image::save_png16(&Image::from_vec(4, 4, 1, vec![1000u16; 16]).unwrap(), &depth).unwrap();
    for args in [
        vec!["--encoding", "bogus"],
        // The default PrimeSense camera is 640x480, not 4x4.
        vec!["--encoding", "mm"],
    ] {
        let out = parse3d()
            .arg("rgbd-to-cloud")
            .arg(&depth)
            .args(&args)
            .arg("-o")
            .arg(dir.path().join("x.ply"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("parse3d: error:") && err.trim_end().lines().count() == 1, "{err}");
    }
}

#[test]
fn real_tum_frame() {
    let Some(dir) = parse3d_core::testdata::shared_data("rgbd/tum") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let mut cmd = parse3d();
    cmd.arg("rgbd-to-cloud").arg(dir.join("TUM_depth.png")).args(["--encoding", "tum", "--color"]);
    cmd.arg(dir.join("TUM_color.png"));
    let cloud = run_to_ply(&mut cmd, &tmp.path().join("tum.ply"));
    assert!(cloud.positions.len() > 100_000);
    assert!(cloud.positions.iter().all(|p| p[2] >= 1.4 && p[2] <= 9.4));
}
