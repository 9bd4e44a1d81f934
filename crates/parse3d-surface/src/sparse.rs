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
    /// The zero `n × n` matrix whose stored entries are the diagonal and `(i, j)` and `(j, i)` for every pair
    /// (pairs may repeat and come in either order; every index below `n`, `i ≠ j`). Built by counting, with
    /// one small sort per row, so it costs about one pass over the pairs.
    pub fn symmetric_pattern(n: usize, pairs: &[(u32, u32)]) -> Self {
        let mut row_ptr = vec![1usize; n + 1];
        row_ptr[n] = 0;
        for &(i, j) in pairs {
            row_ptr[i as usize] += 1;
            row_ptr[j as usize] += 1;
        }
        // Exclusive prefix sums: row r's entries go to `row_ptr[r]..row_ptr[r + 1]`.
        let mut start = 0;
        for v in row_ptr.iter_mut() {
            let count = *v;
            *v = start;
            start += count;
        }
        let mut next = row_ptr[..n].to_vec();
        let mut cols = vec![0u32; start];
        let mut push = |r: u32, c: u32| {
            cols[next[r as usize]] = c;
            next[r as usize] += 1;
        };
        (0..n as u32).for_each(|r| push(r, r));
        for &(i, j) in pairs {
            push(i, j);
            push(j, i);
        }
        // Sort and deduplicate each row in place, compacting the rows to the front.
        let mut kept = 0;
        for r in 0..n {
            let (a, b) = (row_ptr[r], row_ptr[r + 1]);
            cols[a..b].sort_unstable();
            row_ptr[r] = kept;
            for k in a..b {
                if k == a || cols[k] != cols[k - 1] {
                    cols[kept] = cols[k];
                    kept += 1;
                }
            }
        }
        row_ptr[n] = kept;
        cols.truncate(kept);
        Self { row_ptr, vals: vec![0.0; kept], cols }
    }

    /// The number of stored entries.
    pub fn stored(&self) -> usize {
        self.vals.len()
    }

    /// The stored entries `(row, column, slot)` with `column > row`, row by row.
    pub fn upper_entries(&self) -> impl Iterator<Item = (u32, u32, usize)> + '_ {
        (0..self.row_ptr.len() - 1).flat_map(move |r| {
            (self.row_ptr[r]..self.row_ptr[r + 1])
                .filter(move |&k| self.cols[k] as usize > r)
                .map(move |k| (r as u32, self.cols[k], k))
        })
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
    #[inline(always)]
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

/// What a solve is asked: the right side `b`, and when to stop (every column's residual norm below `tol`
/// times that column's `reference`, usually [`column_norms`] of `b`, or `max_iter` iterations).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rhs<'a, const N: usize> {
    pub b: &'a [[f64; N]],
    pub reference: [f64; N],
    pub tol: f64,
    pub max_iter: usize,
}

impl Csr {
    /// [`pcg`] on this matrix with its own diagonal as the preconditioner, compiled for the baseline CPU and,
    /// where the CPU has it, for AVX2, with bit-identical results (no fused multiply-adds either way). With
    /// `N` = 4 each row's columns fill one AVX register.
    pub fn solve<const N: usize>(&self, rhs: &Rhs<'_, N>, x: &mut [[f64; N]]) -> Solve {
        let diag = self.diagonal();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `solve_avx2` only needs the CPU to have AVX2, checked just above.
            #[allow(unsafe_code)]
            return unsafe { solve_avx2(self, &diag, rhs, x) };
        }
        pcg(|u, v| self.mul(u, v), &diag, rhs, x)
    }
}

/// [`Csr::solve`] compiled for CPUs with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn solve_avx2<const N: usize>(a: &Csr, diag: &[f64], rhs: &Rhs<'_, N>, x: &mut [[f64; N]]) -> Solve {
    pcg(|u, v| a.mul(u, v), diag, rhs, x)
}

/// Systems with fewer rows than this are solved on the calling thread: a vector pass over them takes a few
/// microseconds, less than handing it to the thread pool and waiting for it (which, on a loaded machine,
/// can take a scheduler tick).
const PARALLEL_ROWS: usize = 1 << 16;

/// Rows per task of the parallel vector passes.
const CHUNK: usize = 4096;

/// `f(i, &mut v[i])` for every row, in parallel when `par`.
#[inline(always)]
fn for_each_row<T: Send>(par: bool, v: &mut [T], f: impl Fn(usize, &mut T) + Sync + Send) {
    if par {
        v.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, x)| f(i, x));
    } else {
        v.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    }
}

/// The outcome of [`pcg`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solve {
    /// Iterations run.
    pub iterations: usize,
    /// The largest relative residual `‖b − Ax‖ / reference` over the columns.
    pub residual: f64,
}

/// The Euclidean norm of each column.
pub(crate) fn column_norms<const N: usize>(b: &[[f64; N]]) -> [f64; N] {
    dots(b.len() >= PARALLEL_ROWS, b, b).map(f64::sqrt)
}

/// The per-column dot products of `a` and `b`, in parallel when `par`.
#[inline(always)]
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
    a.par_iter().zip(b).with_min_len(CHUNK).fold(|| [0.0; N], add).reduce(|| [0.0; N], add_sums)
}

