//! The selection cost of the 1D fitter's candidate rooms and the simplification of the winner.
//!
//! A candidate room costs (in units of −2 ln likelihood, as BIC)
//!
//! `n_eff · ln max(χ²/n, floor²) + complexity · ln(n_eff) · corners + corner_weight · Σ −ln prominence
//! + short_wall_cost · (walls shorter than short_wall_m)`
//!
//! with `n` the usable columns, `χ²` their truncated squared boundary residuals and `n_eff = n / τ` the columns
//! counted as independent, `τ` the correlation length of the residuals of the most complex candidate
//! ([`SelectionParams::max_correlation_px_at_1024`](crate::fit::SelectionParams)). The winner of the corner-count
//! scan is then simplified greedily: every room with one of its weak corners, or two neighbouring ones of which one
//! is weak (a wall and its two corners), left out is refitted, and the cheapest replaces it while it costs less. Each round tries `2·k`
//! rooms of `k` corners and removes at least one corner, so at most `O(k²)` refits in all.

use parse3d_core::DEFAULT_CAMERA_HEIGHT_M;
use rayon::prelude::*;

use super::{Candidate, FirstFit, Fitted, Fitter};
use crate::fit::manhattan::{
    Model, assemble, boundary_chi2, fit_segments, is_valid, merge_parallel, refine, residual_correlation,
};

/// The smallest prominence a corner's evidence counts, so that a corner on no peak costs a finite amount.
const MIN_PROMINENCE: f64 = 1e-3;

/// What the selection costs of one panorama share.
pub(super) struct Scoring {
    /// Correlation length of the boundary residuals in columns (≥ 1).
    pub tau: f64,
}

