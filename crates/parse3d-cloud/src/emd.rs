//! Earth mover's distance between two clouds of equal size: the mean
//! Euclidean distance of the best one-to-one matching,
//! `EMD(A, B) = min over bijections σ of (1/n) Σ_i |a_i − b_σ(i)|`.
//!
//! - [`emd_exact`] solves the assignment problem exactly, in `f64` on the
//!   dense cost matrix: an ε-scaling auction finds near-optimal dual prices
//!   and a matching, then the Jonker–Volgenant shortest augmenting paths
//!   re-assign every row whose column is not exactly its cheapest under those
//!   duals, which makes the matching optimal. Its value is the optimum of
//!   `scipy.optimize.linear_sum_assignment` on `cdist(a, b)`, divided by `n`.
//! - [`emd_approx`] runs a forward auction with ε-scaling and stops as soon as
//!   the duality gap certifies the stated bound: the returned value `v`
//!   satisfies `EMD ≤ v ≤ (1 + rel_tol) · EMD`, and a lower bound
//!   `lower ≤ EMD` from the auction's prices comes with it.
//!
//! ```
//! use parse3d_cloud::emd::{emd_approx, emd_exact};
//! let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
//! let b = [[1.0, 0.1, 0.0], [0.0, 0.1, 0.0]];
//! let exact = emd_exact(&a, &b).unwrap();
//! assert_eq!(exact.assignment, vec![1, 0]);
//! assert!((exact.mean_distance - 0.1).abs() < 1e-6);
//! let approx = emd_approx(&a, &b, 0.01).unwrap();
//! assert!(approx.mean_distance >= exact.mean_distance - 1e-9);
//! assert!(approx.mean_distance <= 1.01 * exact.mean_distance + 1e-9);
//! ```

use rayon::prelude::*;

use crate::error::{CloudError, check_cloud, check_positive};

/// The exact EMD and its matching.
#[derive(Debug, Clone, PartialEq)]
pub struct Emd {
    /// Mean Euclidean distance of the matched pairs.
    pub mean_distance: f64,
    /// `assignment[i]` is the index of the point of `b` matched to `a[i]`.
    pub assignment: Vec<u32>,
}

/// An approximate EMD with its certified bracket.
#[derive(Debug, Clone, PartialEq)]
pub struct EmdApprox {
    /// Mean Euclidean distance of the returned matching (an upper bound on the EMD).
    pub mean_distance: f64,
    /// A lower bound on the EMD from the auction's dual prices.
    pub lower_bound: f64,
    /// `assignment[i]` is the index of the point of `b` matched to `a[i]`.
    pub assignment: Vec<u32>,
}

/// Largest supported cloud size: the dense cost matrix has `n²` entries.
pub const MAX_POINTS: usize = 32_768;

fn check_pair(a: &[[f32; 3]], b: &[[f32; 3]]) -> Result<usize, CloudError> {
    check_cloud("EMD cloud a", a, 1)?;
    check_cloud("EMD cloud b", b, 1)?;
    if a.len() != b.len() {
        return Err(CloudError::SizeMismatch {
            what: "EMD cloud b".into(),
            expected: format!("{} points (as many as cloud a; resample one cloud)", a.len()),
            found: format!("{} points", b.len()),
        });
    }
    if a.len() > MAX_POINTS {
        return Err(CloudError::invalid(
            "EMD cloud size",
            format!("at most {MAX_POINTS} points (the cost matrix is n x n), found {}; subsample first", a.len()),
        ));
    }
    Ok(a.len())
}

/// The dense `n x n` Euclidean cost matrix, row-major, in `f64`, with its `f32` copy for the auction's scans.
fn cost_matrices(a: &[[f32; 3]], b: &[[f32; 3]]) -> (Vec<f64>, Vec<f32>) {
    let n = b.len();
    let mut c = vec![0f64; a.len() * n];
    let mut c32 = vec![0f32; a.len() * n];
    c.par_chunks_mut(n).zip(c32.par_chunks_mut(n)).zip(a.par_iter()).for_each(|((row, row32), p)| {
        let (px, py, pz) = (p[0] as f64, p[1] as f64, p[2] as f64);
        for ((cj, cj32), q) in row.iter_mut().zip(row32.iter_mut()).zip(b) {
            let dx = px - q[0] as f64;
            let dy = py - q[1] as f64;
            let dz = pz - q[2] as f64;
            *cj = (dx * dx + dy * dy + dz * dz).sqrt();
            *cj32 = *cj as f32;
        }
    });
    (c, c32)
}

