//! The 1D fitter: a Manhattan room from HorizonNet-style outputs (`bon`
//! `[2, W]` boundary angles and `cor` `[W]` wall-wall probabilities;
//! `CONVENTIONS.md`, "HorizonNet bon").
//!
//! Unlike HorizonNet's `gen_ww` (every local maximum above 0.05, yaw-aligned
//! walls), the fitter
//! 1. turns both boundaries into metric floor-plan points per column, weighted
//!    by their inverse variance under angular noise;
//! 2. estimates the room's yaw from local principal directions of the points;
//! 3. ranks corner candidates by prominence (peaks at least the minimum
//!    distance apart, and closer ones prominent enough to stand alone) and
//!    selects the wall count by a BIC-style score combining the boundary fit
//!    with the corner evidence (`select`): the rooms on the `k` most
//!    prominent peaks and the best cuboid compete, the columns counted as
//!    independent measurements are the usable ones divided by the correlation
//!    length of the residuals (a network's boundary errs smoothly, over many
//!    columns, and a BIC that counts every column believes every wobble),
//!    walls shorter than 20 cm pay a prior cost, and the winner is simplified
//!    greedily (one corner or one wall with its two corners left out, while the
//!    score improves), so a corner the boundary does not support loses to the
//!    simpler room;
//! 4. fits each wall (either orientation, occluded walls inserted where two
//!    neighbours are parallel) by weighted least squares in f64, refines by
//!    re-assigning columns to the walls their rays hit, and rejects any
//!    self-intersecting room (repairing by merging walls, or falling back to a
//!    cuboid). Joints between perpendicular walls whose corner-or-occlusion
//!    decision is unsure are enumerated: each is tried as a visible (convex or
//!    concave) corner and as a convex corner hiding a recess, and the variant
//!    with the lowest selection cost is kept. Corner counts whose first fits
//!    coincide once spurious corners are merged are refined only once. The
//!    boundary cannot see how deep a recess hidden behind a convex corner
//!    reaches; the corner signal can (it marks occluded corners too), so each
//!    hidden step reaches as deep as clear peaks at both of its hidden corners
//!    say, else only as deep as the boundary requires;
//! 5. sets the ceiling height from the ceiling boundary.
//!
//! ```
//! use parse3d_layout::Layout;
//! use parse3d_layout::fit::{fit_1d, Fit1dParams};
//! use parse3d_layout::synth_outputs::{render_1d, Noise};
//! let room = Layout::new(vec![[-2.0, -1.5], [3.0, -1.5], [3.0, 2.5], [-2.0, 2.5]], 1.6, 1.2)?;
//! let out = render_1d(&room, 1024, &Noise::clean())?;
//! let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default())?;
//! assert_eq!(fit.layout.wall_count(), 4);
//! assert!((fit.layout.ceiling_z_m - 1.2).abs() < 1e-3);
//! # Ok::<(), parse3d_layout::LayoutError>(())
//! ```

use std::f64::consts::PI;

use parse3d_core::CoreError;
use rayon::prelude::*;

use super::geometry::rotate;
use super::manhattan::{
    ColumnPoints, CornerEvidence, JointKind, Model, Yawed, assemble, boundary_chi2, deepen_recesses, estimate_yaw,
    fit_segments, is_valid, merge_parallel, rectangle_init, refine,
};
use super::params::{Fit1dParams, FitMode};
use super::peaks::Peak;
use crate::{Layout, LayoutError};
use select::Scoring;

mod select;
#[cfg(test)]
mod select_tests;

/// Most column re-assignment passes of a rectangle started from the boundary alone (they stop once converged).
const RECTANGLE_REFINE_PASSES: usize = 60;

/// A perpendicular joint is unsure, and both its variants are tried, when its meeting corner lies within this
/// factor of the jump tolerance (either way) from its column.
const JOINT_AMBIGUITY: f64 = 2.0;

/// At most this many unsure joints of one model are enumerated (2^n variants); with more, the automatic choice
/// stands.
const MAX_ENUMERATED_JOINTS: usize = 4;

