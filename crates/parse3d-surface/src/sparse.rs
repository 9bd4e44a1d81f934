//! A symmetric sparse matrix in compressed rows and a Jacobi-preconditioned conjugate-gradient solver for
//! `N` right-hand sides at once (each with its own step sizes), all in `f64`.

use rayon::prelude::*;

/// A square sparse matrix in compressed sparse rows.
pub(crate) struct Csr {
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

impl Csr {
    /// The `n × n` matrix summing the `(row, column, value)` triplets (repeats add up).
    pub fn from_triplets(n: usize, mut t: Vec<(u32, u32, f64)>) -> Self {
        t.par_sort_unstable_by_key(|e| (e.0, e.1));
        let mut row_ptr = vec![0usize; n + 1];
        let mut cols = Vec::with_capacity(t.len());
        let mut vals: Vec<f64> = Vec::with_capacity(t.len());
        let mut last = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = vals.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            row_ptr[r as usize + 1] += 1;
            cols.push(c);
            vals.push(v);
        }
        for i in 0..n {
            row_ptr[i + 1] += row_ptr[i];
        }
        Self { row_ptr, cols, vals }
    }

    /// The diagonal.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.row_ptr.len() - 1)
            .into_par_iter()
            .map(|r| {
                let range = self.row_ptr[r]..self.row_ptr[r + 1];
                self.cols[range.clone()]
                    .iter()
                    .zip(&self.vals[range])
                    .find(|(c, _)| **c as usize == r)
                    .map_or(0.0, |(_, v)| *v)
            })
            .collect()
    }

    /// `y = A x` for `N` columns at once.
    pub fn mul<const N: usize>(&self, x: &[[f64; N]], y: &mut [[f64; N]]) {
        y.par_iter_mut().enumerate().with_min_len(1024).for_each(|(r, out)| {
            let mut acc = [0.0; N];
            for k in self.row_ptr[r]..self.row_ptr[r + 1] {
                let (c, v) = (self.cols[k] as usize, self.vals[k]);
                for d in 0..N {
                    acc[d] += v * x[c][d];
                }
            }
            *out = acc;
        });
    }
}

/// The outcome of [`pcg`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solve {
    /// Iterations run.
    pub iterations: usize,
    /// The largest relative residual `‖b − Ax‖ / ‖b‖` over the columns.
    pub residual: f64,
}

fn dots<const N: usize>(a: &[[f64; N]], b: &[[f64; N]]) -> [f64; N] {
    a.par_iter()
        .zip(b)
        .with_min_len(4096)
        .fold(
            || [0.0; N],
            |mut s, (u, v)| {
                for d in 0..N {
                    s[d] += u[d] * v[d];
                }
                s
            },
        )
        .reduce(
            || [0.0; N],
            |mut s, t| {
                for d in 0..N {
                    s[d] += t[d];
                }
                s
            },
        )
}

/// Solves `A x = b` (symmetric positive definite `A`, given as `apply(x, y)`: `y = A x`, and its diagonal)
/// by conjugate gradients with a Jacobi preconditioner, from the initial `x`, until every column's relative
/// residual is below `tol` or `max_iter` iterations ran.
pub(crate) fn pcg<const N: usize>(
    apply: impl Fn(&[[f64; N]], &mut [[f64; N]]),
    diag: &[f64],
    b: &[[f64; N]],
    x: &mut [[f64; N]],
    tol: f64,
    max_iter: usize,
) -> Solve {
    let n = b.len();
    let inv: Vec<f64> = diag.iter().map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 }).collect();
    let mut r = vec![[0.0; N]; n];
    apply(x, &mut r);
    r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = std::array::from_fn(|d| bi[d] - ri[d]));
    let bnorm = dots(b, b).map(|v| v.sqrt().max(f64::MIN_POSITIVE));
    let mut z: Vec<[f64; N]> = r.par_iter().zip(&inv).map(|(ri, m)| ri.map(|v| v * m)).collect();
    let mut p = z.clone();
    let mut ap = vec![[0.0; N]; n];
    let mut rz = dots(&r, &z);
    let residual_of = |r: &[[f64; N]]| {
        let rr = dots(r, r);
        (0..N).map(|d| rr[d].sqrt() / bnorm[d]).fold(0.0, f64::max)
    };
    let mut residual = residual_of(&r);
    let mut iterations = 0;
    while residual > tol && iterations < max_iter {
        apply(&p, &mut ap);
        let pap = dots(&p, &ap);
        let alpha: [f64; N] = std::array::from_fn(|d| if pap[d] > 0.0 { rz[d] / pap[d] } else { 0.0 });
        x.par_iter_mut().zip(r.par_iter_mut()).zip(p.par_iter().zip(&ap)).with_min_len(4096).for_each(
            |((xi, ri), (pi, api))| {
                for d in 0..N {
                    xi[d] += alpha[d] * pi[d];
                    ri[d] -= alpha[d] * api[d];
                }
            },
        );
        z.par_iter_mut().zip(&r).zip(&inv).for_each(|((zi, ri), m)| *zi = ri.map(|v| v * m));
        let rz_new = dots(&r, &z);
        let beta: [f64; N] = std::array::from_fn(|d| if rz[d] > 0.0 { rz_new[d] / rz[d] } else { 0.0 });
        rz = rz_new;
        p.par_iter_mut().zip(&z).with_min_len(4096).for_each(|(pi, zi)| {
            for d in 0..N {
                pi[d] = zi[d] + beta[d] * pi[d];
            }
        });
        iterations += 1;
        residual = residual_of(&r);
    }
    Solve { iterations, residual }
}
