//! `scene.json` ground truth (`parse3d_scene::eval::SceneDescription::from_json`).
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_scene::eval::SceneDescription;

fuzz_target!(|data: &[u8]| {
    let Some(text) = parse3d_fuzz::text(data) else { return };
    let _ = SceneDescription::from_json(text, std::path::Path::new("fuzz/scene.json"));
});
