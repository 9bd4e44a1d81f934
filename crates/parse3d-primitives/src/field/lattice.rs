//! The field's sets as the labelled voxels of a grid, and the neighbour
//! query that is an index box instead of a tree walk.
//!
//! # Merged voxels
//! [`Lattice`] may merge `m x m x m` voxels into one cell that carries the
//! counts of its `Q` and `Q⁻` voxels and sits at their centroid. The sum
//! over the cells is then a quadrature of the sum over the voxels at
//! spacing `m`. Two things keep the error small:
//! - with `m ≤ σ` the Gaussian `exp(−s/σ²)` (standard deviation `σ/√2`) is
//!   sampled at no more than 1.41 of its standard deviations;
//! - the shape's boundary is already blurred over `σ` by the kernel.
//!
//! The coarse stage of the parser (σ = 2 voxels) uses `m = 2`: 8 times
//! fewer cells per sample. The tests bound the error against the exact
//! field on real boxes.

use nalgebra::Vector3;

use super::{Kernel, Sum};
use crate::PrimitivesError;

/// The shape and its negative as labels of the voxels of a grid: voxel
/// `(i, j, k)` has its centre at `(i + ½, j + ½, k + ½)`; every voxel is in
/// `Q` or in `Q⁻`, and so is all space beyond the grid, as voxels of `Q⁻`
/// (the parser's working grid, [`crate::grid`]). A box that reaches past the
/// grid pays for it: with nothing beyond the grid, a box long enough to put
/// most of its samples there would keep the energy of the few inside, scaled
/// up by its volume.
#[derive(Debug, Clone)]
pub struct VoxelLabels {
    dims: [usize; 3],
    positive: Vec<bool>,
}

impl VoxelLabels {
    /// Labels of a `dims` grid, `positive[(i·dims[1] + j)·dims[2] + k]` true
    /// for the voxels of `Q`.
    ///
    /// # Errors
    /// [`PrimitivesError::Core`] with `InvalidParameter` when `positive`
    /// does not hold one label per voxel.
    pub fn new(dims: [usize; 3], positive: Vec<bool>) -> Result<Self, PrimitivesError> {
        let n = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
        if n != Some(positive.len()) {
            return Err(PrimitivesError::invalid(
                "voxel labels",
                format!("expected one label per voxel of a {dims:?} grid, found {}", positive.len()),
            ));
        }
        Ok(Self { dims, positive })
    }

    /// Voxels along each axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The labels in flat-index order (`true`: in `Q`).
    pub fn as_slice(&self) -> &[bool] {
        &self.positive
    }

    /// Voxels in `Q`.
    pub fn positives(&self) -> usize {
        self.positive.iter().filter(|&&p| p).count()
    }

    /// Voxels in `Q⁻`.
    pub fn negatives(&self) -> usize {
        self.positive.len() - self.positives()
    }
}

/// Cells of `merge³` voxels with their counts of `Q` (module docs); the
/// rest of each cell, the part beyond the grid included, is `Q⁻`.
#[derive(Debug, Clone)]
pub(super) struct Lattice {
    dims: [usize; 3],
    merge: usize,
    positive: Vec<f32>,
}

impl Lattice {
    /// The cells of `labels` with `merge` (≥ 1) voxels a side.
    pub(super) fn new(labels: &VoxelLabels, merge: usize) -> Self {
        let merge = merge.max(1);
        let dims = labels.dims.map(|d| d.div_ceil(merge));
        let n = dims.iter().product();
        let mut positive = vec![0f32; n];
        let [nx, ny, nz] = labels.dims;
        let mut labels = labels.positive.iter();
        for i in 0..nx {
            for j in 0..ny {
                let row = ((i / merge) * dims[1] + j / merge) * dims[2];
                for (k, &label) in (0..nz).zip(labels.by_ref()) {
                    if label {
                        positive[row + k / merge] += 1.0;
                    }
                }
            }
        }
        Self { dims, merge, positive }
    }

    /// Voxels a side of a cell.
    pub(super) fn merge(&self) -> usize {
        self.merge
    }

