//! `parse3d object` end to end with the closed-form fixtures of parse3d-infer
//! (`completion.onnx`: a dilation of the visible mask; `cloud.onnx`: a sphere of radius 0.5). Skips without
//! ONNX Runtime, except under CI=true.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod runtime;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use parse3d_core::Image;
use parse3d_core::image::save_png;
use parse3d_core::mesh::{load_mesh, read_ply};
use runtime::have_runtime;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../parse3d-infer/tests/fixtures").join(name)
}

fn run(args: &[&OsStr], models: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_parse3d"));
    c.arg("object").args(args);
    match models {
        Some(dir) => c.env("PARSE3D_MODELS", dir),
        None => c.env_remove("PARSE3D_MODELS"),
    };
    c.output().unwrap()
}

/// Runs with the two fixtures as models.
fn run_fixtures(args: &[&OsStr]) -> Output {
    let (c, p) = (fixture("completion.onnx"), fixture("cloud.onnx"));
    let mut all: Vec<&OsStr> = args.to_vec();
    all.extend(["--completion".as_ref(), c.as_os_str(), "--cloud".as_ref(), p.as_os_str()]);
    run(&all, None)
}

/// Writes a 96 x 72 image and the mask of a `w x h` block at (30, 20) into `dir` as `<name>.png` and
/// `masks/<name>.png`.
fn write_pair(dir: &Path, name: &str, w: usize, h: usize) -> (PathBuf, PathBuf) {
    let (iw, ih) = (96, 72);
    let img = Image::from_vec(iw, ih, 3, vec![120u8; iw * ih * 3]).unwrap();
    let mut mask = Image::<u8>::new(iw, ih, 1);
    for y in 20..(20 + h).min(ih) {
        for x in 30..(30 + w).min(iw) {
            mask.data_mut()[y * iw + x] = 255;
        }
    }
    std::fs::create_dir_all(dir.join("images")).unwrap();
    std::fs::create_dir_all(dir.join("masks")).unwrap();
    let (i, m) = (dir.join("images").join(format!("{name}.png")), dir.join("masks").join(format!("{name}.png")));
    save_png(&img, &i).unwrap();
    save_png(&mask, &m).unwrap();
    (i, m)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The repository root.
fn checkout() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Whether every named model is in `root/assets/models`; false (skip) with a message when one is missing, which
/// fails under CI=true.
fn bundled(root: &Path, names: &[&str]) -> bool {
    let missing: Vec<&&str> = names.iter().filter(|n| !root.join("assets/models").join(n).is_file()).collect();
    if missing.is_empty() {
        return true;
    }
    assert!(std::env::var("CI").map(|v| v != "true").unwrap_or(true), "CI=true but {missing:?} are missing");
    eprintln!("skipping: {missing:?} not in assets/models");
    false
}

#[test]
fn one_image_writes_the_four_files() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (img, mask) = write_pair(dir.path(), "chair", 30, 24);
    let out = dir.path().join("out");
    let r = run_fixtures(&[
        img.as_os_str(),
        "--mask".as_ref(),
        mask.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let doc: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let o = &doc["objects"][0];
    assert_eq!((o["raw_points"].as_u64(), o["refined_points"].as_u64()), (Some(4096), Some(2466)));
    assert!(o["complete_mask_pixels"].as_u64().unwrap() > 30 * 24);
    assert!(o["seconds"]["total"].as_f64().unwrap() > 0.0);
    let m = parse3d_core::image::load_gray16(&out.join("complete_mask.png")).unwrap();
    assert_eq!((m.width(), m.height()), (96, 72));
    assert_eq!(read_ply(&out.join("cloud_raw.ply")).unwrap().0.positions.len(), 4096);
    assert_eq!(read_ply(&out.join("cloud.ply")).unwrap().0.positions.len(), 2466);
    assert!(!load_mesh(&out.join("surface.glb")).unwrap().triangles.is_empty());
    // No temporary files are left behind.
    let names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 4, "{names:?}");
    // --no-refine writes the first two only.
    let raw = dir.path().join("raw");
    let r = run_fixtures(&[
        img.as_os_str(),
        "--mask".as_ref(),
        mask.as_os_str(),
        "-o".as_ref(),
        raw.as_os_str(),
        "--no-refine".as_ref(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(
        raw.join("cloud_raw.ply").is_file() && !raw.join("cloud.ply").exists() && !raw.join("surface.glb").exists()
    );
}

#[test]
fn folders_pair_by_name_and_a_bad_pair_is_a_partial_failure() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    write_pair(dir.path(), "a", 20, 20);
    write_pair(dir.path(), "b", 24, 16);
    let (images, masks, out) = (dir.path().join("images"), dir.path().join("masks"), dir.path().join("out"));
    let args = |out: &Path| {
        vec![
            images.clone().into_os_string(),
            "--mask".into(),
            masks.clone().into_os_string(),
            "-o".into(),
            out.as_os_str().to_owned(),
        ]
    };
    let a = args(&out);
    let r = run_fixtures(&a.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert!(r.status.success(), "{}", stderr(&r));
    for n in ["a", "b"] {
        for f in ["complete_mask.png", "cloud_raw.ply", "surface.glb", "cloud.ply"] {
            assert!(out.join(n).join(f).is_file(), "{n}/{f}");
        }
    }
    // An empty mask for c: the others are done, c is reported, exit status 3.
    write_pair(dir.path(), "c", 0, 0);
    let out2 = dir.path().join("out2");
    let a = args(&out2);
    let r = run_fixtures(&a.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert_eq!(r.status.code(), Some(3), "{}", stderr(&r));
    assert!(stderr(&r).contains("c.png") && stderr(&r).contains("empty"), "{}", stderr(&r));
    assert!(out2.join("a/cloud.ply").is_file() && !out2.join("c").exists());
}

#[test]
fn bad_inputs_exit_non_zero_with_one_line() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (img, _) = write_pair(dir.path(), "ok", 20, 20);
    let out = dir.path().join("out");
    let small = dir.path().join("small.png");
    save_png(&Image::<u8>::new(40, 30, 1), &small).unwrap();
    let (_, empty) = write_pair(dir.path(), "empty", 0, 0);
    let (_, full) = write_pair(dir.path(), "full", 96, 72);
    let full_img = dir.path().join("images/full.png");
    let full_mask = Image::from_vec(96, 72, 1, vec![255u8; 96 * 72]).unwrap();
    save_png(&full_mask, &full).unwrap();
    let cases: [(&Path, &Path, &str); 4] = [
        (&img, &small, "visible mask"),
        (&img, &empty, "empty"),
        (&full_img, &full, "covers the whole"),
        (&img, &dir.path().join("none.png"), "none.png"),
    ];
    for (i, m, want) in cases {
        let r = run_fixtures(&[i.as_os_str(), "--mask".as_ref(), m.as_os_str(), "-o".as_ref(), out.as_os_str()]);
        let e = stderr(&r);
        assert_eq!(r.status.code(), Some(1), "{want}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains(want), "{want}: {e}");
    }
    // A model of the other contract, a missing bundled model, a file with a folder.
    let (c, m) = (fixture("cloud.onnx"), fixture("cloud.onnx"));
    let r = run(
        &[
            img.as_os_str(),
            "--mask".as_ref(),
            img.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
            "--completion".as_ref(),
            c.as_os_str(),
            "--cloud".as_ref(),
            m.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.status.code(), Some(1));
    assert!(stderr(&r).contains("silhouette-completion"), "{}", stderr(&r));
    let r =
        run(&[img.as_os_str(), "--mask".as_ref(), img.as_os_str(), "-o".as_ref(), out.as_os_str()], Some(dir.path()));
    assert_eq!(r.status.code(), Some(1));
    assert!(
        stderr(&r).contains("silhouette-completion.onnx") && stderr(&r).contains("PARSE3D_MODELS"),
        "{}",
        stderr(&r)
    );
    let r = run_fixtures(&[
        img.as_os_str(),
        "--mask".as_ref(),
        dir.path().join("masks").as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(stderr(&r).contains("must both be files or both folders"), "{}", stderr(&r));
    assert!(!out.exists());
}

#[test]
fn inspect_names_the_object_contracts() {
    if !have_runtime() {
        return;
    }
    for (name, want) in
        [("completion_mask_logits.onnx", "runs as: silhouette-completion"), ("cloud_rgb.onnx", "runs as: point-cloud")]
    {
        let o = Command::new(env!("CARGO_BIN_EXE_parse3d")).arg("inspect").arg(fixture(name)).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success() && text.contains(want), "{name}: {text}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_parse3d"))
        .arg("inspect")
        .arg(fixture("cloud_wrong_fine.onnx"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("point-cloud: no:") && text.contains("[1, 2048, 3]"), "{text}");
}

#[test]
fn the_bundled_models_run_from_the_checkout() {
    if !have_runtime() {
        return;
    }
    let root = checkout();
    if !bundled(&root, &["silhouette-completion.onnx", "point-cloud.onnx"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (img, mask) = write_pair(dir.path(), "block", 30, 24);
    let out = dir.path().join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_parse3d"))
        .current_dir(&root)
        .env_remove("PARSE3D_MODELS")
        .args(["object".as_ref(), img.as_os_str(), "--mask".as_ref(), mask.as_os_str(), "-o".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    for f in ["complete_mask.png", "cloud_raw.ply", "surface.glb", "cloud.ply"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The complete mask holds every visible pixel.
    let full = parse3d_core::image::load_gray16(&out.join("complete_mask.png")).unwrap();
    let seen = parse3d_core::image::load_gray16(&mask).unwrap();
    assert!(seen.data().iter().zip(full.data()).all(|(&v, &c)| v < 32768 || c >= 32768));
    assert_eq!(read_ply(&out.join("cloud_raw.ply")).unwrap().0.positions.len(), 4096);
}

#[test]
fn the_bundled_mask_only_completion_fills_a_box_with_a_corner_hidden() {
    if !have_runtime() {
        return;
    }
    let root = checkout();
    if !bundled(&root, &["silhouette-completion-mask.onnx"]) {
        return;
    }
    let model = root.join("assets/models/silhouette-completion-mask.onnx");
    // A 120 x 140 box whose lower right 60 x 80 quarter is hidden, on a white image.
    let (w, h) = (320, 240);
    let inside = |x: usize, y: usize| (100..220).contains(&x) && (60..200).contains(&y);
    let hidden = |x: usize, y: usize| (160..220).contains(&x) && (120..200).contains(&y);
    let mut img = Image::from_vec(w, h, 3, vec![255u8; w * h * 3]).unwrap();
    let mut mask = Image::<u8>::new(w, h, 1);
    for y in 0..h {
        for x in 0..w {
            if inside(x, y) {
                img.data_mut()[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[120, 80, 40]);
                if !hidden(x, y) {
                    mask.data_mut()[y * w + x] = 255;
                }
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let (i, m, out) = (dir.path().join("box.png"), dir.path().join("mask.png"), dir.path().join("out"));
    save_png(&img, &i).unwrap();
    save_png(&mask, &m).unwrap();
    let args: [&OsStr; 8] = [
        i.as_ref(),
        "--mask".as_ref(),
        m.as_ref(),
        "--completion".as_ref(),
        model.as_ref(),
        "--no-refine".as_ref(),
        "-o".as_ref(),
        out.as_ref(),
    ];
    let r = Command::new(env!("CARGO_BIN_EXE_parse3d")).current_dir(&root).arg("object").args(args).output().unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    let full = parse3d_core::image::load_gray16(&out.join("complete_mask.png")).unwrap();
    let on = |x: usize, y: usize| full.data()[y * w + x] >= 32768;
    let (mut filled, mut hidden_px, mut outside) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            assert!(mask.data()[y * w + x] == 0 || on(x, y), "a visible pixel ({x}, {y}) was dropped");
            if hidden(x, y) {
                hidden_px += 1;
                filled += usize::from(on(x, y));
            } else if !inside(x, y) && on(x, y) {
                outside += 1;
            }
        }
    }
    // The hidden quarter is mostly restored, and little grows beyond the box.
    assert!(filled * 2 > hidden_px, "{filled} of {hidden_px} hidden pixels restored");
    assert!(outside * 10 < 120 * 140, "{outside} pixels outside the box");
}

#[test]
fn ctrl_c_stops_a_folder_batch_after_the_object_in_hand() {
    if !have_runtime() {
        return;
    }
    const PAIRS: usize = 40;
    let dir = tempfile::tempdir().unwrap();
    for k in 0..PAIRS {
        write_pair(dir.path(), &format!("o{k:02}"), 20 + k % 7, 16 + k % 5);
    }
    let out = dir.path().join("out");
    let (c, p) = (fixture("completion.onnx"), fixture("cloud.onnx"));
    let child = Command::new(env!("CARGO_BIN_EXE_parse3d"))
        .arg("object")
        .arg(dir.path().join("images"))
        .arg("--mask")
        .arg(dir.path().join("masks"))
        .arg("-o")
        .arg(&out)
        .arg("--completion")
        .arg(&c)
        .arg("--cloud")
        .arg(&p)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let folders = || -> Vec<String> {
        std::fs::read_dir(&out)
            .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
            .unwrap_or_default()
    };
    let start = std::time::Instant::now();
    while !folders().iter().any(|n| !n.starts_with('.')) && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap().success());
    let res = child.wait_with_output().unwrap();
    let err = stderr(&res);
    if res.status.success() {
        eprintln!("the batch finished before the signal arrived");
        return;
    }
    assert_eq!(res.status.code(), Some(130), "{err}");
    assert!(err.trim_end().lines().last().unwrap_or_default().contains("interrupted:"), "{err}");
    // Every folder there is whole; fewer than all were written.
    let done: Vec<String> = folders().into_iter().filter(|n| !n.starts_with('.')).collect();
    assert!(!done.is_empty() && done.len() < PAIRS, "{} folders", done.len());
    for n in &done {
        for f in ["complete_mask.png", "cloud_raw.ply", "surface.glb", "cloud.ply"] {
            assert!(out.join(n).join(f).is_file(), "{n}/{f}");
        }
    }
}
