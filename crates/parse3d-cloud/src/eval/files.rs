//! The inputs of `parse3d eval-cloud` and `parse3d eval-silhouette`: clouds read from point-cloud or mesh files,
//! and predictions paired with ground truth by file stem.
//!
//! The pairing is core's ([`parse3d_core::pairing`]): a file's key is its name up to the first `.`
//! (`chair_1.ply` and `chair_1.pred.obj` both have key `chair_1`).

use std::path::Path;

use parse3d_core::CoreError;
use parse3d_core::mesh::load_mesh;
use parse3d_core::mesh::sampling::sample_poisson_disk;
pub use parse3d_core::pairing::{Pairing, file_key, keyed_files, pair_by_key};

use crate::error::CloudError;
use crate::io::load_points;

/// The extensions [`load_eval_cloud`] reads: meshes and point clouds.
pub const CLOUD_EXTENSIONS: [&str; 8] = ["ply", "obj", "off", "glb", "gltf", "xyz", "txt", "pts"];

/// The points of `path` for evaluation at `n` points: a mesh with triangles (PLY, OBJ, OFF, glTF) gives `n`
/// Poisson-disk samples of its surface (`parse3d_core::mesh::sampling::sample_poisson_disk`, seeded by `seed`);
/// a file without triangles gives its points as they are (the protocol resamples them).
///
/// # Errors
/// Those of [`load_points`] and of the mesh readers (a missing or malformed file, an empty or non-finite cloud),
/// and [`CloudError::Core`] with [`Degenerate`](CoreError::Degenerate) for a mesh of zero area.
pub fn load_eval_cloud(path: &Path, n: usize, seed: u64) -> Result<Vec<[f32; 3]>, CloudError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    if matches!(ext.as_str(), "xyz" | "txt" | "pts") {
        return load_points(path);
    }
    let mesh = load_mesh(path)?;
    if mesh.triangles.is_empty() {
        return load_points(path);
    }
    let samples = sample_poisson_disk(&mesh, n, seed).map_err(|e| match e {
        CoreError::Degenerate { detail, .. } => CloudError::degenerate(path.display().to_string(), detail),
        other => other.into(),
    })?;
    Ok(samples.points)
}
