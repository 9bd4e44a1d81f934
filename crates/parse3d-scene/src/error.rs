//! The error type of `parse3d-scene`.

use std::path::PathBuf;

use parse3d_cloud::CloudError;
use parse3d_core::CoreError;

/// Everything that can go wrong in `parse3d-scene`.
///
/// Each variant names the input at fault and what was expected of it. The
/// cases every crate shares (a parameter out of range, non-finite values,
/// file I/O, image and mesh validation) are [`SceneError::Core`].
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A core operation failed (file I/O, image or mesh validation), or a
    /// parameter is out of its valid range
    /// ([`CoreError::InvalidParameter`], e.g. an unknown depth encoding
    /// name). The inner error names the input; fix it as that error's
    /// documentation says.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A point-cloud operation (RANSAC, normals, ICP, kd-tree) failed. The inner error
    /// names the input; fix it as that error's documentation says.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// A camera description is invalid (size, intrinsics, pose, near/far).
    /// Pass positive focal lengths, a non-zero size, a rigid
    /// `world_from_camera` and `0 < near_m < far_m`.
    #[error("camera {what}: {detail}")]
    Camera {
        /// The camera field at fault.
        what: String,
        /// The accepted values and what was passed.
        detail: String,
    },
    /// A camera JSON file could not be parsed. It must be an object with
    /// `fx, fy, cx, cy, width, height` and optionally a row-major 4x4
    /// `world_from_camera` (see `CONVENTIONS.md`, "Pinhole camera").
    #[error("{path}: not a valid camera JSON: {detail}")]
    CameraJson {
        /// The file involved.
        path: PathBuf,
        /// What was wrong.
        detail: String,
    },
    /// A depth or colour image does not fit the camera or its partner image.
    /// Give images of the camera's size (colour and depth of the same size).
    #[error("{what}: expected {expected}, found {found}")]
    ImageSize {
        /// The image at fault.
        what: String,
        /// The expected size.
        expected: String,
        /// The size that was passed.
        found: String,
    },
    /// A depth file is not in the encoding it was declared to have. Check the
    /// `--encoding` (NYU raw disparity is a PGM, the others 16-bit PNGs).
    #[error("{path}: not a valid {encoding} depth file: {detail}")]
    DepthFile {
        /// The file involved.
        path: PathBuf,
        /// The declared encoding.
        encoding: String,
        /// What was wrong.
        detail: String,
    },
    /// A model library cannot furnish a scene: the folder holds no class
    /// folder, a class folder holds no readable mesh, there are more classes
    /// than an 8-bit class mask holds, or no model at all. Lay the library out
    /// as `DIR/<class>/<name>.{obj,off,ply,glb}` with at least one readable
    /// mesh in every class folder.
    #[error("library {path}: {detail}")]
    Library {
        /// The library or class folder at fault.
        path: PathBuf,
        /// What was expected and what was found.
        detail: String,
    },
    /// A depth image holds no usable measurement (every pixel 0, NaN or
    /// outside the accepted range), so no frame or plane can be estimated.
    /// Check the depth encoding and units (`--encoding`).
    #[error("{what}: no valid depth: {detail}")]
    NoDepth {
        /// The depth image at fault.
        what: String,
        /// What was accepted and what was found.
        detail: String,
    },
    /// The scene frame could not be estimated: no floor (or no gravity
    /// direction) is supported by the depth. `detail` says what was tried.
    /// Give the pose as `world_from_camera` in the camera JSON instead, or
    /// a frame that shows some floor.
    #[error("scene frame: {detail}")]
    NoFloor {
        /// What was tried and what was found.
        detail: String,
    },
    /// The region classifier failed or answered something other than one
    /// probability per class plus non-object, or none of its classes is in
    /// the library. Check the model (`parse3d inspect`) and the library's
    /// class folders.
    #[error("region classifier: {detail}")]
    Classifier {
        /// What went wrong.
        detail: String,
    },
}

impl SceneError {
    /// A [`SceneError::Camera`].
    pub fn camera(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Camera { what: what.into(), detail: detail.into() }
    }

    /// A [`CoreError::InvalidParameter`], wrapped.
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Core(CoreError::invalid(what, detail))
    }
}

/// [`SceneError::ImageSize`] naming `what` unless `image` is `expected.0 x expected.1` with `channels` channels;
/// `whose` says whose size that is ("the camera's", "the observed depth's").
pub(crate) fn check_image_size<T>(
    what: &str,
    image: &parse3d_core::Image<T>,
    expected: (usize, usize),
    channels: usize,
    whose: &str,
) -> Result<(), SceneError> {
    if (image.width(), image.height(), image.channels()) != (expected.0, expected.1, channels) {
        return Err(SceneError::ImageSize {
            what: what.to_string(),
            expected: format!("{} x {} x {channels} ({whose} size)", expected.0, expected.1),
            found: format!("{} x {} x {}", image.width(), image.height(), image.channels()),
        });
    }
    Ok(())
}
