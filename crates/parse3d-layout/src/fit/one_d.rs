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
//!    with the corner evidence;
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
use crate::{Layout, LayoutError};

/// Most column re-assignment passes of a rectangle started from the boundary alone (they stop once converged).
const RECTANGLE_REFINE_PASSES: usize = 60;

/// A perpendicular joint is unsure, and both its variants are tried, when its meeting corner lies within this
/// factor of the jump tolerance (either way) from its column.
const JOINT_AMBIGUITY: f64 = 2.0;

/// At most this many unsure joints of one model are enumerated (2^n variants); with more, the automatic choice
/// stands.
const MAX_ENUMERATED_JOINTS: usize = 4;

/// A refined model of the wall-count selection: its cost, the model, its corner columns, χ² and column count.
type Candidate = (f64, Model, Vec<usize>, f64, usize);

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
/// Errors: wrong lengths, non-finite values, too few columns with a boundary
/// on the right side of the horizon, no corner evidence in
/// [`FitMode::General`], fewer than 4 usable walls.
pub fn fit_1d(bon: &[f32], cor: &[f32], params: &Fit1dParams) -> Result<LayoutFit, LayoutError> {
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
    let min_dist = params.peaks.min_distance(w);
    // The corner peaks depend on neither the boundary points nor the yaw: they are found meanwhile.
    let (points, peaks) = rayon::join(
        || -> Result<(ColumnPoints, f64, f64), LayoutError> {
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
        },
        || params.peaks.find(cor),
    );
    let ((pts, ceiling0, yaw), mut peaks) = (points?, peaks);
    let yw = Yawed::new(&pts, yaw);
    let margin = (params.corner_margin * min_dist as f64).round() as usize;
    let skip = 1.5 * std::f64::consts::TAU / w as f64;
    let jump_tol = params.jump_tolerance * min_dist as f64 * std::f64::consts::TAU / w as f64;
    let min_edge = 1e-3 * params.camera_height_m;
    let cap2 = params.selection.outlier_rad.powi(2);

    peaks.sort_by(|a, b| b.prominence.total_cmp(&a.prominence));
    peaks.truncate(params.peaks.max_candidates);
    if params.mode == FitMode::General && peaks.is_empty() {
        return Err(LayoutError::NoCornerEvidence { what: "cor".into() });
    }

    // The peaks clear enough to place a hidden corner on the corner signal alone (the prominence a close
    // corner needs, for the same reason: no boundary evidence backs it); a peak within the corner margin of a
    // corner is that corner's.
    let peak_cols: Vec<usize> =
        peaks.iter().filter(|p| p.prominence >= params.peaks.close_min_prominence).map(|p| p.column).collect();
    let finish = |mut model: Model, cols: Vec<usize>, chi2: f64, n: usize| -> Result<LayoutFit, LayoutError> {
        let evidence = CornerEvidence { cor, peak_cols: &peak_cols, explained_px: margin as f64 };
        deepen_recesses(&pts, &yw, &mut model, &evidence, min_edge, cap2);
        let (poly, _) = assemble(&model).ok_or_else(|| CoreError::degenerate("fitted room", "walls do not meet"))?;
        let is_cuboid = poly.len() == 4;
        let floor: Vec<[f64; 2]> = poly.iter().map(|&c| rotate(c, yaw)).collect();
        let ceiling_z = ceiling_height(&pts, &yw, &poly).unwrap_or(ceiling0);
        if poly.len() < 4 {
            return Err(LayoutError::TooFewWalls { what: "fitted room".into(), min: 4, found: poly.len() });
        }
        let layout = Layout::new(floor, params.camera_height_m, ceiling_z)?;
        Ok(LayoutFit {
            layout,
            yaw_rad: yaw,
            is_cuboid,
            corner_columns: cols,
            boundary_rms_rad: (chi2 / n.max(1) as f64).sqrt(),
        })
    };

    // Cuboid: the four most prominent corners with alternating walls, else
    // (or when invalid) a rectangle from the boundary alone.
    let cuboid = || -> Option<(Model, Vec<usize>, f64, usize)> {
        let mut best: Option<(Model, Vec<usize>, f64, usize)> = None;
        let mut consider = |mut m: Model, cols: Vec<usize>| {
            refine(&pts, &yw, &mut m, params.refine_iterations.max(1) + 2, skip, min_edge);
            if !is_valid(&m, min_edge) {
                return;
            }
            if let Some((poly, _)) = assemble(&m) {
                let (chi2, n) = boundary_chi2(&pts, &yw, &poly, cap2);
                if best.as_ref().is_none_or(|b| chi2 < b.2) {
                    best = Some((m, cols, chi2, n));
                }
            }
        };
        if peaks.len() >= 4 {
            let mut cols: Vec<usize> = peaks[..4].iter().map(|p| p.column).collect();
            cols.sort_unstable();
            for phase in 0..2 {
                if let Some(m) = fit_segments(&pts, &yw, &cols, margin, Some(phase), f64::INFINITY) {
                    consider(m, cols.clone());
                }
            }
        }
        if let Some(mut m) = rectangle_init(&pts, &yw) {
            // The medians of the four diagonal sectors start long rooms short (a corridor's side walls fill its
            // end sectors); re-assigning columns by ray hits walks the end walls out, a few columns per pass.
            refine(&pts, &yw, &mut m, RECTANGLE_REFINE_PASSES, skip, min_edge);
            consider(m, Vec::new());
        }
        best
    };

    if params.mode == FitMode::Cuboid {
        let (m, cols, chi2, n) =
            cuboid().ok_or_else(|| LayoutError::TooFewWalls { what: "cuboid fit of bon".into(), min: 4, found: 0 })?;
        return finish(m, cols, chi2, n);
    }

    // Model selection over the number of corners.
    let sel = &params.selection;
    let floor2 = sel.boundary_noise_floor_rad.powi(2);
    // evidence[k]: the corner-evidence cost of the k most prominent peaks.
    let evidence: Vec<f64> = std::iter::once(0.0)
        .chain(peaks.iter().scan(0.0, |acc, p| {
            *acc += -(p.prominence.max(1e-3) as f64).ln();
            Some(*acc)
        }))
        .collect();
    // The selection cost of a model built on the k most prominent peaks, with its χ² and column count.
    let cost_of = |model: &Model, k: usize| -> Option<(f64, f64, usize)> {
        let (poly, _) = assemble(model)?;
        let (chi2, n) = boundary_chi2(&pts, &yw, &poly, cap2);
        if !chi2.is_finite() || n == 0 {
            return None;
        }
        let nf = n as f64;
        let cost = nf * (chi2 / nf).max(floor2).ln()
            + sel.complexity_per_corner * nf.ln() * (poly.len() + k - model.walls.len()) as f64
            + sel.corner_weight * evidence[k];
        Some((cost, chi2, n))
    };
    // The first wall fit of every corner count. Two counts whose fits have the same walls and joints once
    // spurious corners are merged would refine to the same room, which costs more at the larger count (more
    // corner evidence and complexity), so only the smallest such count goes on.
    let first_fits: Vec<Option<(usize, Vec<usize>, Model)>> = (3..peaks.len().max(2) + 1)
        .into_par_iter()
        .map(|k| {
            let mut cols: Vec<usize> = peaks[..k].iter().map(|p| p.column).collect();
            cols.sort_unstable();
            let mut model = fit_segments(&pts, &yw, &cols, margin, None, jump_tol)?;
            merge_parallel(&mut model, 0.03);
            is_valid(&model, min_edge).then_some((k, cols, model))
        })
        .collect();
    let unique: Vec<&(usize, Vec<usize>, Model)> = first_fits
        .iter()
        .enumerate()
        .filter_map(|(i, f)| {
            let f = f.as_ref()?;
            let seen = first_fits[..i].iter().flatten().any(|g| g.2.same_structure(&f.2));
            (!seen).then_some(f)
        })
        .collect();
    // Every remaining count is refined independently (in parallel); the first lowest cost wins, as in a
    // sequential scan.
    let candidates: Vec<Option<Candidate>> = unique
        .into_par_iter()
        .map(|(k, cols, model)| {
            let (k, cols, mut model) = (*k, cols.clone(), model.clone());
            refine(&pts, &yw, &mut model, params.refine_iterations, skip, min_edge);
            let (cost, chi2, n) = cost_of(&model, k)?;
            let mut best = (cost, model, chi2, n);
            // The variants of the unsure joints: each a visible (convex or concave) corner or a convex corner
            // hiding a recess.
            let unsure = best.1.ambiguous_joints(JOINT_AMBIGUITY);
            if unsure.len() <= MAX_ENUMERATED_JOINTS {
                let base = best.1.clone();
                for mask in 1..1usize << unsure.len() {
                    let mut variant = base.clone();
                    variant.kinds = (0..base.walls.len()).map(|_| JointKind::Auto).collect();
                    for (bit, &j) in unsure.iter().enumerate() {
                        let kind = base.resolved_kind(j);
                        let flipped = if kind == JointKind::Step { JointKind::Corner } else { JointKind::Step };
                        variant.kinds[j] = if mask >> bit & 1 == 1 { flipped } else { kind };
                    }
                    refine(&pts, &yw, &mut variant, params.refine_iterations, skip, min_edge);
                    if !is_valid(&variant, min_edge) {
                        continue;
                    }
                    if let Some((c, x, nn)) = cost_of(&variant, k)
                        && c < best.0
                    {
                        best = (c, variant, x, nn);
                    }
                }
            }
            Some((best.0, best.1, cols, best.2, best.3))
        })
        .collect();
    let mut best: Option<Candidate> = None;
    for cand in candidates.into_iter().flatten() {
        if best.as_ref().is_none_or(|b| cand.0 < b.0) {
            best = Some(cand);
        }
    }
    match best {
        Some((_, model, cols, chi2, n)) => {
            let four = assemble(&model).is_some_and(|(p, _)| p.len() == 4);
            if four && let Some((m, c, x, nn)) = cuboid() {
                return finish(m, if c.is_empty() { cols } else { c }, x, nn);
            }
            finish(model, cols, chi2, n)
        }
        None if params.mode == FitMode::Auto || !peaks.is_empty() => {
            let (m, cols, chi2, n) = cuboid().ok_or_else(|| LayoutError::TooFewWalls {
                what: "fit of bon and cor".into(),
                min: 4,
                found: peaks.len(),
            })?;
            finish(m, cols, chi2, n)
        }
        None => Err(LayoutError::NoCornerEvidence { what: "cor".into() }),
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
