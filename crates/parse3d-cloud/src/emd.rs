//! Earth mover's distance between two clouds of equal size: the mean
//! Euclidean distance of the best one-to-one matching,
//! `EMD(A, B) = min over bijections σ of (1/n) Σ_i |a_i − b_σ(i)|`.
//!
//! - [`emd_exact`] solves the assignment problem exactly with the
//!   Jonker–Volgenant algorithm (column reduction, augmenting row reduction,
//!   then shortest augmenting paths), in `f64` on the dense cost matrix. Its
//!   value is the optimum of `scipy.optimize.linear_sum_assignment` on
//!   `cdist(a, b)`, divided by `n`.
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

/// The dense `n x n` Euclidean cost matrix, row-major, in `f64`.
fn cost_matrix(a: &[[f32; 3]], b: &[[f32; 3]]) -> Vec<f64> {
    let n = b.len();
    let mut c = vec![0f64; a.len() * n];
    c.par_chunks_mut(n).zip(a.par_iter()).for_each(|(row, p)| {
        let (px, py, pz) = (p[0] as f64, p[1] as f64, p[2] as f64);
        for (cj, q) in row.iter_mut().zip(b) {
            let dx = px - q[0] as f64;
            let dy = py - q[1] as f64;
            let dz = pz - q[2] as f64;
            *cj = (dx * dx + dy * dy + dz * dz).sqrt();
        }
    });
    c
}

const NONE: usize = usize::MAX;

/// Jonker–Volgenant on a dense square cost matrix; returns `x` (column of each row).
fn lapjv(n: usize, cost: &[f64]) -> Vec<usize> {
    let row = |i: usize| &cost[i * n..(i + 1) * n];
    let mut x = vec![NONE; n];
    let mut y = vec![NONE; n];
    let mut v = vec![f64::INFINITY; n];
    // Column reduction.
    for i in 0..n {
        for (j, &c) in row(i).iter().enumerate() {
            if c < v[j] {
                v[j] = c;
                y[j] = i;
            }
        }
    }
    let mut unique = vec![true; n];
    for j in (0..n).rev() {
        let i = y[j];
        if x[i] == NONE {
            x[i] = j;
        } else {
            unique[i] = false;
            y[j] = NONE;
        }
    }
    // Reduction transfer.
    let mut free = Vec::with_capacity(n);
    for i in 0..n {
        if x[i] == NONE {
            free.push(i);
        } else if unique[i] {
            let j = x[i];
            let mut min = f64::INFINITY;
            for (j2, &c) in row(i).iter().enumerate() {
                if j2 != j {
                    min = min.min(c - v[j2]);
                }
            }
            if min.is_finite() {
                v[j] -= min;
            }
        }
    }
    // Augmenting row reduction, twice.
    for _ in 0..2 {
        if free.is_empty() || n == 1 {
            break;
        }
        let n_free = free.len();
        let mut current = 0;
        let mut new_free = 0;
        let mut rr_cnt = 0usize;
        while current < n_free {
            rr_cnt += 1;
            let free_i = free[current];
            current += 1;
            let r = row(free_i);
            let (mut j1, mut v1, mut j2, mut v2) = (0, r[0] - v[0], NONE, f64::INFINITY);
            for j in 1..n {
                let c = r[j] - v[j];
                if c < v2 {
                    if c >= v1 {
                        v2 = c;
                        j2 = j;
                    } else {
                        v2 = v1;
                        v1 = c;
                        j2 = j1;
                        j1 = j;
                    }
                }
            }
            let mut i0 = y[j1];
            let v1_new = v[j1] - (v2 - v1);
            let v1_lowers = v1_new < v[j1];
            if rr_cnt < current * n {
                if v1_lowers {
                    v[j1] = v1_new;
                } else if i0 != NONE && j2 != NONE {
                    j1 = j2;
                    i0 = y[j2];
                }
                if i0 != NONE {
                    if v1_lowers {
                        current -= 1;
                        free[current] = i0;
                    } else {
                        free[new_free] = i0;
                        new_free += 1;
                    }
                }
            } else if i0 != NONE {
                free[new_free] = i0;
                new_free += 1;
            }
            x[free_i] = j1;
            y[j1] = free_i;
        }
        free.truncate(new_free);
    }
    // Shortest augmenting paths for the rows still free.
    let mut d = vec![0f64; n];
    let mut pred = vec![0usize; n];
    let mut cols: Vec<usize> = (0..n).collect();
    for &free_i in &free {
        let final_j = find_path(n, cost, free_i, &y, &mut v, &mut d, &mut pred, &mut cols);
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
    x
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
    let cost = cost_matrix(a, b);
    let x = lapjv(n, &cost);
    let total: f64 = x.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
    Ok(Emd { mean_distance: total / n as f64, assignment: x.iter().map(|&j| j as u32).collect() })
}

/// One ε phase of a Gauss–Seidel forward auction (minimisation form):
/// every row bids for its cheapest column `c_ij + p_j`, raising that price by
/// the margin to the second cheapest plus `eps`.
fn auction_phase(n: usize, cost: &[f64], prices: &mut [f64], x: &mut [usize], y: &mut [usize], eps: f64) {
    x.fill(NONE);
    y.fill(NONE);
    let mut free: Vec<usize> = (0..n).rev().collect();
    while let Some(i) = free.pop() {
        let r = &cost[i * n..(i + 1) * n];
        let (mut j1, mut w1, mut w2) = (0, f64::INFINITY, f64::INFINITY);
        for (j, (&c, &p)) in r.iter().zip(prices.iter()).enumerate() {
            let w = c + p;
            if w < w2 {
                if w < w1 {
                    w2 = w1;
                    w1 = w;
                    j1 = j;
                } else {
                    w2 = w;
                }
            }
        }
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
    let cost = cost_matrix(a, b);
    let max_cost = cost.par_iter().copied().reduce(|| 0.0, f64::max);
    let total = |x: &[usize]| -> f64 { x.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum() };
    if max_cost == 0.0 {
        let assignment = (0..n as u32).collect();
        return Ok(EmdApprox { mean_distance: 0.0, lower_bound: 0.0, assignment });
    }
    let mut prices = vec![0f64; n];
    let mut x = vec![NONE; n];
    let mut y = vec![NONE; n];
    let mut eps = max_cost / 8.0;
    // Below this ε the phase is exact up to rounding; stop scaling there.
    let eps_floor = max_cost * 1e-12 / n as f64;
    loop {
        auction_phase(n, &cost, &mut prices, &mut x, &mut y, eps);
        let primal = total(&x);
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
        let target = 0.5 * rel_tol * dual.max(0.0) / n as f64;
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
        let cost = cost_matrix(a, b);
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
