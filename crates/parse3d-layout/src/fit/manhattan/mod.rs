//! Manhattan floor plans in the yawed frame (walls parallel to the axes), the
//! geometry of the 1D fitter: per-column boundary points ([`ColumnPoints`])
//! and their yawed frame ([`Yawed`]), with
//! - `yaw`: the Manhattan yaw of the points;
//! - `model`: the room model (walls, joints, hidden steps);
//! - `assemble`: the model's polygon with occluded walls, and its validity;
//! - `refine`: per-wall least squares, ray-assignment refinement and the
//!   boundary χ²;
//! - `recess`: recess depths of hidden steps from the corner signal.
//!
//! Frames: see `CONVENTIONS.md`, "Room layout frame"; the yawed frame is the
//! room frame turned by `−yaw` about z, so that walls are parallel to its axes.

mod assemble;
mod model;
mod recess;
mod refine;
mod yaw;

use std::f64::consts::{PI, TAU};

pub(crate) use assemble::{assemble, is_valid};
pub(crate) use model::{JointKind, Model, Wall};
pub(crate) use recess::{CornerEvidence, deepen_recesses};
pub(crate) use refine::{boundary_chi2, fit_segments, merge_parallel, rectangle_init, refine, residual_correlation};
pub(crate) use yaw::estimate_yaw;

use super::geometry::{column_dirs, column_hits, for_columns_between};

/// Boundary points of one panorama, one per column.
#[derive(Debug, Clone)]
pub(crate) struct ColumnPoints {
    /// Floor-plane unit direction of each column (camera frame).
    pub dir: Vec<[f64; 2]>,
    /// Ceiling boundary angle below the horizon (negative), radians.
    pub v_ceil: Vec<f64>,
    /// Floor boundary angle below the horizon (positive), radians.
    pub v_floor: Vec<f64>,
    /// Tangent of the ceiling boundary angle above the horizon (`tan(−v_ceil)`).
    pub tan_ceil: Vec<f64>,
    /// Camera height above the floor, metres.
    pub camera_height: f64,
    /// Ceiling height above the camera (from the boundary ratio), metres.
    pub ceiling_z: f64,
    /// Horizontal distance to the wall (metres), combined from the floor and
    /// ceiling boundaries; meaningful where `w > 0`.
    pub d: Vec<f64>,
    /// Inverse variance of `d` for a boundary noise of 1 rad; 0 = unusable.
    pub w: Vec<f64>,
}

impl ColumnPoints {
    /// Points from HorizonNet-style boundary angles (`v` positive downward,
    /// `CONVENTIONS.md`, "HorizonNet bon"). `min_angle` is the smallest usable
    /// angle from the horizon. Returns the points and the ceiling height.
    pub fn from_boundaries(
        v_ceil: &[f32],
        v_floor: &[f32],
        camera_height_m: f64,
        min_angle: f64,
    ) -> Option<(Self, f64)> {
        let w = v_floor.len();
        let max_angle = 0.5 * PI - 1e-3;
        let ok_f = |v: f64| v > min_angle && v < max_angle;
        let ok_c = |v: f64| -v > min_angle && -v < max_angle;
        // Per column: sine and tangent of the ceiling angle (upward, positive) and of the floor angle.
        let trig = |v: f32| {
            let (s, c) = (v as f64).sin_cos();
            (s, s / c)
        };
        let ceil_trig: Vec<(f64, f64)> = v_ceil.iter().map(|&v| trig(-v)).collect();
        let floor_trig: Vec<(f64, f64)> = v_floor.iter().map(|&v| trig(v)).collect();
        // Ceiling height from the per-column ratio of the two boundaries.
        let mut ratios: Vec<f64> = (0..w)
            .filter_map(|i| {
                let (vc, vf) = (v_ceil[i] as f64, v_floor[i] as f64);
                (ok_f(vf) && ok_c(vc)).then(|| ceil_trig[i].1 / floor_trig[i].1)
            })
            .collect();
        if ratios.len() < 8 {
            return None;
        }
        let mid = ratios.len() / 2;
        ratios.select_nth_unstable_by(mid, f64::total_cmp);
        let ceiling_z = camera_height_m * ratios[mid];
        let mut pts = Self {
            dir: column_dirs(w),
            tan_ceil: ceil_trig.iter().map(|t| t.1).collect(),
            v_ceil: v_ceil.iter().map(|&v| v as f64).collect(),
            v_floor: v_floor.iter().map(|&v| v as f64).collect(),
            camera_height: camera_height_m,
            ceiling_z,
            d: vec![0.0; w],
            w: vec![0.0; w],
        };
        for i in 0..w {
            let (vc, vf) = (pts.v_ceil[i], pts.v_floor[i]);
            let (mut sw, mut swd) = (0.0, 0.0);
            if ok_f(vf) {
                let (sin, tan) = floor_trig[i];
                let wf = (sin * sin / camera_height_m).powi(2);
                sw += wf;
                swd += wf * camera_height_m / tan;
            }
            if ok_c(vc) {
                let (sin, tan) = ceil_trig[i];
                let wc = (sin * sin / ceiling_z).powi(2);
                sw += wc;
                swd += wc * ceiling_z / tan;
            }
            if sw > 0.0 {
                pts.d[i] = swd / sw;
                pts.w[i] = sw;
            }
        }
        Some((pts, ceiling_z))
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.d.len()
    }