/// A refined model with the corner columns it was fitted between and its boundary fit.
struct Fitted {
    model: Model,
    /// The corner columns that delimit the walls (sorted); empty for a rectangle from the boundary alone.
    corner_columns: Vec<usize>,
    /// The boundary χ² of the model's polygon ([`boundary_chi2`]).
    chi2: f64,
    /// The number of columns in `chi2`.
    chi2_columns: usize,
}

/// A refined model of the wall-count selection with its selection cost ([`Fitter::selection_cost`]).
struct Candidate {
    cost: f64,
    fitted: Fitted,
}

/// The first wall fit of one corner count: the sorted columns of the most prominent peaks and the model fitted
/// between them, spurious corners merged.
struct FirstFit {
    cols: Vec<usize>,
    model: Model,
}

/// A fitted room with what the fitter decided on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutFit {
    /// The room (`CONVENTIONS.md`, "Room layout frame").
    pub layout: Layout,
    /// Angle of the room's first wall direction against the x axis, radians
    /// in `(−π/4, π/4]`.
    pub yaw_rad: f64,
    /// Whether the room is a cuboid (four walls, a rectangle).
    pub is_cuboid: bool,
    /// The corner columns that delimit the fitted walls (sorted); empty for a
    /// cuboid fitted from the boundary alone.
    pub corner_columns: Vec<usize>,
    /// Root-mean-square boundary residual, in radians-equivalent units.
    pub boundary_rms_rad: f64,
}

/// Checks the shapes of HorizonNet outputs: `bon` must be `[2, W]` and `cor`
/// `[W]` or `[1, W]` with the same `W` (at least 32).
///
/// # Errors
/// [`LayoutError::Core`] with [`CoreError::Shape`] naming `bon` when its shape is not `[2, W]` with `W >= 32`,
/// or `cor` when its shape is neither `[W]` nor `[1, W]` for that `W`.
pub fn check_1d_shapes(bon_shape: &[usize], cor_shape: &[usize]) -> Result<usize, LayoutError> {
    let fmt = |s: &[usize]| format!("{s:?}");
    if bon_shape.len() != 2 || bon_shape[0] != 2 || bon_shape[1] < 32 {
        return Err(CoreError::shape("bon", "[2, W] with W >= 32", fmt(bon_shape)).into());
    }
    let w = bon_shape[1];
    let cor_ok = matches!(cor_shape, [x] if *x == w) || matches!(cor_shape, [1, x] if *x == w);
    if !cor_ok {
        return Err(CoreError::shape("cor", format!("[{w}] or [1, {w}] (W of bon)"), fmt(cor_shape)).into());
    }
    Ok(w)
}

