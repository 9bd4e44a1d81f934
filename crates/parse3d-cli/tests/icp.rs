//! End-to-end tests of `parse3d icp`.

use std::path::Path;
use std::process::Command;

/// A box surface of `n` points on a regular lattice (deterministic).
fn box_points(n_side: usize) -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    let size = [1.0f32, 0.7, 0.4];
    for axis in 0..3 {
        for side in [0.0f32, 1.0] {
            for i in 0..n_side {
                for j in 0..n_side {
                    let mut p = [0.0; 3];
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    p[axis] = side * size[axis];
                    p[u] = (i as f32 + 0.5) / n_side as f32 * size[u];
                    p[v] = (j as f32 + 0.5) / n_side as f32 * size[v];
                    pts.push(p);
                }
            }
        }
    }
    pts
}

fn write_xyz(path: &Path, pts: &[[f32; 3]]) {
    let text: String = pts.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect();
    std::fs::write(path, text).unwrap();
}

fn parse3d(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_parse3d")).args(args).output().unwrap()
}

#[test]
fn recovers_a_translation_in_every_mode_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let dst = box_points(30);
    let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] - 0.01, p[1] + 0.02, p[2] - 0.005]).collect();
    let (s, d) = (dir.path().join("src.xyz"), dir.path().join("dst.xyz"));
    write_xyz(&s, &src);
    write_xyz(&d, &dst);
    let out_path = dir.path().join("aligned.ply");
    for mode in ["point_to_point", "point_to_plane", "translation"] {
        let out = parse3d(&[
            "icp",
            s.to_str().unwrap(),
            d.to_str().unwrap(),
            "--mode",
            mode,
            "--max-distance",
            "0.1",
            "--max-iterations",
            "60",
            "--json",
            "--output",
            out_path.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{mode}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let t = &v["dst_from_src"];
        let tx = t[0][3].as_f64().unwrap();
        let ty = t[1][3].as_f64().unwrap();
        let tz = t[2][3].as_f64().unwrap();
        assert!((tx - 0.01).abs() < 2e-3 && (ty + 0.02).abs() < 2e-3 && (tz - 0.005).abs() < 2e-3, "{mode}: {t}");
        assert!(v["rmse"].as_f64().unwrap() < 0.01, "{mode}: {v}");
        assert!(out_path.exists());
    }
}

#[test]
fn too_few_correspondences_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let dst = box_points(10);
    let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] + 10.0, p[1], p[2]]).collect();
    let (s, d) = (dir.path().join("src.xyz"), dir.path().join("dst.xyz"));
    write_xyz(&s, &src);
    write_xyz(&d, &dst);
    let out = parse3d(&["icp", s.to_str().unwrap(), d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("parse3d: error:") && err.contains("correspondences"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn missing_file_and_bad_distance_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("dst.xyz");
    write_xyz(&d, &box_points(5));
    let missing = dir.path().join("missing.ply");
    let out = parse3d(&["icp", missing.to_str().unwrap(), d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.ply"));
    let out = parse3d(&["icp", d.to_str().unwrap(), d.to_str().unwrap(), "--max-distance", "-1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("max correspondence distance"));
}
