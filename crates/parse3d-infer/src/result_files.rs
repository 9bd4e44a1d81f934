//! The files of one panorama's pipeline result, written into its own folder
//! (what `parse3d layout` writes per image, and what batch helpers call).
//!
//! | file | content |
//! |---|---|
//! | `aligned.png` | the panorama the network saw, at its original size (aligned unless `--no-align`) |
//! | `align.json` | when alignment ran: the rotations `aligned_from_input` and `level_from_input` (3x3 row-major), the vanishing points, counts and timings (`parse3d_pano::align::Alignment::to_json`) |
//! | `layout.json` | the fitted room: parse3d's layout JSON (`parse3d_layout::formats::layout_json`), HorizonNet's `z0`/`z1`/`uv` with `uv` referring to `aligned.png`, plus the metric geometry |
//! | `layout_level.json` | the same room in the level frame of the input panorama (`CONVENTIONS.md`, "Level frame"; [`level_layout`]): the frame layout labels are made in. Without alignment it equals `layout.json` |
//! | `level.png` | when alignment ran and the input was tilted by more than [`LEVEL_PNG_MIN_TILT_DEG`]: the levelled panorama, which `layout_level.json`'s `uv` refer to (otherwise they refer to the input) |
//! | `layout.glb` | the fitted room as a mesh textured with `aligned.png` (`parse3d_layout::Layout::save_glb`) |
//! | `overlay.png` | the fitted room's boundaries drawn on `aligned.png` (`parse3d_layout::overlay`) |
//! | `raw/<output>.npy` | with `save_raw`: each model output exactly as the model returned it (unmirrored run) |
//! | `<role>.npy` | with `save_raw`: each output by contract role after checking, heat maps as probabilities, flip-averaged under flip TTA |
//!
//! Every file is written atomically (`parse3d_core::io::write_atomic`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Rotation3;
use parse3d_core::CoreError;
use parse3d_core::Image;
use parse3d_core::image::save_png;
use parse3d_core::npy::write_npy;
use parse3d_layout::Layout;
use parse3d_layout::formats::layout_json;
use parse3d_layout::overlay::{OverlayStyle, save_overlay};
use parse3d_pano::align::Alignment;
use parse3d_pano::level;
use parse3d_pano::rotate::rotate;

use crate::InferError;
use crate::pipeline::PanoResult;

/// The tilt above which `level.png` is written, degrees: below it the level
/// panorama is the input to within a fraction of a pixel.
pub const LEVEL_PNG_MIN_TILT_DEG: f64 = 0.1;

/// The fitted room of `result` in the level frame of its input panorama
/// (`CONVENTIONS.md`, "Level frame"): the aligned layout turned about the
/// vertical by `−yaw` ([`level::yaw_from_level_rad`]), since the aligned frame
/// is the level one turned by a pure yaw. Without alignment the layout as it
/// was fitted; `None` when no room was fitted.
pub fn level_layout(result: &PanoResult) -> Option<Layout> {
    let fit = result.fit.as_ref()?;
    Some(match &result.alignment {
        Some(a) => layout_in_level_frame(&fit.layout, &a.aligned_from_input),
        None => fit.layout.clone(),
    })
}

/// A layout of the aligned frame of `aligned_from_input` in the level frame:
/// turned about `z` by `−yaw` ([`level::yaw_from_level_rad`]).
pub fn layout_in_level_frame(aligned: &Layout, aligned_from_input: &Rotation3<f64>) -> Layout {
    aligned.rotated_about_z(-level::yaw_from_level_rad(aligned_from_input))
}

/// The levelled panorama of an alignment: its aligned image turned back by
/// the yaw between the frames (a pure yaw, so the rows stay as they are);
/// `None` when the input's tilt is at most [`LEVEL_PNG_MIN_TILT_DEG`].
///
/// # Errors
/// [`InferError::Pano`] when the aligned image is not an equirectangular panorama.
pub fn level_image(alignment: &Alignment) -> Result<Option<Image<u8>>, InferError> {
    if level::tilt_rad(&alignment.aligned_from_input).to_degrees() <= LEVEL_PNG_MIN_TILT_DEG {
        return Ok(None);
    }
    let level_from_aligned = level::aligned_from_level(&alignment.aligned_from_input).inverse();
    Ok(Some(rotate(&alignment.image, &level_from_aligned)?))
}

