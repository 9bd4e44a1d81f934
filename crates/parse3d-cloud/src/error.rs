//! The error type of `parse3d-cloud`.

use parse3d_core::CoreError;

/// A 4x4 rigid transform, row-major (see CONVENTIONS.md, "Transforms").
pub type Pose = [[f64; 4]; 4];

/// Everything that can go wrong in `parse3d-cloud`.
///
/// Each variant names the input at fault and what was expected of it.
#[derive(Debug, thiserror::Error)]
pub enum CloudError {
    /// A point cloud (or mesh) that must hold points holds none, or fewer than
    /// the operation needs. Pass a cloud with at least `needed` points.
    #[error("{what}: expected at least {needed} points, found {found}")]
    TooFewPoints {
        /// The input at fault.
        what: String,
        /// The minimum number of points.
        needed: usize,
        /// The number of points passed.
        found: usize,
    },
    /// A coordinate is NaN or infinite. Drop or replace the non-finite points
    /// before calling.
    #[error("{what}: point {index} has a non-finite coordinate (NaN or inf)")]
    NonFinite {
        /// The input at fault.
        what: String,
        /// The index of the first non-finite point.
        index: usize,
    },
    /// A parameter is out of its valid range (zero or negative sizes and
    /// thresholds, `k` of 0, ...). Pass a value in the stated range.
    #[error("{what}: {detail}")]
    InvalidParameter {
        /// The parameter at fault.
        what: String,
        /// The accepted range and what was passed.
        detail: String,
    },
    /// Two inputs that must have matching sizes do not (EMD needs clouds of
    /// equal size, normals need one per point, voxel IoU needs equal grids).
    /// Resample one input to match the other.
    #[error("{what}: expected {expected}, found {found}")]
    SizeMismatch {
        /// The input at fault.
        what: String,
        /// What was expected.
        expected: String,
        /// What was passed.
        found: String,
    },
    /// ICP found too few source points within the maximum correspondence
    /// distance of the target to estimate an update. Increase
    /// `max_correspondence_distance` or start from a better initial pose;
    /// `dst_from_src` is the last pose that had enough correspondences.
    #[error(
        "icp: iteration {iteration} found {found} correspondences within the maximum distance, \
         at least {needed} are needed (increase the maximum correspondence distance or improve the initial pose)"
    )]
    TooFewCorrespondences {
        /// The iteration (0-based) at which the correspondences ran out.
        iteration: usize,
        /// The number of correspondences found.
        found: usize,
        /// The minimum the mode needs.
        needed: usize,
        /// The last pose with enough correspondences (the initial pose if none had).
        dst_from_src: Box<Pose>,
    },
    /// The geometry admits no meaningful result (all points collinear for a
    /// plane, a mesh without area, a singular ICP system, ...). Check the
    /// input; add points that span the missing directions.
    #[error("degenerate geometry in {what}: {detail}")]
    Degenerate {
        /// The geometry at fault.
        what: String,
        /// Why it is degenerate.
        detail: String,
    },
    /// An error from `parse3d-core` (file I/O, mesh validation).
    #[error(transparent)]
    Core(#[from] CoreError),
}

impl CloudError {
    /// A [`CloudError::InvalidParameter`].
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::InvalidParameter { what: what.into(), detail: detail.into() }
    }

    /// A [`CloudError::Degenerate`].
    pub fn degenerate(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Degenerate { what: what.into(), detail: detail.into() }
    }
}

/// Checks that `points` holds at least `needed` points, all finite.
pub fn check_cloud(what: &str, points: &[[f32; 3]], needed: usize) -> Result<(), CloudError> {
    if points.len() < needed {
        return Err(CloudError::TooFewPoints { what: what.into(), needed, found: points.len() });
    }
    match points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        Some(index) => Err(CloudError::NonFinite { what: what.into(), index }),
        None => Ok(()),
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(what: &str, value: f64) -> Result<(), CloudError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CloudError::invalid(what, format!("expected a finite value > 0, found {value}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_cloud_reports_the_first_bad_point() {
        let err = check_cloud("cloud a", &[[0.0; 3], [1.0, f32::NAN, 0.0]], 1).unwrap_err();
        assert!(matches!(err, CloudError::NonFinite { index: 1, .. }), "{err}");
        let err = check_cloud("cloud a", &[], 1).unwrap_err();
        assert!(err.to_string().contains("cloud a: expected at least 1 points, found 0"), "{err}");
    }

    #[test]
    fn check_positive_rejects_zero_negative_and_nan() {
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(check_positive("tau", v).is_err(), "{v}");
        }
        assert!(check_positive("tau", 1e-9).is_ok());
    }
}
