//! A region prepared for alignment: its 3D points, and the cropped,
//! subsampled pinhole camera every candidate pose is rendered into.

use nalgebra::Matrix4;
use parse3d_core::geometry::transform::{check_affine, invert_rigid, transform_point};
use parse3d_core::geometry::vec3;
use parse3d_core::{Image, TriMesh};

use super::cost::{CostParams, CostSums, FittingCost};
use crate::SceneError;
use crate::error::check_image_size;
use crate::render::{DepthScratch, Faces, PinholeView};

/// How a region is cropped and sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropParams {
    /// The crop is the region's bounding box grown by this fraction of its
    /// width and height on every side (default 0.25), so that a model larger
    /// than the visible region can be seen occluding what lies beside it.
    pub margin: f64,
    /// The crop is sampled every `k` pixels, `k` the smallest step that puts
    /// at most this many samples along its longer side (default 64).
    pub max_side_px: usize,
    /// At most this many region points (full resolution, evenly strided)
    /// are kept for centroids and ICP (default 2000).
    pub max_points: usize,
    /// The screening crop of the coarse-to-fine search (the same box, sampled
    /// so that its longer side has at most this many samples; default 24,
    /// about a seventh of the full crop's pixels): every candidate pose is
    /// first scored there ([`crate::align::AlignParams::screen_models`]).
    pub screen_side_px: usize,
}

impl Default for CropParams {
    fn default() -> Self {
        Self { margin: 0.25, max_side_px: 64, max_points: 2000, screen_side_px: 24 }
    }
}

/// One sampling of the region's crop box: the sampled camera, and the observed
/// depth and region membership at each sample.
#[derive(Debug, Clone)]
pub(crate) struct Sampling {
    view: PinholeView,
    step: usize,
    origin: [usize; 2],
    observed: Vec<f32>,
    inside: Vec<bool>,
    ray_x: Vec<f64>,
    ray_y: Vec<f64>,
}

impl Sampling {
    /// Samples the box `(x0, y0)..=(x1, y1)` of the frame every `k` pixels,
    /// `k` the smallest step that puts at most `max_side` samples along its
    /// longer side.
    fn new(
        depth: &[f32],
        mask: &[bool],
        view: &PinholeView,
        (x0, y0, x1, y1): (usize, usize, usize, usize),
        max_side: usize,
    ) -> Result<Self, SceneError> {
        let w = view.camera.width;
        let (cw, ch) = (x1 - x0 + 1, y1 - y0 + 1);
        let step = cw.max(ch).div_ceil(max_side).max(1);
        let (sw, sh) = ((cw / step).max(1), (ch / step).max(1));
        // Each sample sits mid-step, inside the box even along a side shorter than a step (a thin strip).
        let origin = [x0 + (step / 2).min(cw - 1), y0 + (step / 2).min(ch - 1)];
        let crop_view = view.sampled(origin, step, (sw, sh))?;
        let crop = crop_view.camera;
        let mut observed = Vec::with_capacity(sw * sh);
        let mut inside = Vec::with_capacity(sw * sh);
        for j in 0..sh {
            for i in 0..sw {
                let p = (origin[1] + step * j) * w + origin[0] + step * i;
                observed.push(depth[p]);
                inside.push(mask[p]);
            }
        }
        Ok(Self {
            view: crop_view,
            step,
            origin,
            ray_x: (0..sw).map(|i| (i as f64 - crop.cx) / crop.fx).collect(),
            ray_y: (0..sh).map(|j| (j as f64 - crop.cy) / crop.fy).collect(),
            observed,
            inside,
        })
    }
}

/// Which sampling of the crop a pose is rendered into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Resolution {
    /// The full crop ([`CropParams::max_side_px`]).
    Full,
    /// The screening crop ([`CropParams::screen_side_px`]).
    Screen,
}

/// A region of one depth frame, ready to score model poses against.
#[derive(Debug, Clone)]
pub struct Region {
    /// The cropped, subsampled camera (same pose as the frame's).
    pub view: PinholeView,
    /// The sampling step `k`, full-resolution pixels.
    pub step: usize,
    /// The full-resolution pixel `(x, y)` of crop sample `(0, 0)`; sample
    /// `(i, j)` is full-resolution pixel `origin + k·(i, j)`.
    pub origin: [usize; 2],
    /// The full crop's samples.
    full: Sampling,
    /// The screening crop's samples.
    screen: Sampling,
    /// Region points in the world frame (full resolution, strided).
    pub points: Vec<[f32; 3]>,
    /// Their centroid.
    pub centroid: [f64; 3],
    /// The height of the region's top above the floor: the 98th percentile of the points' z.
    pub top_z: f64,
    camera_from_world: Matrix4<f64>,
}

