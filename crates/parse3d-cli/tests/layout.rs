//! `parse3d layout` and `parse3d inspect` end to end with the ONNX fixtures of
//! parse3d-infer (and, when present, the real panoramas of ../shared/data).

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fresh_copy;
mod runtime;

use fresh_copy::output_of_fresh_copy;
use runtime::have_runtime;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use parse3d_core::Image;
use parse3d_core::image::save_png;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../parse3d-infer/tests/fixtures").join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A 2:1 test panorama with horizontal bands (not a real room).
fn write_pano(path: &Path, w: usize, h: usize) {
    let mut data = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let v = if y < h / 3 {
                200
            } else if y > 2 * h / 3 {
                60
            } else {
                120 + (x * 50 / w) as u8
            };
            data[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[v, v, v]);
        }
    }
    save_png(&Image::from_vec(w, h, 3, data).unwrap(), path).unwrap();
}

#[test]
fn inspect_reports_io_metadata_and_contracts() {
    if !have_runtime() {
        return;
    }
    let o = bin().arg("inspect").arg(fixture("horizonnet_export.onnx")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("input: float32 [batch, 3, 512, 1024]"), "{out}");
    assert!(out.contains("bon: float32 [batch, 2, 1024]"), "{out}");
    assert!(out.contains("layout-1d: fits"), "{out}");
    assert!(out.contains("runs as: layout-1d"), "{out}");

    let o = bin().arg("inspect").arg(fixture("wrong_shape.onnx")).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("parse3d.contract = layout-1d"), "{out}");
    assert!(out.contains("expected shape [1, 3, 512, 1024]") && out.contains("found [1, 3, 256, 512]"), "{out}");
    assert!(out.contains("runs as: none"), "{out}");
}

#[test]
fn layout_writes_each_image_folder_and_keeps_going_past_bad_files() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("room.png");
    write_pano(&good, 512, 256);
    let bad = dir.path().join("broken.png");
    std::fs::write(&bad, b"\x89PNG not really").unwrap();
    let out = dir.path().join("out");
    let o = bin()
        .args(["layout", "--no-align", "--save-raw", "--contract", "layout-1d", "--mode", "cuboid"])
        .arg("--model")
        .arg(fixture("horizonnet_export.onnx"))
        .arg(&good)
        .arg(&bad)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = stderr(&o);
    // A batch that partly failed: status 3, one line for the bad file (its path once) and one summary.
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("broken.png") && err.contains("1 of 2 images failed"), "{err}");
    let bad_lines: Vec<&str> = err.lines().filter(|l| l.contains("broken.png")).collect();
    assert_eq!(bad_lines.len(), 1, "{err}");
    assert_eq!(bad_lines[0].matches("broken.png").count(), 1, "{err}");
    assert_eq!(err.trim_end().lines().count(), 2, "{err}");
    let room = out.join("room");
    for f in ["aligned.png", "raw/bon.npy", "raw/cor.npy", "boundary.npy", "corner.npy"] {
        assert!(room.join(f).is_file(), "{f} missing; {err}");
    }
    let bon = parse3d_core::npy::read_npy(&room.join("raw/bon.npy")).unwrap();
    assert_eq!(bon.shape, vec![1, 2, 1024]);
    let aligned = parse3d_core::image::load_rgb8(&room.join("aligned.png")).unwrap();
    assert_eq!((aligned.width(), aligned.height()), (512, 256));
    assert!(!out.join("broken").join("aligned.png").exists());
    check_room_files(&room, false);
    // Without alignment the level layout is the fitted one.
    assert_eq!(
        std::fs::read(room.join("layout_level.json")).unwrap(),
        std::fs::read(room.join("layout.json")).unwrap()
    );
    assert!(!room.join("level.png").exists());
}

#[test]
fn every_image_failing_leaves_no_folder_and_says_so_once() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    std::fs::write(&a, b"\x89PNG not really").unwrap();
    write_pano(&b, 64, 48);
    for (inputs, lines) in [(vec![&a], 1), (vec![&a, &b], 3)] {
        let out = dir.path().join("out");
        let o = bin()
            .arg("layout")
            .arg("--model")
            .arg(fixture("layout1d.onnx"))
            .args(&inputs)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(!err.contains("written to") && !out.exists(), "{err}");
        // One line per failed image (and, for several, one summary).
        assert_eq!(err.trim_end().lines().count(), lines, "{err}");
        assert_eq!(err.matches("a.png").count(), 1, "{err}");
        if lines == 3 {
            assert!(err.contains("all 2 images failed"), "{err}");
            // The size rule in words, not as a "shape".
            assert!(
                err.contains("64 x 48 is not an equirectangular panorama") && !err.contains("expected shape"),
                "{err}"
            );
        }
    }
}

