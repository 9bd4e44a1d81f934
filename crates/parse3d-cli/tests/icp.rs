//! End-to-end tests of `parse3d icp`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{parse3d, write_xyz};

/// `n` pseudo-random points on the surface of a 1 x 0.7 x 0.4 box (a fixed
/// LCG, so the cloud has no lattice that ICP could alias to).
fn box_points(n: usize) -> Vec<[f32; 3]> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let size = [1.0f32, 0.7, 0.4];
    (0..n)
        .map(|_| {
            let face = (next() * 6.0) as usize % 6;
            let axis = face / 2;
            let mut p = [next() * size[0], next() * size[1], next() * size[2]];
            p[axis] = if face.is_multiple_of(2) { 0.0 } else { size[axis] };
            p
        })
        .collect()
}

#[test]
fn recovers_a_translation_in_every_mode_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let dst = box_points(6000);
    let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] - 0.01, p[1] + 0.02, p[2] - 0.005]).collect();
    let (s, d) = (dir.path().join("src.xyz"), dir.path().join("dst.xyz"));
    write_xyz(&s, &src);
    write_xyz(&d, &dst);
    let out_path = dir.path().join("aligned.ply");
    for mode in ["point-to-point", "point-to-plane", "translation"] {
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
    let dst = box_points(600);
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
    write_xyz(&d, &box_points(100));
    let missing = dir.path().join("missing.ply");
    let out = parse3d(&["icp", missing.to_str().unwrap(), d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.ply"));
    let out = parse3d(&["icp", d.to_str().unwrap(), d.to_str().unwrap(), "--max-distance=-1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("max correspondence distance"));
}

#[test]
fn kebab_case_modes_are_accepted_and_unknown_modes_listed() {
    let dir = tempfile::tempdir().unwrap();
    let dst = box_points(3000);
    let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] + 0.01, p[1], p[2]]).collect();
    let (s, d) = (dir.path().join("src.xyz"), dir.path().join("dst.xyz"));
    write_xyz(&s, &src);
    write_xyz(&d, &dst);
    let out = parse3d(&["icp", s.to_str().unwrap(), d.to_str().unwrap(), "--mode", "point-to-plane", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["dst_from_src"][0][3].as_f64().unwrap() + 0.01).abs() < 2e-3, "{v}");
    let out = parse3d(&["icp", s.to_str().unwrap(), d.to_str().unwrap(), "--mode", "nope"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("point_to_point") && err.contains("'nope'"), "{err}");
}

#[test]
fn an_initial_pose_brings_a_far_cloud_in_and_fitness_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let dst = box_points(4000);
    // The source is the target turned by 90° about z around the box centre (0.5, 0.35): from the identity ICP
    // cannot find it. Truth: dst_from_src = [[0, 1, 0, 0.15], [-1, 0, 0, 0.85], [0, 0, 1, 0]].
    let src: Vec<[f32; 3]> = dst.iter().map(|p| [0.5 - (p[1] - 0.35), 0.35 + (p[0] - 0.5), p[2]]).collect();
    let (s, d) = (dir.path().join("src.xyz"), dir.path().join("dst.xyz"));
    write_xyz(&s, &src);
    write_xyz(&d, &dst);
    let run = |init: Option<&std::path::Path>| {
        let mut args = vec!["icp", s.to_str().unwrap(), d.to_str().unwrap(), "--max-distance", "0.05", "--json"];
        if let Some(p) = init {
            args.extend(["--init", p.to_str().unwrap()]);
        }
        let out = parse3d(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let truth = [[0.0, 1.0, 0.0, 0.15], [-1.0, 0.0, 0.0, 0.85], [0.0, 0.0, 1.0, 0.0]];
    let off = |v: &serde_json::Value| -> f64 {
        (0..3)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| (v["dst_from_src"][i][j].as_f64().unwrap() - truth[i][j]).abs())
            .fold(0.0, f64::max)
    };
    let cold = run(None);
    assert!(off(&cold) > 0.1, "{cold}");
    // A pose 2 cm off the truth, as JSON rows, as the object icp --json prints, and as text.
    let rows = "[[0,1,0,0.17],[-1,0,0,0.85],[0,0,1,0],[0,0,0,1]]";
    let (j, o, t) = (dir.path().join("T.json"), dir.path().join("prev.json"), dir.path().join("T.txt"));
    std::fs::write(&j, rows).unwrap();
    std::fs::write(&o, format!("{{\"dst_from_src\": {rows}}}")).unwrap();
    std::fs::write(&t, "0 1 0 0.17\n-1 0 0 0.85\n0 0 1 0\n0 0 0 1\n").unwrap();
    for init in [&j, &o, &t] {
        let warm = run(Some(init));
        assert!(off(&warm) < 2e-3, "{}: {warm}", init.display());
        let fitness = warm["fitness"].as_f64().unwrap();
        assert!(fitness > 0.99 && fitness <= 1.0, "{warm}");
        assert!(warm["rmse"].as_f64().unwrap() < 1e-3, "{warm}");
    }
    std::fs::write(&t, "1 0 0").unwrap();
    let out = parse3d(&["icp", s.to_str().unwrap(), d.to_str().unwrap(), "--init", t.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("expected 16 numbers") && err.trim_end().lines().count() == 1, "{err}");
}