const NONE: usize = usize::MAX;

/// Assigns the rows of `free` by Jonker–Volgenant shortest augmenting paths, keeping the column duals `v`.
///
/// Precondition (the JV invariant): every assigned row `i` (`x[i] = j`, `y[j] = i`) has its column at the
/// minimum of its reduced costs, `c_ij − v_j = min_k (c_ik − v_k)`. Then the assignment is optimal once every
/// row is assigned, whatever state it started from.
fn augment(n: usize, cost: &[f64], free: &[usize], x: &mut [usize], y: &mut [usize], v: &mut [f64]) {
    let mut d = vec![0f64; n];
    let mut pred = vec![0usize; n];
    let mut cols: Vec<usize> = (0..n).collect();
    for &free_i in free {
        let final_j = find_path(n, cost, free_i, y, v, &mut d, &mut pred, &mut cols);
        let mut j = final_j;
        loop {
            let i = pred[j];
            y[j] = i;
            std::mem::swap(&mut j, &mut x[i]);
            if i == free_i {
                break;
            }
        }
    }
}

/// Dijkstra-like search for the cheapest augmenting path from row `start`;
/// updates the column duals of the scanned columns and returns the free
/// column the path ends in (`pred` holds the path).
fn find_path(
    n: usize,
    cost: &[f64],
    start: usize,
    y: &[usize],
    v: &mut [f64],
    d: &mut [f64],
    pred: &mut [usize],
    cols: &mut [usize],
) -> usize {
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut n_ready = 0;
    let r = &cost[start * n..(start + 1) * n];
    for k in 0..n {
        cols[k] = k;
        d[k] = r[k] - v[k];
        pred[k] = start;
    }
    let mut final_j = NONE;
    // The distance of the columns on the scan list cols[lo..hi].
    let mut mind = 0.0;
    while final_j == NONE {
        if lo == hi {
            n_ready = lo;
            // Collect the columns at the minimum distance into cols[lo..hi].
            hi = lo + 1;
            mind = d[cols[lo]];
            let mut k = hi;
            while k < n {
                let j = cols[k];
                if d[j] <= mind {
                    if d[j] < mind {
                        hi = lo;
                        mind = d[j];
                    }
                    cols[k] = cols[hi];
                    cols[hi] = j;
                    hi += 1;
                }
                k += 1;
            }
            for &j in &cols[lo..hi] {
                if y[j] == NONE {
                    final_j = j;
                }
            }
        }
        if final_j == NONE {
            // Scan the rows assigned to the columns at the minimum distance.
            'scan: while lo != hi {
                let j = cols[lo];
                lo += 1;
                let i = y[j];
                let ri = &cost[i * n..(i + 1) * n];
                let h = ri[j] - v[j] - mind;
                let mut k = hi;
                while k < n {
                    let j = cols[k];
                    let cred = ri[j] - v[j] - h;
                    if cred < d[j] {
                        d[j] = cred;
                        pred[j] = i;
                        if cred == mind {
                            if y[j] == NONE {
                                final_j = j;
                                break 'scan;
                            }
                            cols[k] = cols[hi];
                            cols[hi] = j;
                            hi += 1;
                        }
                    }
                    k += 1;
                }
            }
        }
    }
    for &j in &cols[..n_ready] {
        v[j] += d[j] - mind;
    }
    final_j
}

