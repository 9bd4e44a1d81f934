//! Point clouds: kd-tree search, normals, down-sampling, outlier removal,
//! RANSAC planes, ICP registration, Chamfer/F-score/EMD metrics, mesh
//! voxelisation and surface-to-surface distance; the evaluation protocols of
//! single-view object reconstruction and silhouette IoU (`eval`).
//!
//! Points are `[f32; 3]` in metres; solvers work in `f64` (see CONVENTIONS.md,
//! "Units and types"). Transforms are `target_from_source`
//! `nalgebra::Matrix4<f64>` (`parse3d_core::geometry::transform`,
//! CONVENTIONS.md, "Transforms").

pub mod downsample;
pub mod emd;
pub mod error;
pub mod eval;
pub mod icp;
pub mod io;
pub mod kdtree;
mod linalg;
pub mod metrics;
pub mod normals;
pub mod outliers;
pub mod ransac;
pub mod surface_distance;
#[cfg(test)]
mod testutil;
pub mod voxel;

pub use error::CloudError;
pub use kdtree::{KdTree, Neighbours};
