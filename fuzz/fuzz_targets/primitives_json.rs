//! Cuboid abstractions `primitives.json` (`parse3d_primitives::output::read_cuboids`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some(text) = parse3d_fuzz::text(data) else { return };
    let _ = parse3d_primitives::output::read_cuboids(text, "fuzz.json");
});