/// Fits a Manhattan room to HorizonNet outputs: `bon` holds `2·W` values
/// (ceiling row then floor row, radians, positive downward) and `cor` `W`
/// wall-wall probabilities. See the module docs for the method.
///
/// # Errors
///
/// - [`LayoutError::Core`] with [`CoreError::InvalidParameter`] when `params` are out of range
///   ([`Fit1dParams::validate`]), with [`CoreError::Shape`] when `bon` does not hold `2·W` values for the `W` of
///   `cor` or `W < 32`, with [`CoreError::NonFinite`] when either holds NaN or infinity, and with
///   [`CoreError::Degenerate`] when fewer than 8 columns (or fewer than a quarter of them) have the ceiling
///   boundary above and the floor boundary below the horizon: pass the network's raw `bon` (radians, positive
///   downward, ceiling row first), not a flipped or normalised one.
/// - [`LayoutError::NoCornerEvidence`] in [`FitMode::General`] when `cor` has no peak; use [`FitMode::Auto`]
///   to fall back to a cuboid.
/// - [`LayoutError::TooFewWalls`] when no model of at least 4 walls is valid (simple, around the camera).
pub fn fit_1d(bon: &[f32], cor: &[f32], params: &Fit1dParams) -> Result<LayoutFit, LayoutError> {
    let w = check_inputs(bon, cor, params)?;
    let fitter = Fitter::new(bon, cor, w, params)?;
    if params.mode == FitMode::Cuboid {
        let cuboid = fitter.best_cuboid().ok_or_else(|| LayoutError::TooFewWalls {
            what: "cuboid fit of bon".into(),
            min: 4,
            found: 0,
        })?;
        return fitter.finish(cuboid);
    }
    match fitter.select_wall_count() {
        Some(Candidate { fitted, .. }) => {
            // A four-wall winner is refitted as a cuboid, keeping its corner columns when the cuboid has none.
            let four = assemble(&fitted.model).is_some_and(|(p, _)| p.len() == 4);
            if four && let Some(mut cuboid) = fitter.best_cuboid() {
                if cuboid.corner_columns.is_empty() {
                    cuboid.corner_columns = fitted.corner_columns;
                }
                return fitter.finish(cuboid);
            }
            fitter.finish(fitted)
        }
        None if params.mode == FitMode::Auto || !fitter.peaks.is_empty() => {
            let cuboid = fitter.best_cuboid().ok_or_else(|| LayoutError::TooFewWalls {
                what: "fit of bon and cor".into(),
                min: 4,
                found: fitter.peaks.len(),
            })?;
            fitter.finish(cuboid)
        }
        None => Err(LayoutError::NoCornerEvidence { what: "cor".into() }),
    }
}

/// Checks the parameters and the inputs of [`fit_1d`]; returns the panorama width `W`.
fn check_inputs(bon: &[f32], cor: &[f32], params: &Fit1dParams) -> Result<usize, LayoutError> {
    params.validate()?;
    let w = cor.len();
    if bon.len() != 2 * w || w < 32 {
        return Err(CoreError::shape(
            "bon",
            format!("2·W = {} values (W = {w} from cor, W >= 32)", 2 * w),
            bon.len().to_string(),
        )
        .into());
    }
    parse3d_core::error::check_finite_f32("bon", bon)?;
    parse3d_core::error::check_finite_f32("cor", cor)?;
    Ok(w)
}

/// The metric boundary points of `bon` (`W = w` columns), the ceiling height from the boundary ratio, and the
/// room's yaw (0 unless [`Fit1dParams::estimate_yaw`]).
fn boundary_points(bon: &[f32], w: usize, params: &Fit1dParams) -> Result<(ColumnPoints, f64, f64), LayoutError> {
    let (pts, ceiling0) =
        ColumnPoints::from_boundaries(&bon[..w], &bon[w..], params.camera_height_m, 0.5 * PI / (w / 2) as f64)
            .ok_or_else(|| {
                CoreError::degenerate(
                    "bon",
                    "fewer than 8 columns have the ceiling above and the floor below the horizon",
                )
            })?;
    if pts.usable() < w / 4 {
        return Err(CoreError::degenerate(
            "bon",
            format!(
                "only {} of {w} columns have a usable boundary (ceiling above, floor below the horizon)",
                pts.usable()
            ),
        )
        .into());
    }
    let yaw = if params.estimate_yaw { estimate_yaw(&pts).unwrap_or(0.0) } else { 0.0 };
    Ok((pts, ceiling0, yaw))
}

/// What the steps of [`fit_1d`] share: the boundary points and their yawed frame, the corner peaks, and the
/// tolerances that follow from the parameters and the panorama width.
struct Fitter<'a> {
    params: &'a Fit1dParams,
    cor: &'a [f32],
    pts: ColumnPoints,
    yw: Yawed,
    yaw: f64,
    /// The ceiling height from the boundary ratio, for a room whose own ceiling boundary gives none.
    ceiling0: f64,
    /// The corner peaks, most prominent first, at most `params.peaks.max_candidates`.
    peaks: Vec<Peak>,
    /// The columns of the peaks clear enough to place a hidden corner on.
    peak_cols: Vec<usize>,
    /// Columns left out at each end of a wall in its first fit.
    margin: usize,
    /// Columns within this angle (radians) of a corner are left out of the refinement.
    skip: f64,
    /// [`Model::jump_tol`] of the general models.
    jump_tol: f64,
    /// The shortest wall of a valid room, metres.
    min_edge: f64,
    /// The cap of a column's boundary χ² term.
    cap2: f64,
}

