//! Drawing a layout's boundaries on a 1024x512 panorama
//! (`parse3d_layout::overlay::draw_layout`).

use criterion::{Criterion, criterion_group, criterion_main};
use parse3d_core::Image;
use parse3d_layout::Layout;
use parse3d_layout::overlay::{OverlayStyle, draw_layout};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let room =
        match Layout::new(vec![[-2.0, -1.5], [-2.0, 3.0], [1.0, 3.0], [1.0, 1.0], [2.5, 1.0], [2.5, -1.5]], 1.6, 1.2) {
            Ok(r) => r,
            Err(e) => panic!("benchmark layout is valid: {e}"),
        };
    let pano = Image::<u8>::new(1024, 512, 3);
    let style = OverlayStyle::default();
    c.bench_function("overlay_draw_layout_1024x512_6walls", |b| {
        b.iter(|| draw_layout(black_box(&pano), black_box(&room), &style).map(|o| o.width()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