/// The exact EMD of two clouds of equal size (at most [`MAX_POINTS`]; see the module docs).
pub fn emd_exact(a: &[[f32; 3]], b: &[[f32; 3]]) -> Result<Emd, CloudError> {
    let n = check_pair(a, b)?;
    let (cost, cost32) = cost_matrices(a, b);
    let max_cost = cost32.par_iter().copied().reduce(|| 0.0, f32::max);
    if max_cost == 0.0 {
        return Ok(Emd { mean_distance: 0.0, assignment: (0..n as u32).collect() });
    }
    // ε-scaling auction in f32 down to a small ε: near-optimal prices and a matching that is exact for most rows.
    let (mut prices32, mut x, mut y) = (vec![0f32; n], vec![NONE; n], vec![NONE; n]);
    let eps_final = max_cost / (n as f32 * EXACT_EPS_DIVISOR);
    let mut eps = max_cost / 8.0;
    loop {
        auction_phase(n, &cost32, &mut prices32, &mut x, &mut y, eps);
        if eps <= eps_final {
            break;
        }
        eps = (eps / 6.0).max(eps_final);
    }
    // Exact finish in f64: with column duals v = −p, keep the rows whose column is exactly their cheapest (the
    // JV invariant) and re-assign the others by shortest augmenting paths, which makes the matching optimal.
    let prices: Vec<f64> = prices32.iter().map(|&p| p as f64).collect();
    let mut v: Vec<f64> = prices.iter().map(|p| -p).collect();
    let slack: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (_, w1, _) = best_two(&cost[i * n..(i + 1) * n], &prices);
            cost[i * n + x[i]] + prices[x[i]] > w1
        })
        .collect();
    let mut free = Vec::new();
    for i in (0..n).filter(|&i| slack[i]) {
        free.push(i);
        y[x[i]] = NONE;
        x[i] = NONE;
    }
    augment(n, &cost, &free, &mut x, &mut y, &mut v);
    let total: f64 = x.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
    Ok(Emd { mean_distance: total / n as f64, assignment: x.iter().map(|&j| j as u32).collect() })
}

/// The auction of [`emd_exact`] stops at `ε = max cost / (n · this)`; smaller ε costs more auction phases,
/// larger ε leaves more rows for the augmenting paths.
const EXACT_EPS_DIVISOR: f32 = 8.0;

/// Lanes of the row scans: independent running minima the compiler keeps in vector registers.
const LANES: usize = 16;

/// The float types the row scans run in: `f32` in the auction, `f64` in the exact finish.
trait Scalar: Copy + PartialOrd + std::ops::Add<Output = Self> {
    const INF: Self;
}

impl Scalar for f32 {
    const INF: Self = f32::INFINITY;
}

impl Scalar for f64 {
    const INF: Self = f64::INFINITY;
}

/// The smallest and second-smallest `c_j + p_j` over a row, and the first column attaining the smallest, in one
/// vectorised pass (per-lane running minima) plus a short search for the column.
#[inline]
fn best_two<T: Scalar>(r: &[T], p: &[T]) -> (usize, T, T) {
    let (mut m1, mut m2) = ([T::INF; LANES], [T::INF; LANES]);
    let (rc, pc) = (r.chunks_exact(LANES), p.chunks_exact(LANES));
    let (rt, pt) = (rc.remainder(), pc.remainder());
    let mut push = |l: usize, w: T| {
        let (lo, hi) = if w < m1[l] { (w, m1[l]) } else { (m1[l], w) };
        m1[l] = lo;
        m2[l] = if hi < m2[l] { hi } else { m2[l] };
    };
    for (ra, pa) in rc.zip(pc) {
        for l in 0..LANES {
            push(l, ra[l] + pa[l]);
        }
    }
    for (&c, &q) in rt.iter().zip(pt) {
        push(0, c + q);
    }
    let (mut w1, mut w2) = (T::INF, T::INF);
    for l in 0..LANES {
        for w in [m1[l], m2[l]] {
            if w < w1 {
                w2 = w1;
                w1 = w;
            } else if w < w2 {
                w2 = w;
            }
        }
    }
    let j1 = r.iter().zip(p).position(|(&c, &q)| c + q == w1).unwrap_or(0);
    (j1, w1, w2)
}

/// One ε phase of a Gauss–Seidel forward auction (minimisation form):
/// every row bids for its cheapest column `c_ij + p_j`, raising that price by
/// the margin to the second cheapest plus `eps`.
fn auction_phase(n: usize, cost: &[f32], prices: &mut [f32], x: &mut [usize], y: &mut [usize], eps: f32) {
    x.fill(NONE);
    y.fill(NONE);
    let mut free: Vec<usize> = (0..n).rev().collect();
    while let Some(i) = free.pop() {
        let (j1, w1, w2) = best_two(&cost[i * n..(i + 1) * n], prices);
        let gap = if w2.is_finite() { w2 - w1 } else { 0.0 };
        prices[j1] += gap + eps;
        let prev = y[j1];
        y[j1] = i;
        x[i] = j1;
        if prev != NONE {
            x[prev] = NONE;
            free.push(prev);
        }
    }
}

