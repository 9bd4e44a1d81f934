//! Surfaces from point clouds, after the seed's surface-based refinement (its Section 5.2.2):
//!
//! - [`fssr`]: an FSSR-like floating-scale implicit surface (Fuhrmann & Goesele 2014) on a hashed sparse
//!   grid, with a confidence, contoured where the confidence is high enough;
//! - [`poisson`]: screened Poisson reconstruction (Kazhdan & Hoppe 2013) on a dense regular grid, solved by
//!   conjugate gradients, coarse to fine;
//! - [`clean`]: removal of small components, degenerate and duplicate faces, and a closedness test;
//! - [`smooth`]: implicit curvature flow (Desbrun et al. 1999);
//! - [`refine`]: the whole chain, points → normals and scales → surface → clean → smooth → Poisson-disk
//!   resampling.
//!
//! Points are `[f32; 3]` in metres; the solvers work in `f64` (CONVENTIONS.md, "Units and types").

pub mod clean;
pub mod error;
pub mod fssr;
mod grid;
pub mod oriented;
pub mod poisson;
pub mod refine;
pub mod smooth;
mod sparse;
#[cfg(test)]
mod testutil;

pub use error::SurfaceError;
pub use fssr::{FssrParams, reconstruct_fssr};
pub use oriented::{OrientedPoints, orient_points};
pub use poisson::{PoissonParams, reconstruct_poisson};
pub use refine::{Method, ReconstructParams, RefineParams, Refined, Surface, reconstruct, refine_cloud};
pub use smooth::{SmoothParams, smooth_mesh};
