//! Evaluating corner files and folders: pairing predictions with ground
//! truth by file stem, as HorizonNet's `prepare_gtdt_pairs` does.
//!
//! The pairing is core's ([`parse3d_core::pairing`]): a file's key is its
//! name up to the first `.`, so `pano_abc.txt`, `pano_abc.json`,
//! `pano_abc.panoannotator.json` and `pano_abc.hohonet_pred.txt` all match
//! key `pano_abc`. In a folder, only `.txt` and `.json` files are considered.
//!
//! [`pair_results`] also reads the output folders of `parse3d layout`
//! (`DIR/<stem>/layout_level.json` or `layout.json`, [`ResultFrame`]).
//!
//! ```
//! use std::path::Path;
//! use parse3d_layout::metrics::files::file_key;
//! assert_eq!(file_key(Path::new("gt/pano_abc.panoannotator.json")), "pano_abc");
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use parse3d_core::CoreError;
pub use parse3d_core::pairing::{Pairing, file_key};
use parse3d_core::pairing::{keyed_files, pair_by_key, pair_keyed};

use super::{LayoutMetrics, evaluate};
use crate::LayoutError;
use crate::formats::read_corners;

/// The extensions of corner files in a folder: label_cor `.txt` and `.json` layouts.
const CORNER_EXTENSIONS: [&str; 2] = ["txt", "json"];

/// Pairs `pred` with `gt` ([`pair_by_key`] over corner files): two files make one pair (named by the ground
/// truth's key); two folders are matched by [`file_key`]. A file and a folder are rejected.
///
/// # Errors
/// [`LayoutError::Core`] with [`CoreError::Io`] when a file is missing or a folder cannot be listed, and with
/// [`CoreError::InvalidParameter`] when one path is a file and the other a folder.
pub fn pair_files(pred: &Path, gt: &Path) -> Result<Pairing, LayoutError> {
    Ok(pair_by_key(pred, gt, &CORNER_EXTENSIONS)?)
}

/// Which layout file of a `parse3d layout` result folder is scored: the frame
/// the ground truth was labelled in (`CONVENTIONS.md`, "Level frame").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ResultFrame {
    /// `layout_level.json`: the input panorama levelled, yaw kept (labels of the input panoramas).
    #[default]
    Level,
    /// `layout.json`: the frame of `aligned.png` (labels made on aligned panoramas).
    Aligned,
}

impl ResultFrame {
    /// The file of a result folder holding the layout in this frame.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Level => "layout_level.json",
            Self::Aligned => "layout.json",
        }
    }
}

/// Whether `dir` is a result folder of `parse3d layout` (or `layout-fit`): it holds `layout.json`.
fn is_result_folder(dir: &Path) -> bool {
    dir.join("layout.json").is_file() || dir.join(ResultFrame::Level.file_name()).is_file()
}

/// The layout file of the result folder `dir` in `frame`. A folder without
/// `layout_level.json` and without `align.json` (no alignment ran, as with
/// `layout-fit`) has its level layout in `layout.json`.
fn result_file(dir: &Path, frame: ResultFrame) -> Result<PathBuf, LayoutError> {
    let f = dir.join(frame.file_name());
    if f.is_file() {
        return Ok(f);
    }
    let plain = dir.join("layout.json");
    if frame == ResultFrame::Level && plain.is_file() && !dir.join("align.json").is_file() {
        return Ok(plain);
    }
    Err(CoreError::invalid(
        dir.display().to_string(),
        format!(
            "result folder without {} (made by an older parse3d? score layout.json with --gt-frame aligned)",
            frame.file_name()
        ),
    )
    .into())
}