    /// Number of usable columns.
    pub fn usable(&self) -> usize {
        self.w.iter().filter(|&&w| w > 0.0).count()
    }

    /// Point of column `i` in the camera frame.
    #[inline]
    pub fn point(&self, i: usize) -> [f64; 2] {
        let dir = self.dir[i];
        [self.d[i] * dir[0], self.d[i] * dir[1]]
    }
}

/// Weighted sums of one wall's observations, per axis.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    sw: [f64; 2],
    swq: [f64; 2],
    swqq: [f64; 2],
}

impl Sums {
    /// Adds the yawed point `q` with its per-axis weights `wa` ([`Yawed::axis_weights`]).
    #[inline]
    fn add(&mut self, q: [f64; 2], wa: [f64; 2]) {
        self.n += 1;
        for a in 0..2 {
            self.sw[a] += wa[a];
            self.swq[a] += wa[a] * q[a];
            self.swqq[a] += wa[a] * q[a] * q[a];
        }
    }

    /// The sums of the observations in `self` that are not in `earlier` (both running sums over columns).
    #[inline]
    fn minus(&self, earlier: &Self) -> Self {
        let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        Self {
            n: self.n - earlier.n,
            sw: sub(self.sw, earlier.sw),
            swq: sub(self.swq, earlier.swq),
            swqq: sub(self.swqq, earlier.swqq),
        }
    }

    /// The sums of two disjoint sets of observations.
    #[inline]
    fn plus(&self, other: &Self) -> Self {
        let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
        Self {
            n: self.n + other.n,
            sw: add(self.sw, other.sw),
            swq: add(self.swq, other.swq),
            swqq: add(self.swqq, other.swqq),
        }
    }

    fn fit(&self, axis: usize) -> (f64, f64) {
        let o = self.swq[axis] / self.sw[axis];
        let rss = (self.swqq[axis] - self.swq[axis] * o).max(0.0);
        (o, rss)
    }
}

/// Yawed-frame points and ray directions of the usable columns.
pub(crate) struct Yawed {
    /// Yawed direction of each column.
    pub dir: Vec<[f64; 2]>,
    /// Yawed point of each column.
    pub q: Vec<[f64; 2]>,
    /// `running[i]`: the sums of the usable columns before column `i` (`len + 1` entries), so that the sums of
    /// any run of columns are one difference.
    running: Vec<Sums>,
    /// Per column and axis, the least-squares weight of the point's coordinate on that axis: the column's
    /// weight over the squared direction component (at least 1e-3), since a wall `u[axis] = offset` is seen
    /// at distance `offset / dir[axis]`.
    axis_weights: Vec<[f64; 2]>,
    /// The yaw: column `i` looks along yawed longitude `lon_from_px(i) + yaw`.
    yaw: f64,
}

impl Yawed {
    /// Rotates the points of `pts` into the frame of `yaw`.
    pub fn new(pts: &ColumnPoints, yaw: f64) -> Self {
        let (s, c) = (-yaw).sin_cos();
        let dir: Vec<[f64; 2]> = pts.dir.iter().map(|d| [c * d[0] - s * d[1], s * d[0] + c * d[1]]).collect();
        let q: Vec<[f64; 2]> = dir.iter().zip(&pts.d).map(|(u, &d)| [u[0] * d, u[1] * d]).collect();
        let axis_weights: Vec<[f64; 2]> =
            dir.iter().zip(&pts.w).map(|(u, &w)| [w / u[0].powi(2).max(1e-3), w / u[1].powi(2).max(1e-3)]).collect();
        let mut running = Vec::with_capacity(pts.len() + 1);
        let mut acc = Sums::default();
        running.push(acc);
        for i in 0..pts.len() {
            if pts.w[i] > 0.0 {
                acc.add(q[i], axis_weights[i]);
            }
            running.push(acc);
        }
        Self { dir, q, running, axis_weights, yaw }
    }

    /// Number of columns.
    fn len(&self) -> usize {
        self.dir.len()
    }

    /// For every column, the distance along its ray to the nearest edge of `poly` and that edge's index
    /// (`None` when the ray hits nothing); see [`column_hits`].
    pub fn hits(&self, poly: &[[f64; 2]], out: &mut Vec<Option<(f64, usize)>>) {
        column_hits(poly, self.yaw, self.len(), |i| self.dir[i], out);
    }

