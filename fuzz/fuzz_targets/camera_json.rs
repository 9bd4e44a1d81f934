//! RGB-D camera files (`parse3d_scene::rgbd::read_camera`): parse3d's camera JSON with an optional pose, or an
//! Open3D `PinholeCameraIntrinsic` JSON.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse3d_scene::rgbd::read_camera(&parse3d_fuzz::input_file("json", data));
});
