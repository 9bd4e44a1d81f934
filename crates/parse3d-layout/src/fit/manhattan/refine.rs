//! Wall fits of a room model: the first least-squares fit between corner
//! columns, merging spurious corners, the rectangle started from the boundary
//! alone, refinement by assigning columns to the walls their rays hit, and the
//! boundary χ² that judges them.

use parse3d_core::fast_math;

use super::assemble::{assemble, is_valid};
use super::model::{Model, Wall};
use super::{ColumnPoints, Sums, Yawed};

/// First wall fit between corner columns `cols` (sorted): each segment's
/// columns, less `margin` on each side, fit both orientations by weighted
/// least squares; `forced_phase` alternates the axes (wall 0 gets that axis).
pub(crate) fn fit_segments(
    pts: &ColumnPoints,
    yw: &Yawed,
    cols: &[usize],
    margin: usize,
    forced_phase: Option<usize>,
    jump_tol: f64,
) -> Option<Model> {
    let n = pts.len();
    let k = cols.len();
    if k < 2 {
        return None;
    }
    let mut walls = Vec::with_capacity(k);
    for j in 0..k {
        let start = cols[j];
        let len = (cols[(j + 1) % k] + n - start - 1) % n + 1;
        let m = margin.min(len / 4);
        // Columns start + m ..= start + len − m (wrapping), as in a per-column loop.
        let (first, count) = ((start + m) % n, (len.saturating_sub(m) + 1).saturating_sub(m).min(n));
        let s = yw.run_sums(first, count);
        if s.n < 2 {
            return None;
        }
        let axis = match forced_phase {
            Some(p) => (p + j) % 2,
            None => {
                let (_, r0) = s.fit(0);
                let (_, r1) = s.fit(1);
                if r0 <= r1 { 0 } else { 1 }
            }
        };
        walls.push(Wall { axis, offset: s.fit(axis).0 });
    }
    let joints = (0..k).map(|j| yw.dir[cols[(j + 1) % k]]).collect();
    Some(Model::new(walls, joints, jump_tol))
}

/// Merges neighbouring parallel walls whose offsets differ by less than
/// `rel_tol` of their distance (a spurious corner), keeping at least 2 walls.
pub(crate) fn merge_parallel(model: &mut Model, rel_tol: f64) {
    loop {
        let k = model.walls.len();
        if k <= 2 {
            return;
        }
        let found = (0..k).find(|&j| {
            let (a, b) = (model.walls[j], model.walls[(j + 1) % k]);
            a.axis == b.axis && (a.offset - b.offset).abs() < rel_tol * a.offset.abs().max(b.offset.abs())
        });
        let Some(j) = found else { return };
        let next = (j + 1) % k;
        let merged = 0.5 * (model.walls[j].offset + model.walls[next].offset);
        model.walls[j].offset = merged;
        model.walls.remove(next);
        // The joint between j and next disappears; j now ends at next's joint.
        model.joints[j] = model.joints[next];
        model.joints.remove(next);
        if !model.kinds.is_empty() {
            model.kinds[j] = model.kinds[next];
            model.kinds.remove(next);
        }
        if !model.depths.is_empty() {
            model.depths[j] = model.depths[next];
            model.depths.remove(next);
        }
    }
}

