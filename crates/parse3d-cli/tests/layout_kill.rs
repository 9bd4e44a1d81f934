//! Crash safety of `parse3d layout` batches: the run is killed with SIGKILL at random moments, 20 times, each time
//! resumed with `--skip-existing`. After every kill each output folder present must be complete and identical to
//! the one an uninterrupted run writes, and the last resumed run must finish the batch with the same outputs.
//! Leftovers of a killed write are hidden `.<name>.partial-*` siblings, never an output folder; the next run
//! clears them. Ctrl-C (SIGINT) stops cleanly with a summary and exit status 130.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod runtime;

use runtime::have_runtime;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use parse3d_core::image::save_png;
use parse3d_pano::synth::{SynthOptions, generate};

const IMAGES: u64 = 30;

/// Writes the 30 synthetic panoramas (small, so that the batch spends its time in the pipeline's stages).
fn write_inputs(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let opts = SynthOptions { width: 256, furniture: 2, max_tilt_deg: 5.0, ..SynthOptions::default() };
    for seed in 0..IMAGES {
        let room = generate(seed, &opts).unwrap();
        save_png(&room.image, &dir.join(format!("pano_{seed:02}.png"))).unwrap();
    }
}

fn layout(inputs: &Path, out: &Path, skip_existing: bool) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_parse3d"));
    cmd.arg("layout").arg(inputs).arg("-o").arg(out).arg("--workers").arg("2");
    if skip_existing {
        cmd.arg("--skip-existing");
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    cmd
}

/// Every file of every visible output folder, by `folder/file`.
fn outputs(out: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(out) else { return files };
    for folder in entries.map(|e| e.unwrap().path()) {
        let name = folder.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        assert!(folder.is_dir(), "{name} is not a folder");
        collect(&folder, &name, &mut files);
    }
    files
}

fn collect(dir: &Path, prefix: &str, files: &mut BTreeMap<String, Vec<u8>>) {
    for path in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()) {
        let key = format!("{prefix}/{}", path.file_name().unwrap().to_string_lossy());
        if path.is_dir() {
            collect(&path, &key, files);
        } else {
            files.insert(key, std::fs::read(&path).unwrap());
        }
    }
}

/// The folders of `files` (the part of each key before its first `/`).
fn folders(files: &BTreeMap<String, Vec<u8>>) -> Vec<String> {
    let mut f: Vec<String> = files.keys().map(|k| k.split('/').next().unwrap().to_string()).collect();
    f.dedup();
    f
}

/// Each folder present in `out` holds exactly the reference's files of that folder, byte for byte.
fn assert_complete(out: &Path, reference: &BTreeMap<String, Vec<u8>>, when: &str) -> usize {
    let got = outputs(out);
    let present = folders(&got);
    for folder in &present {
        let want: Vec<(&String, &Vec<u8>)> = reference.range(format!("{folder}/")..format!("{folder}0")).collect();
        let have: Vec<(&String, &Vec<u8>)> = got.range(format!("{folder}/")..format!("{folder}0")).collect();
        assert!(!want.is_empty(), "{when}: {folder} is not an output of the batch");
        let names = |v: &[(&String, &Vec<u8>)]| v.iter().map(|(k, _)| (*k).clone()).collect::<Vec<_>>();
        assert_eq!(names(&have), names(&want), "{when}: {folder} is incomplete");
        for ((k, a), (_, b)) in have.iter().zip(&want) {
            assert!(same_output(k, a, b), "{when}: {k} differs from the uninterrupted run's");
        }
    }
    present.len()
}

/// Whether two versions of output file `key` agree: byte for byte, except the stage timings of `align.json`.
fn same_output(key: &str, a: &[u8], b: &[u8]) -> bool {
    if !key.ends_with("/align.json") {
        return a == b;
    }
    let untimed = |bytes: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        v.as_object_mut().unwrap().remove("timings_s");
        v
    };
    untimed(a) == untimed(b)
}

/// A small deterministic generator of kill delays.
struct Delays(u64);

impl Delays {
    fn next_ms(&mut self, max: u64) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % max
    }
}

fn kill_after(mut child: Child, ms: u64) {
    std::thread::sleep(Duration::from_millis(ms));
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn killed_batches_leave_only_complete_folders_and_resume_to_the_same_outputs() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    write_inputs(&inputs);
    let reference_dir = dir.path().join("reference");
    let start = std::time::Instant::now();
    let status = layout(&inputs, &reference_dir, false).status().unwrap();
    assert!(status.success());
    let full_ms = start.elapsed().as_millis() as u64;
    let reference = outputs(&reference_dir);
    assert_eq!(folders(&reference).len(), IMAGES as usize);

    let out = dir.path().join("out");
    let mut delays = Delays(0x5EED);
    let mut progress = Vec::new();
    for kill in 0..20 {
        // Kills during start-up and mid-batch, up to a sixth of a whole run, so that the batch ends over the kills.
        let ms = 20 + delays.next_ms(full_ms / 6 + 1);
        kill_after(layout(&inputs, &out, true).spawn().unwrap(), ms);
        progress.push(assert_complete(&out, &reference, &format!("after kill {kill} at {ms} ms")));
    }
    eprintln!("complete folders after each of the 20 kills: {progress:?} (a whole run: {full_ms} ms)");
    let finish = layout(&inputs, &out, true).output().unwrap();
    assert!(finish.status.success(), "{}", String::from_utf8_lossy(&finish.stderr));
    assert_eq!(assert_complete(&out, &reference, "after the resumed run"), IMAGES as usize);
    let hidden: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "leftovers after the resumed run: {hidden:?}");
}

#[test]
fn ctrl_c_stops_after_the_images_in_hand_with_a_summary() {
    if !have_runtime() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    write_inputs(&inputs);
    let out = dir.path().join("out");
    let child = layout(&inputs, &out, false).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let sent = Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap();
    assert!(sent.success());
    let res = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    let last = err.trim_end().lines().last().unwrap_or_default().to_string();
    if res.status.success() {
        // The batch finished before the signal arrived; nothing to check but that.
        eprintln!("the batch finished within 1.5 s: {last}");
        return;
    }
    assert_eq!(res.status.code(), Some(130), "{err}");
    assert!(last.contains("interrupted:") && last.contains("--skip-existing"), "{last}");
    let done = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| !e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
        .count();
    assert!(done < IMAGES as usize, "{done} folders after Ctrl-C");
    let finish = layout(&inputs, &out, true).output().unwrap();
    assert!(finish.status.success(), "{}", String::from_utf8_lossy(&finish.stderr));
    assert_eq!(outputs(&out).keys().filter(|k| k.ends_with("/layout.json")).count(), IMAGES as usize);
}
