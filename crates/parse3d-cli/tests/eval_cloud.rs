//! `parse3d eval-cloud` and `parse3d eval-silhouette`: known answers, folders, bad input and real data.

// Test helpers unwrap: a failure there is a broken test, not user input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::{parse3d, write_xyz};
use parse3d_core::Image;
use parse3d_core::image::{load_gray16, save_png};
use serde_json::Value;

/// Points on a wavy closed curve band, rich in all three directions.
fn cloud(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f32 * 0.013;
            [t.sin() + 0.1 * (7.0 * t).cos(), (1.7 * t).cos(), 0.3 * (0.5 * t).sin() + 0.05 * (3.0 * t).sin()]
        })
        .collect()
}

fn json_of(args: &[&str]) -> Value {
    let out = parse3d(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// A deterministic offset in `[-1, 1]` per (index, axis).
fn jitter(i: usize, k: usize) -> f32 {
    let mut z = (i as u64 * 3 + k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z ^= z >> 29;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
}

fn noisy(points: &[[f32; 3]], sigma: f32) -> Vec<[f32; 3]> {
    points.iter().enumerate().map(|(i, p)| std::array::from_fn(|k| p[k] + sigma * jitter(i, k))).collect()
}

#[test]
fn identical_and_shifted_clouds() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("gt.xyz");
    // 3000 points: both protocols subsample; the shifted copy has exactly the Pix3D count, so no sampling
    // differs between it and its reference.
    write_xyz(&a, &cloud(3000));
    let (c, d) = (dir.path().join("ref.xyz"), dir.path().join("shift.xyz"));
    let gt = cloud(1024);
    write_xyz(&c, &gt);
    write_xyz(&d, &gt.iter().map(|p| [p[0] + 0.25, p[1] - 0.1, p[2]]).collect::<Vec<_>>());
    let sa = a.to_str().unwrap();
    for protocol in ["pixel2mesh", "pix3d"] {
        let v = json_of(&["eval-cloud", sa, sa, "--protocol", protocol, "--json"]);
        assert_eq!(f(&v["files"][0]["chamfer"]), 0.0, "{v}");
        assert_eq!(f(&v["files"][0]["emd"]), 0.0, "{v}");
    }
    let (sb, sa) = (d.to_str().unwrap(), c.to_str().unwrap());
    let p2m = json_of(&["eval-cloud", sb, sa, "--protocol", "pixel2mesh", "--json"]);
    assert_eq!(p2m["points"], 2466);
    assert!(p2m["chamfer_convention"].as_str().unwrap().starts_with("squared"), "{p2m}");
    assert!(f(&p2m["files"][0]["chamfer"]) > 1e-3 && f(&p2m["files"][0]["emd"]) > 0.1, "{p2m}");
    let pix3d = json_of(&["eval-cloud", sb, sa, "--protocol", "pix3d", "--json"]);
    assert_eq!(pix3d["points"], 1024);
    assert!(f(&pix3d["files"][0]["chamfer"]) < 1e-5, "{pix3d}");
    let text = parse3d(&["eval-cloud", sb, sa, "--protocol", "pix3d"]);
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("chamfer euclidean"));
}

#[test]
fn folders_pair_by_stem_with_a_mean_row_and_partial_failure() {
    let dir = tempfile::tempdir().unwrap();
    let (p, g) = (dir.path().join("pred"), dir.path().join("gt"));
    std::fs::create_dir_all(&p).unwrap();
    std::fs::create_dir_all(&g).unwrap();
    let gt = cloud(1500);
    for name in ["a", "b", "c"] {
        write_xyz(&g.join(format!("{name}.xyz")), &gt);
    }
    write_xyz(&p.join("a.xyz"), &gt);
    write_xyz(&p.join("b.pred.xyz"), &noisy(&gt, 0.02));
    let (sp, sg) = (p.to_str().unwrap(), g.to_str().unwrap());
    let out = parse3d(&["eval-cloud", sp, sg, "--protocol", "pix3d", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["files"].as_array().unwrap().len(), 2);
    assert_eq!(v["missing_predictions"][0], "c");
    let (a, b) = (f(&v["files"][0]["chamfer"]), f(&v["files"][1]["chamfer"]));
    assert!((f(&v["mean"]["chamfer"]) - 0.5 * (a + b)).abs() < 1e-12 && b > a, "{v}");
    // A broken prediction: the others are scored, exit status 3.
    std::fs::write(p.join("c.xyz"), "0 0 nan\n1 1 1\n").unwrap();
    let out = parse3d(&["eval-cloud", sp, sg, "--protocol", "pix3d"]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("c.xyz") && err.contains("non-finite"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("mean (2 files)"));
}

#[test]
fn bad_input_is_one_line_and_exit_codes_match_the_other_eval_commands() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.xyz");
    write_xyz(&a, &cloud(100));
    let empty = dir.path().join("empty.xyz");
    std::fs::write(&empty, "").unwrap();
    let same = dir.path().join("same.xyz");
    write_xyz(&same, &[[1.0, 2.0, 3.0]; 5]);
    let sa = a.to_str().unwrap();
    for (other, needle) in [(&empty, "expected at least 1 points"), (&same, "all points coincide")] {
        let out = parse3d(&["eval-cloud", other.to_str().unwrap(), sa, "--protocol", "pix3d"]);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("parse3d: error: ") && err.contains(needle), "{err}");
    }
    let out = parse3d(&["eval-cloud", sa, dir.path().to_str().unwrap(), "--protocol", "pix3d"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must both be files or both folders"));
    let out = parse3d(&["eval-cloud", sa, sa, "--protocol", "chamfer"]);
    assert_eq!(out.status.code(), Some(2));
}

fn write_mask(path: &Path, w: usize, h: usize, inside: impl Fn(usize, usize) -> bool) {
    let data = (0..w * h).map(|i| if inside(i % w, i / w) { 255 } else { 0 }).collect();
    save_png(&Image::from_vec(w, h, 1, data).unwrap(), path).unwrap();
}

#[test]
fn silhouette_known_answers_and_bad_masks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_mask(&d.join("gt.png"), 10, 4, |x, _| x < 8);
    write_mask(&d.join("vis.png"), 10, 4, |x, _| x < 4);
    write_mask(&d.join("pred.png"), 10, 4, |x, _| x < 6);
    write_mask(&d.join("small.png"), 9, 4, |x, _| x < 6);
    write_mask(&d.join("empty.png"), 10, 4, |_, _| false);
    let s = |n: &str| d.join(n).to_str().unwrap().to_string();
    let v = json_of(&["eval-silhouette", &s("pred.png"), &s("gt.png"), "--visible", &s("vis.png"), "--json"]);
    let file = &v["files"][0];
    assert_eq!((f(&file["full"]), f(&file["visible"]), f(&file["occluded"])), (0.75, 1.0, 0.5), "{v}");
    for (pred, gt, needle) in
        [("small.png", "gt.png", "expected 1 channel of 10 x 4"), ("pred.png", "empty.png", "empty")]
    {
        let out = parse3d(&["eval-silhouette", &s(pred), &s(gt), "--visible", &s("vis.png")]);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.lines().count() == 1 && err.contains(needle), "{err}");
    }
}

/// `mask` eroded `k` times by the 3 x 3 square (a pixel stays inside when its 8 neighbours are inside).
fn erode(mask: &[bool], w: usize, h: usize, k: usize) -> Vec<bool> {
    let mut cur = mask.to_vec();
    for _ in 0..k {
        let prev = cur.clone();
        for y in 0..h {
            for x in 0..w {
                let all = (y.saturating_sub(1)..=(y + 1).min(h - 1))
                    .all(|yy| (x.saturating_sub(1)..=(x + 1).min(w - 1)).all(|xx| prev[yy * w + xx]));
                cur[y * w + x] = prev[y * w + x] && all;
            }
        }
    }
    cur
}

#[test]
fn real_pix3d_masks_against_eroded_copies() {
    let Some(dir) = parse3d_core::testdata::shared_data("silhouettes/pix3d/mask/chair") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let img = load_gray16(&path).unwrap();
        let (w, h) = (img.width(), img.height());
        let gt: Vec<bool> = img.data().iter().map(|&v| v >= 32768).collect();
        let eroded = erode(&gt, w, h, 3);
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        let pred = tmp.path().join(&name);
        write_mask(&pred, w, h, |x, y| eroded[y * w + x]);
        // Visible: the left half of the object's columns; the occluder hides the right half.
        let cols: Vec<usize> = (0..w * h).filter(|&i| gt[i]).map(|i| i % w).collect();
        let mid = (cols.iter().min().unwrap() + cols.iter().max().unwrap()) / 2;
        let vis = tmp.path().join(format!("vis_{name}"));
        write_mask(&vis, w, h, |x, y| gt[y * w + x] && x <= mid);
        let v = json_of(&[
            "eval-silhouette",
            pred.to_str().unwrap(),
            path.to_str().unwrap(),
            "--visible",
            vis.to_str().unwrap(),
            "--json",
        ]);
        // The eroded mask lies inside the GT, so its IoU is the ratio of the pixel counts.
        let count = |m: &[bool]| m.iter().filter(|&&b| b).count() as f64;
        let expected = count(&eroded) / count(&gt);
        let full = f(&v["files"][0]["full"]);
        assert!((full - expected).abs() < 1e-12 && full > 0.3 && full < 1.0, "{name}: {full} vs {expected}");
        assert!(f(&v["files"][0]["occluded"]) < 1.0, "{v}");
        checked += 1;
    }
    assert!(checked > 0, "no mask in {}", dir.display());
}