impl<'a> Fitter<'a> {
    /// Steps 1 and 2 of the module docs and the corner peaks (found meanwhile: they depend on neither the
    /// boundary points nor the yaw).
    fn new(bon: &[f32], cor: &'a [f32], w: usize, params: &'a Fit1dParams) -> Result<Self, LayoutError> {
        let (points, mut peaks) = rayon::join(|| boundary_points(bon, w, params), || params.peaks.find(cor));
        let (pts, ceiling0, yaw) = points?;
        let yw = Yawed::new(&pts, yaw);
        let min_dist = params.peaks.min_distance(w);
        peaks.sort_by(|a, b| b.prominence.total_cmp(&a.prominence));
        peaks.truncate(params.peaks.max_candidates);
        if params.mode == FitMode::General && peaks.is_empty() {
            return Err(LayoutError::NoCornerEvidence { what: "cor".into() });
        }
        // The peaks clear enough to place a hidden corner on the corner signal alone (the prominence a close
        // corner needs, for the same reason: no boundary evidence backs it); a peak within the corner margin of
        // a corner is that corner's.
        let peak_cols =
            peaks.iter().filter(|p| p.prominence >= params.peaks.close_min_prominence).map(|p| p.column).collect();
        Ok(Self {
            params,
            cor,
            pts,
            yw,
            yaw,
            ceiling0,
            peaks,
            peak_cols,
            margin: (params.corner_margin * min_dist as f64).round() as usize,
            skip: 1.5 * std::f64::consts::TAU / w as f64,
            jump_tol: params.jump_tolerance * min_dist as f64 * std::f64::consts::TAU / w as f64,
            min_edge: 1e-3 * params.camera_height_m,
            cap2: params.selection.outlier_rad.powi(2),
        })
    }

    /// The room of a refined model: hidden recesses deepened from the corner signal, turned back by the yaw,
    /// with the ceiling height of its ceiling boundary (step 5).
    fn finish(&self, fitted: Fitted) -> Result<LayoutFit, LayoutError> {
        let Fitted { mut model, corner_columns, chi2, chi2_columns } = fitted;
        let evidence = CornerEvidence { cor: self.cor, peak_cols: &self.peak_cols, explained_px: self.margin as f64 };
        deepen_recesses(&self.pts, &self.yw, &mut model, &evidence, self.min_edge, self.cap2);
        let (poly, _) = assemble(&model).ok_or_else(|| CoreError::degenerate("fitted room", "walls do not meet"))?;
        let is_cuboid = poly.len() == 4;
        let floor: Vec<[f64; 2]> = poly.iter().map(|&c| rotate(c, self.yaw)).collect();
        let ceiling_z = ceiling_height(&self.pts, &self.yw, &poly).unwrap_or(self.ceiling0);
        if poly.len() < 4 {
            return Err(LayoutError::TooFewWalls { what: "fitted room".into(), min: 4, found: poly.len() });
        }
        let layout = Layout::new(floor, self.params.camera_height_m, ceiling_z)?;
        Ok(LayoutFit {
            layout,
            yaw_rad: self.yaw,
            is_cuboid,
            corner_columns,
            boundary_rms_rad: (chi2 / chi2_columns.max(1) as f64).sqrt(),
        })
    }

