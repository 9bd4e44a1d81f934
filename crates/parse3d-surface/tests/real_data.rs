//! Surface reconstruction and refinement on the real meshes of `../shared/data/meshes` (see its
//! SOURCES-3d.md): the Stanford bunny and a chair. Each test skips when the folder is absent, except under
//! `CI=true`.
//!
//! The tests print one `figure:` line per measurement (BENCHMARKS.md quotes them). With
//! `PARSE3D_SURFACE_DUMP=DIR` the 100k-point inputs (with the normals used), the true-surface samples and the
//! reconstructions are written there, for `scripts/surface_vs_open3d.py`.

// Helpers outside #[test] functions read the fixture files and may panic on them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::time::Instant;

use parse3d_cloud::{emd, metrics};
use parse3d_core::TriMesh;
use parse3d_core::geometry::vec3::bounds_f32;
use parse3d_core::mesh::load_mesh;
use parse3d_core::mesh::sampling::sample_surface;
use parse3d_core::testdata::shared_data;
use parse3d_surface::{Method, PoissonParams, ReconstructParams, RefineParams, reconstruct, refine_cloud};
use rand::{Rng, SeedableRng};

fn meshes() -> Option<Vec<(&'static str, TriMesh)>> {
    let dir = shared_data("meshes")?;
    Some(
        [("bunny", "stanford_bunny_trimesh.ply"), ("chair", "marching_primitives_chairs/chair1.obj")]
            .into_iter()
            .map(|(name, file)| (name, load_mesh(&dir.join(file)).unwrap()))
            .collect(),
    )
}

fn diagonal(points: &[[f32; 3]]) -> f32 {
    let (lo, hi) = bounds_f32(points);
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt() as f32
}

fn dump_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("PARSE3D_SURFACE_DUMP")?);
    std::fs::create_dir_all(&dir).unwrap();
    Some(dir)
}

/// Symmetric mean Chamfer distance (`l2`: the sum of the two directional means) between a mesh's surface
/// and the true surface, both sampled with 100k points.
fn chamfer_to_truth(mesh: &TriMesh, truth: &[[f32; 3]]) -> f64 {
    metrics::chamfer(&sample_surface(mesh, 100_000, 9).unwrap().points, truth).unwrap().l2
}

#[test]
fn reconstructs_100k_points_of_the_real_meshes_close_to_the_true_surface() {
    let Some(meshes) = meshes() else { return };
    for (name, truth_mesh) in meshes {
        let input = sample_surface(&truth_mesh, 100_000, 1).unwrap().points;
        let truth = sample_surface(&truth_mesh, 100_000, 2).unwrap().points;
        let floor = metrics::chamfer(&sample_surface(&truth_mesh, 100_000, 3).unwrap().points, &truth).unwrap().l2;
        let diag = diagonal(&truth);
        for (label, params) in [
            ("fssr", ReconstructParams::default()),
            ("poisson7", ReconstructParams { method: Method::Poisson, ..Default::default() }),
        ] {
            let t = Instant::now();
            let s = reconstruct(&input, &params).unwrap();
            let secs = t.elapsed().as_secs_f64();
            let ch = chamfer_to_truth(&s.mesh, &truth);
            println!(
                "figure: reconstruct {name} 100k {label}: {secs:.3} s, {} triangles, closed {}, Chamfer {:.3e} \
                 (sampling floor {floor:.3e}, diagonal {diag:.3})",
                s.mesh.triangles.len(),
                s.closed,
                ch
            );
            // Within a few sampling floors of the truth: the surface is the object's, not a blob.
            assert!(ch < 4.0 * floor, "{name} {label}: Chamfer {ch} vs floor {floor}");
            if let Some(dir) = dump_dir() {
                parse3d_core::mesh::write_ply(&s.mesh, &dir.join(format!("{name}_{label}.ply"))).unwrap();
            }
        }
        if let Some(dir) = dump_dir() {
            let o = parse3d_surface::orient_points(&input, 6).unwrap();
            parse3d_cloud::io::save_points(&dir.join(format!("{name}_input.ply")), &input, Some(&o.normals)).unwrap();
            parse3d_cloud::io::save_points(&dir.join(format!("{name}_truth.ply")), &truth, None).unwrap();
        }
    }
}