/// Sum of squared boundary-angle residuals (radians²) of the polygon `poly`
/// over the usable columns (ceiling and floor boundary each count where
/// they lie on their side of the horizon), each column's term truncated at
/// `cap2` (outlier columns), with the number of columns used.
pub(crate) fn boundary_chi2(pts: &ColumnPoints, yw: &Yawed, poly: &[[f64; 2]], cap2: f64) -> (f64, usize) {
    let (h, c) = (pts.camera_height, pts.ceiling_z);
    let mut hits = Vec::new();
    yw.hits(poly, &mut hits);
    let missed = hits.iter().zip(&pts.w).any(|(hit, &w)| w > 0.0 && hit.is_none());
    if missed {
        return (f64::INFINITY, pts.usable());
    }
    // The terms in f32 (the residuals are small angles, the arctangent is the same polynomial as in f64), with
    // selects only, every column computed, over plain slices, so that the loop vectorises; sums in f64.
    let ts: Vec<f32> = hits.iter().map(|hit| hit.map_or(1.0, |(t, _)| t as f32)).collect();
    let (h, c, cap2) = (h as f32, c as f32, cap2 as f32);
    let term = |t: f32, w: f64, vf: f64, vc: f64| -> f64 {
        let (vf, vc) = (vf as f32, vc as f32);
        // t > 0, so atan(z / t) is atan2(z, t).
        let (rf, rc) = (fast_math::atan2_f32(h, t) - vf, fast_math::atan2_f32(c, t) + vc);
        let r = if vf > 0.0 { rf * rf } else { 0.0 } + if vc < 0.0 { rc * rc } else { 0.0 };
        let term = 0.5 * r;
        let term = if term < cap2 { term } else { cap2 };
        if w > 0.0 { term as f64 } else { 0.0 }
    };
    const LANES: usize = 8;
    let (t8, w8, f8, c8) = (
        ts.chunks_exact(LANES),
        pts.w.chunks_exact(LANES),
        pts.v_floor.chunks_exact(LANES),
        pts.v_ceil.chunks_exact(LANES),
    );
    let mut sum: f64 = (t8.remainder().iter().zip(w8.remainder()))
        .zip(f8.remainder().iter().zip(c8.remainder()))
        .map(|((&t, &w), (&vf, &vc))| term(t, w, vf, vc))
        .sum();
    let mut lanes = [0.0f64; LANES];
    for ((t, w), (vf, vc)) in t8.zip(w8).zip(f8.zip(c8)) {
        for l in 0..LANES {
            lanes[l] += term(t[l], w[l], vf[l], vc[l]);
        }
    }
    sum += lanes.iter().sum::<f64>();
    let n = pts.usable();
    (sum, n)
}

/// Lag-1 autocorrelation of the signed boundary residuals of the polygon `poly` along the columns: per usable
/// column the mean of its floor and ceiling angle residuals (model minus network, radians, each where its
/// boundary lies on its side of the horizon), clamped to `±cap` (outlier columns). Only columns farther than
/// `near` radians from every corner of `poly` count (a corner placed a few columns off leaves a run of residuals
/// of one sign, which is the model's error, not the boundary's); each polygon edge's residuals are taken about
/// their mean (a wall offset off by a little is the model's error too), and the median over the edges with at
/// least 8 pairs of neighbouring columns is returned, so that one badly fitted wall does not stand for the
/// boundary. `None` when the polygon misses a usable column or no edge has enough columns.
pub(crate) fn residual_correlation(
    pts: &ColumnPoints,
    yw: &Yawed,
    poly: &[[f64; 2]],
    cap: f64,
    near: f64,
) -> Option<f64> {
    let (h, c) = (pts.camera_height, pts.ceiling_z);
    let mut hits = Vec::new();
    yw.hits(poly, &mut hits);
    let corner_lon: Vec<f64> = poly.iter().map(|c| c[0].atan2(c[1])).collect();
    let mut close = Vec::new();
    yw.mark_near(&corner_lon, near, &mut close);
    let n = pts.len();
    let mut res = vec![f64::NAN; n];
    for (i, r) in res.iter_mut().enumerate() {
        if pts.w[i] <= 0.0 || close[i] {
            continue;
        }
        let (t, _) = hits[i]?;
        let (vf, vc) = (pts.v_floor[i], pts.v_ceil[i]);
        let (mut sum, mut count) = (0.0, 0.0);
        if vf > 0.0 {
            sum += h.atan2(t) - vf;
            count += 1.0;
        }
        if vc < 0.0 {
            sum += c.atan2(t) + vc;
            count += 1.0;
        }
        if count > 0.0 {
            *r = (sum / count).clamp(-cap, cap);
        }
    }
    // Per polygon edge: the residuals' sum, then their lag-1 sums about that mean, over neighbouring columns on
    // the edge.
    let edge = |i: usize| hits[i].map(|(_, e)| e);
    let mut sums = vec![(0.0f64, 0usize); poly.len()];
    for i in (0..n).filter(|&i| res[i].is_finite()) {
        if let Some(e) = edge(i) {
            sums[e].0 += res[i];
            sums[e].1 += 1;
        }
    }
    let mut lags = vec![(0.0f64, 0.0f64, 0usize); poly.len()];
    for i in 0..n {
        let j = (i + 1) % n;
        let (Some(e), true) = (edge(i), res[i].is_finite() && res[j].is_finite()) else { continue };
        if edge(j) != Some(e) {
            continue;
        }
        let mean = sums[e].0 / sums[e].1 as f64;
        let (a, b) = (res[i] - mean, res[j] - mean);
        lags[e].0 += 0.5 * (a * a + b * b);
        lags[e].1 += a * b;
        lags[e].2 += 1;
    }
    let mut rhos: Vec<f64> =
        lags.iter().filter(|l| l.2 >= MIN_CORRELATION_PAIRS && l.0 > 0.0).map(|l| l.1 / l.0).collect();
    if rhos.is_empty() {
        return None;
    }
    let mid = rhos.len() / 2;
    rhos.select_nth_unstable_by(mid, f64::total_cmp);
    Some(rhos[mid])
}

