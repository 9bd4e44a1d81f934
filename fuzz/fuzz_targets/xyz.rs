//! XYZ point text (`parse3d_cloud::io::load_points` on `.xyz`) and the shape reader of the primitive parser on
//! the same file (`parse3d_primitives::input::load_shape`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = parse3d_fuzz::input_file("xyz", data);
    let _ = parse3d_cloud::io::load_points(&path);
    let _ = parse3d_primitives::input::load_shape(&path);
});