#[test]
fn a_missing_model_is_one_line_without_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let pano = dir.path().join("p.png");
    write_pano(&pano, 64, 32);
    let mut cmd = bin();
    cmd.arg("layout").arg("--model").arg(dir.path().join("nope.onnx")).arg(&pano).arg("-o").arg(dir.path().join("o"));
    let o = cmd.output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("nope.onnx") && err.matches("No such file or directory").count() == 1, "{err}");
    assert!(!dir.path().join("o").exists(), "{err}");
}

#[test]
fn duplicate_stems_say_which_input_went_where() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for sub in ["a", "b"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        write_pano(&dir.path().join(sub).join("x.png"), 512, 256);
    }
    let out = dir.path().join("out");
    let o = bin()
        .args(["layout", "--no-align", "--contract", "layout-1d", "--mode", "cuboid", "--model"])
        .arg(fixture("horizonnet_export.onnx"))
        .arg(dir.path().join("a/x.png"))
        .arg(dir.path().join("b/x.png"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let note = format!("{} -> {}", dir.path().join("b/x.png").display(), out.join("x-2").display());
    assert!(
        err.contains(&note)
            && err.contains(&format!("{} -> {}", dir.path().join("a/x.png").display(), out.join("x").display())),
        "{err}"
    );
    assert!(out.join("x-2/layout.json").is_file() && out.join("x/layout.json").is_file());
}

/// The 3D IoU (percent) that `eval-layout PRED GT [extra]` reports.
fn iou3d(pred: &Path, gt: &Path, extra: &[&str]) -> f64 {
    let o = bin().arg("eval-layout").arg(pred).arg(gt).args(extra).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["mean"]["iou3d"].as_f64().unwrap()
}

#[test]
fn the_sample_scores_against_its_own_label_and_its_raw_outputs_refit_the_same_room() {
    if !have_runtime() {
        return;
    }
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/samples");
    let gt = samples.join("room_label_cor.txt");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o =
        bin().arg("layout").arg(samples.join("room.png")).args(["--save-raw", "--json"]).arg("-o").arg(&out).output();
    let o = o.unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let room = out.join("room");
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let level_json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(room.join("layout_level.json")).unwrap()).unwrap();
    let image = &printed["images"][0];
    assert_eq!(image["walls"], level_json["floor_xy_m"].as_array().unwrap().len(), "{printed}");
    assert_eq!(image["floor_area_m2"], level_json["floor_area_m2"], "{printed}");
    assert!(image["tilt_deg"].as_f64().unwrap() > 5.0 && printed["failed"] == 0, "{printed}");
    // The label is in the level frame: the output folder, the result folder and layout_level.json score alike.
    let level = iou3d(&out, &gt, &[]);
    assert!(level >= 90.0, "level-frame 3D IoU {level}");
    assert_eq!(iou3d(&room, &gt, &[]), level);
    assert_eq!(iou3d(&room.join("layout_level.json"), &gt, &[]), level);
    // The aligned layout against the level label is another frame (the sample is yawed and tilted by 8°).
    let aligned = iou3d(&out, &gt, &["--gt-frame", "aligned"]);
    eprintln!("sample 3D IoU: level frame {level:.2}, layout.json against the level label {aligned:.2}");
    assert!(aligned < level - 5.0, "aligned {aligned} vs level {level}");
    assert!(room.join("level.png").is_file());
    let align: serde_json::Value = serde_json::from_slice(&std::fs::read(room.join("align.json")).unwrap()).unwrap();
    assert!(align["tilt_deg"].as_f64().unwrap() > 5.0 && align["level_from_input"].is_array(), "{align}");

    // layout-fit on the --save-raw files gives layout.json again: checked outputs, and raw logits.
    let fitted = std::fs::read_to_string(room.join("layout.json")).unwrap();
    let want: serde_json::Value = serde_json::from_str(&fitted).unwrap();
    for (bon, cor, extra) in
        [("boundary.npy", "corner.npy", None), ("raw/boundary.npy", "raw/corner.npy", Some("--cor-logits"))]
    {
        let refit = dir.path().join("refit");
        let o = bin()
            .arg("layout-fit")
            .arg("--bon")
            .arg(room.join(bon))
            .arg("--cor")
            .arg(room.join(cor))
            .args(extra)
            .arg("-o")
            .arg(&refit)
            .output()
            .unwrap();
        assert!(o.status.success(), "{bon}: {}", stderr(&o));
        let got: serde_json::Value =
            serde_json::from_slice(&std::fs::read(refit.join("layout.json")).unwrap()).unwrap();
        assert_eq!(got, want, "{bon}");
    }
}