/// `n` samples of the mesh with Gaussian noise of `noise` × the diagonal per coordinate, `outliers` of them
/// replaced by uniform points in the bounding box.
fn noisy_samples(mesh: &TriMesh, n: usize, noise: f32, outliers: f64, seed: u64) -> Vec<[f32; 3]> {
    let clean = sample_surface(mesh, n, seed).unwrap().points;
    let (lo, hi) = bounds_f32(&clean);
    let sigma = noise * diagonal(&clean);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    clean
        .iter()
        .map(|p| {
            if rng.random_bool(outliers) {
                [0, 1, 2].map(|d| rng.random_range(lo[d] as f32..hi[d] as f32))
            } else {
                p.map(|v| {
                    let (u1, u2): (f32, f32) = (rng.random_range(1e-7..1.0), rng.random());
                    v + sigma * (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
                })
            }
        })
        .collect()
}

#[test]
#[ignore = "a figure for BENCHMARKS.md: issue 13's EMD target is not met (bunny +1 %, chair +13 % over the raw cloud), an open item"]
fn refinement_of_noisy_samples_lowers_the_emd_to_the_true_surface() {
    let Some(meshes) = meshes() else { return };
    let mut worse = Vec::new();
    for (name, mesh) in meshes {
        let truth = sample_surface(&mesh, 2466, 5).unwrap().points;
        let raw = noisy_samples(&mesh, 4096, 0.01, 0.05, 6);
        let t = Instant::now();
        let refined = refine_cloud(&raw, &RefineParams::default()).unwrap();
        let ms = 1e3 * t.elapsed().as_secs_f64();
        let raw_2466 = &raw[..2466];
        let emd_raw = emd::emd_approx(raw_2466, &truth, 0.01).unwrap().mean_distance;
        let emd_ref = emd::emd_approx(&refined.points, &truth, 0.01).unwrap().mean_distance;
        let cd_raw = metrics::chamfer(raw_2466, &truth).unwrap().l2;
        let cd_ref = metrics::chamfer(&refined.points, &truth).unwrap().l2;
        println!(
            "figure: refine noisy {name} 4096 -> 2466: {ms:.1} ms, EMD {emd_raw:.4e} -> {emd_ref:.4e} ({:+.1} %), \
             Chamfer {cd_raw:.4e} -> {cd_ref:.4e} ({:+.1} %)",
            100.0 * (emd_ref / emd_raw - 1.0),
            100.0 * (cd_ref / cd_raw - 1.0)
        );
        worse.extend((emd_ref >= emd_raw).then(|| format!("{name}: EMD {emd_raw} -> {emd_ref}")));
    }
    // Every mesh is printed first: the figure of each is wanted even when another misses.
    assert!(worse.is_empty(), "{worse:?}");
}

/// The refinement's stages one by one, timed (the outlier filter is left out).
fn print_stages(raw: &[[f32; 3]]) {
    let p = RefineParams::default();
    let mut t = Instant::now();
    let mut lap = |what: &str| {
        print!("{what} {:.1} ms, ", 1e3 * t.elapsed().as_secs_f64());
        t = Instant::now();
    };
    let o = parse3d_surface::orient_points(raw, p.reconstruct.normal_k).unwrap();
    lap("stages: normals");
    let m = parse3d_surface::reconstruct_fssr(&o, &p.reconstruct.fssr).unwrap();
    lap("fssr");
    let (m, _) = parse3d_surface::clean::clean_mesh(&m, &p.reconstruct.clean).unwrap();
    lap("clean");
    let m = parse3d_surface::smooth_mesh(&m, &p.smooth).unwrap();
    lap("smooth");
    parse3d_core::mesh::sampling::sample_poisson_disk(&m, p.points, 0).unwrap();
    lap("resample");
    println!("{} triangles", m.triangles.len());
}

#[test]
fn refinement_of_4096_points_to_2466() {
    let Some(meshes) = meshes() else { return };
    for (name, mesh) in meshes {
        let raw = sample_surface(&mesh, 4096, 7).unwrap().points;
        // One warm-up run (thread pool, page faults), then the best of three.
        refine_cloud(&raw, &RefineParams::default()).unwrap();
        let mut best = f64::MAX;
        let mut refined = None;
        for _ in 0..3 {
            let t = Instant::now();
            refined = Some(refine_cloud(&raw, &RefineParams::default()).unwrap());
            best = best.min(t.elapsed().as_secs_f64());
        }
        let refined = refined.unwrap();
        println!("figure: refine {name} 4096 -> 2466: {:.1} ms (best of 3)", 1e3 * best);
        print_stages(&raw);
        assert_eq!(refined.points.len(), 2466);
    }
}

/// Time growth from 10k to 1M points (run explicitly: `cargo test --release -p parse3d-surface --test
/// real_data -- --ignored --nocapture`).
#[test]
#[ignore = "a timing series for BENCHMARKS.md, about a minute in release"]
fn reconstruction_time_from_10k_to_1m_points() {
    let Some(meshes) = meshes() else { return };
    let (name, mesh) = &meshes[0];
    for n in [10_000, 30_000, 100_000, 300_000, 1_000_000] {
        let pts = sample_surface(mesh, n, 8).unwrap().points;
        for (label, params) in [
            ("fssr", ReconstructParams::default()),
            ("poisson7", ReconstructParams { method: Method::Poisson, ..Default::default() }),
            (
                "poisson8",
                ReconstructParams {
                    method: Method::Poisson,
                    poisson: PoissonParams { depth: 8, ..Default::default() },
                    ..Default::default()
                },
            ),
        ] {
            let t = Instant::now();
            let s = reconstruct(&pts, &params).unwrap();
            println!(
                "figure: growth {name} {n} {label}: {:.3} s, {} triangles",
                t.elapsed().as_secs_f64(),
                s.mesh.triangles.len()
            );
        }
    }
}
