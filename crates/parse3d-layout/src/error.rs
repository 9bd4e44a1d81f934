//! The error type of `parse3d-layout`.

/// Everything that can go wrong in `parse3d-layout`.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// An error from `parse3d-core` (files, shapes, non-finite values).
    #[error(transparent)]
    Core(#[from] parse3d_core::CoreError),
    /// The layout has too few walls to be a room. Provide at least 4 corners
    /// (or 3 for a general, non-Manhattan polygon used in evaluation).
    #[error("{what}: a room needs at least {min} walls, found {found}")]
    TooFewWalls {
        /// The input at fault.
        what: String,
        /// The minimum number of walls.
        min: usize,
        /// How many there were.
        found: usize,
    },
    /// The room's heights are invalid: the camera must be above the floor and
    /// below the ceiling, both finite.
    #[error("invalid room heights: {0}")]
    Heights(String),
}
