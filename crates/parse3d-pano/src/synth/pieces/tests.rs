use super::*;
use crate::synth::scene::{Scene, Surface};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

fn l_room() -> Vec<[f64; 2]> {
    vec![[-2.5, -2.5], [4.0, -2.5], [4.0, 1.0], [1.0, 1.0], [1.0, 3.5], [-2.5, 3.5]]
}

#[test]
fn pieces_fit_the_room_stand_on_the_floor_and_keep_apart() {
    let poly = l_room();
    let scene = Scene::new(poly.clone(), Vec::new(), 1.5, 1.2);
    let mut classes = std::collections::BTreeSet::new();
    let mut free = 0;
    for seed in 0..60 {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let (boxes, pieces) = place(&mut rng, &poly, &scene.walls, 6, -1.5, 1.2);
        assert_eq!(boxes.len(), pieces.len());
        assert!(boxes.len() <= 6);
        for (i, (b, parts)) in boxes.iter().zip(&pieces).enumerate() {
            classes.insert(format!("{:?}", b.kind));
            assert!(fits(b, &poly) && clear_of_camera(b, 0.6), "{b:?}");
            assert!((b.min[2] + 1.5).abs() < 1e-9 && b.max[2] < 1.2, "on the floor, under the ceiling: {b:?}");
            assert!(!parts.is_empty());
            for p in parts {
                let (lo, hi) = p.cuboid.aabb();
                assert!((0..3).all(|k| lo[k] >= b.min[k] - 1e-9 && hi[k] <= b.max[k] + 1e-9));
            }
            for o in &boxes[i + 1..] {
                assert!(apart(b, o, 0.0), "{b:?} {o:?}");
            }
            let near_wall = scene.walls.iter().any(|w| {
                let c = 1 - w.axis;
                let gap = if w.normal[c] > 0.0 { b.min[c] - w.c } else { w.c - b.max[c] };
                gap.abs() < 0.05 && b.max[w.axis] > w.lo && b.min[w.axis] < w.hi
            });
            free += usize::from(!near_wall);
        }
    }
    assert!(classes.len() >= 7, "most classes appear: {classes:?}");
    assert!(free > 10, "some pieces stand free of the walls ({free})");
}

#[test]
fn rays_pass_between_the_legs_of_a_table() {
    let poly = l_room();
    let mut scene = Scene::new(poly.clone(), Vec::new(), 1.5, 1.2);
    let table = generate(FurnitureClass::Table, 5);
    let mut out: Placed = (Vec::new(), Vec::new());
    assert!(try_add(&mut out, &table, [2.5, -1.0], 0.0, -1.5, &poly, 0.1));
    (scene.boxes, scene.pieces) = out;
    let b = scene.boxes[0];
    // Aimed at the middle of the table's footprint, just above the floor: under the top, between the legs.
    let target = [0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1]), -1.45];
    let n = (target[0] * target[0] + target[1] * target[1] + target[2] * target[2]).sqrt();
    let low = scene.cast([target[0] / n, target[1] / n, target[2] / n]).unwrap();
    assert_ne!(low.surface, Surface::Furniture(0), "the floor shows under the table: {low:?}");
    // Aimed at the top's centre from above it: the top.
    let target = [target[0], target[1], b.max[2] - 0.01];
    let n = (target[0] * target[0] + target[1] * target[1] + target[2] * target[2]).sqrt();
    let top = scene.cast([target[0] / n, target[1] / n, target[2] / n]).unwrap();
    assert_eq!(top.surface, Surface::Furniture(0));
    assert!(top.part.is_some());
}
