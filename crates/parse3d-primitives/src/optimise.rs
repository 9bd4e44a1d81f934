//! L-BFGS stages over a subset of a box's parameters (f64).
//!
//! Algorithm 6.2 alternates the size and centre `(S, T)` with the rotation
//! `θ`: each stage maximises the field energy over one block with the other
//! held fixed, by L-BFGS with an Armijo backtracking line search.
//!
//! # Why not argmin's L-BFGS
//! The field energy is not concave: along a line search the curvature is
//! often negative. argmin's L-BFGS keeps every `(s, y)` pair, so a pair with
//! `sᵀy ≤ 0` turns the next direction uphill, the backtracking then shrinks
//! the step until the cost no longer changes, and argmin reports
//! convergence. On a slab 37 voxels wide, a box stopped at 10 x 4 voxels
//! after two iterations, at a fifth of the slab box's energy. Here:
//! - a pair is kept only when `sᵀy > 0` (the curvature condition), so the
//!   inverse-Hessian estimate stays positive definite;
//! - a direction that is not downhill is replaced by steepest descent;
//! - the first step (and any after a reset) is scaled to move the
//!   parameters by [`FIRST_STEP`], not by the gradient's magnitude (the
//!   energy is a volume times a density, in the thousands).

use std::ops::Range;

use crate::field::{BoxParams, Field, N_PARAMS, Scratch};

/// The size and centre block `(S, T)`.
pub const SIZE_AND_CENTRE: Range<usize> = 0..6;
/// The rotation block `θ`.
pub const ROTATION: Range<usize> = 6..9;

/// Memory of the L-BFGS inverse-Hessian estimate (pairs kept).
const LBFGS_MEMORY: usize = 5;

/// Cost evaluations a stage may spend per L-BFGS iteration.
pub const EVALS_PER_ITER: u64 = 4;

/// Length of the first step of a stage, in parameter units (log half-sizes,
/// voxels, radians).
pub const FIRST_STEP: f64 = 0.5;

/// Sufficient decrease of the Armijo condition.
const ARMIJO: f64 = 1e-4;

/// Log half-sizes outside this range (half-sizes of 0.05 to 400 voxels) cost
/// `+inf`, so a long line-search step backs off instead of overflowing.
const LOG_HALF_RANGE: Range<f64> = -3.0..6.0;

/// How long one L-BFGS stage may run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// At most this many iterations, and [`EVALS_PER_ITER`] times as many
    /// energy evaluations.
    pub max_iters: u64,
    /// Stop once an iteration changes the energy by less than this fraction
    /// of the start's energy (0: only the iteration cap stops it).
    pub tolerance: f64,
}

/// The cost `−E` of one block of parameters, with its gradient.
struct Stage<'a> {
    field: &'a Field,
    base: BoxParams,
    free: Range<usize>,
    scratch: Scratch,
    evals_left: u64,
}

