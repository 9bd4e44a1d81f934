//! NumPy `.npy` (`parse3d_core::npy::parse_npy`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse3d_core::npy::parse_npy(data, std::path::Path::new("fuzz.npy"));
});
