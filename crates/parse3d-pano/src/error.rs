//! The error type of `parse3d-pano`.

/// Everything that can go wrong in `parse3d-pano`.
#[derive(Debug, thiserror::Error)]
pub enum PanoError {
    /// An error from `parse3d-core` (files, shapes, non-finite values).
    #[error(transparent)]
    Core(#[from] parse3d_core::CoreError),
    /// The image is not an equirectangular panorama: its width must be twice
    /// its height. Resize or pad it to 2:1 first.
    #[error("{what}: an equirectangular panorama must be 2:1 (W = 2H), found {width}x{height}")]
    NotEquirect {
        /// The input at fault.
        what: String,
        /// Width found.
        width: usize,
        /// Height found.
        height: usize,
    },
    /// A requested output size is zero. Ask for at least 1x1 pixels.
    #[error("{what}: output size must be at least 1x1, got {width}x{height}")]
    ZeroSize {
        /// The output at fault.
        what: String,
        /// Width requested.
        width: usize,
        /// Height requested.
        height: usize,
    },
    /// Too few line segments support three orthogonal directions (a flat, dark
    /// or blurred panorama). Check the image, or skip alignment.
    #[error("no vanishing directions found: {0}")]
    NoVanishingDirections(String),
}
