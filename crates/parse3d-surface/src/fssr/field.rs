//! FSSR's implicit function at the vertices of the sparse grid, evaluated a block of vertices at a time.
//!
//! One tree query per block of [`BLOCK`]³ grid cells gathers the samples that can reach any of its vertices,
//! in the tree's order, into columns (one array per coordinate). Each vertex then sums the basis of every
//! gathered sample without branches, [`LANES`] samples at a time, so the loop compiles to vector
//! instructions; a build for AVX2 is chosen at run time, with bit-identical results.

use parse3d_cloud::KdTree;
use parse3d_core::fast_math::exp;
use rayon::prelude::*;

use crate::grid::{pack, unpack};

/// Grid cells per block side: the vertices of a block share one tree query.
const BLOCK: i64 = 3;
/// Samples summed side by side.
const LANES: usize = 4;

/// One oriented sample: position, unit normal, and the constants of its basis at scale `σ`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    /// Position.
    pub p: [f64; 3],
    /// Unit normal.
    pub n: [f64; 3],
    /// `1 / σ`.
    pub inv_sigma: f64,
    /// The basis' amplitude `1 / (2π σ⁴)`.
    pub amplitude: f64,
}

impl Sample {
    /// The sample at `p` with normal `n` and scale `sigma`.
    pub fn new(p: [f32; 3], n: [f32; 3], sigma: f64) -> Self {
        Self {
            p: p.map(f64::from),
            n: n.map(f64::from),
            inv_sigma: 1.0 / sigma,
            amplitude: 1.0 / (std::f64::consts::TAU * sigma.powi(4)),
        }
    }

    /// A sample too far from any vertex to reach it, padding a block's columns to whole lanes.
    const FAR: Self = Self { p: [1e30; 3], n: [1.0, 0.0, 0.0], inv_sigma: 1.0, amplitude: 0.0 };
}

/// The gathered samples of one block, by column.
#[derive(Default)]
struct Columns {
    p: [Vec<f64>; 3],
    n: [Vec<f64>; 3],
    inv_sigma: Vec<f64>,
    amplitude: Vec<f64>,
}

impl Columns {
    fn clear(&mut self) {
        self.p.iter_mut().chain(&mut self.n).for_each(Vec::clear);
        self.inv_sigma.clear();
        self.amplitude.clear();
    }

    fn push(&mut self, s: &Sample) {
        for d in 0..3 {
            self.p[d].push(s.p[d]);
            self.n[d].push(s.n[d]);
        }
        self.inv_sigma.push(s.inv_sigma);
        self.amplitude.push(s.amplitude);
    }

    fn len(&self) -> usize {
        self.inv_sigma.len()
    }
}

/// The grid and the samples a field is evaluated from.
pub(super) struct Field<'a> {
    /// Packed grid vertex keys (see `crate::grid`).
    pub keys: &'a [u64],
    /// The grid's origin.
    pub origin: [f64; 3],
    /// The grid's cell size.
    pub h: f64,
    /// The kd-tree of the samples' positions.
    pub tree: &'a KdTree,
    /// The samples in the tree's order.
    pub by_slot: &'a [Sample],
    /// Samples farther than this from a vertex are not summed there (3 `σ` of the largest scale).
    pub radius: f64,
}