    /// The sums of the usable columns `first, first + 1, …` (`count` of them, wrapping; `count <= len`).
    fn run_sums(&self, first: usize, count: usize) -> Sums {
        let n = self.len();
        let end = first + count;
        if end <= n {
            self.running[end].minus(&self.running[first])
        } else {
            self.running[n].minus(&self.running[first]).plus(&self.running[end - n])
        }
    }

    /// The panorama column (pixel-index coordinate, in `[−0.5, W − 0.5)`) at which the yawed-frame point `p`
    /// appears.
    pub fn column_of(&self, p: [f64; 2]) -> f64 {
        let n = self.len() as f64;
        let lon = p[0].atan2(p[1]) - self.yaw;
        ((lon / TAU + 0.5) * n).rem_euclid(n) - 0.5
    }

    /// Marks in `mask` (resized to the column count) the columns within `skip` radians of any of `lons`.
    fn mark_near(&self, lons: &[f64], skip: f64, mask: &mut Vec<bool>) {
        mask.clear();
        mask.resize(self.len(), false);
        for &c in lons {
            for_columns_between(self.len(), self.yaw, c - skip, c + skip, |i| {
                // The yawed longitude of column `i` (the angle of `dir[i]`).
                let lon = parse3d_core::equirect::lon_from_px(i as f64, self.len()) + self.yaw;
                if ((lon - c + PI).rem_euclid(TAU) - PI).abs() < skip {
                    mask[i] = true;
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::geometry::{dir_from_lon, ray_hit, rotate};

    /// Boundary points of a room `poly` seen from the origin, `w` columns, turned by `yaw`.
    pub(super) fn room_points(poly: &[[f64; 2]], yaw: f64, w: usize) -> ColumnPoints {
        let h = 1.6;
        let c = 1.2;
        let (mut vc, mut vf) = (vec![0.0f32; w], vec![0.0f32; w]);
        for i in 0..w {
            let lon = parse3d_core::equirect::lon_from_px(i as f64, w);
            let dir = rotate(dir_from_lon(lon), -yaw);
            let (t, _) = ray_hit(poly, dir).unwrap();
            vf[i] = (h / t).atan() as f32;
            vc[i] = -(c / t).atan() as f32;
        }
        ColumnPoints::from_boundaries(&vc, &vf, h, 1e-3).unwrap().0
    }

    #[test]
    fn swept_hits_equal_per_column_ray_casts() {
        // An L room, a room with a recess hidden behind a wall (rays hit two edges), and a thin sliver.
        let polys: [&[[f64; 2]]; 3] = [
            &[[-2.0, -1.0], [-2.0, 3.0], [0.5, 3.0], [0.5, 1.5], [3.0, 1.5], [3.0, -1.0]],
            &[[-2.0, -2.0], [2.0, -2.0], [2.0, 1.0], [1.0, 1.0], [1.0, 3.0], [-1.0, 3.0], [-1.0, 2.0], [-2.0, 2.0]],
            &[[-0.1, -5.0], [0.2, -5.0], [0.2, 5.0], [-0.1, 5.0]],
        ];
        for (n, yaw) in [(1024usize, 0.0), (333, 0.37), (64, -0.7)] {
            let pts = room_points(polys[0], 0.0, n);
            let yw = Yawed::new(&pts, yaw);
            let mut hits = Vec::new();
            for poly in polys {
                yw.hits(poly, &mut hits);
                for (i, got) in hits.iter().enumerate() {
                    assert_eq!(*got, ray_hit(poly, yw.dir[i]), "n {n} yaw {yaw} column {i}");
                }
            }
        }
    }

    #[test]
    fn run_sums_equal_sums_over_the_columns() {
        let poly = [[-2.0, -1.0], [3.0, -1.0], [3.0, 1.5], [0.5, 1.5], [0.5, 3.0], [-2.0, 3.0]];
        let mut pts = room_points(&poly, 0.2, 256);
        pts.w[17] = 0.0;
        let yw = Yawed::new(&pts, 0.2);
        for (first, count) in [(0, 256), (0, 0), (10, 30), (240, 40), (255, 1), (200, 256)] {
            let got = yw.run_sums(first, count);
            let mut want = Sums::default();
            for i in (first..first + count).map(|i| i % 256).filter(|&i| pts.w[i] > 0.0) {
                want.add(yw.q[i], yw.axis_weights[i]);
            }
            assert_eq!(got.n, want.n, "{first} {count}");
            for a in 0..2 {
                for (g, w) in [(got.sw[a], want.sw[a]), (got.swq[a], want.swq[a]), (got.swqq[a], want.swqq[a])] {
                    assert!((g - w).abs() <= 1e-9 * (1.0 + w.abs()), "{first} {count}: {g} vs {w}");
                }
            }
        }
    }
}