/// What one rendered pose gives: its cost, and its visible points' centroid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PoseRender {
    pub cost: FittingCost,
    /// Centroid of the model's rendered crop pixels in the world, when any.
    pub centroid: Option<[f64; 3]>,
    /// Those points (at most the requested number, strided).
    pub points: Vec<[f32; 3]>,
}

impl Region {
    /// Prepares the region `mask` of the frame `depth_m` seen by `view`.
    ///
    /// # Errors
    /// [`SceneError::ImageSize`] when `depth_m` is not of the camera's size or `mask` not of the
    /// depth's, those of [`PinholeView::validate`], [`SceneError::Core`] for non-finite depth, and
    /// [`SceneError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    /// naming the region mask when no region pixel has valid depth, or for crop parameters out
    /// of range.
    pub fn new(
        depth_m: &Image<f32>,
        view: &PinholeView,
        mask: &Image<bool>,
        params: &CropParams,
    ) -> Result<Self, SceneError> {
        view.validate()?;
        let (w, h) = (view.camera.width, view.camera.height);
        check_image_size("depth", depth_m, (w, h), 1, "the camera's")?;
        check_image_size("region mask", mask, (w, h), 1, "the depth's")?;
        depth_m.check_finite("depth")?;
        if !(params.margin.is_finite() && params.margin >= 0.0)
            || params.max_side_px == 0
            || params.max_points == 0
            || params.screen_side_px == 0
        {
            return Err(SceneError::invalid(
                "crop parameters",
                format!(
                    "expected margin >= 0, max_side_px >= 1, max_points >= 1, screen_side_px >= 1, found {params:?}"
                ),
            ));
        }
        let (depth, m) = (depth_m.data(), mask.data());
        let (mut x0, mut y0, mut x1, mut y1, mut valid) = (usize::MAX, usize::MAX, 0, 0, 0usize);
        for y in 0..h {
            for x in 0..w {
                if m[y * w + x] {
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                    valid += usize::from(depth[y * w + x] > 0.0);
                }
            }
        }
        if valid == 0 {
            return Err(SceneError::invalid(
                "region mask",
                "expected at least one region pixel with valid depth (> 0), found none",
            ));
        }
        let grow = |lo: usize, hi: usize, n: usize| {
            let pad = (params.margin * (hi - lo + 1) as f64).ceil() as usize;
            (lo.saturating_sub(pad), (hi + pad).min(n - 1))
        };
        let ((x0, x1), (y0, y1)) = (grow(x0, x1, w), grow(y0, y1, h));
        let full = Sampling::new(depth, m, view, (x0, y0, x1, y1), params.max_side_px)?;
        let screen = Sampling::new(depth, m, view, (x0, y0, x1, y1), params.screen_side_px.min(params.max_side_px))?;
        let points = region_points(depth, m, view, valid, params.max_points);
        let n = points.len().max(1) as f64;
        let mut centroid = [0.0; 3];
        for p in &points {
            for a in 0..3 {
                centroid[a] += f64::from(p[a]) / n;
            }
        }
        let mut zs: Vec<f32> = points.iter().map(|p| p[2]).collect();
        zs.sort_unstable_by(f32::total_cmp);
        let top_z = zs.get(((zs.len() as f64 - 1.0) * 0.98).round() as usize).map_or(0.0, |&z| f64::from(z));
        Ok(Self {
            view: full.view,
            step: full.step,
            origin: full.origin,
            full,
            screen,
            points,
            centroid,
            top_z,
            camera_from_world: invert_rigid(&view.world_from_camera),
        })
    }

    /// The crop's size in samples `(width, height)`.
    pub fn crop_size(&self) -> (usize, usize) {
        (self.view.camera.width, self.view.camera.height)
    }

    /// The screening crop's size in samples `(width, height)`
    /// ([`CropParams::screen_side_px`]).
    pub fn screen_size(&self) -> (usize, usize) {
        (self.screen.view.camera.width, self.screen.view.camera.height)
    }

