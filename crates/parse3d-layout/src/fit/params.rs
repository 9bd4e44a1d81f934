//! Parameters of the fitting pipelines, one struct per stage (Open3D-style),
//! each with a `Default` that matches the published methods.

use std::str::FromStr;

use parse3d_core::DEFAULT_CAMERA_HEIGHT_M;

use crate::LayoutError;

/// Which room shape a fitter may return.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FitMode {
    /// Decide from the corner evidence: a cuboid when four walls explain the
    /// outputs best, a general Manhattan room otherwise.
    #[default]
    Auto,
    /// Always four walls (a rectangle in the floor plan).
    Cuboid,
    /// Any even number of Manhattan walls (occluded walls included).
    General,
}

impl FromStr for FitMode {
    type Err = LayoutError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "cuboid" => Ok(Self::Cuboid),
            "general" => Ok(Self::General),
            _ => {
                Err(parse3d_core::CoreError::invalid("mode", format!("expected auto, cuboid or general, got {s:?}"))
                    .into())
            }
        }
    }
}

/// Corner-peak detection on a column response.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakParams {
    /// Minimum distance between two corners in pixels at W = 1024 (scaled
    /// with the width), as HorizonNet's `r = 0.05·W/2 ≈ 26` but tighter.
    pub min_distance_px_at_1024: f64,
    /// Peaks less prominent than this are never corner candidates.
    pub min_prominence: f32,
    /// At most this many candidates (the most prominent) enter model selection.
    pub max_candidates: usize,
    /// Corners closer than the minimum distance: a peak within
    /// `min_distance_px_at_1024` of a higher one is still a candidate when it
    /// lies more than this far (pixels at W = 1024, scaled) from every other
    /// candidate and its prominence reaches `close_min_prominence`. 3 px
    /// (about 1°) only keeps the maxima of one corner's peak together; the
    /// prominence decides.
    pub close_distance_px_at_1024: f64,
    /// Prominence a peak needs to stand as a corner on the corner signal
    /// alone: a peak closer than the minimum distance, or one that places a
    /// corner hidden from the boundary (the far end of an occluded recess).
    /// Two corners `s` pixels apart in HorizonNet's `0.96^d` target leave a
    /// valley of `0.96^(s/2)` between them, so a prominence of
    /// `1 − 0.96^(s/2)`; 0.15 admits corners at least 8 px apart, and is
    /// several times the peak prominence that column noise of a few
    /// hundredths produces.
    pub close_min_prominence: f32,
}

impl Default for PeakParams {
    fn default() -> Self {
        Self {
            min_distance_px_at_1024: 20.0,
            min_prominence: 0.03,
            max_candidates: 24,
            close_distance_px_at_1024: 3.0,
            close_min_prominence: 0.15,
        }
    }
}

impl PeakParams {
    /// The minimum peak distance in columns for a panorama `width` wide.
    pub fn min_distance(&self, width: usize) -> usize {
        Self::columns(self.min_distance_px_at_1024, width)
    }

    /// The minimum distance of a close corner ([`Self::close_distance_px_at_1024`]) in columns for a panorama
    /// `width` wide.
    pub fn close_distance(&self, width: usize) -> usize {
        Self::columns(self.close_distance_px_at_1024, width)
    }

    fn columns(px_at_1024: f64, width: usize) -> usize {
        ((px_at_1024 * width as f64 / 1024.0).round() as usize).max(1)
    }

    /// The corner candidates of the column response `signal`: the peaks of
    /// [`find_peaks`](crate::fit::peaks::find_peaks) at the minimum distance,
    /// and the prominent close ones (see [`Self::close_min_prominence`]),
    /// sorted by column.
    pub fn find(&self, signal: &[f32]) -> Vec<crate::fit::peaks::Peak> {
        let w = signal.len();
        crate::fit::peaks::find_peaks_with_close(
            signal,
            self.min_distance(w),
            self.min_prominence,
            self.close_distance(w),
            self.close_min_prominence,
        )
    }
}

