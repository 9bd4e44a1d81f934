//! OFF meshes through `parse3d_core::mesh::load_mesh_with_report` (the reader takes a path).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse3d_core::mesh::load_mesh_with_report(&parse3d_fuzz::input_file("off", data));
});