    /// The best cuboid: the four most prominent corners with alternating walls (both phases), or a rectangle
    /// from the boundary alone, whichever valid one fits the boundary best.
    fn best_cuboid(&self) -> Option<Fitted> {
        let mut best: Option<Fitted> = None;
        if self.peaks.len() >= 4 {
            let mut cols: Vec<usize> = self.peaks[..4].iter().map(|p| p.column).collect();
            cols.sort_unstable();
            for phase in 0..2 {
                if let Some(m) = fit_segments(&self.pts, &self.yw, &cols, self.margin, Some(phase), f64::INFINITY) {
                    self.consider_cuboid(&mut best, m, cols.clone());
                }
            }
        }
        if let Some(mut m) = rectangle_init(&self.pts, &self.yw) {
            // The medians of the four diagonal sectors start long rooms short (a corridor's side walls fill its
            // end sectors); re-assigning columns by ray hits walks the end walls out, a few columns per pass.
            refine(&self.pts, &self.yw, &mut m, RECTANGLE_REFINE_PASSES, self.skip, self.min_edge);
            self.consider_cuboid(&mut best, m, Vec::new());
        }
        best
    }

    /// Refines the cuboid `m` between corner columns `cols` and keeps it in `best` when it is valid and fits
    /// the boundary better.
    fn consider_cuboid(&self, best: &mut Option<Fitted>, mut m: Model, cols: Vec<usize>) {
        refine(&self.pts, &self.yw, &mut m, self.params.refine_iterations.max(1) + 2, self.skip, self.min_edge);
        if !is_valid(&m, self.min_edge) {
            return;
        }
        if let Some((poly, _)) = assemble(&m) {
            let (chi2, n) = boundary_chi2(&self.pts, &self.yw, &poly, self.cap2);
            if best.as_ref().is_none_or(|b| chi2 < b.chi2) {
                *best = Some(Fitted { model: m, corner_columns: cols, chi2, chi2_columns: n });
            }
        }
    }

    /// Step 3, model selection over the number of corners: every distinct first fit is refined (in parallel)
    /// with its unsure joints enumerated, the best cuboid competes with them, and the first lowest selection cost
    /// wins, as in a sequential scan; the winner is then simplified ([`Self::simplify`]) while that lowers the
    /// cost.
    fn select_wall_count(&self) -> Option<Candidate> {
        let mut firsts = self.first_fits();
        let iterations = self.params.refine_iterations;
        firsts
            .par_iter_mut()
            .for_each(|f| refine(&self.pts, &self.yw, &mut f.model, iterations, self.skip, self.min_edge));
        let scoring = self.scoring(&firsts);
        let (candidates, cuboid): (Vec<Option<Candidate>>, Option<Candidate>) = rayon::join(
            || firsts.into_par_iter().map(|first| self.refine_count(first, &scoring)).collect(),
            || self.cuboid_candidate(&scoring),
        );
        let mut best: Option<Candidate> = None;
        for cand in candidates.into_iter().flatten().chain(cuboid) {
            if best.as_ref().is_none_or(|b| cand.cost < b.cost) {
                best = Some(cand);
            }
        }
        best.map(|b| self.simplify(b, &scoring))
    }

    /// The first wall fit of every corner count from 3 on. Two counts whose fits have the same walls and joints
    /// once spurious corners are merged would refine to the same room, which costs more at the larger count
    /// (more corner evidence and complexity), so only the smallest such count is kept.
    fn first_fits(&self) -> Vec<FirstFit> {
        let fits: Vec<Option<FirstFit>> = (3..self.peaks.len().max(2) + 1)
            .into_par_iter()
            .map(|k| {
                let mut cols: Vec<usize> = self.peaks[..k].iter().map(|p| p.column).collect();
                cols.sort_unstable();
                let mut model = fit_segments(&self.pts, &self.yw, &cols, self.margin, None, self.jump_tol)?;
                merge_parallel(&mut model, 0.03);
                is_valid(&model, self.min_edge).then_some(FirstFit { cols, model })
            })
            .collect();
        let mut unique: Vec<FirstFit> = Vec::with_capacity(fits.len());
        for fit in fits.into_iter().flatten() {
            if !unique.iter().any(|u| u.model.same_structure(&fit.model)) {
                unique.push(fit);
            }
        }
        unique
    }

