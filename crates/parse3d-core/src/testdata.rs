//! Locating the real data in `../shared/data` for regression tests and benchmarks.
//!
//! The folder sits beside the repository root. Tests call [`shared_data`]:
//! when the folder is absent it prints a skip message and returns `None`,
//! except under `CI=true`, where a missing folder is a failure (panic), so CI
//! can never pass by skipping. `PARSE3D_SHARED_DATA` overrides the location.
//!
//! [`sphere_points`] is the known-answer cloud the geometry crates' tests share.

use std::path::PathBuf;

use rand::{Rng, SeedableRng};

/// The repository root (the folder holding the workspace `Cargo.toml`).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The path of `../shared/data/<sub>` when present; see the module docs for
/// what happens when it is absent.
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let base = std::env::var_os("PARSE3D_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join("../shared/data"));
    let path = base.join(sub);
    if path.exists() {
        return Some(path);
    }
    let ci = std::env::var("CI").map(|v| v == "true").unwrap_or(false);
    assert!(!ci, "CI=true but the real data folder {} is missing", path.display());
    eprintln!("skipping: real data folder {} is absent", path.display());
    None
}

/// `n` points drawn uniformly on the sphere of radius `r` about `c` (uniform `z`, uniform azimuth, which is
/// uniform on the sphere by Archimedes' hat-box theorem), seeded by `seed`: a cloud whose surface, normals and
/// curvature are known exactly.
///
/// ```
/// let pts = parse3d_core::testdata::sphere_points(100, [1.0, 0.0, 0.0], 2.0, 7);
/// assert!(pts.iter().all(|p| (((p[0] - 1.0).powi(2) + p[1] * p[1] + p[2] * p[2]).sqrt() - 2.0).abs() < 1e-5));
/// ```
pub fn sphere_points(n: usize, c: [f32; 3], r: f32, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let z: f32 = rng.random_range(-1.0..1.0);
            let t: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            [c[0] + r * s * t.cos(), c[1] + r * s * t.sin(), c[2] + r * z]
        })
        .collect()
}
