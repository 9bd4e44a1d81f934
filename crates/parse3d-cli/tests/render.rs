//! `parse3d render` end to end.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn parse3d() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

/// A 4 m x 4 m wall at z = 2 m, as OBJ.
fn write_wall(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("wall.obj");
    std::fs::write(&p, "v -2 -2 2\nv 2 -2 2\nv 2 2 2\nv -2 2 2\nf 1 2 3\nf 1 3 4\n").unwrap();
    p
}

#[test]
fn renders_npy_and_png_depth() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = write_wall(dir.path());
    let cam = dir.path().join("cam.json");
    // Moving the camera 0.5 m towards the wall leaves 1.5 m of depth.
    std::fs::write(
        &cam,
        r#"{"fx": 50, "fy": 50, "cx": 15.5, "cy": 11.5, "width": 32, "height": 24,
            "world_from_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0.5],[0,0,0,1]]}"#,
    )
    .unwrap();
    let npy = dir.path().join("d.npy");
    let out = parse3d().arg("render").arg(&mesh).arg("--camera").arg(&cam).arg("-o").arg(&npy).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a = parse3d_core::npy::read_npy(&npy).unwrap();
    assert_eq!(a.shape, vec![24, 32]);
    assert!(a.data.iter().all(|&z| (z - 1.5).abs() < 1e-6));
    let png = dir.path().join("d.png");
    let out = parse3d()
        .arg("render")
        .arg(&mesh)
        .arg("--camera")
        .arg(&cam)
        .arg("-o")
        .arg(&png)
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64(), v["hits"].as_u64()),
        (Some(32), Some(24), Some(32 * 24)),
        "{v}"
    );
    let img = parse3d_core::image::load_gray16(&png).unwrap();
    assert!(img.data().iter().all(|&v| v == 1500));
    let pano = dir.path().join("p.npy");
    let out = parse3d().arg("render").arg(&mesh).arg("--panorama").arg("64").arg("-o").arg(&pano).output().unwrap();
    assert!(out.status.success());
    let a = parse3d_core::npy::read_npy(&pano).unwrap();
    assert_eq!(a.shape, vec![32, 64]);
    // The ray along +z (looking at the wall's centre) is 2 m long; nothing is behind.
    assert!(a.data.iter().any(|&z| (z - 2.0).abs() < 0.05));
    assert!(a.data.contains(&0.0));
}

#[test]
fn bad_input_fails_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = write_wall(dir.path());
    let cam = dir.path().join("cam.json");
    std::fs::write(&cam, r#"{"fx": 50, "fy": 50, "cx": 15.5, "width": 32, "height": 24}"#).unwrap();
    for (m, c, o) in [
        (mesh.clone(), cam.clone(), dir.path().join("d.npy")),
        (dir.path().join("missing.obj"), cam.clone(), dir.path().join("d.npy")),
        (mesh.clone(), cam.clone(), dir.path().join("d.tiff")),
    ] {
        let out = parse3d().arg("render").arg(&m).arg("--camera").arg(&c).arg("-o").arg(&o).output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("parse3d: error:") && err.trim_end().lines().count() == 1, "{err}");
    }
}
