//! Shared helpers of the parse3d fuzz targets (see `fuzz/README.md`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A temporary folder of this fuzzing process (statics are not dropped, so it stays in the system temp folder).
fn scratch() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::Builder::new().prefix("parse3d-fuzz-").tempdir().expect("a temporary folder")).path()
}

/// Writes `bytes` to `input.<ext>` in this process's scratch folder (for readers that only take a path) and
/// returns the path; each call replaces the previous input.
pub fn input_file(ext: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch().join(format!("input.{ext}"));
    std::fs::write(&path, bytes).expect("the scratch folder is writable");
    path
}

/// The bytes as text, for readers that take `&str` (their file readers refuse non-UTF-8 before parsing).
pub fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}
