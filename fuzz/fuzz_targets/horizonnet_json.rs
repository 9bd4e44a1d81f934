//! HorizonNet's layout JSON (`uv`, `z0`, `z1`), then what callers do with it: corner pixels and the camera ratio.
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_layout::formats::horizonnet_json::HorizonNetJson;

fuzz_target!(|data: &[u8]| {
    let Some(text) = parse3d_fuzz::text(data) else { return };
    if let Ok(j) = HorizonNetJson::parse(text, "fuzz.json") {
        let _ = j.corners_px(1024, 512);
        let _ = j.camera_to_ceiling_ratio();
    }
});
