//! PanoAnnotator / MatterportLayout JSON (`layoutPoints`), then its projection to corner pixels.
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_layout::formats::panoannotator;

fuzz_target!(|data: &[u8]| {
    let Some(text) = parse3d_fuzz::text(data) else { return };
    if let Ok(layout) = panoannotator::parse(text, "fuzz.json") {
        let _ = layout.to_corners(1024, 512);
    }
});
