//! Screened Poisson surface reconstruction (Kazhdan & Hoppe 2013) on a dense regular grid.
//!
//! The indicator `χ` lives on the vertices of a `2^depth` cube grid around the samples (10 % padding), with
//! `χ = 0` one layer outside it. Minimising `∫ |∇χ − V|² + α Σᵢ aᵢ χ(pᵢ)²`, with `V` the samples' normals
//! (each weighted by the area it stands for, `aᵢ = scaleᵢ²`) splatted trilinearly onto the grid edges
//! (a staggered grid, so divergence and Laplacian are exactly consistent), gives a sparse symmetric positive
//! definite system: the 7-point Laplacian plus the screening, lumped onto the diagonal. It is solved by
//! Jacobi-preconditioned conjugate gradients, coarse to fine: each depth from `depth − 2` starts from the
//! trilinear prolongation of the coarser solution (a cascadic multigrid). The surface is the level set of
//! `χ` at its mean over the samples, contoured by marching tetrahedra within `trim_cells` cells of a sample
//! (or everywhere with `trim_cells = 0`: then the surface is closed, hallucinating where data is missing).

use rayon::prelude::*;

use crate::grid::{SparseGrid, pack, unpack, vertices_near};
use crate::sparse::{Rhs, column_norms, pcg};
use crate::{OrientedPoints, SurfaceError};
use parse3d_core::TriMesh;

/// Parameters of [`reconstruct_poisson`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoissonParams {
    /// The finest grid has `2^depth` cells per side (4..=8; default 7; memory grows 8× per level, about
    /// 150 MB at 7).
    pub depth: u32,
    /// The screening weight `α` (≥ 0; default 4, as in Kazhdan & Hoppe and Open3D).
    pub screening: f64,
    /// Keep the surface only within this many cells of a sample (0: keep the whole closed level set;
    /// default 3).
    pub trim_cells: usize,
    /// Relative residual at which each level's solve stops (> 0; default 1e-5).
    pub tolerance: f64,
    /// Conjugate-gradient iterations per level at most (default 300).
    pub max_cg_iterations: usize,
}

impl Default for PoissonParams {
    fn default() -> Self {
        Self { depth: 7, screening: 4.0, trim_cells: 3, tolerance: 1e-5, max_cg_iterations: 300 }
    }
}

/// A dense vertex grid over the padded bounding cube.
struct Level {
    origin: [f64; 3],
    h: f64,
    /// Vertices per side.
    m: usize,
}

impl Level {
    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.m + c[1]) * self.m + c[0]
    }

    /// The lower corner and trilinear fractions of `p` shifted by `shift` cells per axis.
    #[inline]
    fn locate(&self, p: &[f32; 3], shift: [f64; 3]) -> ([usize; 3], [f64; 3]) {
        let mut c = [0usize; 3];
        let mut f = [0f64; 3];
        for d in 0..3 {
            let u = ((p[d] as f64 - self.origin[d]) / self.h - shift[d]).clamp(0.0, (self.m - 2) as f64);
            c[d] = (u.floor() as usize).min(self.m - 2);
            f[d] = u - c[d] as f64;
        }
        (c, f)
    }

    /// Calls `visit(index, weight)` for the 8 trilinear neighbours of `p` (shifted by `shift` cells).
    #[inline]
    fn splat(&self, p: &[f32; 3], shift: [f64; 3], mut visit: impl FnMut(usize, f64)) {
        let (c, f) = self.locate(p, shift);
        for code in 0..8 {
            let mut w = 1.0;
            let mut q = c;
            for d in 0..3 {
                if code >> d & 1 == 1 {
                    w *= f[d];
                    q[d] += 1;
                } else {
                    w *= 1.0 - f[d];
                }
            }
            visit(self.index(q), w);
        }
    }
}

/// The screened Poisson surface of oriented samples (see the module docs): the raw contour, before cleaning.
///
/// # Errors
/// [`SurfaceError::Core`] with `InvalidParameter` for `depth` outside 4..=8, a negative or non-finite
/// `screening` or a non-positive `tolerance`, and [`SurfaceError::EmptySurface`] when the level set misses
/// the grid.
pub fn reconstruct_poisson(samples: &OrientedPoints, params: &PoissonParams) -> Result<TriMesh, SurfaceError> {
    if !(4..=8).contains(&params.depth) {
        return Err(SurfaceError::invalid("Poisson depth", format!("expected 4..=8, found {}", params.depth)));
    }
    if !(params.screening.is_finite() && params.screening >= 0.0) {
        return Err(SurfaceError::invalid(
            "Poisson screening",
            format!("expected a finite value >= 0, found {}", params.screening),
        ));
    }
    crate::error::check_positive("Poisson tolerance", params.tolerance)?;
    let (lo, hi) = parse3d_core::geometry::vec3::bounds_f32(&samples.points);
    let size = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max) * 1.2;
    let centre = [0, 1, 2].map(|d| 0.5 * (lo[d] + hi[d]));
    let origin = centre.map(|c| c - 0.5 * size);
    let mut chi: Vec<[f64; 1]> = Vec::new();
    let mut coarse: Option<Level> = None;
    for depth in params.depth.saturating_sub(2).max(3)..=params.depth {
        let n = 1usize << depth;
        let level = Level { origin, h: size / n as f64, m: n + 1 };
        let mut x = match &coarse {
            Some(c) => prolongate(c, &chi, &level),
            None => vec![[0.0]; level.m.pow(3)],
        };
        solve_level(samples, &level, params, &mut x);
        chi = x;
        coarse = Some(level);
    }
    let level = coarse.ok_or_else(|| SurfaceError::invalid("Poisson depth", "no level was solved"))?;
    let iso = samples
        .points
        .par_iter()
        .map(|p| {
            let mut v = 0.0;
            level.splat(p, [0.0; 3], |i, w| v += w * chi[i][0]);
            v
        })
        .sum::<f64>()
        / samples.points.len() as f64;
    let grid = contour_grid(samples, &level, &chi, params.trim_cells);
    let mesh = grid.contour(iso as f32);
    if mesh.triangles.is_empty() {
        return Err(SurfaceError::EmptySurface {
            what: "screened Poisson".into(),
            detail: format!("the level set at {iso} misses the grid"),
        });
    }
    Ok(mesh)
}

