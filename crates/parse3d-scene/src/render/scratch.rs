//! Rendering one mesh's depth into a small pinhole camera again and again
//! (a pose search) without allocating: [`DepthScratch`] keeps the vertex,
//! triangle and z-buffers of the last call and reuses them. One thread owns
//! one scratch; the rasteriser is the one behind [`super::render`], run over
//! the whole image as one band.

use nalgebra::Matrix4;
use parse3d_core::geometry::transform::check_affine;
use parse3d_core::{Pinhole, TriMesh};

use super::raster::{Band, BandJob, Cull, Posed, Rays, Setup, draw_band, setups_into};
use super::{Camera, NO_HIT, PinholeView};
use crate::SceneError;

/// Which triangles [`DepthScratch::render_depth_faces`] draws.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Faces {
    /// Every triangle.
    #[default]
    Both,
    /// Those facing the camera (counter-clockwise seen from it); for closed,
    /// outward-wound meshes.
    Front,
}

/// Reusable buffers for [`DepthScratch::render_depth`]; see the module docs.
#[derive(Default)]
pub struct DepthScratch {
    /// The camera the ray tables were built for.
    camera: Option<Pinhole>,
    rays: Option<Rays>,
    verts: Vec<[f64; 3]>,
    setups: Vec<Setup>,
    list: Vec<u32>,
    near: Vec<f32>,
    far: Vec<f32>,
    win: Vec<u32>,
    depth: Vec<f32>,
}

impl std::fmt::Debug for DepthScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DepthScratch").field("camera", &self.camera).finish_non_exhaustive()
    }
}

impl DepthScratch {
    /// The nearest depth (camera-frame z, metres; 0 where nothing is hit) of
    /// `mesh` mapped into `view`'s camera frame by `camera_from_mesh` (any
    /// affine map: a scale is rendered as it is, so the depth is in the
    /// scaled units). `view`'s pose is not used, its intrinsics and
    /// `near_m..=far_m` are. The result is row-major, of the camera's size,
    /// and borrowed until the next call; it equals the depth
    /// [`super::render`] gives for the transformed mesh.
    ///
    /// # Errors
    /// Those of [`PinholeView::validate`], [`SceneError::Core`] for a mesh that fails
    /// [`TriMesh::validate`], and for a `camera_from_mesh` that fails
    /// [`check_affine`](parse3d_core::geometry::transform::check_affine).
    pub fn render_depth(
        &mut self,
        mesh: &TriMesh,
        view: &PinholeView,
        camera_from_mesh: &Matrix4<f64>,
    ) -> Result<&[f32], SceneError> {
        self.render_depth_faces(mesh, view, camera_from_mesh, Faces::Both)
    }

    /// [`DepthScratch::render_depth`] drawing only the triangles of `faces`.
    /// [`Faces::Front`] is for a closed mesh whose triangles wind
    /// counter-clockwise seen from outside (CONVENTIONS.md, "Meshes"): seen
    /// from outside, the nearest surface along every ray faces the camera, so
    /// the depth is that of [`Faces::Both`] at about half the work. A mirroring
    /// `camera_from_mesh` (negative determinant) is accounted for.
    ///
    /// # Errors
    /// Those of [`DepthScratch::render_depth`].
    pub fn render_depth_faces(
        &mut self,
        mesh: &TriMesh,
        view: &PinholeView,
        camera_from_mesh: &Matrix4<f64>,
        faces: Faces,
    ) -> Result<&[f32], SceneError> {
        let cull = match faces {
            Faces::Both => Cull::None,
            // Corners wound counter-clockwise seen from the camera give `d < 0` (`raster::Cull`); a mirror swaps it.
            Faces::Front if camera_from_mesh.fixed_view::<3, 3>(0, 0).determinant() < 0.0 => Cull::Negative,
            Faces::Front => Cull::Positive,
        };
        self.draw(mesh, view, camera_from_mesh, cull, false)?;
        self.depth.clear();
        self.depth.extend(self.near.iter().zip(&self.win).map(|(&z, &s)| if s == NO_HIT { 0.0 } else { z }));
        Ok(&self.depth)
    }

    /// The nearest and the farthest depth of `mesh` (0 where nothing is hit),
    /// as [`DepthScratch::render_depth`] gives the nearest: the farthest is
    /// the back surface along each ray, so `near..far` is the mesh's extent
    /// along the ray for a closed mesh. Both are borrowed until the next call.
    ///
    /// # Errors
    /// Those of [`DepthScratch::render_depth`].
    pub fn render_near_far(
        &mut self,
        mesh: &TriMesh,
        view: &PinholeView,
        camera_from_mesh: &Matrix4<f64>,
    ) -> Result<(&[f32], &[f32]), SceneError> {
        self.draw(mesh, view, camera_from_mesh, Cull::None, true)?;
        self.depth.clear();
        self.depth.extend(self.near.iter().zip(&self.win).map(|(&z, &s)| if s == NO_HIT { 0.0 } else { z }));
        for (f, &s) in self.far.iter_mut().zip(&self.win) {
            if s == NO_HIT {
                *f = 0.0;
            }
        }
        Ok((&self.depth, &self.far))
    }

    /// Rasterises `mesh` into the near and winner buffers, and the far one
    /// with `want_far`.
    fn draw(
        &mut self,
        mesh: &TriMesh,
        view: &PinholeView,
        camera_from_mesh: &Matrix4<f64>,
        cull: Cull,
        want_far: bool,
    ) -> Result<(), SceneError> {
        let view = PinholeView { world_from_camera: Matrix4::identity(), ..*view };
        view.validate()?;
        mesh.validate()?;
        check_affine(camera_from_mesh, "camera_from_mesh")?;
        let camera = Camera::Pinhole(view);
        let (w, h) = (view.camera.width, view.camera.height);
        if self.camera != Some(view.camera) || self.rays.is_none() {
            self.rays = Some(Rays::new(&camera));
            self.camera = Some(view.camera);
        }
        setups_into(&Posed { mesh, camera_from_mesh, camera: &camera, cull }, &mut self.verts, &mut self.setups);
        self.list.clear();
        self.list.extend(0..self.setups.len() as u32);
        reset(&mut self.near, w * h, f32::INFINITY);
        if want_far {
            reset(&mut self.far, w * h, f32::NEG_INFINITY);
        }
        reset(&mut self.win, w * h, NO_HIT);
        if let Some(rays) = &self.rays {
            let job =
                BandJob { setups: &self.setups, list: &self.list, rays, j0: 0, w, range: (view.near_m, view.far_m) };
            let far = want_far.then_some(&mut self.far[..]);
            draw_band(&job, Band { near: &mut self.near, far, win: &mut self.win });
        }
        Ok(())
    }
}

/// `buf` as `n` copies of `value`, reusing its allocation.
fn reset<T: Copy>(buf: &mut Vec<T>, n: usize, value: T) {
    buf.clear();
    buf.resize(n, value);
}