/// Wall-count model selection of the 1D fitter.
///
/// How the defaults were chosen: the weights of the boundary, complexity and
/// corner terms are the ones the fitter had, chosen on synthetic outputs
/// (`synth_outputs`, MatterportLayout labels); the correlation cap is the
/// minimum corner distance, the short-wall threshold and cost a prior from
/// those labels. None was tuned to real network outputs (the committed real
/// cases of `tests/layout_fit_network.rs` are the held-out check).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectionParams {
    /// BIC-style cost per corner, in units of `ln n_eff` (`n_eff` = usable
    /// columns over the correlation length, see
    /// [`Self::max_correlation_px_at_1024`]).
    pub complexity_per_corner: f64,
    /// Weight of the corner evidence: each selected corner costs
    /// `−corner_weight · ln(prominence)`.
    pub corner_weight: f64,
    /// Boundary noise floor in radians, so that exact (synthetic) outputs do
    /// not make the boundary term unbounded.
    pub boundary_noise_floor_rad: f64,
    /// Boundary residuals beyond this (radians) count as outliers: a column's
    /// squared residual is truncated there.
    pub outlier_rad: f64,
    /// Longest correlation length of the boundary residuals (pixels at
    /// W = 1024, scaled with the width) that the selection accounts for.
    /// Neighbouring columns of a network's boundary err together (a smooth
    /// wobble, a sofa followed for a metre), so `n` columns are not `n`
    /// independent measurements: the selection counts `n / τ`, with
    /// `τ = (1 + ρ) / (1 − ρ)` from the lag-1 autocorrelation `ρ` of the
    /// residuals of the best-fitting candidate (columns near its corners left
    /// out, each edge about its own mean, the median over its edges: the
    /// boundary's errors rather than the model's; white column noise gives
    /// `τ ≈ 1`, the pre-existing BIC). `τ` is capped here: structure finer
    /// than the minimum corner distance (`PeakParams::min_distance_px_at_1024`,
    /// 20 px) is never a wall, so residuals correlated over longer spans are
    /// still resolved at that scale. 1 disables the correction.
    pub max_correlation_px_at_1024: f64,
    /// Walls shorter than this (metres at the default camera height of
    /// 1.6 m, scaled with `camera_height_m`) pay [`Self::short_wall_cost`]
    /// on top of their corners.
    pub short_wall_m: f64,
    /// Extra cost of each wall shorter than [`Self::short_wall_m`], in the
    /// units of the boundary term (−2 ln likelihood): −2 ln p of a prior
    /// probability `p ≈ 0.04` that a room has such a wall (11 of the 300
    /// MatterportLayout test labels have a wall of 10–19 cm). A short wall
    /// the boundary clearly shows (a pillar, a door frame step) still wins;
    /// one that only follows a wobble merges into its neighbours.
    pub short_wall_cost: f64,
}

impl Default for SelectionParams {
    fn default() -> Self {
        Self {
            complexity_per_corner: 2.0,
            corner_weight: 4.0,
            boundary_noise_floor_rad: 0.002,
            outlier_rad: 0.05,
            max_correlation_px_at_1024: 20.0,
            short_wall_m: 0.2,
            short_wall_cost: 6.4,
        }
    }
}

/// Parameters of [`fit_1d`](crate::fit::fit_1d).
#[derive(Debug, Clone, PartialEq)]
pub struct Fit1dParams {
    /// Room shape; see [`FitMode`].
    pub mode: FitMode,
    /// Camera height above the floor in metres; fixes the metric scale
    /// (default [`DEFAULT_CAMERA_HEIGHT_M`]).
    pub camera_height_m: f64,
    /// Corner-peak detection.
    pub peaks: PeakParams,
    /// Wall-count model selection.
    pub selection: SelectionParams,
    /// Fraction of the minimum peak distance excluded on each side of a
    /// corner when the first wall fit assigns columns to walls.
    pub corner_margin: f64,
    /// Re-assignment rounds (each column to the wall its ray hits) after the
    /// first fit.
    pub refine_iterations: usize,
    /// Estimate the room's yaw (walls not parallel to the panorama axes);
    /// when false the walls are assumed parallel to x and y.
    pub estimate_yaw: bool,
    /// A joint whose walls would meet farther than this fraction of the
    /// minimum peak distance from its corner column is a jump (a recess
    /// hidden behind the nearer wall), closed by hidden walls.
    pub jump_tolerance: f64,
}

