//! Layout file formats: label_cor text ([`label_cor`]), HorizonNet's JSON
//! ([`horizonnet_json`]), the PanoAnnotator / MatterportLayout JSON
//! ([`panoannotator`]) and parse3d's metric layout JSON ([`layout_json`]).
//!
//! Readers return `CoreError::Format` (wrapped in [`crate::LayoutError`]) for
//! empty, truncated or malformed files, naming the file and the line or field;
//! writers are atomic (`parse3d_core::io::write_atomic`).

pub mod horizonnet_json;
pub mod label_cor;
pub mod layout_json;
pub mod panoannotator;

use std::path::Path;

use parse3d_core::CoreError;

use crate::LayoutError;

/// Reads a whole text file, failing with a format error when it is empty.
pub(crate) fn read_text(path: &Path, format: &'static str) -> Result<String, LayoutError> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(CoreError::format(path, format, "the file is empty").into());
    }
    String::from_utf8(bytes).map_err(|e| CoreError::format(path, format, format!("not UTF-8 text: {e}")).into())
}

/// Which corner-file format a path holds, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CornerFormat {
    /// label_cor text (`.txt`).
    LabelCor,
    /// HorizonNet inference JSON (`.json` with `uv`).
    HorizonNetJson,
}

impl CornerFormat {
    /// The format of `path` by extension (`.txt` or `.json`, any case).
    pub fn of_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "txt" => Some(Self::LabelCor),
            "json" => Some(Self::HorizonNetJson),
            _ => None,
        }
    }
}

/// Reads the label_cor corner list of a `.txt` label_cor file or a
/// HorizonNet `.json` (whose `uv` is scaled by `width`, `height`).
pub fn read_corners(path: &Path, width: usize, height: usize) -> Result<Vec<[f64; 2]>, LayoutError> {
    match CornerFormat::of_path(path) {
        Some(CornerFormat::LabelCor) => label_cor::read(path),
        Some(CornerFormat::HorizonNetJson) => Ok(horizonnet_json::read(path)?.corners_px(width, height)),
        None => Err(CoreError::format(
            path,
            "corner file",
            "expected a label_cor .txt or a HorizonNet .json file (by extension)",
        )
        .into()),
    }
}
