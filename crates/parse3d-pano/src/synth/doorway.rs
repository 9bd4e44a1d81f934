//! Open doorways of the realistic look: openings in the walls of a synthetic
//! room through which the camera sees the next room. The floor plan (and so
//! the layout ground truth) is unchanged: as in the public layout datasets,
//! the labelled wall runs across the doorway.

use rand::Rng;

use super::plan::contains;
use super::scene::{Opening, Scene};

/// Up to `count` open doorways for `scene` (whose furniture is placed): each
/// 0.75–1.8 m wide (an open-plan passage up to the ceiling one time in six),
/// clear of the wall's ends, of the furniture against it and of the other
/// openings, with a space behind it 1–4.5 m deep that stays outside the
/// room's floor plan.
pub(crate) fn place<R: Rng>(rng: &mut R, scene: &Scene, count: usize) -> Vec<Opening> {
    let height = scene.ceil_z - scene.floor_z;
    let mut openings: Vec<Opening> = Vec::with_capacity(count);
    for _ in 0..12 * count {
        if openings.len() >= count {
            break;
        }
        let wall = rng.random_range(0..scene.walls.len());
        let w = &scene.walls[wall];
        let width = rng.random_range(0.75..1.8f64);
        if w.len < width + 0.4 {
            continue;
        }
        let u0 = rng.random_range(0.2..w.len - 0.2 - width);
        let u1 = u0 + width;
        let top_m = if rng.random_bool(1.0 / 6.0) { height } else { rng.random_range(2.0..2.3f64).min(height - 0.1) };
        let blocked = super::look::blocked_spans(w, &scene.boxes, scene.floor_z);
        let clear_of_boxes = blocked.iter().all(|&(a, b, _)| u1 + 0.1 < a || u0 - 0.1 > b);
        let clear_of_others = openings.iter().all(|o| o.wall != wall || u1 + 0.3 < o.u0 || u0 > o.u1 + 0.3);
        if !(clear_of_boxes && clear_of_others) {
            continue;
        }
        let depth = rng.random_range(1.0..4.5f64);
        let (before, after) = (rng.random_range(0.0..2.5f64).min(u0), rng.random_range(0.0..2.5f64).min(w.len - u1));
        let beyond_height = rng.random_range((top_m + 0.05).min(height)..=height + 0.3);
        // Shrink the space behind until it leaves the floor plan alone.
        let mut scale = 1.0;
        for _ in 0..4 {
            let (lo, hi) = space_behind(scene, wall, u0 - before * scale, u1 + after * scale, depth * scale);
            if outside(&scene.poly, lo, hi) {
                openings.push(Opening {
                    wall,
                    u0,
                    u1,
                    top_m,
                    beyond_lo: [lo[0], lo[1], scene.floor_z],
                    beyond_hi: [hi[0], hi[1], scene.floor_z + beyond_height],
                });
                break;
            }
            scale *= 0.5;
        }
    }
    openings
}

/// The footprint `(lo, hi)` of the space `depth` metres deep behind wall
/// `wall`, spanning `u0..u1` along it.
fn space_behind(scene: &Scene, wall: usize, u0: f64, u1: f64, depth: f64) -> ([f64; 2], [f64; 2]) {
    let w = &scene.walls[wall];
    let at = |u: f64, out: f64| {
        [w.start[0] + w.dir[0] * u - w.normal[0] * out, w.start[1] + w.dir[1] * u - w.normal[1] * out]
    };
    let (a, b) = (at(u0, 0.0), at(u1, depth));
    ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])])
}

/// Whether the open rectangle `(lo, hi)` lies outside polygon `poly`: no
/// edge enters it and its centre is not inside.
fn outside(poly: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> bool {
    const EPS: f64 = 1e-9;
    if contains(poly, [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])]) {
        return false;
    }
    let n = poly.len();
    (0..n).all(|i| {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (x0, x1) = (p[0].min(q[0]), p[0].max(q[0]));
        let (y0, y1) = (p[1].min(q[1]), p[1].max(q[1]));
        !(x1 > lo[0] + EPS && x0 < hi[0] - EPS && y1 > lo[1] + EPS && y0 < hi[1] - EPS)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::scene::Surface;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn rays_through_a_doorway_see_the_space_behind_it() {
        // A 4 m x 6 m room; the camera 1 m from the −x wall.
        let poly = vec![[-1.0, -2.0], [3.0, -2.0], [3.0, 4.0], [-1.0, 4.0]];
        let mut scene = Scene::new(poly.clone(), Vec::new(), 1.5, 1.2);
        let mut found = 0;
        for seed in 0..40 {
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            for o in place(&mut rng, &scene, 2) {
                found += 1;
                assert!(outside(&poly, [o.beyond_lo[0], o.beyond_lo[1]], [o.beyond_hi[0], o.beyond_hi[1]]));
                assert!(o.u1 - o.u0 >= 0.75 && o.u0 >= 0.2 && o.u1 <= scene.walls[o.wall].len - 0.2);
            }
        }
        assert!(found > 40, "doorways are placed in a plain room ({found} in 40 rooms)");
        // A doorway 1 m wide in the −x wall (wall 3, from (−1, 4) down to (−1, −2)), centred on y = 0.
        scene.openings = vec![Opening {
            wall: 3,
            u0: 3.5,
            u1: 4.5,
            top_m: 2.0,
            beyond_lo: [-3.0, -1.0, -1.5],
            beyond_hi: [-1.0, 1.0, 1.5],
        }];
        let through = scene.cast([-1.0, 0.0, 0.0]).unwrap();
        assert_eq!(through.surface, Surface::Beyond(0));
        assert!((through.distance_m - 3.0).abs() < 1e-12 && through.normal == [1.0, 0.0, 0.0]);
        // Above the doorway's top (0.5 m above the camera) the wall is solid.
        let d = [-1.0f64, 0.0, 0.8];
        let n = d[0].hypot(d[2]);
        let above = scene.cast([d[0] / n, 0.0, d[2] / n]).unwrap();
        assert_eq!(above.surface, Surface::Wall(3));
        // Beside it too.
        let d = [-1.0f64, 0.8, 0.0];
        let n = d[0].hypot(d[1]);
        assert_eq!(scene.cast([d[0] / n, d[1] / n, 0.0]).unwrap().surface, Surface::Wall(3));
        // Down through the doorway the floor behind it.
        let d = [-2.0f64, 0.0, -1.5];
        let n = d[0].hypot(d[2]);
        let floor = scene.cast([d[0] / n, 0.0, d[2] / n]).unwrap();
        assert_eq!(floor.surface, Surface::Beyond(0));
        assert!(floor.normal == [0.0, 0.0, 1.0] && (floor.point[2] + 1.5).abs() < 1e-9);
    }
}