    /// Scores one corner count's refined first fit and refines the variants of its unsure joints (each a
    /// visible, convex or concave, corner or a convex corner hiding a recess); the variant of the lowest cost,
    /// `None` when the refined model has no cost.
    fn refine_count(&self, first: FirstFit, scoring: &Scoring) -> Option<Candidate> {
        let FirstFit { cols, model } = first;
        let refine_iterations = self.params.refine_iterations;
        let (cost, chi2, n) = self.selection_cost(&model, &cols, scoring)?;
        let mut best = Candidate { cost, fitted: Fitted { model, corner_columns: cols, chi2, chi2_columns: n } };
        let unsure = best.fitted.model.ambiguous_joints(JOINT_AMBIGUITY);
        if unsure.len() > MAX_ENUMERATED_JOINTS {
            return Some(best);
        }
        let base = best.fitted.model.clone();
        for mask in 1..1usize << unsure.len() {
            let mut variant = base.clone();
            variant.kinds = (0..base.walls.len()).map(|_| JointKind::Auto).collect();
            for (bit, &j) in unsure.iter().enumerate() {
                let kind = base.resolved_kind(j);
                let flipped = if kind == JointKind::Step { JointKind::Corner } else { JointKind::Step };
                variant.kinds[j] = if mask >> bit & 1 == 1 { flipped } else { kind };
            }
            refine(&self.pts, &self.yw, &mut variant, refine_iterations, self.skip, self.min_edge);
            if !is_valid(&variant, self.min_edge) {
                continue;
            }
            if let Some((c, x, nn)) = self.selection_cost(&variant, &best.fitted.corner_columns, scoring)
                && c < best.cost
            {
                best.cost = c;
                best.fitted.model = variant;
                best.fitted.chi2 = x;
                best.fitted.chi2_columns = nn;
            }
        }
        Some(best)
    }
}

