//! Procedural furniture `parts.json` (`parse3d_furniture::Furniture::from_json`), then its mesh.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some(text) = parse3d_fuzz::text(data) else { return };
    if let Ok(f) = parse3d_furniture::Furniture::from_json(text, "fuzz.json") {
        let _ = f.mesh();
    }
});
