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

    /// The position in the value array of entry `(r, c)`, if it is stored.
    pub fn slot(&self, r: u32, c: u32) -> Option<usize> {
        let start = self.row_ptr[r as usize];
        self.cols[start..self.row_ptr[r as usize + 1]].binary_search(&c).ok().map(|k| start + k)
    }

    /// The stored values, in the order of [`Csr::slot`]: rewriting them keeps the sparsity.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.vals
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
        for_each_row(y.len() >= PARALLEL_ROWS, y, |r, out| {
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

/// Systems with fewer rows than this are solved on the calling thread: a vector pass over them takes a few
/// microseconds, less than handing it to the thread pool and waiting for it (which, on a loaded machine,
/// can take a scheduler tick).
const PARALLEL_ROWS: usize = 1 << 16;

/// `f(i, &mut v[i])` for every row, in parallel when `par`.
fn for_each_row<T: Send>(par: bool, v: &mut [T], f: impl Fn(usize, &mut T) + Sync + Send) {
    if par {
        v.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, x)| f(i, x));
    } else {
        v.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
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

/// The per-column dot products of `a` and `b`, in parallel when `par`.
fn dots<const N: usize>(par: bool, a: &[[f64; N]], b: &[[f64; N]]) -> [f64; N] {
    let add = |mut s: [f64; N], (u, v): (&[f64; N], &[f64; N])| {
        for d in 0..N {
            s[d] += u[d] * v[d];
        }
        s
    };
    if !par {
        return a.iter().zip(b).fold([0.0; N], add);
    }
    a.par_iter().zip(b).with_min_len(4096).fold(|| [0.0; N], add).reduce(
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
/// residual is below `tol` or `max_iter` iterations ran. Systems of fewer than [`PARALLEL_ROWS`] rows run
/// on the calling thread.
pub(crate) fn pcg<const N: usize>(
    apply: impl Fn(&[[f64; N]], &mut [[f64; N]]),
    diag: &[f64],
    b: &[[f64; N]],
    x: &mut [[f64; N]],
    tol: f64,
    max_iter: usize,
) -> Solve {
    let n = b.len();
    let par = n >= PARALLEL_ROWS;
    let inv: Vec<f64> = diag.iter().map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 }).collect();
    let mut r = vec![[0.0; N]; n];
    apply(x, &mut r);
    for_each_row(par, &mut r, |i, ri| *ri = std::array::from_fn(|d| b[i][d] - ri[d]));
    let bnorm = dots(par, b, b).map(|v| v.sqrt().max(f64::MIN_POSITIVE));
    let mut z: Vec<[f64; N]> = r.iter().zip(&inv).map(|(ri, m)| ri.map(|v| v * m)).collect();
    let mut p = z.clone();
    let mut ap = vec![[0.0; N]; n];
    let mut rz = dots(par, &r, &z);
    let residual_of = |r: &[[f64; N]]| {
        let rr = dots(par, r, r);
        (0..N).map(|d| rr[d].sqrt() / bnorm[d]).fold(0.0, f64::max)
    };
    let mut residual = residual_of(&r);
    let mut iterations = 0;
    while residual > tol && iterations < max_iter {
        apply(&p, &mut ap);
        let pap = dots(par, &p, &ap);
        let alpha: [f64; N] = std::array::from_fn(|d| if pap[d] > 0.0 { rz[d] / pap[d] } else { 0.0 });
        for_each_row(par, x, |i, xi| (0..N).for_each(|d| xi[d] += alpha[d] * p[i][d]));
        for_each_row(par, &mut r, |i, ri| (0..N).for_each(|d| ri[d] -= alpha[d] * ap[i][d]));
        for_each_row(par, &mut z, |i, zi| *zi = r[i].map(|v| v * inv[i]));
        let rz_new = dots(par, &r, &z);
        let beta: [f64; N] = std::array::from_fn(|d| if rz[d] > 0.0 { rz_new[d] / rz[d] } else { 0.0 });
        rz = rz_new;
        for_each_row(par, &mut p, |i, pi| (0..N).for_each(|d| pi[d] = z[i][d] + beta[d] * pi[d]));
        iterations += 1;
        residual = residual_of(&r);
    }
    Solve { iterations, residual }
}