/// An edge needs this many pairs of neighbouring columns for its own residual correlation.
const MIN_CORRELATION_PAIRS: usize = 8;

/// Refits the wall offsets by assigning each usable column to the wall its
/// ray hits in the current polygon (columns within `skip` radians of a
/// corner are left out), `iterations` times. Keeps the last valid model.
pub(crate) fn refine(pts: &ColumnPoints, yw: &Yawed, model: &mut Model, iterations: usize, skip: f64, min_edge: f64) {
    let (mut hits, mut near) = (Vec::new(), Vec::new());
    for _ in 0..iterations {
        let Some((poly, edges)) = assemble(model) else { return };
        let corner_lon: Vec<f64> = poly.iter().map(|c| c[0].atan2(c[1])).collect();
        yw.mark_near(&corner_lon, skip, &mut near);
        yw.hits(&poly, &mut hits);
        let k = model.walls.len();
        let mut sums = vec![Sums::default(); k];
        for i in 0..pts.len() {
            if pts.w[i] <= 0.0 || near[i] {
                continue;
            }
            if let Some((_, e)) = hits[i]
                && let Some(wall) = edges[e]
            {
                sums[wall].add(yw.q[i], yw.axis_weights[i]);
            }
        }
        let mut next = model.clone();
        let mut moved = 0.0f64;
        for (wall, s) in next.walls.iter_mut().zip(&sums) {
            if s.n >= 2 {
                let offset = s.fit(wall.axis).0;
                moved = moved.max((offset - wall.offset).abs());
                wall.offset = offset;
            }
        }
        if !is_valid(&next, min_edge) {
            return;
        }
        *model = next;
        // Converged: another pass would assign the same columns.
        if moved <= 1e-9 * (1.0 + pts.camera_height) {
            return;
        }
    }
}

/// A rectangle model (walls `v = b+`, `u = a+`, `v = b−`, `u = a−` in column
/// order) initialised from robust medians of the points on each side.
pub(crate) fn rectangle_init(pts: &ColumnPoints, yw: &Yawed) -> Option<Model> {
    let mut sides: [Vec<f64>; 4] = Default::default();
    for i in 0..pts.len() {
        if pts.w[i] <= 0.0 {
            continue;
        }
        let q = yw.q[i];
        let side = if q[1].abs() >= q[0].abs() {
            if q[1] > 0.0 { 0 } else { 2 }
        } else if q[0] > 0.0 {
            1
        } else {
            3
        };
        sides[side].push(q[1 - side % 2]);
    }
    let mut med = [0.0; 4];
    for (m, s) in med.iter_mut().zip(sides.iter_mut()) {
        if s.is_empty() {
            return None;
        }
        let mid = s.len() / 2;
        s.select_nth_unstable_by(mid, f64::total_cmp);
        *m = s[mid];
    }
    let walls = vec![
        Wall { axis: 1, offset: med[0] },
        Wall { axis: 0, offset: med[1] },
        Wall { axis: 1, offset: med[2] },
        Wall { axis: 0, offset: med[3] },
    ];
    let joints = vec![[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]];
    Some(Model::new(walls, joints, f64::INFINITY))
}