impl Fitter<'_> {
    /// The scoring of this panorama: the residual correlation length of the refined first fit that explains the
    /// boundary best (the lowest χ²: its residuals are the closest to the network's own errors, with the least
    /// model error in them), clamped to `[1, max_correlation]`; 1 when there is none.
    pub(super) fn scoring(&self, firsts: &[FirstFit]) -> Scoring {
        let sel = &self.params.selection;
        let max_tau = (sel.max_correlation_px_at_1024 * self.pts.len() as f64 / 1024.0).max(1.0);
        let mut best: Option<(f64, Vec<[f64; 2]>)> = None;
        for f in firsts {
            if let Some((poly, _)) = assemble(&f.model) {
                let (chi2, _) = boundary_chi2(&self.pts, &self.yw, &poly, self.cap2);
                if chi2.is_finite() && best.as_ref().is_none_or(|b| chi2 < b.0) {
                    best = Some((chi2, poly));
                }
            }
        }
        let rho = best.and_then(|(_, poly)| {
            let w = self.pts.len();
            let near = std::f64::consts::TAU * self.params.peaks.min_distance(w) as f64 / w as f64;
            residual_correlation(&self.pts, &self.yw, &poly, sel.outlier_rad, near)
        });
        let tau = match rho {
            Some(r) if r >= 1.0 => max_tau,
            Some(r) if r > 0.0 => ((1.0 + r) / (1.0 - r)).min(max_tau),
            _ => 1.0,
        };
        Scoring { tau: tau.max(1.0) }
    }

    /// The selection cost of a model fitted between the corner columns `cols` (see the module docs), with its
    /// boundary χ² and column count. `None` when the model has no polygon or no finite fit.
    pub(super) fn selection_cost(&self, model: &Model, cols: &[usize], scoring: &Scoring) -> Option<(f64, f64, usize)> {
        let sel = &self.params.selection;
        let floor2 = sel.boundary_noise_floor_rad.powi(2);
        let (poly, _) = assemble(model)?;
        let (chi2, n) = boundary_chi2(&self.pts, &self.yw, &poly, self.cap2);
        if !chi2.is_finite() || n == 0 {
            return None;
        }
        let nf = n as f64;
        let n_eff = (nf / scoring.tau).max(2.0);
        // Corners merged away still count (a spurious corner costs its complexity); a rectangle fitted without
        // corner columns counts its four.
        let corners = poly.len() + cols.len().saturating_sub(model.walls.len());
        let short = sel.short_wall_m * self.params.camera_height_m / DEFAULT_CAMERA_HEIGHT_M;
        let short_walls = (0..poly.len())
            .filter(|&i| {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                (q[0] - p[0]).hypot(q[1] - p[1]) < short
            })
            .count();
        let cost = n_eff * (chi2 / nf).max(floor2).ln()
            + sel.complexity_per_corner * n_eff.ln() * corners as f64
            + sel.corner_weight * self.corner_evidence(cols, &poly)
            + sel.short_wall_cost * short_walls as f64;
        Some((cost, chi2, n))
    }

    /// The corner-evidence cost (the sum of negative log prominences) of the corner columns `cols`, or, for a
    /// room fitted without them, of the peaks nearest to the corners of its polygon `poly` (yawed frame) within
    /// the minimum peak distance.
    fn corner_evidence(&self, cols: &[usize], poly: &[[f64; 2]]) -> f64 {
        let cost = |prominence: f64| -prominence.max(MIN_PROMINENCE).ln();
        if !cols.is_empty() {
            return cols
                .iter()
                .map(|&c| cost(self.peaks.iter().find(|p| p.column == c).map_or(0.0, |p| f64::from(p.prominence))))
                .sum();
        }
        let w = self.pts.len();
        let reach = (std::f64::consts::TAU * self.params.peaks.min_distance(w) as f64 / w as f64).cos();
        poly.iter()
            .map(|c| {
                let r = c[0].hypot(c[1]).max(f64::MIN_POSITIVE);
                let near = self
                    .peaks
                    .iter()
                    .filter(|p| {
                        let d = self.yw.dir[p.column];
                        (c[0] * d[0] + c[1] * d[1]) / r >= reach
                    })
                    .map(|p| f64::from(p.prominence))
                    .fold(0.0, f64::max);
                cost(near)
            })
            .sum()
    }

    /// The best cuboid ([`Fitter::best_cuboid`]) as a candidate of the selection.
    pub(super) fn cuboid_candidate(&self, scoring: &Scoring) -> Option<Candidate> {
        let fitted = self.best_cuboid()?;
        let (cost, ..) = self.selection_cost(&fitted.model, &fitted.corner_columns, scoring)?;
        Some(Candidate { cost, fitted })
    }

    /// The room fitted between the corner columns `cols` (sorted): first fit, spurious corners merged, refined;
    /// `None` when it is not a valid room.
    fn fit_columns(&self, cols: Vec<usize>, scoring: &Scoring) -> Option<Candidate> {
        let mut model = fit_segments(&self.pts, &self.yw, &cols, self.margin, None, self.jump_tol)?;
        merge_parallel(&mut model, 0.03);
        if !is_valid(&model, self.min_edge) {
            return None;
        }
        refine(&self.pts, &self.yw, &mut model, self.params.refine_iterations, self.skip, self.min_edge);
        let (cost, chi2, chi2_columns) = self.selection_cost(&model, &cols, scoring)?;
        Some(Candidate { cost, fitted: Fitted { model, corner_columns: cols, chi2, chi2_columns } })
    }

    /// Greedy simplification of the selected room (module docs): while a room with one weak corner, or two
    /// neighbouring corners of which one is weak, fewer costs less, the cheapest of them (the first in column
    /// order on ties) replaces it. A corner is weak when its peak is less prominent than
    /// [`PeakParams::close_min_prominence`](crate::fit::PeakParams::close_min_prominence), the prominence a peak
    /// needs to stand on the corner signal alone: a clear peak may mark a corner the boundary cannot see (the
    /// far end of a hidden recess), which the boundary term cannot weigh. Never adds a corner; at least 3 corner
    /// columns stay.
    pub(super) fn simplify(&self, mut best: Candidate, scoring: &Scoring) -> Candidate {
        let clear = self.params.peaks.close_min_prominence;
        loop {
            let cols = &best.fitted.corner_columns;
            let k = cols.len();
            if k <= 3 {
                return best;
            }
            // Leave out corner j alone, or corners j and j + 1, when one of them is weak.
            let weak =
                |i: usize| self.peaks.iter().find(|p| p.column == cols[i % k]).is_none_or(|p| p.prominence < clear);
            let drops: Vec<(usize, usize)> = (0..k)
                .flat_map(|j| [(j, 1), (j, 2)])
                .filter(|&(j, count)| k - count >= 3 && (weak(j) || (count == 2 && weak(j + 1))))
                .collect();
            let tries: Vec<Option<Candidate>> = drops
                .into_par_iter()
                .map(|(j, count)| {
                    let kept = (0..k).filter(|&i| (i + k - j) % k >= count).map(|i| cols[i]).collect();
                    self.fit_columns(kept, scoring)
                })
                .collect();
            let mut next: Option<Candidate> = None;
            for cand in tries.into_iter().flatten() {
                if next.as_ref().is_none_or(|b| cand.cost < b.cost) {
                    next = Some(cand);
                }
            }
            match next {
                Some(cand) if cand.cost < best.cost => best = cand,
                _ => return best,
            }
        }
    }
}
