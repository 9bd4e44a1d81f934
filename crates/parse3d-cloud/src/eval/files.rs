//! The inputs of `parse3d eval-cloud` and `parse3d eval-silhouette`: clouds read from point-cloud or mesh files,
//! and predictions paired with ground truth by file stem.
//!
//! A file's key is its name up to the first `.` (`chair_1.ply` and `chair_1.pred.obj` both have key `chair_1`).
//! In a folder only files of the accepted extensions count (not recursively); when two share a key the first in
//! name order is used.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use parse3d_core::CoreError;
use parse3d_core::mesh::load_mesh;
use parse3d_core::mesh::sampling::sample_poisson_disk;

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

/// The matching key of a file: its name up to the first `.`.
pub fn file_key(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    name.split('.').next().unwrap_or_default().to_string()
}

/// Predictions paired with ground truth.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pairing {
    /// `(key, prediction, ground truth)` in key order.
    pub pairs: Vec<(String, PathBuf, PathBuf)>,
    /// Ground-truth keys without a prediction.
    pub missing_predictions: Vec<String>,
}

/// The files of `dir` with one of `extensions` (lower case, no dot), by [`file_key`] (the first in name order per key).
///
/// # Errors
/// [`CloudError::Core`] with [`Io`](CoreError::Io) when the folder cannot be listed.
pub fn keyed_files(dir: &Path, extensions: &[&str]) -> Result<BTreeMap<String, PathBuf>, CloudError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| CoreError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let ext = p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
            p.is_file() && extensions.contains(&ext.as_str())
        })
        .collect();
    paths.sort();
    let mut map = BTreeMap::new();
    for p in paths {
        map.entry(file_key(&p)).or_insert(p);
    }
    Ok(map)
}

/// Pairs `pred` with `gt`: two files make one pair (named by the ground truth's key); two folders are matched by
/// [`file_key`] over their files with one of `extensions` (lower case, no dot).
///
/// # Errors
/// [`CloudError::Core`] with [`Io`](CoreError::Io) when a file is missing or a folder cannot be listed, and
/// with [`InvalidParameter`](CoreError::InvalidParameter) when one path is a file and the other a folder.
pub fn pair_by_key(pred: &Path, gt: &Path, extensions: &[&str]) -> Result<Pairing, CloudError> {
    match (pred.is_dir(), gt.is_dir()) {
        (false, false) => {
            for p in [pred, gt] {
                std::fs::metadata(p).map_err(|e| CoreError::io(p, e))?;
            }
            Ok(Pairing { pairs: vec![(file_key(gt), pred.to_path_buf(), gt.to_path_buf())], ..Default::default() })
        }
        (true, true) => {
            let dt = keyed_files(pred, extensions)?;
            let mut out = Pairing::default();
            for (k, g) in keyed_files(gt, extensions)? {
                match dt.get(&k) {
                    Some(d) => out.pairs.push((k, d.clone(), g)),
                    None => out.missing_predictions.push(k),
                }
            }
            Ok(out)
        }
        _ => Err(CloudError::invalid(
            "prediction and ground-truth paths",
            format!("must both be files or both folders: {} and {}", pred.display(), gt.display()),
        )),
    }
}
