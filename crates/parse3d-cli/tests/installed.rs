//! An installed `parse3d` (`cargo install --path crates/parse3d-cli`) works from any folder: the bundled layout
//! model is embedded in the binary, so `parse3d layout pano.png` needs neither `--model` nor a checkout.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fresh_copy;

use fresh_copy::output_of_fresh_copy;
use std::path::Path;
use std::process::Command;

#[test]
fn a_copy_of_the_program_outside_the_checkout_runs_the_bundled_model() {
    // ONNX Runtime still comes from the onnxruntime wheel; the copy is told where it is, as a user would be.
    let runtime = match parse3d_infer::runtime::find_library() {
        Ok(p) => p,
        Err(e) => {
            assert!(std::env::var("CI").map(|v| v != "true").unwrap_or(true), "CI=true but {e}");
            eprintln!("skipping: {e}");
            return;
        }
    };
    // The program and the panorama each in a folder of their own, with no assets/models above either.
    let root = tempfile::tempdir().unwrap();
    let (bin_dir, work) = (root.path().join("bin"), root.path().join("work"));
    std::fs::create_dir_all(&bin_dir).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    let exe = bin_dir.join("parse3d");
    std::fs::copy(env!("CARGO_BIN_EXE_parse3d"), &exe).unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/samples/room.png");
    std::fs::copy(sample, work.join("pano.png")).unwrap();
    let mut cmd = Command::new(&exe);
    cmd.current_dir(&work)
        .env_remove("PARSE3D_MODELS")
        .env_remove("PARSE3D_ORT_LIB")
        .env_remove("VIRTUAL_ENV")
        .env("ORT_DYLIB_PATH", &runtime)
        .args(["layout", "pano.png", "-o", "out"]);
    let o = output_of_fresh_copy(&mut cmd);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let layout = std::fs::read_to_string(work.join("out/pano/layout.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&layout).unwrap();
    assert!(v["uv"].as_array().is_some_and(|uv| uv.len() >= 8), "{layout}");
}
