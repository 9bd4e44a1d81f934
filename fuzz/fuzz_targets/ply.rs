//! PLY meshes, ASCII and binary (both endiannesses), through `parse3d_core::mesh::load_mesh_with_report`, and
//! the point-cloud reader `parse3d_cloud::io::load_points` on the same file (faces optional there).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = parse3d_fuzz::input_file("ply", data);
    let _ = parse3d_core::mesh::load_mesh_with_report(&path);
    let _ = parse3d_cloud::io::load_points(&path);
});
