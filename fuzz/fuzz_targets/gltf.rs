//! glTF 2.0: binary `.glb` when the input starts with the `glTF` magic, JSON `.gltf` otherwise (external buffer
//! URIs resolve next to the scratch file), through `parse3d_core::mesh::load_mesh_with_report`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let ext = if data.starts_with(b"glTF") { "glb" } else { "gltf" };
    let _ = parse3d_core::mesh::load_mesh_with_report(&parse3d_fuzz::input_file(ext, data));
});
