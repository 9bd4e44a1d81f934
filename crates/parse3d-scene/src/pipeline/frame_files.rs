//! One RGB-D frame from its files to its output folder: read the colour,
//! depth, camera and optional regions, parse the scene and write the folder
//! of [`write_scene`]. `parse3d scene` runs this for every frame, and so does
//! the Python package (`parse3d.scene.parse_to_folder`, the distributed
//! helpers), so that a frame gives the same files whichever runs it.

use std::path::{Path, PathBuf};

use parse3d_core::{CoreError, Image};
use serde_json::{Value, json};

use super::output::{explained_fraction, write_scene};
use super::{SceneParams, StageTimes, parse_scene_classified, read_regions, regions_from_labels};
use crate::SceneError;
use crate::classify::RegionClassifier;
use crate::library::index::LibraryIndex;
use crate::rgbd::{self, DepthEncoding};

/// The files of one frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameFiles {
    /// The colour image (.png, .jpg, .ppm).
    pub color: PathBuf,
    /// The depth image, stored as [`DepthSource`] says.
    pub depth: PathBuf,
    /// The camera JSON (parse3d's or Open3D's intrinsics).
    pub camera: PathBuf,
    /// An instance mask of the object regions (0 = none); `None` for
    /// automatic region proposals.
    pub regions: Option<PathBuf>,
}

impl FrameFiles {
    /// The files of a scene folder as `parse3d synth-scene` writes it:
    /// `color.png`, `depth.png` (millimetres) and `camera.json`, with
    /// `instances.png` as the regions when `use_instances`.
    pub fn of_scene_folder(dir: &Path, use_instances: bool) -> Self {
        Self {
            color: dir.join("color.png"),
            depth: dir.join("depth.png"),
            camera: dir.join("camera.json"),
            regions: use_instances.then(|| dir.join("instances.png")),
        }
    }
}

/// How a depth file stores depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthSource {
    /// An integer image in one of the encodings of [`DepthEncoding`].
    Encoded(DepthEncoding),
    /// A `.npy` array `[height, width]` of float metres (NaN and values ≤ 0
    /// are missing).
    NpyMetres,
}

/// What parsing one frame gave, besides its folder.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReport {
    /// The class of every object placed, in scene order.
    pub classes: Vec<String>,
    /// Regions aligned to a model.
    pub regions_aligned: usize,
    /// Regions considered (aligned or skipped).
    pub regions: usize,
    /// The fraction of the valid depth that the parsed scene explains within 10 %.
    pub explained_fraction: f64,
    /// Seconds per stage.
    pub times: StageTimes,
}

impl FrameReport {
    /// The JSON record of `parse3d scene --json` for frame `name` written to `out`.
    pub fn to_json(&self, name: &str, out: &Path) -> Value {
        let t = &self.times;
        json!({
            "name": name,
            "output": out.display().to_string(),
            "objects": self.classes.len(),
            "classes": self.classes,
            "regions_aligned": self.regions_aligned,
            "regions": self.regions,
            "explained_fraction": self.explained_fraction,
            "times_s": {"frame": t.frame_layout_s, "proposals": t.proposals_s, "align": t.align_s,
                        "compose": t.compose_s, "classify": t.classify_s},
        })
    }

    /// Total seconds over the stages.
    pub fn seconds(&self) -> f64 {
        let t = &self.times;
        t.frame_layout_s + t.proposals_s + t.align_s + t.compose_s
    }
}

/// Parses the frame of `files` against the library `index` with `params`
/// and writes its folder `out` (see [`write_scene`]).
///
/// # Errors
/// Those of the readers ([`rgbd::read_camera`], [`rgbd::read_color`],
/// [`rgbd::read_depth`], [`read_regions`]): [`SceneError::DepthFile`] names a
/// depth file that is not what `depth` says, [`SceneError::Core`] an
/// unreadable file; those of [`parse_scene`](super::parse_scene) and [`write_scene`].
pub fn parse_frame_files(
    files: &FrameFiles,
    depth: DepthSource,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
    out: &Path,
) -> Result<FrameReport, SceneError> {
    parse_frame_files_classified(files, depth, index, params, out, None)
}

/// [`parse_frame_files`] with an optional region classifier for Eq. 4.4
/// (see [`parse_scene_classified`]).
///
/// # Errors
/// As [`parse_frame_files`], and those of [`parse_scene_classified`].
pub fn parse_frame_files_classified(
    files: &FrameFiles,
    depth: DepthSource,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
    out: &Path,
    classifier: Option<&mut dyn RegionClassifier>,
) -> Result<FrameReport, SceneError> {
    let camera = rgbd::read_camera(&files.camera)?;
    let size = (camera.view.camera.width, camera.view.camera.height);
    let color = rgbd::read_color(&files.color)?;
    let depth = match depth {
        DepthSource::Encoded(e) => rgbd::read_depth(&files.depth, e)?,
        DepthSource::NpyMetres => read_npy_depth(&files.depth)?,
    };
    let regions = match &files.regions {
        Some(path) => Some(regions_from_labels(&read_regions(path, size)?)),
        None => None,
    };
    let parsed = parse_scene_classified(&color, &depth, &camera, regions, index, params, classifier)?;
    let (rendered, _) = write_scene(out, &parsed, index, &color)?;
    Ok(FrameReport {
        classes: parsed.chosen().map(|c| c.alignment.class.clone()).collect(),
        regions_aligned: parsed.regions.len(),
        regions: parsed.regions.len() + parsed.skipped_regions.len(),
        explained_fraction: explained_fraction(&depth, &rendered, 0.1),
        times: parsed.times,
    })
}

/// A `.npy` depth map of float metres (`[H, W]`; NaN and non-positive values are missing).
fn read_npy_depth(path: &Path) -> Result<Image<f32>, SceneError> {
    let a = parse3d_core::npy::read_npy(path)?;
    let [h, w] = a.shape[..] else {
        return Err(SceneError::DepthFile {
            path: path.to_path_buf(),
            encoding: "npy".into(),
            detail: format!("expected a 2-D array [height, width] of metres, found shape {:?}", a.shape),
        });
    };
    let data = a.data.iter().map(|&z| if z.is_finite() && z > 0.0 { z } else { 0.0 }).collect();
    Image::from_vec(w, h, 1, data).map_err(|e: CoreError| SceneError::Core(e))
}
