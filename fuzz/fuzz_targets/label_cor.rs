//! label_cor corner text (`parse3d_layout::formats::label_cor`), then the corner reader's dispatch on `.txt`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use parse3d_layout::formats::{label_cor, read_corners};

fuzz_target!(|data: &[u8]| {
    if let Some(text) = parse3d_fuzz::text(data) {
        let _ = label_cor::parse(text, "fuzz.txt");
    }
    let _ = read_corners(&parse3d_fuzz::input_file("txt", data), 1024, 512);
});