/// Median over the columns of the ceiling height implied by the fitted
/// polygon's distance and the ceiling boundary angle.
fn ceiling_height(pts: &ColumnPoints, yw: &Yawed, poly: &[[f64; 2]]) -> Option<f64> {
    let mut hits = Vec::new();
    yw.hits(poly, &mut hits);
    let mut zs: Vec<f64> = hits
        .iter()
        .zip(pts.v_ceil.iter().zip(&pts.tan_ceil))
        .filter(|&(_, (&vc, _))| vc < 0.0 && vc > -0.5 * PI + 1e-3)
        .filter_map(|(hit, (_, &tan))| hit.map(|(t, _)| t * tan))
        .collect();
    if zs.is_empty() {
        return None;
    }
    let mid = zs.len() / 2;
    zs.select_nth_unstable_by(mid, f64::total_cmp);
    Some(zs[mid])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth_outputs::{Noise, render_1d};

    fn l_room(yaw: f64) -> Layout {
        let poly = [[-2.0, -1.0], [3.0, -1.0], [3.0, 1.5], [0.5, 1.5], [0.5, 3.0], [-2.0, 3.0]];
        Layout::new(poly.iter().map(|&p| rotate(p, yaw)).collect(), 1.6, 1.1).unwrap()
    }

    fn area(p: &[[f64; 2]]) -> f64 {
        crate::polygon::signed_area(p).abs()
    }

    #[test]
    fn clean_l_room_is_recovered_at_any_yaw() {
        for yaw in [0.0, 0.25, -0.5] {
            let room = l_room(yaw);
            let out = render_1d(&room, 1024, &Noise::clean()).unwrap();
            let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
            assert_eq!(fit.layout.wall_count(), 6, "yaw {yaw}");
            assert!(!fit.is_cuboid);
            assert!((area(&fit.layout.floor_xy_m) - area(&room.floor_xy_m)).abs() < 0.05, "yaw {yaw}: {fit:?}");
            assert!((fit.layout.ceiling_z_m - 1.1).abs() < 0.01);
        }
    }

    /// A long room with a corridor (x in [1.7, 3.2], down to y = −4) whose far corners the room's wall
    /// y = −0.75 hides; only the corridor's side wall x = 3.2 shows beyond the convex corner (1.7, −0.75).
    fn corridor_room() -> Layout {
        let poly = [[-8.0, 0.75], [3.2, 0.75], [3.2, -4.0], [1.7, -4.0], [1.7, -0.75], [-8.0, -0.75]];
        Layout::new(poly.to_vec(), 1.6, 1.1).unwrap()
    }

    #[test]
    fn hidden_corridor_takes_its_depth_from_the_corner_signal() {
        let room = corridor_room();
        let out = render_1d(&room, 1024, &Noise::clean()).unwrap();
        let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
        assert_eq!(fit.layout.wall_count(), 6);
        let want = area(&room.floor_xy_m);
        assert!((area(&fit.layout.floor_xy_m) - want).abs() < 0.1, "{fit:?}");
        // Without peaks at the hidden corners the recess stays as shallow as the boundary allows.
        let corners = room.to_corners(1024, 512).unwrap();
        let visible: Vec<f64> = [0, 1, 4, 5].iter().map(|&k| corners[2 * k][0]).collect();
        let cor: Vec<f32> = (0..1024)
            .map(|i| {
                let d = visible
                    .iter()
                    .map(|&c| (i as f64 - c).abs().min(1024.0 - (i as f64 - c).abs()))
                    .fold(f64::MAX, f64::min);
                0.96f64.powf(d.round()) as f32
            })
            .collect();
        let fit = fit_1d(&out.bon, &cor, &Fit1dParams::default()).unwrap();
        let shallow = want - 1.5 * (4.0 - 0.75 * 3.2 / 1.7);
        assert!((area(&fit.layout.floor_xy_m) - shallow).abs() < 0.1, "{fit:?}");
    }

    #[test]
    fn noisy_l_room_keeps_its_wall_count() {
        let room = l_room(0.1);
        for seed in 0..5 {
            let out = render_1d(&room, 1024, &Noise::noisy(seed)).unwrap();
            let fit = fit_1d(&out.bon, &out.cor, &Fit1dParams::default()).unwrap();
            assert_eq!(fit.layout.wall_count(), 6, "seed {seed}");
            assert!((area(&fit.layout.floor_xy_m) - area(&room.floor_xy_m)).abs() < 1.0);
        }
    }

    #[test]
    fn cuboid_mode_needs_no_corner_signal() {
        let room = Layout::new(vec![[-2.0, -1.5], [3.0, -1.5], [3.0, 2.5], [-2.0, 2.5]], 1.6, 1.2).unwrap();
        let out = render_1d(&room, 512, &Noise::clean()).unwrap();
        let zeros = vec![0.0; 512];
        let p = Fit1dParams { mode: FitMode::Cuboid, ..Default::default() };
        let fit = fit_1d(&out.bon, &zeros, &p).unwrap();
        assert!(fit.is_cuboid);
        assert!((area(&fit.layout.floor_xy_m) - 20.0).abs() < 0.05);
        let p = Fit1dParams { mode: FitMode::General, ..Default::default() };
        assert!(matches!(fit_1d(&out.bon, &zeros, &p), Err(LayoutError::NoCornerEvidence { .. })));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = Fit1dParams::default();
        assert!(fit_1d(&[0.0; 10], &[0.0; 64], &p).is_err());
        let mut bon = vec![-0.5f32; 64];
        bon[32..].fill(0.5);
        let mut cor = vec![0.0f32; 32];
        cor[3] = f32::NAN;
        assert!(matches!(fit_1d(&bon, &cor, &p), Err(LayoutError::Core(CoreError::NonFinite { .. }))));
        // Boundaries on the wrong side of the horizon.
        let flipped: Vec<f32> = bon.iter().map(|v| -v).collect();
        assert!(fit_1d(&flipped, &[0.0; 32], &p).is_err());
        assert!(check_1d_shapes(&[3, 1024], &[1024]).is_err());
        assert!(check_1d_shapes(&[2, 1024], &[1, 512]).is_err());
        assert_eq!(check_1d_shapes(&[2, 1024], &[1, 1024]).unwrap(), 1024);
    }
}