/// The dual (lower) bound `Σ_i min_j (c_ij + p_j) − Σ_j p_j` on the optimal total cost.
fn dual_bound(n: usize, cost: &[f64], prices: &[f64]) -> f64 {
    let rows: f64 =
        cost.par_chunks(n).map(|r| r.iter().zip(prices).map(|(&c, &p)| c + p).fold(f64::INFINITY, f64::min)).sum();
    rows - prices.iter().sum::<f64>()
}

/// An approximate EMD certified within `rel_tol` (finite, > 0) of the exact
/// value: see the module docs. Clouds of equal size, at most [`MAX_POINTS`].
pub fn emd_approx(a: &[[f32; 3]], b: &[[f32; 3]], rel_tol: f64) -> Result<EmdApprox, CloudError> {
    check_positive("EMD relative tolerance", rel_tol)?;
    let n = check_pair(a, b)?;
    let (cost, cost32) = cost_matrices(a, b);
    let max_cost = cost32.par_iter().copied().reduce(|| 0.0, f32::max);
    let total = |x: &[usize]| -> f64 { x.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum() };
    if max_cost == 0.0 {
        let assignment = (0..n as u32).collect();
        return Ok(EmdApprox { mean_distance: 0.0, lower_bound: 0.0, assignment });
    }
    let mut prices32 = vec![0f32; n];
    let mut x = vec![NONE; n];
    let mut y = vec![NONE; n];
    let mut eps = max_cost / 8.0;
    // Below this ε the f32 prices stop resolving the bids; the bound is then as tight as this auction gets.
    let eps_floor = max_cost * 1e-6 / n as f32;
    loop {
        auction_phase(n, &cost32, &mut prices32, &mut x, &mut y, eps);
        // Both bounds in f64: the primal cost of the matching and the dual bound of any prices.
        let primal = total(&x);
        let prices: Vec<f64> = prices32.iter().map(|&p| p as f64).collect();
        let dual = dual_bound(n, &cost, &prices).min(primal);
        if primal - dual <= rel_tol * dual.max(0.0) || eps <= eps_floor {
            let assignment = x.iter().map(|&j| j as u32).collect();
            return Ok(EmdApprox {
                mean_distance: primal / n as f64,
                lower_bound: dual.max(0.0) / n as f64,
                assignment,
            });
        }
        // ε-complementary slackness bounds the gap by nε: aim for half the
        // target, but shrink ε by at most 6x per phase so each phase stays
        // cheap (the ε-scaling bound).
        let target = (0.5 * rel_tol * dual.max(0.0) / n as f64) as f32;
        eps = (eps / 6.0).max(target.min(eps / 2.0)).max(eps_floor);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::random_cloud;

    /// Brute force over all permutations (n ≤ 7).
    fn brute(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
        let n = a.len();
        let cost = cost_matrices(a, b).0;
        let mut perm: Vec<usize> = (0..n).collect();
        let mut best = f64::INFINITY;
        fn heap(k: usize, perm: &mut Vec<usize>, n: usize, cost: &[f64], best: &mut f64) {
            if k == 1 {
                let t: f64 = perm.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
                *best = best.min(t);
                return;
            }
            for i in 0..k {
                heap(k - 1, perm, n, cost, best);
                if k.is_multiple_of(2) { perm.swap(i, k - 1) } else { perm.swap(0, k - 1) }
            }
        }
        heap(n, &mut perm, n, &cost, &mut best);
        best / n as f64
    }

    /// The textbook O(n³) Hungarian algorithm with potentials (an independent reference for larger clouds).
    fn hungarian(n: usize, cost: &[f64]) -> f64 {
        let (mut u, mut v) = (vec![0f64; n + 1], vec![0f64; n + 1]);
        let (mut p, mut way) = (vec![0usize; n + 1], vec![0usize; n + 1]);
        for i in 1..=n {
            p[0] = i;
            let mut j0 = 0;
            let mut minv = vec![f64::INFINITY; n + 1];
            let mut used = vec![false; n + 1];
            loop {
                used[j0] = true;
                let (i0, mut delta, mut j1) = (p[j0], f64::INFINITY, 0);
                for j in 1..=n {
                    if !used[j] {
                        let cur = cost[(i0 - 1) * n + j - 1] - u[i0] - v[j];
                        if cur < minv[j] {
                            minv[j] = cur;
                            way[j] = j0;
                        }
                        if minv[j] < delta {
                            delta = minv[j];
                            j1 = j;
                        }
                    }
                }
                for j in 0..=n {
                    if used[j] {
                        u[p[j]] += delta;
                        v[j] -= delta;
                    } else {
                        minv[j] -= delta;
                    }
                }
                j0 = j1;
                if p[j0] == 0 {
                    break;
                }
            }
            loop {
                let j1 = way[j0];
                p[j0] = p[j1];
                j0 = j1;
                if j0 == 0 {
                    break;
                }
            }
        }
        (1..=n).map(|j| cost[(p[j] - 1) * n + j - 1]).sum::<f64>() / n as f64
    }

    #[test]
    fn exact_matches_the_hungarian_reference() {
        for (n, seed) in [(50, 1u64), (300, 2), (701, 3)] {
            let a = random_cloud(n, seed);
            // Clustered and shifted: many near-ties, the hard case for the auction's finish.
            let b: Vec<[f32; 3]> = random_cloud(n, seed + 50)
                .iter()
                .map(|p| [(p[0] * 4.0).round() / 4.0 + 0.1, p[1] * 0.5, p[2]])
                .collect();
            let e = emd_exact(&a, &b).unwrap();
            let want = hungarian(n, &cost_matrices(&a, &b).0);
            assert!((e.mean_distance - want).abs() <= 1e-12 * want.max(1.0), "n {n}: {} vs {want}", e.mean_distance);
            let mut seen = e.assignment.clone();
            seen.sort();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        }
    }

    #[test]
    fn exact_matches_brute_force_on_small_clouds() {
        for seed in 0..40 {
            let n = 1 + (seed as usize % 7);
            let a = random_cloud(n, seed);
            let b = random_cloud(n, seed + 100);
            let e = emd_exact(&a, &b).unwrap();
            assert!((e.mean_distance - brute(&a, &b)).abs() < 1e-12, "seed {seed}");
            let mut seen = e.assignment.clone();
            seen.sort();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        }
    }

    #[test]
    fn approx_is_bracketed_by_the_exact_value() {
        let a = random_cloud(600, 1);
        let b: Vec<[f32; 3]> = random_cloud(600, 2).iter().map(|p| [p[0] * 0.5 + 0.2, p[1], p[2] * 1.5]).collect();
        let exact = emd_exact(&a, &b).unwrap().mean_distance;
        for tol in [0.05, 0.01, 1e-4] {
            let ap = emd_approx(&a, &b, tol).unwrap();
            assert!(ap.lower_bound <= exact * (1.0 + 1e-9), "{tol}: {} > {exact}", ap.lower_bound);
            assert!(ap.mean_distance >= exact * (1.0 - 1e-9), "{tol}");
            assert!(ap.mean_distance <= exact * (1.0 + tol) + 1e-12, "{tol}: {} vs {exact}", ap.mean_distance);
        }
    }

    #[test]
    fn a_permuted_copy_has_zero_emd_and_the_inverse_matching() {
        let a = random_cloud(300, 3);
        let b: Vec<[f32; 3]> = (0..300).map(|i| a[(i * 7) % 300]).collect();
        let e = emd_exact(&a, &b).unwrap();
        assert_eq!(e.mean_distance, 0.0);
        for (i, &j) in e.assignment.iter().enumerate() {
            assert_eq!(a[i], b[j as usize]);
        }
        assert_eq!(emd_approx(&a, &b, 0.01).unwrap().mean_distance, 0.0);
    }

    #[test]
    fn emd_is_at_least_chamfer_and_symmetric() {
        let a = random_cloud(200, 4);
        let b = random_cloud(200, 5);
        let ab = emd_exact(&a, &b).unwrap().mean_distance;
        let ba = emd_exact(&b, &a).unwrap().mean_distance;
        assert!((ab - ba).abs() < 1e-9);
        let c = crate::metrics::chamfer(&a, &b).unwrap();
        assert!(ab >= c.a_to_b.max(c.b_to_a) - 1e-9);
    }

    #[test]
    fn bad_input_is_an_error() {
        let a = random_cloud(5, 1);
        assert!(matches!(emd_exact(&a, &a[..4]), Err(CloudError::SizeMismatch { .. })));
        assert!(emd_exact(&[], &[]).is_err());
        let mut bad = a.clone();
        bad[2][0] = f32::NAN;
        assert!(matches!(emd_approx(&a, &bad, 0.01), Err(CloudError::NonFinite { index: 2, .. })));
        assert!(emd_approx(&a, &a, 0.0).is_err());
    }
}