/// Pairs predictions with ground truth as [`pair_files`] does, where `pred`
/// may also be an output folder of `parse3d layout`: one result folder
/// (holding `layout.json`), or a folder of them (`DIR/<stem>/`), keyed by
/// the folder name ([`file_key`]); the layout scored is the one in `frame`.
/// A folder of results against one ground-truth file takes the result of the
/// same key, else the only result.
///
/// # Errors
/// Those of [`pair_files`]; [`LayoutError::Core`] with
/// [`CoreError::InvalidParameter`] when a result folder lacks the layout of
/// `frame` (written with alignment by an older version), or when one
/// ground-truth file meets several results, none of its key.
pub fn pair_results(pred: &Path, gt: &Path, frame: ResultFrame) -> Result<Pairing, LayoutError> {
    if !pred.is_dir() {
        return pair_files(pred, gt);
    }
    let results: BTreeMap<String, PathBuf> = if is_result_folder(pred) {
        BTreeMap::from([(file_key(pred), result_file(pred, frame)?)])
    } else {
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(pred)
            .map_err(|e| CoreError::io(pred, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir() && is_result_folder(p))
            .collect();
        dirs.sort();
        let mut map = BTreeMap::new();
        for d in dirs {
            let f = result_file(&d, frame)?;
            map.entry(file_key(&d)).or_insert(f);
        }
        map
    };
    if results.is_empty() {
        return pair_files(pred, gt);
    }
    if gt.is_dir() {
        return Ok(pair_keyed(&results, &keyed_files(gt, &CORNER_EXTENSIONS)?));
    }
    std::fs::metadata(gt).map_err(|e| CoreError::io(gt, e))?;
    let key = file_key(gt);
    let chosen = match results.get(&key) {
        Some(f) => f.clone(),
        None if results.len() == 1 => results.into_values().next().unwrap_or_default(),
        None => {
            return Err(CoreError::invalid(
                pred.display().to_string(),
                format!(
                    "holds {} results and none is named {key}: give a ground-truth folder, or one result folder",
                    results.len()
                ),
            )
            .into());
        }
    };
    Ok(Pairing { pairs: vec![(key, chosen, gt.to_path_buf())], ..Default::default() })
}

/// Reads two corner files ([`read_corners`]) and evaluates the prediction
/// against the ground truth for a `width x height` panorama.
///
/// # Errors
/// Those of [`read_corners`] (naming the file that cannot be read or parsed), and those of [`evaluate`] as
/// [`LayoutError::Corners`] naming both files.
pub fn evaluate_files(pred: &Path, gt: &Path, width: usize, height: usize) -> Result<LayoutMetrics, LayoutError> {
    let p = read_corners(pred, width, height)?;
    let g = read_corners(gt, width, height)?;
    evaluate(&p, &g, width, height).map_err(|e| match e {
        // Name the files: corner-list errors only say "predicted/ground-truth corners".
        LayoutError::Core(CoreError::Format { .. }) | LayoutError::Core(CoreError::Io { .. }) => e,
        other => LayoutError::corners(format!("{} vs {}", pred.display(), gt.display()), other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::label_cor;

    #[test]
    fn folders_pair_by_key() {
        let dir = tempfile::tempdir().unwrap();
        let (p, g) = (dir.path().join("pred"), dir.path().join("gt"));
        std::fs::create_dir_all(&p).unwrap();
        std::fs::create_dir_all(&g).unwrap();
        let room = crate::Layout::new(vec![[-2.0, -1.0], [-2.0, 3.0], [1.5, 3.0], [1.5, -1.0]], 1.6, 1.2).unwrap();
        let c = room.to_corners(1024, 512).unwrap();
        label_cor::write(&g.join("a.txt"), &c).unwrap();
        label_cor::write(&g.join("b.txt"), &c).unwrap();
        label_cor::write(&p.join("a.pred.txt"), &c).unwrap();
        label_cor::write(&p.join("z.txt"), &c).unwrap();
        std::fs::write(p.join("notes.md"), "x").unwrap();
        let pairing = pair_files(&p, &g).unwrap();
        assert_eq!(pairing.pairs.len(), 1);
        assert_eq!(pairing.pairs[0].0, "a");
        assert_eq!(pairing.missing_predictions, vec!["b".to_string()]);
        assert_eq!(pairing.unmatched_predictions, vec!["z".to_string()]);
        let m = evaluate_files(&pairing.pairs[0].1, &pairing.pairs[0].2, 1024, 512).unwrap();
        assert!((m.iou3d - 1.0).abs() < 1e-12);
        assert!(pair_files(&p, &g.join("a.txt")).is_err());
        assert!(pair_files(&p.join("nope.txt"), &g.join("a.txt")).is_err());
    }

    #[test]
    fn result_folders_pair_by_folder_name_in_the_chosen_frame() {
        let dir = tempfile::tempdir().unwrap();
        let (out, g) = (dir.path().join("out"), dir.path().join("gt"));
        for d in ["a", "b", "c"] {
            std::fs::create_dir_all(out.join(d)).unwrap();
        }
        std::fs::create_dir_all(&g).unwrap();
        for f in ["a/layout.json", "a/layout_level.json", "a/align.json", "b/layout.json", "b/layout_level.json"] {
            std::fs::write(out.join(f), "{}").unwrap();
        }
        // c: no alignment ran (as layout-fit writes it), so layout.json is level.
        std::fs::write(out.join("c/layout.json"), "{}").unwrap();
        for f in ["a.txt", "c.txt", "d.txt"] {
            std::fs::write(g.join(f), "").unwrap();
        }
        let level = pair_results(&out, &g, ResultFrame::Level).unwrap();
        let names: Vec<_> = level.pairs.iter().map(|(k, p, _)| (k.as_str(), p.clone())).collect();
        assert_eq!(names, vec![("a", out.join("a/layout_level.json")), ("c", out.join("c/layout.json"))]);
        assert_eq!(level.missing_predictions, vec!["d".to_string()]);
        assert_eq!(level.unmatched_predictions, vec!["b".to_string()]);
        let aligned = pair_results(&out, &g, ResultFrame::Aligned).unwrap();
        assert_eq!(aligned.pairs[0].1, out.join("a/layout.json"));
        // One result folder against one file; a tree against a file of its key; several and none of the key.
        let one = pair_results(&out.join("a"), &g.join("d.txt"), ResultFrame::Level).unwrap();
        assert_eq!(one.pairs, vec![("d".into(), out.join("a/layout_level.json"), g.join("d.txt"))]);
        let keyed = pair_results(&out, &g.join("c.txt"), ResultFrame::Level).unwrap();
        assert_eq!(keyed.pairs[0].1, out.join("c/layout.json"));
        let e = pair_results(&out, &g.join("d.txt"), ResultFrame::Level).unwrap_err().to_string();
        assert!(e.contains("3 results") && e.contains("none is named d"), "{e}");
        // An aligned result without layout_level.json is not scored as if it were level.
        std::fs::remove_file(out.join("a/layout_level.json")).unwrap();
        let e = pair_results(&out.join("a"), &g.join("a.txt"), ResultFrame::Level).unwrap_err().to_string();
        assert!(e.contains("without layout_level.json") && e.contains("--gt-frame aligned"), "{e}");
        // A folder of corner files is paired as before.
        assert_eq!(pair_results(&g, &g, ResultFrame::Level).unwrap().pairs.len(), 3);
    }
}
