//! Grown initialisations: a box grown from one voxel over the voxels of `Q`
//! that no primitive explains yet.
//!
//! The seed starts each optimisation from a small random box, which the
//! energy must then widen to the part. A thin part (a shelf's side board,
//! one voxel thick) has no positive energy at the coarse kernel width and
//! too little gradient at the fine one to grow far, so random starts on it
//! are lost. Growing gives a start that already spans the part: from its
//! seed voxel, the box advances one layer at a time through the face whose
//! next layer holds the largest fill of unexplained `Q`, while that fill is
//! at least [`MIN_LAYER_FILL`]. A summed-volume table makes each layer's
//! count four lookups, so a box grows in time linear in its extent. The box
//! is axis-aligned in the grid; the optimisation then turns and fits it.

use crate::field::BoxParams;

/// Least fill of the next layer through which a face advances.
pub const MIN_LAYER_FILL: f64 = 0.75;

/// Counts of a boolean grid over boxes, by a summed-volume table.
#[derive(Debug, Clone)]
pub struct VolumeCounts {
    dims: [usize; 3],
    /// `(dims + 1)³` prefix sums: `sum[i][j][k]` counts the voxels below `(i, j, k)`.
    sum: Vec<u32>,
}

impl VolumeCounts {
    /// The table of `occupied` (flat index `(i·dims[1] + j)·dims[2] + k`).
    pub fn new(dims: [usize; 3], occupied: &[bool]) -> Self {
        let [nx, ny, nz] = dims;
        let (sy, sz) = ((ny + 1) * (nz + 1), nz + 1);
        let mut sum = vec![0u32; (nx + 1) * sy];
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    let v = u32::from(occupied[(i * ny + j) * nz + k]);
                    let at = |a: usize, b: usize, c: usize| a * sy + b * sz + c;
                    let s = v + sum[at(i, j + 1, k + 1)] + sum[at(i + 1, j, k + 1)] + sum[at(i + 1, j + 1, k)]
                        - sum[at(i, j, k + 1)]
                        - sum[at(i, j + 1, k)]
                        - sum[at(i + 1, j, k)]
                        + sum[at(i, j, k)];
                    sum[at(i + 1, j + 1, k + 1)] = s;
                }
            }
        }
        Self { dims, sum }
    }

    /// Occupied voxels in the half-open index box `[lo, hi)`.
    pub fn count(&self, lo: [usize; 3], hi: [usize; 3]) -> u32 {
        let [_, ny, nz] = self.dims;
        let (sy, sz) = ((ny + 1) * (nz + 1), nz + 1);
        let s = |a: usize, b: usize, c: usize| i64::from(self.sum[a * sy + b * sz + c]);
        let v = s(hi[0], hi[1], hi[2]) - s(lo[0], hi[1], hi[2]) - s(hi[0], lo[1], hi[2]) - s(hi[0], hi[1], lo[2])
            + s(lo[0], lo[1], hi[2])
            + s(lo[0], hi[1], lo[2])
            + s(hi[0], lo[1], lo[2])
            - s(lo[0], lo[1], lo[2]);
        v as u32
    }

    /// The box grown from voxel `seed` (module docs), as half-open indices.
    pub fn grow(&self, seed: [usize; 3]) -> ([usize; 3], [usize; 3]) {
        let (mut lo, mut hi) = (seed, seed.map(|s| s + 1));
        loop {
            let mut best: Option<(f64, usize, bool)> = None;
            for axis in 0..3 {
                for upper in [false, true] {
                    let (mut a, mut b) = (lo, hi);
                    if upper {
                        if hi[axis] >= self.dims[axis] {
                            continue;
                        }
                        a[axis] = hi[axis];
                        b[axis] = hi[axis] + 1;
                    } else {
                        if lo[axis] == 0 {
                            continue;
                        }
                        a[axis] = lo[axis] - 1;
                        b[axis] = lo[axis];
                    }
                    let area: usize = (0..3).filter(|&k| k != axis).map(|k| hi[k] - lo[k]).product();
                    let fill = f64::from(self.count(a, b)) / area as f64;
                    if fill >= MIN_LAYER_FILL && best.is_none_or(|(f, _, _)| fill > f) {
                        best = Some((fill, axis, upper));
                    }
                }
            }
            let Some((_, axis, upper)) = best else { return (lo, hi) };
            if upper {
                hi[axis] += 1;
            } else {
                lo[axis] -= 1;
            }
        }
    }
}

/// The grown box of [`VolumeCounts::grow`] as box parameters (grid units:
/// voxel `i` spans `[i, i + 1]`).
pub fn grown_box(counts: &VolumeCounts, seed: [usize; 3]) -> BoxParams {
    let (lo, hi) = counts.grow(seed);
    let half = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]) as f64);
    let centre = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]) as f64);
    BoxParams::from_half_sizes(half, centre, [0.0; 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(dims: [usize; 3], inside: impl Fn(usize, usize, usize) -> bool) -> Vec<bool> {
        let mut v = vec![false; dims.iter().product()];
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    v[(i * dims[1] + j) * dims[2] + k] = inside(i, j, k);
                }
            }
        }
        v
    }

    #[test]
    fn counts_match_a_direct_sum() {
        let dims = [7, 5, 6];
        let occ = grid(dims, |i, j, k| (i * 3 + j * 5 + k * 7) % 4 == 0);
        let t = VolumeCounts::new(dims, &occ);
        for (lo, hi) in [([0, 0, 0], [7, 5, 6]), ([1, 2, 3], [4, 5, 6]), ([2, 0, 1], [3, 1, 2]), ([3, 3, 3], [3, 4, 5])]
        {
            let mut direct = 0;
            for i in lo[0]..hi[0] {
                for j in lo[1]..hi[1] {
                    for k in lo[2]..hi[2] {
                        direct += u32::from(occ[(i * dims[1] + j) * dims[2] + k]);
                    }
                }
            }
            assert_eq!(t.count(lo, hi), direct, "{lo:?} {hi:?}");
        }
    }

    #[test]
    fn a_seed_on_a_thin_board_grows_to_the_board_and_not_into_the_leg_below() {
        // A board one voxel thick (z = 8) over a leg (x, y in 4..6, z < 8).
        let dims = [20, 12, 10];
        let board = |i: usize, j: usize, k: usize| (2..18).contains(&i) && (1..11).contains(&j) && k == 8;
        let leg = |i: usize, j: usize, k: usize| (4..6).contains(&i) && (4..6).contains(&j) && k < 8;
        let occ = grid(dims, |i, j, k| board(i, j, k) || leg(i, j, k));
        let t = VolumeCounts::new(dims, &occ);
        assert_eq!(t.grow([10, 6, 8]), ([2, 1, 8], [18, 11, 9]));
        let (lo, hi) = t.grow([4, 4, 2]);
        assert_eq!((lo[0], lo[1], hi[0], hi[1]), (4, 4, 6, 6), "{lo:?} {hi:?}");
        assert_eq!(lo[2], 0);
        let b = grown_box(&t, [10, 6, 8]);
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9);
        assert!(close(b.half_sizes(), [8.0, 5.0, 0.5]), "{:?}", b.half_sizes());
        assert!(close(b.centre(), [10.0, 6.0, 8.5]), "{:?}", b.centre());
    }
}
