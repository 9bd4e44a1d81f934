//! Placement of furniture boxes (beds, cabinets, wardrobes, tables, sofas)
//! against or near the walls of a floor plan, clear of the camera and of each
//! other.

use rand::Rng;

use super::plan::contains;
use super::scene::{FurnitureKind, SynthBox, Wall};

/// Up to `count` boxes for the counter-clockwise polygon `poly` (camera at the
/// origin) with walls `walls`, floor at `floor_z` and ceiling at `ceil_z`.
/// Fewer are returned when the room has no space left.
pub(crate) fn place<R: Rng>(
    rng: &mut R,
    poly: &[[f64; 2]],
    walls: &[Wall],
    count: usize,
    floor_z: f64,
    ceil_z: f64,
) -> Vec<SynthBox> {
    let mut boxes: Vec<SynthBox> = Vec::with_capacity(count);
    let mut tries = 0;
    while boxes.len() < count && tries < 40 * count {
        tries += 1;
        let kind = match rng.random_range(0..10) {
            0..=1 => FurnitureKind::Bed,
            2..=4 => FurnitureKind::Cabinet,
            5..=6 => FurnitureKind::Wardrobe,
            7..=8 => FurnitureKind::Table,
            _ => FurnitureKind::Sofa,
        };
        // (width along the wall, depth into the room, height, gap to the wall)
        let (width, depth, height, gap) = match kind {
            FurnitureKind::Bed => {
                (rng.random_range(1.0..1.8), rng.random_range(1.9..2.1), rng.random_range(0.45..0.6), 0.0)
            }
            // Solid boxes are drawn only in the five kinds above and below; the others are procedural
            // furniture (`super::pieces`) and get a cabinet's proportions here.
            FurnitureKind::Cabinet
            | FurnitureKind::Desk
            | FurnitureKind::Shelf
            | FurnitureKind::Nightstand
            | FurnitureKind::Chair => {
                (rng.random_range(0.6..1.4), rng.random_range(0.4..0.55), rng.random_range(0.7..1.1), 0.01)
            }
            FurnitureKind::Wardrobe => {
                (rng.random_range(0.8..1.8), rng.random_range(0.5..0.62), rng.random_range(1.8..2.2), 0.01)
            }
            FurnitureKind::Table => (
                rng.random_range(0.9..1.6),
                rng.random_range(0.6..0.9),
                rng.random_range(0.72..0.78),
                rng.random_range(0.0..0.4),
            ),
            FurnitureKind::Sofa => {
                (rng.random_range(1.6..2.4), rng.random_range(0.8..0.95), rng.random_range(0.75..0.85), 0.05)
            }
        };
        let height = f64::min(height, ceil_z - floor_z - 0.15);
        let Some(w) = walls.get(rng.random_range(0..walls.len())) else {
            break;
        };
        if w.len <= width + 0.25 {
            continue;
        }
        let u = rng.random_range(0.1..w.len - width - 0.1);
        let at = |along: f64, out: f64| {
            [w.start[0] + w.dir[0] * along + w.normal[0] * out, w.start[1] + w.dir[1] * along + w.normal[1] * out]
        };
        let a = at(u, gap);
        let b = at(u + width, gap + depth);
        let cand = SynthBox {
            kind,
            min: [a[0].min(b[0]), a[1].min(b[1]), floor_z],
            max: [a[0].max(b[0]), a[1].max(b[1]), floor_z + height],
        };
        if fits(&cand, poly) && clear_of_camera(&cand, 0.6) && boxes.iter().all(|o| apart(&cand, o, 0.15)) {
            boxes.push(cand);
        }
    }
    boxes
}

/// Whether the footprint of `b` lies inside `poly` (touching walls allowed).
pub(super) fn fits(b: &SynthBox, poly: &[[f64; 2]]) -> bool {
    const EPS: f64 = 1e-9;
    let centre = [0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1])];
    if !contains(poly, centre) {
        return false;
    }
    let n = poly.len();
    (0..n).all(|i| {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let (x0, x1) = (p[0].min(q[0]), p[0].max(q[0]));
        let (y0, y1) = (p[1].min(q[1]), p[1].max(q[1]));
        // An edge must not enter the open footprint.
        !(x1 > b.min[0] + EPS && x0 < b.max[0] - EPS && y1 > b.min[1] + EPS && y0 < b.max[1] - EPS)
    })
}

pub(super) fn clear_of_camera(b: &SynthBox, clearance_m: f64) -> bool {
    let dx = b.min[0].max(-b.max[0]).max(0.0);
    let dy = b.min[1].max(-b.max[1]).max(0.0);
    dx.hypot(dy) >= clearance_m
}

pub(super) fn apart(a: &SynthBox, b: &SynthBox, margin_m: f64) -> bool {
    a.max[0] + margin_m < b.min[0]
        || b.max[0] + margin_m < a.min[0]
        || a.max[1] + margin_m < b.min[1]
        || b.max[1] + margin_m < a.min[1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::scene::Scene;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn boxes_fit_the_room_and_avoid_camera_and_each_other() {
        // An L-shaped room around the origin.
        let poly = vec![[-2.0, -2.0], [4.0, -2.0], [4.0, 1.0], [1.0, 1.0], [1.0, 3.0], [-2.0, 3.0]];
        let scene = Scene::new(poly.clone(), Vec::new(), 1.5, 1.2);
        for seed in 0..50 {
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            let boxes = place(&mut rng, &poly, &scene.walls, 4, -1.5, 1.2);
            for (i, b) in boxes.iter().enumerate() {
                assert!(fits(b, &poly), "{b:?}");
                assert!(clear_of_camera(b, 0.6));
                assert!(b.max[2] < 1.2 && b.min[2] == -1.5);
                for o in &boxes[i + 1..] {
                    assert!(apart(b, o, 0.1));
                }
            }
        }
        // A box across the notch of the L does not fit.
        let across = SynthBox { kind: FurnitureKind::Table, min: [0.5, 0.5, -1.5], max: [2.0, 2.0, -0.8] };
        assert!(!fits(&across, &poly));
    }
}
