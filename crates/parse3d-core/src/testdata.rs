//! Locating the real data in `../shared/data` for regression tests and benchmarks.
//!
//! The folder sits beside the repository root. Tests call [`shared_data`]:
//! when the folder is absent it prints a skip message and returns `None`,
//! except under `CI=true`, where a missing folder is a failure (panic), so CI
//! can never pass by skipping. `PARSE3D_SHARED_DATA` overrides the location.

use std::path::PathBuf;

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