/// The element-wise sum of two per-column sums.
fn add_sums<const N: usize>(mut s: [f64; N], t: [f64; N]) -> [f64; N] {
    for d in 0..N {
        s[d] += t[d];
    }
    s
}

/// Per-column `(rᵀ z, rᵀ r)` with `z = inv ∘ r`.
type Sums<const N: usize> = ([f64; N], [f64; N]);

/// The conjugate-gradient step `x += α p`, `r −= α Ap`, returning the [`Sums`] after the update, in parallel
/// chunks when `par`.
#[inline(always)]
fn step<const N: usize>(
    par: bool,
    alpha: &[f64; N],
    x: &mut [[f64; N]],
    r: &mut [[f64; N]],
    p: &[[f64; N]],
    ap: &[[f64; N]],
    inv: &[f64],
) -> Sums<N> {
    let rows = |x: &mut [[f64; N]], r: &mut [[f64; N]], p: &[[f64; N]], ap: &[[f64; N]], inv: &[f64]| {
        let (mut rz, mut rr) = ([0.0; N], [0.0; N]);
        for ((((xi, ri), pi), api), &m) in x.iter_mut().zip(r.iter_mut()).zip(p).zip(ap).zip(inv) {
            for d in 0..N {
                xi[d] += alpha[d] * pi[d];
                ri[d] -= alpha[d] * api[d];
                rz[d] += ri[d] * ri[d] * m;
                rr[d] += ri[d] * ri[d];
            }
        }
        (rz, rr)
    };
    if !par {
        return rows(x, r, p, ap, inv);
    }
    x.par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK).zip(ap.par_chunks(CHUNK)).zip(inv.par_chunks(CHUNK)))
        .map(|((x, r), ((p, ap), inv))| rows(x, r, p, ap, inv))
        .reduce(|| ([0.0; N], [0.0; N]), |a, b| (add_sums(a.0, b.0), add_sums(a.1, b.1)))
}

/// The new search direction `p = inv ∘ r + β p`, in parallel when `par`.
#[inline(always)]
fn next_direction<const N: usize>(par: bool, beta: &[f64; N], p: &mut [[f64; N]], r: &[[f64; N]], inv: &[f64]) {
    let rows = |p: &mut [[f64; N]], r: &[[f64; N]], inv: &[f64]| {
        for ((pi, ri), &m) in p.iter_mut().zip(r).zip(inv) {
            for d in 0..N {
                pi[d] = ri[d] * m + beta[d] * pi[d];
            }
        }
    };
    if par {
        p.par_chunks_mut(CHUNK).zip(r.par_chunks(CHUNK).zip(inv.par_chunks(CHUNK))).for_each(|(p, (r, inv))| {
            rows(p, r, inv);
        });
    } else {
        rows(p, r, inv);
    }
}

/// Solves `A x = b` (symmetric positive definite `A`, given as `apply(x, y)`: `y = A x`, and its diagonal)
/// by conjugate gradients with a Jacobi preconditioner, from the initial `x`, until `rhs` says to stop
/// ([`Rhs`]). Systems of fewer than [`PARALLEL_ROWS`] rows run on the calling thread. Each iteration is the product and three passes over the vectors (`pᵀAp`; the
/// updates of `x` and `r` with both of `r`'s dot products; the new direction); `z = M⁻¹ r` is never stored.
#[inline(always)]
pub(crate) fn pcg<const N: usize>(
    apply: impl Fn(&[[f64; N]], &mut [[f64; N]]),
    diag: &[f64],
    rhs: &Rhs<'_, N>,
    x: &mut [[f64; N]],
) -> Solve {
    let Rhs { b, reference, tol, max_iter } = *rhs;
    let n = b.len();
    let par = n >= PARALLEL_ROWS;
    let inv: Vec<f64> = diag.iter().map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 }).collect();
    let mut r = vec![[0.0; N]; n];
    apply(x, &mut r);
    for_each_row(par, &mut r, |i, ri| *ri = std::array::from_fn(|d| b[i][d] - ri[d]));
    let bnorm = reference.map(|v| v.max(f64::MIN_POSITIVE));
    let mut p: Vec<[f64; N]> = r.iter().zip(&inv).map(|(ri, m)| ri.map(|v| v * m)).collect();
    let mut ap = vec![[0.0; N]; n];
    let mut rz = dots(par, &r, &p);
    let residual_of = |rr: [f64; N]| (0..N).map(|d| rr[d].sqrt() / bnorm[d]).fold(0.0, f64::max);
    let mut residual = residual_of(dots(par, &r, &r));
    let mut iterations = 0;
    while residual > tol && iterations < max_iter {
        apply(&p, &mut ap);
        let pap = dots(par, &p, &ap);
        let alpha: [f64; N] = std::array::from_fn(|d| if pap[d] > 0.0 { rz[d] / pap[d] } else { 0.0 });
        let (rz_new, rr) = step(par, &alpha, x, &mut r, &p, &ap, &inv);
        let beta: [f64; N] = std::array::from_fn(|d| if rz[d] > 0.0 { rz_new[d] / rz[d] } else { 0.0 });
        rz = rz_new;
        next_direction(par, &beta, &mut p, &r, &inv);
        iterations += 1;
        residual = residual_of(rr);
    }
    Solve { iterations, residual }
}

#[cfg(test)]
mod tests;
