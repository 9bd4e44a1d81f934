//! Output folders written whole or not at all, and the file encodings the
//! scene folders share.
//!
//! A folder is written into a hidden temporary sibling and renamed into
//! place when complete, so a reader (or a crash) never sees half of it. An
//! existing folder is replaced only when it is empty or a scene folder (it
//! holds `scene.json`), so a mistyped path cannot wipe unrelated files.

use std::path::Path;

use parse3d_core::geometry::transform::to_rows;
use parse3d_core::{CoreError, Image};
use serde_json::{Value, json};

use crate::SceneError;
use crate::render::PinholeView;
use crate::synth::LayoutPlane;

/// `scene.json`'s `layout`: per plane its `id`, `kind`, inward unit `normal`,
/// `offset` (`normal · p = offset`, metres) and `polygon`.
pub(crate) fn layout_json(planes: &[LayoutPlane]) -> Vec<Value> {
    planes
        .iter()
        .enumerate()
        .map(|(i, p)| json!({"id": i, "kind": p.kind.name(), "normal": p.normal, "offset": p.offset_m, "polygon": p.polygon}))
        .collect()
}

/// `camera.json` of a posed camera: intrinsics, size and `world_from_camera`
/// (row-major), the format [`PinholeView::from_json`] reads.
pub(crate) fn camera_json(view: &PinholeView) -> Value {
    let c = &view.camera;
    json!({
        "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "width": c.width, "height": c.height,
        "world_from_camera": to_rows(&view.world_from_camera),
    })
}

/// Millimetres as a 16-bit PNG image (0 = no measurement, also beyond 65.535 m).
pub(crate) fn millimetres(depth_m: &Image<f32>) -> Image<u16> {
    let mm = |z: f32| {
        let v = (z as f64 * 1000.0).round();
        if v > 0.0 && v <= u16::MAX as f64 { v as u16 } else { 0 }
    };
    let data = depth_m.data().iter().map(|&z| mm(z)).collect();
    Image::from_vec(depth_m.width(), depth_m.height(), 1, data).unwrap_or_else(|_| Image::new(1, 1, 1))
}

/// Writes `dir` through `fill`, which writes the files into the folder it is
/// given (a temporary sibling); see the module docs. `what` names the folder
/// in errors.
///
/// # Errors
/// [`SceneError::Core`] with [`CoreError::Io`] when a folder or file cannot be created, written
/// or renamed (nothing is left behind), with [`CoreError::InvalidParameter`] when `dir` exists
/// and is neither empty nor a scene folder, and whatever `fill` returns.
pub(crate) fn write_folder(
    dir: &Path,
    what: &str,
    fill: impl FnOnce(&Path) -> Result<(), SceneError>,
) -> Result<(), SceneError> {
    if dir.exists() && !replaceable(dir) {
        return Err(SceneError::invalid(
            what,
            format!("{} exists and is not a scene folder (no scene.json); pick another or remove it", dir.display()),
        ));
    }
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| CoreError::io(parent, e))?;
    }
    parse3d_core::io::write_dir_atomic(dir, fill)
}

/// Writes `v` as pretty JSON with a final newline, atomically.
pub(crate) fn write_json(v: &Value, path: &Path) -> Result<(), SceneError> {
    let mut text = serde_json::to_string_pretty(v).map_err(|e| CoreError::format(path, "JSON", e.to_string()))?;
    text.push('\n');
    parse3d_core::io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Whether an existing `dir` may be replaced: an empty folder or a scene folder.
fn replaceable(dir: &Path) -> bool {
    dir.is_dir() && (dir.join("scene.json").is_file() || std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none()))
}
