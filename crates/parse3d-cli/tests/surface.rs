//! End-to-end tests of `parse3d refine-cloud` and `parse3d reconstruct`.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{parse3d, write_xyz};

/// `n` points on a Fibonacci sphere of radius 0.5.
fn sphere(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let t = i as f32 * 2.399_963;
            let r = (1.0 - z * z).sqrt();
            [0.5 * r * t.cos(), 0.5 * r * t.sin(), 0.5 * z]
        })
        .collect()
}

#[test]
fn refine_cloud_writes_the_cloud_and_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.xyz");
    write_xyz(&input, &sphere(3000));
    let (out, mesh) = (dir.path().join("out.ply"), dir.path().join("mesh.glb"));
    for method in ["fssr", "poisson"] {
        let o = parse3d(&[
            "refine-cloud",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--mesh",
            mesh.to_str().unwrap(),
            "--points",
            "500",
            "--method",
            method,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let pts = parse3d_cloud::io::load_points(&out).unwrap();
        assert_eq!(pts.len(), 500);
        assert!(pts.iter().all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 0.5).abs() < 0.02));
        let m = parse3d_core::mesh::load_mesh(&mesh).unwrap();
        assert!(m.triangles.len() > 100);
        assert!(String::from_utf8_lossy(&o.stdout).contains("500 points in"), "{}", String::from_utf8_lossy(&o.stdout));
    }
}

#[test]
fn reconstruct_writes_a_mesh_and_bad_clouds_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.xyz");
    write_xyz(&input, &sphere(2000));
    let out = dir.path().join("mesh.obj");
    let o = parse3d(&["reconstruct", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let triangles = parse3d_core::mesh::load_mesh(&out).unwrap().triangles.len();
    assert!(triangles > 100);
    // --json: the same surface's figures as one object on stdout, for both commands.
    let o = parse3d(&["reconstruct", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["input_points"], 2000);
    assert_eq!(doc["surface"]["triangles"].as_u64(), Some(triangles as u64));
    assert_eq!(doc["surface"]["closed"], true, "{doc}");
    let cloud = dir.path().join("refined.ply");
    let o =
        parse3d(&["refine-cloud", input.to_str().unwrap(), "-o", cloud.to_str().unwrap(), "--points", "300", "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((doc["input_points"].as_u64(), doc["points"].as_u64()), (Some(2000), Some(300)), "{doc}");
    assert!(doc["seconds"].as_f64().unwrap() > 0.0);
    let few = dir.path().join("few.xyz");
    write_xyz(&few, &sphere(5));
    let o = parse3d(&["reconstruct", few.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("at least 10 points"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let line = dir.path().join("line.xyz");
    write_xyz(&line, &(0..50).map(|i| [i as f32, 0.0, 0.0]).collect::<Vec<_>>());
    let o = parse3d(&["refine-cloud", line.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("collinear"), "{}", String::from_utf8_lossy(&o.stderr));
}