#[test]
fn real_mesh_and_cloud_against_noisy_copies() {
    let Some(bunny) = parse3d_core::testdata::shared_data("meshes/stanford_bunny_trimesh.ply") else { return };
    let Some(cloud_path) =
        parse3d_core::testdata::shared_data("pointclouds/ems_single_superquadric/noisy_pointCloud_example_1.ply")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mesh = parse3d_core::mesh::load_mesh(&bunny).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f32>().sqrt();
    let mut chamfers = Vec::new();
    for sigma in [0.002, 0.01] {
        let mut m = mesh.clone();
        m.positions = noisy(&mesh.positions, sigma * diag);
        let path = tmp.path().join(format!("bunny_{sigma}.ply"));
        parse3d_core::mesh::save_mesh(&m, &path).unwrap();
        let v = json_of(&[
            "eval-cloud",
            path.to_str().unwrap(),
            bunny.to_str().unwrap(),
            "--protocol",
            "pixel2mesh",
            "--json",
        ]);
        chamfers.push((f(&v["files"][0]["chamfer"]), f(&v["files"][0]["emd"])));
    }
    let same = json_of(&[
        "eval-cloud",
        bunny.to_str().unwrap(),
        bunny.to_str().unwrap(),
        "--protocol",
        "pixel2mesh",
        "--json",
    ]);
    assert_eq!(f(&same["files"][0]["chamfer"]), 0.0, "{same}");
    // More noise, larger distances; both well below the size of the bunny.
    assert!(chamfers[0].0 < chamfers[1].0 && chamfers[0].1 < chamfers[1].1, "{chamfers:?}");
    assert!(chamfers[1].1 < 0.05 * diag as f64, "{chamfers:?}");
    let points = parse3d_cloud::io::load_points(&cloud_path).unwrap();
    let (lo, hi) = parse3d_core::geometry::vec3::bounds_f32(&points);
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt() as f32;
    let noisy_path = tmp.path().join("noisy.xyz");
    write_xyz(&noisy_path, &noisy(&points, 0.01 * diag));
    let v = json_of(&[
        "eval-cloud",
        noisy_path.to_str().unwrap(),
        cloud_path.to_str().unwrap(),
        "--protocol",
        "pix3d",
        "--json",
    ]);
    let c = f(&v["files"][0]["chamfer"]);
    assert!(c > 0.0 && c < 0.2, "{v}");
}
