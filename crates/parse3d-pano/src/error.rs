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
    /// An input image is empty or a requested output size is zero. Pass a
    /// non-empty image and ask for at least 1x1 pixels.
    #[error("{what}: size must be at least 1x1, got {width}x{height}")]
    ZeroSize {
        /// The input or output at fault.
        what: String,
        /// Width requested.
        width: usize,
        /// Height requested.
        height: usize,
    },
    /// A perspective view's parameters are out of range. Pass a finite
    /// horizontal field of view strictly between 0° and 180° and finite yaw,
    /// pitch and roll.
    #[error("perspective view: {0}")]
    InvalidView(String),
    /// Too few line segments support three orthogonal directions (a flat, dark
    /// or blurred panorama). Check the image, or skip alignment.
    #[error("no vanishing directions found: {0}")]
    NoVanishingDirections(String),
}