/// Builds and solves one level's system in place.
fn solve_level(samples: &OrientedPoints, level: &Level, params: &PoissonParams, x: &mut [[f64; 1]]) {
    let (m, h) = (level.m, level.h);
    let count = m * m * m;
    let mut field = vec![[0.0f64; 3]; count];
    let mut screen = vec![0.0f64; count];
    for ((p, nrm), s) in samples.points.iter().zip(&samples.normals).zip(&samples.scales) {
        let a = (*s as f64).powi(2);
        for d in 0..3 {
            let mut shift = [0.0; 3];
            shift[d] = 0.5;
            level.splat(p, shift, |i, w| field[i][d] += a * nrm[d] as f64 * w / (h * h));
        }
        level.splat(p, [0.0; 3], |i, w| screen[i] += params.screening * a * w / h);
    }
    let stride = [1, m, m * m];
    let b: Vec<[f64; 1]> = (0..count)
        .into_par_iter()
        .map(|v| {
            let c = [v % m, v / m % m, v / (m * m)];
            let mut s = 0.0;
            for d in 0..3 {
                if c[d] + 1 < m {
                    s -= field[v][d];
                }
                if c[d] > 0 {
                    s += field[v - stride[d]][d];
                }
            }
            [s]
        })
        .collect();
    let diag: Vec<f64> = screen.iter().map(|s| 6.0 + s).collect();
    let apply = |u: &[[f64; 1]], y: &mut [[f64; 1]]| {
        y.par_chunks_mut(m).enumerate().for_each(|(row, out)| {
            let (cy, cz) = (row % m, row / m);
            let base = row * m;
            for (cx, o) in out.iter_mut().enumerate() {
                let v = base + cx;
                let mut s = diag[v] * u[v][0];
                if cx > 0 {
                    s -= u[v - 1][0];
                }
                if cx + 1 < m {
                    s -= u[v + 1][0];
                }
                if cy > 0 {
                    s -= u[v - m][0];
                }
                if cy + 1 < m {
                    s -= u[v + m][0];
                }
                if cz > 0 {
                    s -= u[v - m * m][0];
                }
                if cz + 1 < m {
                    s -= u[v + m * m][0];
                }
                o[0] = s;
            }
        });
    };
    let rhs = Rhs { b: &b, reference: column_norms(&b), tol: params.tolerance, max_iter: params.max_cg_iterations };
    pcg(apply, &diag, &rhs, x);
}

/// The trilinear interpolation of the coarse solution at the fine level's vertices (twice as many cells).
fn prolongate(coarse: &Level, chi: &[[f64; 1]], fine: &Level) -> Vec<[f64; 1]> {
    let m = fine.m;
    (0..m * m * m)
        .into_par_iter()
        .map(|v| {
            let c = [v % m, v / m % m, v / (m * m)];
            let lo = c.map(|x| (x / 2).min(coarse.m - 1));
            let hi = c.map(|x| (x.div_ceil(2)).min(coarse.m - 1));
            let mut s = 0.0;
            for code in 0..8 {
                let q = [0, 1, 2].map(|d| if code >> d & 1 == 1 { hi[d] } else { lo[d] });
                s += chi[coarse.index(q)][0];
            }
            [s / 8.0]
        })
        .collect()
}

/// The sparse grid to contour: the vertices within `trim` cells of a sample, or all of them.
fn contour_grid(samples: &OrientedPoints, level: &Level, chi: &[[f64; 1]], trim: usize) -> SparseGrid {
    let m = level.m as i64;
    let keys: Vec<u64> = if trim == 0 {
        (0..level.m.pow(3))
            .map(|v| pack([v % level.m, v / level.m % level.m, v / (level.m * level.m)].map(|x| x as i64)))
            .collect::<Vec<_>>()
    } else {
        vertices_near(&samples.points, &level.origin, level.h, trim as i64)
    };
    let mut keys: Vec<u64> = keys.into_iter().filter(|&k| unpack(k).iter().all(|&c| c < m)).collect();
    keys.par_sort_unstable();
    let values = keys.par_iter().map(|&k| chi[level.index(unpack(k).map(|c| c as usize))][0] as f32).collect();
    let ok = vec![true; keys.len()];
    SparseGrid { origin: level.origin, h: level.h, keys, values, ok }
}

#[cfg(test)]
mod tests;
