//! RGB-D depth and colour files (`parse3d_scene::rgbd`): the first byte picks the container and encoding, the
//! rest is the file: NYU disparity PGM (little-endian), big-endian 16-bit PGM, 16-bit PNG, or a colour PPM.
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_scene::rgbd::{DepthEncoding, read_color, read_depth};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, file)) = data.split_first() else { return };
    let _ = match pick % 4 {
        0 => read_depth(&parse3d_fuzz::input_file("pgm", file), DepthEncoding::NyuDisparity).map(drop),
        1 => read_depth(&parse3d_fuzz::input_file("pgm", file), DepthEncoding::Tum).map(drop),
        2 => read_depth(&parse3d_fuzz::input_file("png", file), DepthEncoding::SunRgbd).map(drop),
        _ => read_color(&parse3d_fuzz::input_file("ppm", file)).map(drop),
    };
});
