//! Pairing prediction files with ground-truth files by key, as HorizonNet's `prepare_gtdt_pairs` does: the one
//! rule behind `parse3d eval-layout`, `eval-cloud` and `eval-silhouette`.
//!
//! A file's key is its name up to the first `.`, so `pano_abc.txt`, `pano_abc.panoannotator.json` and
//! `pano_abc.pred.ply` all have key `pano_abc`. In a folder only files of the accepted extensions count (not
//! recursively); when two share a key, the first in name order is used.
//!
//! ```
//! use std::path::Path;
//! use parse3d_core::pairing::file_key;
//! assert_eq!(file_key(Path::new("gt/pano_abc.panoannotator.json")), "pano_abc");
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::CoreError;

/// The matching key of a file or folder: its name up to the first `.`.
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
    /// Prediction keys without ground truth.
    pub unmatched_predictions: Vec<String>,
}

/// Whether `path`'s extension, lower-cased, is one of `extensions` (lower case, no dot).
fn has_extension(path: &Path, extensions: &[&str]) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    extensions.contains(&ext.as_str())
}

/// The files of `dir` with one of `extensions` (lower case, no dot), by [`file_key`] (the first in name order per
/// key).
///
/// # Errors
/// [`CoreError::Io`] naming `dir` when the folder cannot be listed: check that it exists and is readable.
pub fn keyed_files(dir: &Path, extensions: &[&str]) -> Result<BTreeMap<String, PathBuf>, CoreError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| CoreError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && has_extension(p, extensions))
        .collect();
    paths.sort();
    let mut map = BTreeMap::new();
    for p in paths {
        map.entry(file_key(&p)).or_insert(p);
    }
    Ok(map)
}

/// Pairs two keyed sets: every ground-truth key with the prediction of the same key, the rest listed as missing
/// or unmatched.
pub fn pair_keyed(pred: &BTreeMap<String, PathBuf>, gt: &BTreeMap<String, PathBuf>) -> Pairing {
    let mut out = Pairing::default();
    for (k, g) in gt {
        match pred.get(k) {
            Some(d) => out.pairs.push((k.clone(), d.clone(), g.clone())),
            None => out.missing_predictions.push(k.clone()),
        }
    }
    out.unmatched_predictions = pred.keys().filter(|k| !gt.contains_key(*k)).cloned().collect();
    out
}

/// Pairs `pred` with `gt`: two files make one pair (named by the ground truth's key); two folders are matched by
/// [`file_key`] over their files with one of `extensions` (lower case, no dot).
///
/// # Errors
/// [`CoreError::Io`] when a file is missing or a folder cannot be listed, and [`CoreError::InvalidParameter`] when
/// one path is a file and the other a folder: give two files or two folders.
pub fn pair_by_key(pred: &Path, gt: &Path, extensions: &[&str]) -> Result<Pairing, CoreError> {
    match (pred.is_dir(), gt.is_dir()) {
        (false, false) => {
            for p in [pred, gt] {
                std::fs::metadata(p).map_err(|e| CoreError::io(p, e))?;
            }
            Ok(Pairing { pairs: vec![(file_key(gt), pred.to_path_buf(), gt.to_path_buf())], ..Default::default() })
        }
        (true, true) => Ok(pair_keyed(&keyed_files(pred, extensions)?, &keyed_files(gt, extensions)?)),
        _ => Err(CoreError::invalid(
            "prediction and ground-truth paths",
            format!("must both be files or both folders: {} and {}", pred.display(), gt.display()),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_pair_by_key_with_extensions_and_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let (p, g) = (dir.path().join("p"), dir.path().join("g"));
        std::fs::create_dir_all(&p).unwrap();
        std::fs::create_dir_all(&g).unwrap();
        for (d, names) in [(&p, ["a.pred.TXT", "z.txt", "b.md"]), (&g, ["a.txt", "b.txt", "c.png"])] {
            for n in names {
                std::fs::write(d.join(n), "").unwrap();
            }
        }
        let pairing = pair_by_key(&p, &g, &["txt"]).unwrap();
        assert_eq!(pairing.pairs, vec![("a".into(), p.join("a.pred.TXT"), g.join("a.txt"))]);
        assert_eq!(pairing.missing_predictions, ["b"]);
        assert_eq!(pairing.unmatched_predictions, ["z"]);
        let one = pair_by_key(&p.join("z.txt"), &g.join("b.txt"), &["txt"]).unwrap();
        assert_eq!(one.pairs[0].0, "b");
        assert!(matches!(pair_by_key(&p, &g.join("a.txt"), &["txt"]), Err(CoreError::InvalidParameter { .. })));
        assert!(matches!(pair_by_key(&p.join("no.txt"), &g.join("a.txt"), &["txt"]), Err(CoreError::Io { .. })));
        assert!(matches!(keyed_files(&dir.path().join("none"), &["txt"]), Err(CoreError::Io { .. })));
    }
}