impl Default for Fit1dParams {
    fn default() -> Self {
        Self {
            mode: FitMode::Auto,
            camera_height_m: DEFAULT_CAMERA_HEIGHT_M,
            peaks: PeakParams::default(),
            selection: SelectionParams::default(),
            corner_margin: 0.5,
            refine_iterations: 3,
            estimate_yaw: true,
            jump_tolerance: 0.75,
        }
    }
}

impl Fit1dParams {
    /// Checks that every parameter lies in its valid range.
    ///
    /// # Errors
    /// [`LayoutError::Core`] with [`CoreError::InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    /// naming the first field out of range (e.g. `peaks.max_candidates`) and the range it must lie in.
    pub fn validate(&self) -> Result<(), LayoutError> {
        let bad = |what: &str, detail: String| -> LayoutError { parse3d_core::CoreError::invalid(what, detail).into() };
        if !(self.camera_height_m.is_finite() && self.camera_height_m > 0.0) {
            return Err(bad("camera_height_m", format!("must be finite and > 0, got {}", self.camera_height_m)));
        }
        if !(self.peaks.min_distance_px_at_1024.is_finite() && self.peaks.min_distance_px_at_1024 > 0.0) {
            return Err(bad("peaks.min_distance_px_at_1024", "must be finite and > 0".into()));
        }
        if !(self.peaks.min_prominence.is_finite() && self.peaks.min_prominence >= 0.0) {
            return Err(bad("peaks.min_prominence", "must be finite and >= 0".into()));
        }
        if !(self.peaks.close_distance_px_at_1024.is_finite() && self.peaks.close_distance_px_at_1024 > 0.0) {
            return Err(bad("peaks.close_distance_px_at_1024", "must be finite and > 0".into()));
        }
        if !(self.peaks.close_min_prominence.is_finite() && self.peaks.close_min_prominence >= 0.0) {
            return Err(bad("peaks.close_min_prominence", "must be finite and >= 0".into()));
        }
        if self.peaks.max_candidates < 4 {
            return Err(bad("peaks.max_candidates", format!("must be >= 4, got {}", self.peaks.max_candidates)));
        }
        if !(self.jump_tolerance.is_finite() && self.jump_tolerance > 0.0) {
            return Err(bad("jump_tolerance", format!("must be finite and > 0, got {}", self.jump_tolerance)));
        }
        if !(self.corner_margin.is_finite() && (0.0..1.0).contains(&self.corner_margin)) {
            return Err(bad("corner_margin", format!("must lie in [0, 1), got {}", self.corner_margin)));
        }
        let s = &self.selection;
        if ![
            s.complexity_per_corner,
            s.corner_weight,
            s.boundary_noise_floor_rad,
            s.outlier_rad,
            s.short_wall_m,
            s.short_wall_cost,
        ]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0)
            || s.boundary_noise_floor_rad <= 0.0
            || s.outlier_rad <= 0.0
        {
            return Err(bad("selection", "weights must be finite and >= 0, the noise floor > 0".into()));
        }
        if !(s.max_correlation_px_at_1024.is_finite() && s.max_correlation_px_at_1024 >= 1.0) {
            return Err(bad(
                "selection.max_correlation_px_at_1024",
                format!("must be finite and >= 1, got {}", s.max_correlation_px_at_1024),
            ));
        }
        Ok(())
    }
}

/// Sampling search of LayoutNet's Algorithm 3.1.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingParams {
    /// Relative range of each wall move (±10 % of its distance in LayoutNet).
    pub wall_range: f64,
    /// Samples per wall in that range.
    pub wall_samples: usize,
    /// Relative range of the ceiling-height move.
    pub height_range: f64,
    /// Samples of the ceiling height.
    pub height_samples: usize,
    /// Rounds over all walls.
    pub rounds: usize,
}

impl Default for SamplingParams {
    fn default() -> Self {
        Self { wall_range: 0.1, wall_samples: 9, height_range: 0.1, height_samples: 9, rounds: 2 }
    }
}