    /// Eq. 4.1 of `mesh` placed by `world_from_model` (any affine map from
    /// the mesh's frame to the world; alignment uses a turn about z, a uniform
    /// scale and a translation), rendered into the crop. Allocates its
    /// render buffers; a search reuses them through [`DepthScratch`].
    ///
    /// # Errors
    /// [`SceneError::Core`] for invalid `params`, a mesh that fails validation, or a
    /// `world_from_model` that is not a finite, invertible affine map.
    pub fn fitting_cost(
        &self,
        mesh: &TriMesh,
        world_from_model: &Matrix4<f64>,
        params: &CostParams,
    ) -> Result<FittingCost, SceneError> {
        params.validate()?;
        check_affine(world_from_model, "world_from_model")?;
        let mut scratch = DepthScratch::default();
        Ok(self.render_pose((mesh, Faces::Both), world_from_model, params, (Resolution::Full, 0), &mut scratch)?.cost)
    }

    /// Renders the posed mesh (its triangles of `faces`) into the crop of `resolution` through `scratch`:
    /// its cost and up to `keep_points` of its visible points (world frame).
    /// See [`Region::fitting_cost`].
    pub(crate) fn render_pose(
        &self,
        (mesh, faces): (&TriMesh, Faces),
        world_from_model: &Matrix4<f64>,
        params: &CostParams,
        (resolution, keep_points): (Resolution, usize),
        scratch: &mut DepthScratch,
    ) -> Result<PoseRender, SceneError> {
        let crop = match resolution {
            Resolution::Full => &self.full,
            Resolution::Screen => &self.screen,
        };
        let camera_from_model = self.camera_from_world * world_from_model;
        let rendered = scratch.render_depth_faces(mesh, &crop.view, &camera_from_model, faces)?;
        let mut sums = CostSums::default();
        let (mut sum, mut hits) = ([0.0f64; 3], 0usize);
        let sw = crop.ray_x.len();
        let margin = params.occlusion_margin_m as f32;
        // A model pixel is seen unless an observed surface outside the region lies in front of it.
        let seen = |p: usize, d_r: f32| {
            let d_o = crop.observed[p];
            d_r > 0.0 && (crop.inside[p] || !(d_o > 0.0 && d_o + margin < d_r))
        };
        for (p, &d_r) in rendered.iter().enumerate() {
            sums.add(crop.observed[p], d_r, crop.inside[p], params);
            if seen(p, d_r) {
                let d = f64::from(d_r);
                sum[0] += crop.ray_x[p % sw] * d;
                sum[1] += crop.ray_y[p / sw] * d;
                sum[2] += d;
                hits += 1;
            }
        }
        let world_from_camera = &crop.view.world_from_camera;
        let centroid = (hits > 0).then(|| transform_point(world_from_camera, sum.map(|v| v / hits as f64)));
        let mut points = Vec::new();
        if keep_points > 0 && hits > 0 {
            let stride = hits.div_ceil(keep_points);
            points.reserve(hits / stride + 1);
            let mut k = 0usize;
            for (p, &d_r) in rendered.iter().enumerate() {
                if seen(p, d_r) {
                    if k.is_multiple_of(stride) {
                        let d = f64::from(d_r);
                        let c = [crop.ray_x[p % sw] * d, crop.ray_y[p / sw] * d, d];
                        points.push(vec3::to_f32(transform_point(world_from_camera, c)));
                    }
                    k += 1;
                }
            }
        }
        Ok(PoseRender { cost: sums.cost(params), centroid, points })
    }
}

/// Up to `max` region points (strided over the `valid` ones), in the world frame.
fn region_points(depth: &[f32], mask: &[bool], view: &PinholeView, valid: usize, max: usize) -> Vec<[f32; 3]> {
    let c = &view.camera;
    let stride = valid.div_ceil(max).max(1);
    let mut out = Vec::with_capacity(valid / stride + 1);
    let mut k = 0usize;
    for (p, (&d, &m)) in depth.iter().zip(mask).enumerate() {
        if m && d > 0.0 {
            if k.is_multiple_of(stride) {
                let (x, y, z) = ((p % c.width) as f64, (p / c.width) as f64, f64::from(d));
                let q = transform_point(&view.world_from_camera, [(x - c.cx) / c.fx * z, (y - c.cy) / c.fy * z, z]);
                out.push([q[0] as f32, q[1] as f32, q[2] as f32]);
            }
            k += 1;
        }
    }
    out
}
