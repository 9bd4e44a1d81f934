//! Whether the tests that run a model can: ONNX Runtime must be found.

/// True when ONNX Runtime can be found; otherwise prints a skip (fails under CI=true).
pub fn have_runtime() -> bool {
    match parse3d_infer::runtime::find_library() {
        Ok(_) => true,
        Err(e) => {
            assert!(std::env::var("CI").map(|v| v != "true").unwrap_or(true), "CI=true but {e}");
            eprintln!("skipping: {e}");
            false
        }
    }
}
