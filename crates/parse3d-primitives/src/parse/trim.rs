//! Face trimming and tightening: steps the parser adds to the seed's Algorithm 6.2.
//!
//! The field energy with the seed's `α = clamp(5·|Q|/|Q⁻|, 0.1, 10)` lets a
//! box take in up to `1/(1 + α)` of empty space (about 75 % for a chair,
//! whose bounding box is mostly empty), and the σ = 2 stage widens boxes by
//! about σ. Trimming moves each face of a fitted box inward, half a voxel at
//! a time, while the one-voxel slab inside it (and half a voxel beyond) holds less than
//! [`MIN_SLAB_FILL`] of the shape's voxels it would hold if full; the
//! box's own frame is kept. It is exact and cheap (a pass over the voxels
//! near the box), and it is what turns the energy's coarse boxes into tight ones.

use nalgebra::Vector3;

use crate::field::BoxParams;

/// Least fill of a face's outer slab that keeps the face in place.
pub const MIN_SLAB_FILL: f64 = 0.5;

/// Inward step of a face (voxels).
const STEP: f64 = 0.5;

/// Smallest half-size a trimmed box keeps (voxels).
const MIN_HALF: f64 = 0.5;

/// Smallest half-size a tightened box keeps (voxels).
const MIN_TIGHT_HALF: f64 = 0.25;

/// `p` with each face moved inward while its outer slab is mostly empty of `q` (grid units).
pub fn trim(p: &BoxParams, q: &[[f64; 3]]) -> BoxParams {
    let r = p.rotation();
    let c = Vector3::from(p.centre());
    let h = p.half_sizes();
    let local: Vec<Vector3<f64>> = q
        .iter()
        .map(|x| r.transpose() * (Vector3::new(x[0], x[1], x[2]) - c))
        .filter(|l| (0..3).all(|k| l[k].abs() <= h[k] + 0.5))
        .collect();
    let (mut lo, mut hi) = ([-h[0], -h[1], -h[2]], h);
    for _ in 0..200 {
        let mut moved = false;
        for k in 0..3 {
            for side in [-1.0, 1.0] {
                if hi[k] - lo[k] <= 2.0 * MIN_HALF + STEP {
                    continue;
                }
                let face = if side > 0.0 { hi[k] } else { lo[k] };
                let area: f64 = (0..3).filter(|&j| j != k).map(|j| (hi[j] - lo[j]).max(1.0)).product();
                let inside = |l: &&Vector3<f64>| (0..3).all(|j| j == k || (l[j] >= lo[j] - 0.5 && l[j] <= hi[j] + 0.5));
                let count = local
                    .iter()
                    .filter(inside)
                    .filter(|l| side * (face - l[k]) <= 1.0 && side * (l[k] - face) <= 0.5)
                    .count();
                if (count as f64) < MIN_SLAB_FILL * area {
                    if side > 0.0 {
                        hi[k] -= STEP
                    } else {
                        lo[k] += STEP
                    }
                    moved = true;
                }
            }
        }
        if !moved {
            break;
        }
    }
    let half: [f64; 3] = std::array::from_fn(|k| (0.5 * (hi[k] - lo[k])).max(MIN_HALF));
    let shift = r * Vector3::new(0.5 * (hi[0] + lo[0]), 0.5 * (hi[1] + lo[1]), 0.5 * (hi[2] + lo[2]));
    let centre = c + shift;
    BoxParams::from_half_sizes(half, [centre[0], centre[1], centre[2]], p.angles())
}

/// Width of the layer [`tighten`] weighs at a face (grid units).
pub const LAYER: f64 = 0.25;

