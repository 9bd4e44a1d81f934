//! The error type of `parse3d-primitives`.

use parse3d_cloud::CloudError;
use parse3d_core::CoreError;

/// Everything that can go wrong in `parse3d-primitives`.
///
/// Each variant names the input at fault and what was expected of it. The
/// cases every crate shares (NaN coordinates, parameters out of range, file
/// I/O, degenerate geometry) are [`PrimitivesError::Core`]; kd-tree, voxel
/// and metric failures are [`PrimitivesError::Cloud`].
#[derive(Debug, thiserror::Error)]
pub enum PrimitivesError {
    /// A cloud to parse holds fewer points than parsing needs (at least 2,
    /// spanning more than one voxel). Pass a denser cloud or a mesh.
    #[error("{what}: expected at least {needed} distinct points, found {found}")]
    TooFewPoints {
        /// The input at fault.
        what: String,
        /// The minimum number of points.
        needed: usize,
        /// The number of points passed.
        found: usize,
    },
    /// A `primitives.json` that is not of the documented shape
    /// (`{"primitives": [{"size", "centre", "rotation", ...}]}`). Rewrite it
    /// with [`ParseResult::to_json`](crate::ParseResult::to_json).
    #[error("{what}: not a valid primitives.json: {detail}")]
    Json {
        /// The file or text at fault.
        what: String,
        /// What was wrong.
        detail: String,
    },
    /// A Torch7 file that cannot be read: not Torch7 ASCII (binary t7, another
    /// format), a Torch class object, truncated, or not a table of 3D-PRNN
    /// sequences. Re-save it with `torch.save(f, x, 'ascii')`.
    #[error("{what}: Torch7 ASCII, byte {offset}: {detail}")]
    Torch7 {
        /// The file at fault.
        what: String,
        /// The byte offset where reading failed (0 for structural errors).
        offset: usize,
        /// What was wrong.
        detail: String,
    },
    /// A depth map or generator input that cannot be used (no foreground,
    /// a feature bank that does not match the model). The message says what
    /// was expected.
    #[error("{what}: {detail}")]
    BadInput {
        /// The input at fault.
        what: String,
        /// What was wrong and what was expected.
        detail: String,
    },
    /// An error shared with `parse3d-core`: a NaN or infinite coordinate
    /// ([`CoreError::NonFinite`]; drop or replace the point), a parameter out
    /// of range ([`CoreError::InvalidParameter`]), degenerate geometry
    /// ([`CoreError::Degenerate`]: all points at one place, a mesh without
    /// area) and file I/O.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// An error of `parse3d-cloud` (kd-tree, voxelisation, bounding sphere,
    /// surface sampling); its message names the input.
    #[error(transparent)]
    Cloud(#[from] CloudError),
}

impl PrimitivesError {
    /// A [`CoreError::InvalidParameter`], wrapped.
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Core(CoreError::invalid(what, detail))
    }
}