impl Field<'_> {
    /// `F = Σ fᵢwᵢ / Σ wᵢ` at every vertex (0 where no sample reaches), and whether `W = Σ wᵢ` exceeds
    /// `threshold` there.
    pub fn evaluate(&self, threshold: f64) -> (Vec<f32>, Vec<bool>) {
        let mut order: Vec<(u64, u32)> =
            self.keys.par_iter().enumerate().map(|(i, &k)| (pack(unpack(k).map(|c| c / BLOCK)), i as u32)).collect();
        order.par_sort_unstable();
        let mut starts: Vec<usize> = (0..order.len()).filter(|&i| i == 0 || order[i].0 != order[i - 1].0).collect();
        starts.push(order.len());
        let results: Vec<(u32, f32, bool)> = starts
            .par_windows(2)
            .map_init(Columns::default, |near, w| {
                let run = &order[w[0]..w[1]];
                self.gather(unpack(run[0].0), near);
                run.iter()
                    .map(|&(_, i)| {
                        let c = unpack(self.keys[i as usize]);
                        let q = [0, 1, 2].map(|d| self.origin[d] + self.h * c[d] as f64);
                        let (fw, w) = sums(&q, near, self.radius * self.radius);
                        (i, if w > 0.0 { (fw / w) as f32 } else { 0.0 }, w > threshold)
                    })
                    .collect::<Vec<_>>()
            })
            .flatten()
            .collect();
        let mut values = vec![0f32; self.keys.len()];
        let mut ok = vec![false; self.keys.len()];
        for (i, v, t) in results {
            values[i as usize] = v;
            ok[i as usize] = t;
        }
        (values, ok)
    }

    /// The samples within `radius` of any vertex of `block` into `near`, padded to whole lanes.
    fn gather(&self, block: [i64; 3], near: &mut Columns) {
        let mid = 0.5 * (BLOCK - 1) as f64;
        let centre = [0, 1, 2].map(|d| self.origin[d] + self.h * ((block[d] * BLOCK) as f64 + mid));
        let half_diagonal = mid * self.h * 3f64.sqrt();
        near.clear();
        let centre = centre.map(|v| v as f32);
        self.tree.for_each_within(centre, (self.radius + half_diagonal) as f32 * 1.0001, |slot, _| {
            near.push(&self.by_slot[slot]);
        });
        while !near.len().is_multiple_of(LANES) {
            near.push(&Sample::FAR);
        }
    }
}

/// `(Σ fᵢwᵢ, Σ wᵢ)` at `q` over the samples of `near` within `sqrt(r2)` of it, compiled for AVX2 where the
/// CPU has it.
fn sums(q: &[f64; 3], near: &Columns, r2: f64) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `sums_avx2` only needs the CPU to have AVX2, checked just above.
        #[allow(unsafe_code)]
        return unsafe { sums_avx2(q, near, r2) };
    }
    sums_portable(q, near, r2)
}

/// [`sums`] compiled for CPUs with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sums_avx2(q: &[f64; 3], near: &Columns, r2: f64) -> (f64, f64) {
    sums_portable(q, near, r2)
}

/// [`sums`]' body: FSSR's basis `fᵢ` and weight `wᵢ` (see the parent module) of [`LANES`] samples at a time,
/// with selects for the support test (`|d| ≤ radius`, `|x| < 3σ`, `r < 3σ`) instead of branches.
#[inline(always)]
fn sums_portable(q: &[f64; 3], near: &Columns, r2: f64) -> (f64, f64) {
    let mut fw = [0.0; LANES];
    let mut ws = [0.0; LANES];
    let columns = lanes(&near.p[0])
        .zip(lanes(&near.p[1]))
        .zip(lanes(&near.p[2]))
        .zip(lanes(&near.n[0]).zip(lanes(&near.n[1])).zip(lanes(&near.n[2])))
        .zip(lanes(&near.inv_sigma).zip(lanes(&near.amplitude)));
    for ((((px, py), pz), ((nx, ny), nz)), (is, amp)) in columns {
        for l in 0..LANES {
            let d = [q[0] - px[l], q[1] - py[l], q[2] - pz[l]];
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let u = (d[0] * nx[l] + d[1] * ny[l] + d[2] * nz[l]) * is[l];
            let d2 = dd * (is[l] * is[l]);
            let v2 = (d2 - u * u).max(0.0);
            let inside = dd <= r2 && (-3.0..3.0).contains(&u) && v2 < 9.0;
            let v = v2.sqrt();
            let wx =
                if u < 0.0 { u * u / 9.0 + 2.0 * u / 3.0 + 1.0 } else { 2.0 * u * u * u / 27.0 - u * u / 3.0 + 1.0 };
            let wr = 2.0 * v * v2 / 27.0 - v2 / 3.0 + 1.0;
            let f = u / is[l] * amp[l] * exp(-0.5 * d2);
            let w = if inside { wx * wr } else { 0.0 };
            fw[l] += f * w;
            ws[l] += w;
        }
    }
    (fw.iter().sum(), ws.iter().sum())
}

/// `v` in groups of [`LANES`].
#[inline(always)]
fn lanes(v: &[f64]) -> std::slice::ChunksExact<'_, f64> {
    v.chunks_exact(LANES)
}

#[cfg(test)]
mod tests;
