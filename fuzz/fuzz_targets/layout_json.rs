//! parse3d's metric layout JSON (`floor_xy_m`), its projection to corners, and the `.json` corner reader that
//! recognises all three JSON layouts by their fields.
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_layout::formats::{layout_json, read_corners};

fuzz_target!(|data: &[u8]| {
    if let Some(text) = parse3d_fuzz::text(data) {
        if let Ok(layout) = layout_json::parse(text, "fuzz.json") {
            let _ = layout.to_corners(1024, 512);
        }
    }
    let _ = read_corners(&parse3d_fuzz::input_file("json", data), 1024, 512);
});
