//! Shared foundations of parse3d: coordinate frames and camera models, images,
//! triangle meshes, small file formats and the errors they return.
//!
//! Every frame, unit and angle sign used here is stated once in the
//! repository's `CONVENTIONS.md`; the docs below cite it rather than restate it.

pub mod assignment;
pub mod camera;
pub mod error;
pub mod fast_math;
pub mod geometry;
pub mod image;
pub mod io;
pub mod mesh;
pub mod npy;
pub mod pairing;
pub mod polygon;
pub mod sorted;
pub mod testdata;

pub use camera::{DEFAULT_CAMERA_HEIGHT_M, Pinhole, equirect};
pub use error::CoreError;
pub use image::Image;
pub use mesh::TriMesh;
