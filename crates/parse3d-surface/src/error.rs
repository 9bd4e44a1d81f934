//! The error type of `parse3d-surface`.

use parse3d_cloud::CloudError;
use parse3d_core::CoreError;

/// Everything that can go wrong in `parse3d-surface`.
///
/// The cases shared with the other crates (too few points, a NaN or infinite coordinate, a parameter out of
/// range, degenerate geometry, file I/O) wrap their [`CloudError`] or [`CoreError`]; the variants here are
/// those only surface reconstruction has.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    /// The points span no surface at all: they are all (nearly) on one line or at one position, so no plane
    /// can be fitted. Pass points that span two directions at least.
    #[error(
        "{what}: the points are collinear (extent {extents:?} along their principal axes); no surface passes through them"
    )]
    Collinear {
        /// The input at fault.
        what: String,
        /// The standard deviations along the three principal axes, largest first (metres).
        extents: [f64; 3],
    },
    /// The reconstruction produced no triangle (every grid cell had too little confidence). Lower
    /// `confidence_threshold` or raise `scale_factor` (FSSR), or pass more points.
    #[error("{what}: the reconstruction produced no surface ({detail})")]
    EmptySurface {
        /// The reconstruction at fault.
        what: String,
        /// Why, with the numbers involved.
        detail: String,
    },
    /// The sparse solver did not reach its tolerance. Raise the iteration limit or lower the time step.
    #[error("{what}: conjugate gradients stopped after {iterations} iterations at relative residual {residual:e}")]
    NotConverged {
        /// The solve at fault.
        what: String,
        /// Iterations run.
        iterations: usize,
        /// The relative residual reached.
        residual: f64,
    },
    /// An error of `parse3d-cloud`: too few points ([`CloudError::TooFewPoints`]; reconstruction needs 10 at
    /// least), a NaN or infinite coordinate, a parameter out of range, ...
    /// (Errors `parse3d-cloud` wraps from `parse3d-core` come as [`SurfaceError::Core`].)
    #[error(transparent)]
    Cloud(CloudError),
    /// An error of `parse3d-core`: a parameter out of range ([`CoreError::InvalidParameter`]), an invalid
    /// mesh, a NaN coordinate ([`CoreError::NonFinite`]), file I/O, ...
    #[error(transparent)]
    Core(#[from] CoreError),
}

impl From<CloudError> for SurfaceError {
    fn from(e: CloudError) -> Self {
        match e {
            CloudError::Core(c) => Self::Core(c),
            e => Self::Cloud(e),
        }
    }
}

impl SurfaceError {
    /// A [`CoreError::InvalidParameter`], wrapped.
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Core(CoreError::invalid(what, detail))
    }
}

/// Checks that `value` is finite and strictly positive; `what` names it in errors.
pub(crate) fn check_positive(what: &str, value: f64) -> Result<(), SurfaceError> {
    Ok(parse3d_cloud::error::check_positive(what, value)?)
}