/// Gradient-ascent refinement on LayoutNet's Eq. 3.4 score (LayoutNet v2).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineParams {
    /// Iterations of gradient ascent.
    pub iterations: usize,
    /// Initial step, relative to each parameter's size.
    pub step: f64,
    /// Relative finite-difference step of the numerical gradient.
    pub fd_step: f64,
}

impl Default for RefineParams {
    fn default() -> Self {
        Self { iterations: 40, step: 0.02, fd_step: 0.004 }
    }
}

/// Parameters of [`fit_2d`](crate::fit::fit_2d).
#[derive(Debug, Clone, PartialEq)]
pub struct Fit2dParams {
    /// Room shape; see [`FitMode`].
    pub mode: FitMode,
    /// Camera height above the floor in metres (default [`DEFAULT_CAMERA_HEIGHT_M`]).
    pub camera_height_m: f64,
    /// Corner-peak detection on the column response of the corner map.
    pub peaks: PeakParams,
    /// Sampling search (Algorithm 3.1).
    pub sampling: SamplingParams,
    /// Gradient-ascent refinement.
    pub refine: RefineParams,
    /// Weight of the corner term against the edge term of Eq. 3.4.
    pub corner_term_weight: f64,
    /// Probability floor inside the logarithms of Eq. 3.4.
    pub log_floor: f64,
}

impl Default for Fit2dParams {
    fn default() -> Self {
        Self {
            mode: FitMode::Auto,
            camera_height_m: DEFAULT_CAMERA_HEIGHT_M,
            peaks: PeakParams::default(),
            sampling: SamplingParams::default(),
            refine: RefineParams::default(),
            corner_term_weight: 1.0,
            log_floor: 1e-3,
        }
    }
}

impl Fit2dParams {
    /// Checks that every parameter lies in its valid range.
    ///
    /// # Errors
    /// [`LayoutError::Core`] with [`CoreError::InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    /// naming the first field out of range (e.g. `log_floor`) and the range it must lie in.
    pub fn validate(&self) -> Result<(), LayoutError> {
        let bad = |what: &str, detail: String| -> LayoutError { parse3d_core::CoreError::invalid(what, detail).into() };
        if !(self.camera_height_m.is_finite() && self.camera_height_m > 0.0) {
            return Err(bad("camera_height_m", format!("must be finite and > 0, got {}", self.camera_height_m)));
        }
        let s = &self.sampling;
        let unit = |v: f64| v.is_finite() && (0.0..1.0).contains(&v);
        if !(unit(s.wall_range) && unit(s.height_range)) {
            return Err(bad("sampling", "ranges must lie in [0, 1)".into()));
        }
        let r = &self.refine;
        if !(r.step.is_finite() && r.step >= 0.0 && r.fd_step.is_finite() && r.fd_step > 0.0) {
            return Err(bad("refine", "step must be >= 0 and fd_step > 0, both finite".into()));
        }
        if !(self.log_floor.is_finite() && self.log_floor > 0.0 && self.log_floor < 1.0) {
            return Err(bad("log_floor", format!("must lie in (0, 1), got {}", self.log_floor)));
        }
        if !(self.corner_term_weight.is_finite() && self.corner_term_weight >= 0.0) {
            return Err(bad("corner_term_weight", "must be finite and >= 0".into()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_parses() {
        assert_eq!("Cuboid".parse::<FitMode>().unwrap(), FitMode::Cuboid);
        assert!("box".parse::<FitMode>().is_err());
    }

    #[test]
    fn defaults_are_valid_and_bad_values_rejected() {
        assert!(Fit1dParams::default().validate().is_ok());
        assert!(Fit2dParams::default().validate().is_ok());
        let p = Fit1dParams { camera_height_m: f64::NAN, ..Default::default() };
        assert!(p.validate().is_err());
        let peaks = PeakParams { close_distance_px_at_1024: 0.0, ..Default::default() };
        assert!(Fit1dParams { peaks, ..Default::default() }.validate().is_err());
        let peaks = PeakParams { close_min_prominence: f32::NAN, ..Default::default() };
        assert!(Fit1dParams { peaks, ..Default::default() }.validate().is_err());
        let p = Fit2dParams { log_floor: 0.0, ..Default::default() };
        assert!(p.validate().is_err());
    }
}
