//! NumPy `.npy` (`parse3d_core::npy::parse_npy`, what `read_npy` calls) and the region-mask reader of
//! `parse3d scene` on the same file (`parse3d_scene::pipeline::read_regions`: 2-D arrays of whole ids).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse3d_core::npy::parse_npy(data, std::path::Path::new("fuzz.npy"));
    let _ = parse3d_scene::pipeline::read_regions(&parse3d_fuzz::input_file("npy", data), (2, 3));
});
