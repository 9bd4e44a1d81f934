//! PNG and JPEG through parse3d's image loader: 8-bit RGB (`decode_rgb8`, what `load_rgb8` calls) and 16-bit
//! grey (`load_gray16`, depth maps).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse3d_core::image::decode_rgb8(data, std::path::Path::new("fuzz.png"));
    let _ = parse3d_core::image::load_gray16(&parse3d_fuzz::input_file("png", data));
});