/// `p` with each face moved inward to the outermost of the input points
/// (grid units) it contains within `tol`, in its own frame, or with
/// `layers`, to the outermost layer of them (`outer_layer`); a box that
/// contains none is returned as it is, no face moves out, and no half-size
/// drops below a quarter voxel.
///
/// The parser works on a grid of about 40 voxels, so a board thinner than a
/// voxel still fits as a box one or two voxels thick. The input points are
/// finer (a mesh's solid voxels at 64³, or a scan's own samples); taking the
/// faces in to them gives each box the thickness of the points it explains.
/// The points within `tol` of a box include the ends of the parts that meet
/// it (a chair's legs under its seat), and stray samples of a scan. With
/// `layers`, a face goes to the outermost layer that is substantially filled,
/// which gives boxes the thickness of their part. Without, boxes keep the
/// reach of every point they explain, which scores better by the seed's IoU
/// protocol (a voxel counts when its centre is inside a box; BENCHMARKS.md,
/// session 31).
pub fn tighten(p: &BoxParams, points: &[[f64; 3]], tol: f64, layers: bool) -> BoxParams {
    let r = p.rotation();
    let c = Vector3::from(p.centre());
    let h = p.half_sizes();
    let rt = r.transpose();
    let inside = points
        .iter()
        .map(|x| rt * (Vector3::new(x[0], x[1], x[2]) - c))
        .filter(|l| (0..3).all(|k| l[k].abs() <= h[k] + tol));
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    if layers {
        let mut local: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for l in inside {
            for (k, axis) in local.iter_mut().enumerate() {
                axis.push(l[k]);
            }
        }
        for (k, axis) in local.iter_mut().enumerate() {
            if axis.is_empty() {
                return *p;
            }
            axis.sort_unstable_by(f64::total_cmp);
            let down: Vec<f64> = axis.iter().rev().copied().collect();
            (lo[k], hi[k]) = (outer_layer(axis, -1.0), outer_layer(&down, 1.0));
        }
    } else {
        for l in inside {
            for k in 0..3 {
                lo[k] = lo[k].min(l[k]);
                hi[k] = hi[k].max(l[k]);
            }
        }
        if !lo[0].is_finite() {
            return *p;
        }
    }
    let (lo, hi): ([f64; 3], [f64; 3]) =
        (std::array::from_fn(|k| lo[k].max(-h[k])), std::array::from_fn(|k| hi[k].min(h[k])));
    let half: [f64; 3] = std::array::from_fn(|k| (0.5 * (hi[k] - lo[k])).max(MIN_TIGHT_HALF));
    let centre = c + r * Vector3::new(0.5 * (hi[0] + lo[0]), 0.5 * (hi[1] + lo[1]), 0.5 * (hi[2] + lo[2]));
    BoxParams::from_half_sizes(half, [centre[0], centre[1], centre[2]], p.angles())
}