    /// Adds `Σ_Q k − α·Σ_{Q⁻} k` and its gradient at `x` to `sum`; `x`, the
    /// gradient and `kernel` are in cell units.
    ///
    /// The cell centres within the radius `r` lie in a box of indices along
    /// each axis, and the Gaussian factorises over the axes, so two
    /// exponentials per axis are taken (the rest by a recurrence), not one per
    /// cell. The truncated kernel is affine in the Gaussian `g` and the
    /// squared distance `s`, so each row of cells along z only sums the
    /// weights `w` (`n_Q − α·n_{Q⁻}`) times `1`, `g_z`, `dz`, `dz²` and
    /// `g_z·dz`, and the row's share of the value and gradient follows from
    /// those five sums.
    #[inline]
    pub(super) fn accumulate(
        &self,
        kernel: &Kernel,
        alpha: f64,
        x: &Vector3<f64>,
        axes: &mut AxisScratch,
        sum: &mut Sum,
    ) {
        if !axes.fill(kernel, x) {
            return;
        }
        let n = self.dims.map(|d| d as i64);
        // Voxels in a cell; a cell beyond the grid is a full cell of Q⁻.
        let full = (self.merge * self.merge * self.merge) as f32;
        let w_out = -alpha * f64::from(full);
        // Σw, Σw·g, Σw·s, Σw·d and Σw·g·d over the cells in the ball.
        let (mut sw, mut swg, mut sws) = (0.0, 0.0, 0.0);
        let (mut swd, mut swgd) = (Vector3::zeros(), Vector3::zeros());
        let off = axes.start[2];
        let last = off + axes.d[2].len() as i64 - 1;
        for (i, (&dx, &ex)) in (axes.start[0]..).zip(axes.d[0].iter().zip(&axes.e[0])) {
            for (j, (&dy, &ey)) in (axes.start[1]..).zip(axes.d[1].iter().zip(&axes.e[1])) {
                let sxy = dx * dx + dy * dy;
                if sxy >= kernel.r2 {
                    continue;
                }
                // Only the z offsets with dz² < r² − sxy are inside the ball.
                let (k_lo, k_hi) = index_range(x[2], (kernel.r2 - sxy).sqrt());
                let (k_lo, k_hi) = (k_lo.max(off), k_hi.min(last));
                let mut row = RowSums::default();
                let inside = (0..n[0]).contains(&i) && (0..n[1]).contains(&j);
                let (in_lo, in_hi) = if inside { (k_lo.max(0), k_hi.min(n[2] - 1)) } else { (k_hi + 1, k_hi) };
                let beyond = (k_lo..=k_hi.min(in_lo - 1)).chain((in_hi + 1).max(k_lo)..=k_hi);
                for k in beyond {
                    row.add(w_out, axes.d[2][(k - off) as usize], axes.e[2][(k - off) as usize]);
                }
                if in_lo <= in_hi {
                    let flat = ((i * n[1] + j) * n[2]) as usize;
                    let (a, b) = (flat + in_lo as usize, flat + in_hi as usize);
                    let from = (in_lo - off) as usize;
                    for ((&p, &dz), &ez) in self.positive[a..=b].iter().zip(&axes.d[2][from..]).zip(&axes.e[2][from..])
                    {
                        row.add(f64::from(p) - alpha * f64::from(full - p), dz, ez);
                    }
                }
                let exy = ex * ey;
                sw += row.w;
                swg += exy * row.we;
                sws += sxy * row.w + row.wdd;
                swd += Vector3::new(dx * row.w, dy * row.w, row.wd);
                swgd += Vector3::new(dx * exy * row.we, dy * exy * row.we, exy * row.wed);
            }
        }
        let c_s = kernel.floor / kernel.sigma2;
        sum.f += (swg - (kernel.floor + c_s * kernel.r2) * sw + c_s * sws) / kernel.k0;
        sum.g += (swd * kernel.floor - swgd) * (2.0 / (kernel.sigma2 * kernel.k0));
    }
}

/// The five sums of one row of cells along z ([`Lattice::accumulate`]).
#[derive(Debug, Clone, Copy, Default)]
struct RowSums {
    w: f64,
    we: f64,
    wd: f64,
    wdd: f64,
    wed: f64,
}

impl RowSums {
    #[inline]
    fn add(&mut self, w: f64, dz: f64, ez: f64) {
        self.w += w;
        self.we += w * ez;
        self.wd += w * dz;
        self.wdd += w * dz * dz;
        self.wed += w * ez * dz;
    }
}

/// Per-axis offsets and Gaussian factors of [`Lattice::accumulate`].
#[derive(Debug, Clone, Default)]
pub(super) struct AxisScratch {
    start: [i64; 3],
    d: [Vec<f64>; 3],
    e: [Vec<f64>; 3],
}

impl AxisScratch {
    /// The offsets `d` from `x` of the cell centres within the kernel's
    /// radius along each axis (in the grid or beyond it), and `exp(−d²/σ²)`;
    /// false when `x` is not finite.
    fn fill(&mut self, kernel: &Kernel, x: &Vector3<f64>) -> bool {
        for a in 0..3 {
            let (lo, hi) = index_range(x[a], kernel.radius());
            let (d, e) = (&mut self.d[a], &mut self.e[a]);
            d.clear();
            e.clear();
            if hi < lo {
                return false;
            }
            self.start[a] = lo;
            // exp(−d²/σ²) at d, d − 1, d − 2, …: each is the last times a
            // ratio exp((2d − 1)/σ²) that shrinks by exp(−2/σ²) a step.
            let mut di = x[a] - (lo as f64 + 0.5);
            let mut ei = (-di * di / kernel.sigma2).exp();
            let mut ratio = ((2.0 * di - 1.0) / kernel.sigma2).exp();
            for _ in lo..=hi {
                d.push(di);
                e.push(ei);
                di -= 1.0;
                ei *= ratio;
                ratio *= kernel.step2;
            }
        }
        true
    }
}

/// The indices `lo..=hi` whose cell centres `i + ½` lie strictly within
/// `reach` of `x` (`hi < lo` when none do, or when `x` is not finite).
#[inline]
fn index_range(x: f64, reach: f64) -> (i64, i64) {
    // ⌊v⌋ by truncation (`f64::floor` is a libm call on baseline x86-64, and
    // this runs once per row of cells); the casts saturate.
    let floor = |v: f64| {
        let t = v as i64;
        if (t as f64) > v { t - 1 } else { t }
    };
    if !(x.is_finite() && x.abs() < 1e15) {
        return (1, 0);
    }
    (floor(x - 0.5 - reach) + 1, -floor(-(x - 0.5 + reach)) - 1)
}
