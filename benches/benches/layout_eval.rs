//! Layout evaluation of one prediction/ground-truth pair (all metrics of
//! `parse3d_layout::evaluate` at 1024x512), and its parts.

use criterion::{Criterion, criterion_group, criterion_main};
use parse3d_layout::metrics::iou::room_ious;
use parse3d_layout::{Layout, evaluate};
use std::hint::black_box;

fn pair() -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let gt = Layout::new(vec![[-2.0, -1.5], [-2.0, 3.0], [1.0, 3.0], [1.0, 1.0], [2.5, 1.0], [2.5, -1.5]], 1.6, 1.2)
        .and_then(|l| l.to_corners(1024, 512));
    let pred = Layout::new(vec![[-2.1, -1.4], [-2.1, 3.1], [1.1, 3.1], [1.1, 0.9], [2.4, 0.9], [2.4, -1.4]], 1.6, 1.25)
        .and_then(|l| l.to_corners(1024, 512));
    match (pred, gt) {
        (Ok(p), Ok(g)) => (p, g),
        _ => panic!("benchmark layouts are valid"),
    }
}

fn bench(c: &mut Criterion) {
    let (pred, gt) = pair();
    c.bench_function("layout_evaluate_1024x512_6walls", |b| {
        b.iter(|| evaluate(black_box(&pred), black_box(&gt), 1024, 512).map(|m| m.iou3d))
    });
    c.bench_function("layout_room_ious_6walls", |b| {
        b.iter(|| room_ious(black_box(&pred), black_box(&gt), 1024, 512).map(|m| m.iou3d))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
