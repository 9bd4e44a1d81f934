//! Helpers shared by the tests that run models through ONNX Runtime.

use std::path::{Path, PathBuf};

use parse3d_infer::runtime;

/// The committed fixture `name` of `tests/fixtures`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// True when ONNX Runtime can be loaded; otherwise prints a skip (fails under CI=true).
pub fn have_runtime() -> bool {
    match runtime::environment() {
        Ok(_) => true,
        Err(e) => {
            assert!(std::env::var("CI").map(|v| v != "true").unwrap_or(true), "CI=true but {e}");
            eprintln!("skipping: {e}");
            false
        }
    }
}
