//! Depth rendering of triangle meshes into pinhole and equirectangular cameras.
//!
//! Every triangle is set up once in the camera frame: three edge planes
//! through the camera centre and its supporting plane. A pixel is covered when
//! its ray lies on the inner side of all three edge planes, and its depth is
//! the exact ray–plane intersection (so depth is perspective-correct and no
//! near-plane clipping of coverage is needed). Triangles are binned into bands
//! of rows, and bands are drawn in parallel (rayon) with f32 z-buffers.
//! Shared edges are evaluated with exactly negated coefficients, so a closed
//! mesh has no cracks.
//!
//! Per pixel the renderer keeps the nearest depth, the farthest depth (for
//! front/back occupancy), the instance (index of the mesh in the slice) and,
//! on request, the triangle index and the camera-frame unit normal of the
//! nearest surface (the side its counter-clockwise winding faces,
//! `CONVENTIONS.md`, "Meshes").
//!
//! A pose search renders one small mesh many times: [`DepthScratch`] runs the
//! same rasteriser on one thread into buffers it reuses.
//!
//! ```
//! use parse3d_core::{Pinhole, TriMesh};
//! use parse3d_scene::render::{render_depth, PinholeView};
//! // A 4 m x 4 m wall 2 m in front of the camera.
//! let wall = TriMesh::new(
//!     vec![[-2.0, -2.0, 2.0], [2.0, -2.0, 2.0], [2.0, 2.0, 2.0], [-2.0, 2.0, 2.0]],
//!     vec![[0, 1, 2], [0, 2, 3]],
//! )
//! .unwrap();
//! let view = PinholeView::new(Pinhole::new(100.0, 100.0, 31.5, 23.5, 64, 48).unwrap());
//! let depth = render_depth(&wall, &view).unwrap();
//! assert!(depth.data().iter().all(|&z| (z - 2.0).abs() < 1e-6));
//! ```

mod camera;
mod raster;
mod scratch;

pub use camera::{Camera, CameraJson, EquirectView, PinholeView};
pub use scratch::{DepthScratch, Faces};

use parse3d_core::{Image, TriMesh};

use crate::SceneError;

/// The id stored where no surface was hit (instance and triangle images).
pub const NO_HIT: u32 = u32::MAX;

/// Which optional per-pixel outputs to produce.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// Fill [`DepthMaps::triangle`].
    pub triangle_ids: bool,
    /// Fill [`DepthMaps::normal`].
    pub normals: bool,
}

/// The per-pixel results of [`render`], all of the camera's size.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthMaps {
    /// Depth of the nearest surface, metres; 0 where nothing is hit. Pinhole:
    /// camera-frame z; equirectangular: ray length.
    pub depth_m: Image<f32>,
    /// Depth of the farthest surface along the pixel's ray (same units); 0
    /// where nothing is hit. With `depth_m` it brackets the occupied interval.
    pub far_depth_m: Image<f32>,
    /// Index (into the mesh slice) of the nearest surface's mesh, or [`NO_HIT`].
    pub instance: Image<u32>,
    /// Index of the nearest triangle within its mesh, or [`NO_HIT`]; present
    /// when [`RenderOptions::triangle_ids`] was set.
    pub triangle: Option<Image<u32>>,
    /// Camera-frame unit normal (3 channels) of the nearest triangle, zeros
    /// where nothing is hit; present when [`RenderOptions::normals`] was set.
    pub normal: Option<Image<f32>>,
}

/// Renders `meshes` (world coordinates) into `camera`; see the module docs.
/// Meshes are validated (indices, finite coordinates); degenerate triangles
/// and triangles seen exactly edge-on draw nothing.
///
/// # Errors
/// Those of [`Camera::validate`], and [`SceneError::Core`] for a mesh that fails
/// [`TriMesh::validate`] (an index out of range, a non-finite coordinate).
pub fn render(meshes: &[&TriMesh], camera: &Camera, options: RenderOptions) -> Result<DepthMaps, SceneError> {
    camera.validate()?;
    for m in meshes {
        m.validate()?;
    }
    Ok(raster::render(meshes, camera, options))
}

/// The nearest depth (metres, 0 where nothing is hit) of one mesh seen by a
/// pinhole camera.
///
/// # Errors
/// Those of [`render`].
pub fn render_depth(mesh: &TriMesh, view: &PinholeView) -> Result<Image<f32>, SceneError> {
    Ok(render(&[mesh], &Camera::Pinhole(*view), RenderOptions::default())?.depth_m)
}

#[cfg(test)]
mod tests;