impl Stage<'_> {
    /// `(−E, −∂E/∂x)` at the free parameters `x` into `grad`; `None` once the
    /// evaluation budget is spent. Parameters out of range cost `+inf`.
    fn eval(&mut self, x: &[f64], grad: &mut [f64]) -> Option<f64> {
        if self.evals_left == 0 {
            return None;
        }
        self.evals_left -= 1;
        let mut p = self.base;
        p.0[self.free.clone()].copy_from_slice(x);
        if !p.0.iter().all(|v| v.is_finite()) || !p.0[..3].iter().all(|u| LOG_HALF_RANGE.contains(u)) {
            grad.fill(0.0);
            return Some(f64::INFINITY);
        }
        let (e, g) = self.field.energy_and_gradient(&p, &mut self.scratch);
        for (out, v) in grad.iter_mut().zip(&g[self.free.clone()]) {
            *out = -v;
        }
        Some(-e)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The L-BFGS direction `−H·g` from the kept pairs (two-loop recursion).
fn direction(g: &[f64], pairs: &[(Vec<f64>, Vec<f64>, f64)], d: &mut [f64]) {
    d.copy_from_slice(g);
    let mut alphas = [0.0; LBFGS_MEMORY];
    for (k, (s, y, rho)) in pairs.iter().enumerate().rev() {
        let a = rho * dot(s, d);
        alphas[k] = a;
        for (di, yi) in d.iter_mut().zip(y) {
            *di -= a * yi;
        }
    }
    if let Some((s, y, _)) = pairs.last() {
        let gamma = dot(s, y) / dot(y, y);
        d.iter_mut().for_each(|v| *v *= gamma);
    }
    for (k, (s, y, rho)) in pairs.iter().enumerate() {
        let b = rho * dot(y, d);
        for (di, si) in d.iter_mut().zip(s) {
            *di += (alphas[k] - b) * si;
        }
    }
    d.iter_mut().for_each(|v| *v = -*v);
}

/// Maximises `field`'s energy over the parameters `free` of `start` (the
/// others fixed) within `budget`. Returns the best parameters evaluated
/// (`start` when none beats it).
pub fn maximise(field: &Field, start: BoxParams, free: Range<usize>, budget: Budget) -> BoxParams {
    debug_assert!(free.end <= N_PARAMS);
    let n = free.len();
    let mut stage = Stage {
        field,
        base: start,
        free: free.clone(),
        scratch: Scratch::default(),
        evals_left: EVALS_PER_ITER * budget.max_iters.max(1),
    };
    let mut x = start.0[free.clone()].to_vec();
    let mut g = vec![0.0; n];
    let Some(mut cost) = stage.eval(&x, &mut g) else { return start };
    if !cost.is_finite() {
        return start;
    }
    let (start_cost, tol) = (cost, budget.tolerance * cost.abs());
    let mut pairs: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::with_capacity(LBFGS_MEMORY);
    let (mut d, mut x_new, mut g_new) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    'iterations: for _ in 0..budget.max_iters {
        let g_norm = dot(&g, &g).sqrt();
        if g_norm < 1e-12 {
            break;
        }
        direction(&g, &pairs, &mut d);
        let mut slope = dot(&g, &d);
        if pairs.is_empty() || slope >= 0.0 {
            // Steepest descent, of length FIRST_STEP.
            pairs.clear();
            d.iter_mut().zip(&g).for_each(|(di, gi)| *di = -gi * FIRST_STEP / g_norm);
            slope = dot(&g, &d);
        }
        let mut step = 1.0;
        let new_cost = loop {
            for ((xn, xi), di) in x_new.iter_mut().zip(&x).zip(&d) {
                *xn = xi + step * di;
            }
            let Some(c) = stage.eval(&x_new, &mut g_new) else { break 'iterations };
            if c <= cost + ARMIJO * step * slope {
                break c;
            }
            step *= 0.5;
        };
        // The new pair, in the oldest pair's storage once the memory is full.
        let (mut s, mut y, _) =
            if pairs.len() == LBFGS_MEMORY { pairs.remove(0) } else { (vec![0.0; n], vec![0.0; n], 0.0) };
        for k in 0..n {
            s[k] = x_new[k] - x[k];
            y[k] = g_new[k] - g[k];
        }
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() {
            pairs.push((s, y, 1.0 / sy));
        }
        let change = cost - new_cost;
        x.copy_from_slice(&x_new);
        g.copy_from_slice(&g_new);
        cost = new_cost;
        if change < tol {
            break;
        }
    }
    // Every accepted step lowered the cost, so `x` is the best point seen.
    let mut out = start;
    if cost < start_cost {
        out.0[free].copy_from_slice(&x);
    }
    out
}

/// The alternation of Algorithm 6.2 at one kernel width: `(S, T)`, then `θ`,
/// `rounds` times.
pub fn alternate(field: &Field, start: BoxParams, rounds: usize, budget: Budget) -> BoxParams {
    let mut p = start;
    for _ in 0..rounds {
        p = maximise(field, p, SIZE_AND_CENTRE, budget);
        p = maximise(field, p, ROTATION, budget);
    }
    p
}

#[cfg(test)]
mod tests;
