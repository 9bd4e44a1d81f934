//! A missing or unloadable ONNX Runtime library gives an error with the
//! install hint. This file holds a single test so that no other test of the
//! same process has loaded the runtime first (it is loaded once per process).

use std::path::Path;

use parse3d_infer::{InferError, runtime};

#[test]
fn missing_or_invalid_runtime_library_says_how_to_install() {
    let err = runtime::environment_from(Path::new("/nonexistent-parse3d/libonnxruntime.so.1.32.0")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, InferError::RuntimeNotFound { .. }), "{msg}");
    assert!(msg.contains("pip install \"onnxruntime>=1.31\"") && msg.contains("ORT_DYLIB_PATH"), "{msg}");

    let dir = tempfile::tempdir().unwrap();
    let fake = dir.path().join("libonnxruntime.so.1.32.0");
    std::fs::write(&fake, b"this is not a shared library").unwrap();
    let err = runtime::environment_from(&fake).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, InferError::RuntimeLoad { .. }), "{msg}");
    assert!(msg.contains("libonnxruntime.so.1.32.0") && msg.contains("scripts/setup.sh"), "{msg}");
    assert!(runtime::loaded_path().is_none());
}
