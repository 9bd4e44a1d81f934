//! Cuboid parsing: one evaluation of the Gaussian-field energy and its
//! gradient (the kd-tree field against the voxel field, exact and merged,
//! at both of the parser's kernel widths) and the parse of a procedural chair,
//! with and without the face expansion.
//! Run: `cargo bench -p parse3d-benches --bench primitives`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use parse3d_furniture::{FurnitureClass, generate};
use parse3d_primitives::field::{BoxParams, Field, Scratch, merge_for};
use parse3d_primitives::grid::ShapeGrid;
use parse3d_primitives::input::points_from_mesh;
use parse3d_primitives::{ParseParams, parse};

/// The solid voxels of procedural chair 1000, the parser's input.
fn chair_points() -> Vec<[f32; 3]> {
    let mesh = generate(FurnitureClass::Chair, 1000).mesh();
    points_from_mesh(&mesh).map(|s| s.points).unwrap_or_default()
}

fn bench_primitives(c: &mut Criterion) {
    let points = chair_points();
    let Ok(grid) = ShapeGrid::new(&points, ParseParams::default().resolution, false) else { return };
    let centre: [f64; 3] = std::array::from_fn(|a| grid.dims[a] as f64 / 2.0);
    // A box over the middle of the chair, a little turned.
    let boxp = BoxParams::from_half_sizes([6.0, 4.0, 3.0], centre, [0.1, -0.2, 0.3]);
    let mut g = c.benchmark_group("primitives_field_energy");
    g.sample_size(30).measurement_time(Duration::from_secs(2));
    for sigma in [2.0, 0.5] {
        let (Ok(tree), Ok(labels)) = (Field::new(&grid.positive, &grid.negative, sigma), grid.labels(|_| true)) else {
            return;
        };
        let (Ok(voxels), Ok(merged)) =
            (Field::on_voxels(&labels, sigma, 1), Field::on_voxels(&labels, sigma, merge_for(sigma)))
        else {
            return;
        };
        let mut scratch = Scratch::default();
        g.bench_with_input(BenchmarkId::new("kd_tree", sigma), &sigma, |b, _| {
            b.iter(|| black_box(tree.energy_and_gradient(black_box(&boxp), &mut scratch)))
        });
        g.bench_with_input(BenchmarkId::new("voxels", sigma), &sigma, |b, _| {
            b.iter(|| black_box(voxels.energy_and_gradient(black_box(&boxp), &mut scratch)))
        });
        if merge_for(sigma) > 1 {
            g.bench_with_input(BenchmarkId::new("voxels_merged", sigma), &sigma, |b, _| {
                b.iter(|| black_box(merged.energy_and_gradient(black_box(&boxp), &mut scratch)))
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("primitives_parse");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("procedural_chair_1000", |b| {
        b.iter(|| parse(black_box(&points), &ParseParams::default()).map(|r| r.primitives.len()).unwrap_or(0))
    });
    // The same without the face expansion (`parse::expand`): what that step costs.
    let no_expansion = ParseParams { expand_faces: false, ..ParseParams::default() };
    g.bench_function("procedural_chair_1000_without_face_expansion", |b| {
        b.iter(|| parse(black_box(&points), &no_expansion).map(|r| r.primitives.len()).unwrap_or(0))
    });
    g.finish();
}

criterion_group!(benches, bench_primitives);
criterion_main!(benches);