/// The face position along one axis, from the points' coordinates `v`
/// sorted from the outside in (`side` = +1 for a face at the top of the
/// axis, −1 at the bottom): the outermost coordinate whose layer, the
/// [`LAYER`]-wide slice inward from it, holds at least [`MIN_SLAB_FILL`] of
/// the points a layer holds on average over the span of `v`. The search stops
/// at the median, and the outermost point is the answer when no layer
/// qualifies before it. `v` must not be empty.
fn outer_layer(v: &[f64], side: f64) -> f64 {
    let n = v.len();
    let span = (side * (v[0] - v[n - 1])).max(LAYER);
    let need = MIN_SLAB_FILL * n as f64 * LAYER / span;
    let mut end = 0;
    for j in 0..=n / 2 {
        end = end.max(j);
        while end < n && side * (v[j] - v[end]) <= LAYER {
            end += 1;
        }
        if (end - j) as f64 >= need {
            return v[j];
        }
    }
    v[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_oversized_box_shrinks_onto_its_block() {
        let mut q = Vec::new();
        for i in 0..6 {
            for j in 0..4 {
                for k in 0..2 {
                    q.push([i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5]);
                }
            }
        }
        let big = BoxParams::from_half_sizes([6.0, 5.0, 4.0], [3.5, 2.0, 1.0], [0.0; 3]);
        let t = trim(&big, &q);
        let (h, c) = (t.half_sizes(), t.centre());
        assert!((h[0] - 3.0).abs() <= 0.51 && (h[1] - 2.0).abs() <= 0.51 && (h[2] - 1.0).abs() <= 0.51, "{h:?}");
        assert!((c[0] - 3.0).abs() <= 0.51 && (c[1] - 2.0).abs() <= 0.51 && (c[2] - 1.0).abs() <= 0.51, "{c:?}");
        let tight = BoxParams::from_half_sizes([3.0, 2.0, 1.0], [3.0, 2.0, 1.0], [0.0; 3]);
        assert_eq!(trim(&tight, &q).half_sizes().map(|v| (v * 2.0).round()), [6.0, 4.0, 2.0]);
    }

    #[test]
    fn a_face_goes_to_the_outermost_filled_layer_not_to_stray_points() {
        // A board of 3 layers (100 points each) and, more than a layer below it, 4 leg ends of 2 points each.
        let mut z: Vec<f64> = (0..300).map(|i| 1.0 + 0.2 * f64::from(i / 100)).collect();
        z.extend((0..8).map(|i| 0.6 + 0.01 * f64::from(i)));
        z.sort_unstable_by(f64::total_cmp);
        assert_eq!(outer_layer(&z, -1.0), 1.0);
        let down: Vec<f64> = z.iter().rev().copied().collect();
        assert!((outer_layer(&down, 1.0) - 1.4).abs() < 1e-12);
        // One layer, or a lone point: the outermost point.
        assert_eq!(outer_layer(&[2.0; 5], 1.0), 2.0);
        assert_eq!(outer_layer(&[3.0], -1.0), 3.0);
        // Evenly spread points keep their outermost one.
        let even: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.1).collect();
        assert_eq!(outer_layer(&even, -1.0), 0.0);
    }

    #[test]
    fn a_box_tightens_to_the_points_it_contains_and_never_grows() {
        // A board of points at z = 1.2 (one layer), 4 x 3 wide, and a far point.
        let mut q: Vec<[f64; 3]> = (0..12).map(|n| [1.0 + (n % 4) as f64, 2.0 + (n / 4) as f64, 1.2]).collect();
        q.push([20.0, 20.0, 20.0]);
        let thick = BoxParams::from_half_sizes([2.0, 1.5, 1.0], [2.5, 3.0, 1.0], [0.0; 3]);
        let t = tighten(&thick, &q, 0.5, false);
        let (h, c) = (t.half_sizes(), t.centre());
        assert!(
            (h[0] - 1.5).abs() < 1e-9 && (h[1] - 1.0).abs() < 1e-9 && (h[2] - MIN_TIGHT_HALF).abs() < 1e-9,
            "{h:?}"
        );
        assert!((c[0] - 2.5).abs() < 1e-9 && (c[1] - 3.0).abs() < 1e-9 && (c[2] - 1.2).abs() < 1e-9, "{c:?}");
        let small = BoxParams::from_half_sizes([1.0, 0.5, 0.5], [2.5, 3.0, 1.2], [0.0; 3]);
        let s = tighten(&small, &q, 0.5, false);
        assert!((0..3).all(|k| s.half_sizes()[k] <= small.half_sizes()[k] + 1e-9), "{:?}", s.half_sizes());
        let empty = BoxParams::from_half_sizes([1.0; 3], [10.0; 3], [0.0; 3]);
        assert_eq!(tighten(&empty, &q, 0.5, false), empty);
    }

    #[test]
    fn with_layers_a_board_sheds_the_leg_ends_under_it() {
        // A board 10 x 10 points at z = 2.0 and 2.5, and two leg ends of one point at z = 1.6, inside the tolerance.
        let mut q: Vec<[f64; 3]> =
            (0..200).map(|n| [f64::from(n % 10), f64::from(n / 10 % 10), 2.0 + 0.5 * f64::from(n / 100)]).collect();
        q.extend([[0.0, 0.0, 1.6], [9.0, 9.0, 1.6]]);
        let board = BoxParams::from_half_sizes([4.5, 4.5, 0.5], [4.5, 4.5, 2.0], [0.0; 3]);
        let z_range = |b: BoxParams| (b.centre()[2] - b.half_sizes()[2], b.centre()[2] + b.half_sizes()[2]);
        let (lo, hi) = z_range(tighten(&board, &q, 0.5, false));
        assert!((lo - 1.6).abs() < 1e-9 && (hi - 2.5).abs() < 1e-9, "{lo} {hi}");
        let (lo, hi) = z_range(tighten(&board, &q, 0.5, true));
        assert!((lo - 2.0).abs() < 1e-9 && (hi - 2.5).abs() < 1e-9, "{lo} {hi}");
    }
}
