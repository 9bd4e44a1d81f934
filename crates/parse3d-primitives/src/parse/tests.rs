use parse3d_furniture::{FurnitureClass, generate};

use super::*;
use crate::input::points_from_mesh;
use crate::metrics::iou;

fn slab_points() -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for i in 0..30 {
        for j in 0..30 {
            for k in 0..3 {
                pts.push([i as f32 * 0.02, j as f32 * 0.02, k as f32 * 0.02]);
            }
        }
    }
    for i in 0..30 {
        for j in 0..3 {
            for k in 0..30 {
                pts.push([i as f32 * 0.02, 0.6 + j as f32 * 0.02, k as f32 * 0.02]);
            }
        }
    }
    pts
}

#[test]
fn two_slabs_are_explained_by_boxes_inside_them() {
    let pts = slab_points();
    let r = parse(&pts, &ParseParams::default()).unwrap();
    assert!((2..=12).contains(&r.primitives.len()), "{}", r.primitives.len());
    assert!(r.coverage > 0.85, "{}", r.coverage);
    let two = [
        Cuboid::axis_aligned([-0.03, -0.03, -0.03], [0.62, 0.62, 0.07]).unwrap(),
        Cuboid::axis_aligned([-0.03, 0.57, -0.03], [0.62, 0.67, 0.62]).unwrap(),
    ];
    for p in &r.primitives {
        assert!(p.cuboid.corners().iter().all(|&c| two.iter().any(|s| s.contains(c, 0.0))), "{:?}", p.cuboid);
    }
    assert_eq!(r.assignment.len(), pts.len());
    let explained = r.assignment.iter().filter(|a| a.is_some()).count();
    assert_eq!(explained, r.primitives.iter().map(|p| p.points).sum::<usize>());
}

#[test]
fn parsing_is_deterministic_per_seed() {
    let pts = slab_points();
    let p = ParseParams { seed: 7, max_primitives: 3, ..ParseParams::default() };
    let a = parse(&pts, &p).unwrap();
    let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| parse(&pts, &p).unwrap());
    assert_eq!(a, b);
}

#[test]
fn bad_settings_and_clouds_are_typed_errors() {
    let pts = slab_points();
    for p in [
        ParseParams { max_primitives: 0, ..ParseParams::default() },
        ParseParams { initialisations: 0, ..ParseParams::default() },
        ParseParams { coverage: 1.5, ..ParseParams::default() },
        ParseParams { sigmas: [2.0, f64::NAN], ..ParseParams::default() },
    ] {
        assert!(matches!(parse(&pts, &p), Err(PrimitivesError::Core(_))));
    }
    assert!(matches!(parse(&[], &ParseParams::default()), Err(PrimitivesError::Cloud(_))));
    assert!(matches!(parse(&[[0.0; 3]], &ParseParams::default()), Err(PrimitivesError::TooFewPoints { .. })));
    assert!(parse(&[[0.0; 3], [f32::NAN; 3]], &ParseParams::default()).is_err());
}

#[test]
fn a_procedural_table_is_recovered() {
    let table = generate(FurnitureClass::Table, 3);
    let mesh = table.mesh();
    let shape = points_from_mesh(&mesh).unwrap();
    let r = parse(&shape.points, &ParseParams::default()).unwrap();
    let cuboids: Vec<Cuboid> = r.primitives.iter().map(|p| p.cuboid).collect();
    let score = iou(&cuboids, &mesh).unwrap();
    assert!(score > 0.35, "IoU {score}, {} primitives for {} parts", cuboids.len(), table.parts.len());
    assert!(r.symmetry.is_some_and(|s| s.axis == 0 || s.axis == 1));
}

#[test]
fn the_thin_boards_of_a_procedural_shelf_are_found() {
    // Side boards under a voxel thick: random starts alone stopped this parse
    // at 47 % coverage with neither side found.
    let shelf = generate(FurnitureClass::Shelf, 1000);
    let mesh = shelf.mesh();
    let shape = points_from_mesh(&mesh).unwrap();
    let r = parse(&shape.points, &ParseParams { max_primitives: 24, ..ParseParams::default() }).unwrap();
    assert!(r.coverage > 0.9, "coverage {}", r.coverage);
    // A side is found when a thin upright box stands on it, over at least
    // 40 % of its height (axis-aligned boxes: the shelf's axes are the grid's).
    let (lo, hi) = shelf.bounds();
    let width = hi[0] - lo[0];
    for side in shelf.parts.iter().filter(|p| p.kind == parse3d_furniture::PartKind::Side) {
        let (c, size) = (side.cuboid.centre, side.cuboid.size);
        let found = r.primitives.iter().any(|p| {
            let along = p.cuboid.axis(2)[2].abs() > 0.99;
            (p.cuboid.centre[0] - c[0]).abs() < 0.05 * width
                && p.cuboid.size[0] < 0.1 * width
                && along
                && p.cuboid.size[2] > 0.4 * size[2]
        });
        assert!(found, "no primitive on the side board at {c:?}");
    }
}