/// Output folder names for `inputs`, as `parse3d layout` and the Python batch helpers name them: each file's
/// stem, made unique with `-2`, `-3`, ... when two inputs share a stem.
pub fn output_names(inputs: &[PathBuf]) -> Vec<String> {
    let mut seen = HashMap::<String, usize>::new();
    inputs
        .iter()
        .map(|p| {
            let stem = p.file_stem().map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
            let k = seen.entry(stem.clone()).or_insert(0);
            *k += 1;
            if *k == 1 { stem } else { format!("{stem}-{k}") }
        })
        .collect()
}

/// Fails unless a file can be created in `dir` (checked up front so a batch
/// does not run the network on every image only to fail writing).
///
/// # Errors
/// [`InferError::Core`] (an I/O error naming `dir`) when the folder does not
/// exist or is not writable.
pub fn check_writable(dir: &Path) -> Result<(), InferError> {
    let probe = dir.join(format!(".parse3d-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| CoreError::io(dir, e))?;
    std::fs::remove_file(&probe).map_err(|e| CoreError::io(&probe, e))?;
    Ok(())
}

/// Writes `result` (computed from `input`, which `align.json` names) into
/// `dir`, creating it; see the module docs for the files. The folder appears
/// whole or not at all (`parse3d_core::io::write_dir_atomic`), replacing any
/// folder of that name, so a killed batch never leaves a partial one.
///
/// # Errors
/// [`InferError::Core`] (I/O, naming the file) when `dir` cannot be created or
/// a file cannot be written; [`InferError::Pano`] or [`InferError::Layout`]
/// when the alignment record, the layout files or the overlay cannot be made
/// (a degenerate fitted room).
pub fn write_result(dir: &Path, input: &Path, result: &PanoResult, save_raw: bool) -> Result<(), InferError> {
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| CoreError::io(parent, e))?;
    }
    parse3d_core::io::write_dir_atomic(dir, |tmp| write_files(tmp, input, result, save_raw))
}

/// The files of [`write_result`], written into the (temporary) folder `dir`.
fn write_files(dir: &Path, input: &Path, result: &PanoResult, save_raw: bool) -> Result<(), InferError> {
    save_png(&result.aligned, &dir.join("aligned.png"))?;
    if let Some(alignment) = &result.alignment {
        alignment.write_json(&dir.join("align.json"), &input.display().to_string(), &[])?;
    }
    if let Some(level_png) = result.alignment.as_ref().map(level_image).transpose()?.flatten() {
        save_png(&level_png, &dir.join("level.png"))?;
    }
    if let (Some(fit), Some(level)) = (&result.fit, level_layout(result)) {
        let (w, h) = (result.aligned.width(), result.aligned.height());
        layout_json::write(&dir.join("layout.json"), &fit.layout, w, h)?;
        layout_json::write(&dir.join("layout_level.json"), &level, w, h)?;
        fit.layout.save_glb(&dir.join("layout.glb"), Some(&result.aligned))?;
        save_overlay(&dir.join("overlay.png"), &result.aligned, &fit.layout, &OverlayStyle::default())?;
    }
    if save_raw {
        let raw_dir = dir.join("raw");
        std::fs::create_dir_all(&raw_dir).map_err(|e| CoreError::io(&raw_dir, e))?;
        for t in &result.prediction.raw {
            write_npy(&raw_dir.join(format!("{}.npy", safe_file_name(&t.name))), &t.shape, &t.data)?;
        }
        for (role, shape, data) in &result.prediction.outputs.tensors {
            write_npy(&dir.join(format!("{role}.npy")), shape, data)?;
        }
    }
    Ok(())
}

/// An output name made safe as a file name (`/`, `\`, `:` and control
/// characters become `_`; an empty name becomes `output`).
pub fn safe_file_name(name: &str) -> String {
    let s: String =
        name.chars().map(|c| if c == '/' || c == '\\' || c == ':' || c.is_control() { '_' } else { c }).collect();
    if s.is_empty() || s == "." || s == ".." { "output".into() } else { s }
}

#[cfg(test)]
mod tests;