/// Checks `layout.glb` (glTF binary magic), `overlay.png` (decodes at the
/// panorama's size) and, when alignment ran, `align.json` (a 3x3 rotation).
fn check_room_files(room: &Path, aligned: bool) {
    let pano = parse3d_core::image::load_rgb8(&room.join("aligned.png")).unwrap();
    let glb = std::fs::read(room.join("layout.glb")).unwrap();
    assert!(glb.len() > 20 && &glb[..4] == b"glTF", "layout.glb is not glb");
    let declared = u32::from_le_bytes([glb[8], glb[9], glb[10], glb[11]]) as usize;
    assert_eq!(declared, glb.len(), "glb header length");
    let overlay = parse3d_core::image::load_rgb8(&room.join("overlay.png")).unwrap();
    assert_eq!((overlay.width(), overlay.height()), (pano.width(), pano.height()));
    assert_ne!(overlay.data(), pano.data(), "overlay draws nothing");
    let align = room.join("align.json");
    assert_eq!(align.is_file(), aligned, "align.json presence");
    if aligned {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&align).unwrap()).unwrap();
        let rows = v["aligned_from_input"].as_array().expect("aligned_from_input array");
        assert_eq!(rows.len(), 3);
        let m: Vec<Vec<f64>> =
            rows.iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect();
        // Orthonormal rows: R R^T = I.
        for i in 0..3 {
            assert_eq!(m[i].len(), 3);
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9, "rotation {m:?}");
            }
        }
        assert_eq!(v["vanishing_points"].as_array().map(|a| a.len()), Some(3));
    }
}

#[test]
fn non_equirect_image_explains_the_size_rule() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let photo = dir.path().join("photo.png");
    write_pano(&photo, 64, 48);
    for extra in [&["--no-align"][..], &[][..]] {
        let o = bin()
            .arg("layout")
            .args(extra)
            .arg("--model")
            .arg(fixture("layout1d.onnx"))
            .arg(&photo)
            .arg("-o")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("64 x 48") && err.contains("width = 2 x height"), "{err}");
    }
}

#[test]
fn unwritable_output_folder_fails_before_running() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let pano = dir.path().join("p.png");
    write_pano(&pano, 64, 32);
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let o = bin()
        .arg("layout")
        .arg("--model")
        .arg(fixture("layout1d.onnx"))
        .arg(&pano)
        .arg("-o")
        .arg(blocker.join("sub"))
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.starts_with("parse3d: error:") && err.contains("output folder"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn missing_runtime_and_missing_model_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .env("ORT_DYLIB_PATH", "/nonexistent-parse3d/libonnxruntime.so")
        .arg("inspect")
        .arg(fixture("layout1d.onnx"))
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("pip install") && err.contains("ORT_DYLIB_PATH"), "{err}");

    // A copy of the program outside the checkout, run outside it, finds no bundled model and says what to do.
    let pano = dir.path().join("p.png");
    write_pano(&pano, 64, 32);
    let exe = dir.path().join("parse3d");
    std::fs::copy(env!("CARGO_BIN_EXE_parse3d"), &exe).unwrap();
    let mut cmd = Command::new(&exe);
    cmd.current_dir(dir.path())
        .env("PARSE3D_MODELS", dir.path())
        .arg("layout")
        .arg(&pano)
        .arg("-o")
        .arg(dir.path().join("o"));
    let o = output_of_fresh_copy(&mut cmd);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("was not found") && err.contains("PARSE3D_MODELS") && err.contains("--model"), "{err}");
}

#[test]
fn the_bundled_model_runs_without_a_model_flag() {
    if !have_runtime() {
        return;
    }
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/samples/room.png");
    let dir = tempfile::tempdir().unwrap();
    let o = bin().arg("layout").arg(&sample).arg("-o").arg(dir.path()).output().unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let room = dir.path().join("room");
    let layout = std::fs::read_to_string(room.join("layout.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&layout).unwrap();
    let uv = v["uv"].as_array().expect("uv");
    assert!(uv.len() >= 8 && uv.len().is_multiple_of(2), "{layout}");
    assert!(v["z0"].as_f64().unwrap() > 0.0 && v["z1"].as_f64().unwrap() < 0.0, "{layout}");
    check_room_files(&room, true);
}

#[test]
fn real_panorama_runs_end_to_end() {
    if !have_runtime() {
        return;
    }
    let Some(img_dir) = parse3d_core::testdata::shared_data("layout/panocontext/img") else { return };
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["layout", "--flip-tta", "--model"])
        .arg(fixture("horizonnet_export.onnx"))
        .args(["--contract", "layout-1d"])
        .arg(img_dir.join("pano_aaztihqxgckbtu.jpg"))
        .arg("-o")
        .arg(dir.path())
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let aligned = parse3d_core::image::load_rgb8(&dir.path().join("pano_aaztihqxgckbtu/aligned.png")).unwrap();
    assert_eq!((aligned.width(), aligned.height()), (1024, 512));
    let layout = std::fs::read_to_string(dir.path().join("pano_aaztihqxgckbtu/layout.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&layout).unwrap();
    assert!(v["uv"].as_array().is_some_and(|uv| uv.len() >= 8), "{layout}");
    assert!(v["floor_xy_m"].as_array().is_some_and(|f| f.len() >= 4), "{layout}");
    check_room_files(&dir.path().join("pano_aaztihqxgckbtu"), true);
}
