//! Automatic object region proposals of one RGB-D frame (issue 12 item 4; the
//! seed follows Guo, Zou and Hoiem, who take Gupta et al.'s hierarchical
//! segmentation with randomised merging).
//!
//! [`propose_regions`] runs these stages:
//! 1. **Residual** (`residual`): the pixels no layout plane explains. The
//!    explaining planes are the floor, the ceilings at least
//!    [`ProposalParams::min_ceiling_m`] high, and the wall candidates that look
//!    like walls: few depth samples lie beyond them, and they are the farthest
//!    of their direction or reach the top of the view or the ceiling. A
//!    pixel is explained when it lies within `max(k·σ(z), band_min)` of one
//!    ([`crate::frame::depth_sigma`], [`KINECT_SIGMA_Z`]); pixels without depth
//!    are never proposed.
//! 2. **Superpixels** (`graph`): Felzenszwalb–Huttenlocher segmentation of
//!    the 4-connected residual pixels, with edge weights from the depth step
//!    relative to depth, the normal change ([`crate::depth_normals`]'s grid)
//!    and the colour difference; then the superpixel adjacency graph with the
//!    mean of each cue along every shared boundary.
//! 3. **Merging** (`merge`): agglomerative merging over the adjacency graph,
//!    the pair with the weakest boundary first (boundaries of merged regions
//!    pool their pixels), once per cue weighting
//!    ([`ProposalParams::cue_weights`]); every merge below
//!    [`ProposalParams::max_level`] is a candidate, i.e. the regions of every
//!    threshold. Then randomised Prim's (Manen et al.): from a seeded random
//!    superpixel, grow along the strongest affinity `exp(−D/τ)` and stop with
//!    probability `1 − affinity` at each step
//!    ([`ProposalParams::prim_runs`]; deterministic per
//!    [`ProposalParams::seed`], whatever the thread count).
//! 4. **Selection** (`select`): candidates with fewer than
//!    [`ProposalParams::min_pixels`] pixels, a 3D extent outside
//!    [`ProposalParams::extent_m`] are dropped; the rest, most distinct first
//!    (the gap between the boundary that closes a region and the strongest one
//!    inside it), are kept unless their mask IoU with a kept one reaches
//!    [`ProposalParams::max_iou`], at most [`ProposalParams::max_proposals`].
//!    A kept region's holes of pixels without depth, explained by a wall only
//!    (a shelf's back panel) or in specks (superpixels under
//!    [`ProposalParams::superpixel_min_px`]) join its mask; the floor it
//!    encloses (under a chair) does not.
//!
//! The debug overlay ([`overlay`]) draws proposals over the colour image.

mod graph;
mod merge;
pub mod overlay;
mod residual;
mod select;

use parse3d_core::Image;

use crate::SceneError;
use crate::depth_normals::{DepthNormalParams, check_depth, depth_normals};
use crate::error::check_image_size;
use crate::frame::KINECT_SIGMA_Z;
use crate::layout_planes::LayoutProposals;
use crate::render::PinholeView;

/// Parameters of [`propose_regions`] (see the module docs for each stage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProposalParams {
    /// The depth noise `σ(z) = a + b (z − c)²` (default [`KINECT_SIGMA_Z`]).
    pub sigma_z: [f64; 3],
    /// A pixel is explained by a plane within this many σ of it (> 0; default 3) ...
    pub band_sigmas: f64,
    /// ... or within this distance, metres (≥ 0; default 0.02).
    pub band_min_m: f64,
    /// Ceiling candidates lower than this are not layout, metres (default 1.9).
    pub min_ceiling_m: f64,
    /// Normals of the superpixel weights and of the wall tests.
    pub normals: DepthNormalParams,
    /// Relative depth step that weighs 1 in an edge weight (> 0; default 0.03, 3 % of the depth).
    pub depth_step_rel: f32,
    /// Normal change that weighs 1, degrees (> 0; default 30).
    pub normal_step_deg: f32,
    /// RGB distance (0–441) that weighs 1 (> 0; default 60).
    pub colour_step: f32,
    /// Felzenszwalb–Huttenlocher scale `k` (> 0; default 10): larger gives larger superpixels.
    pub superpixel_k: f32,
    /// Smallest superpixel, pixels (≥ 1; default 40).
    pub superpixel_min_px: usize,
    /// Largest superpixel the segmentation grows, pixels (> `superpixel_min_px`; default 1500), so
    /// that the merging, not the segmentation, decides what joins.
    pub superpixel_max_px: usize,
    /// Weights of the depth, normal and colour cues in the boundary dissimilarity, one
    /// hierarchy per triple (each ≥ 0, not all 0; default `[1, 0.5, 1]`, `[1, 0.2, 0.3]` and depth
    /// alone, `[1, 0, 0]`). The first also weighs randomised Prim's.
    pub cue_weights: [[f32; 3]; 3],
    /// Merges above this dissimilarity give no candidate (> 0; default 6, above the capped depth cue
    /// of 5, so only regions parted by depth steps all along their boundary stay apart).
    pub max_level: f32,
    /// Randomised Prim's runs (default 400).
    pub prim_runs: usize,
    /// Affinity scale `τ` of randomised Prim's (> 0; default 1.2).
    pub prim_tau: f32,
    /// Seed of the randomised merging.
    pub seed: u64,
    /// Smallest proposal, pixels (≥ 1; default 150).
    pub min_pixels: usize,
    /// Smallest and largest diagonal of a proposal's 3D bounding box, metres (default 0.1–4.0).
    pub extent_m: [f64; 2],
    /// A candidate whose mask IoU with a kept proposal reaches this is dropped (0–1; default 0.9).
    pub max_iou: f64,
    /// Most proposals kept (≥ 1; default 200).
    pub max_proposals: usize,
}

impl Default for ProposalParams {
    fn default() -> Self {
        Self {
            sigma_z: KINECT_SIGMA_Z,
            band_sigmas: 3.0,
            band_min_m: 0.02,
            min_ceiling_m: 1.9,
            normals: DepthNormalParams::default(),
            depth_step_rel: 0.03,
            normal_step_deg: 30.0,
            colour_step: 60.0,
            superpixel_k: 10.0,
            superpixel_min_px: 40,
            superpixel_max_px: 1500,
            cue_weights: [[1.0, 0.5, 1.0], [1.0, 0.2, 0.3], [1.0, 0.0, 0.0]],
            max_level: 6.0,
            prim_runs: 400,
            prim_tau: 1.2,
            seed: 0,
            min_pixels: 150,
            extent_m: [0.1, 4.0],
            max_iou: 0.9,
            max_proposals: 200,
        }
    }
}

impl ProposalParams {
    fn validate(&self) -> Result<(), SceneError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let pos32 = |v: f32| v.is_finite() && v > 0.0;
        let ok = self.sigma_z.iter().all(|v| v.is_finite() && *v >= 0.0)
            && pos(self.band_sigmas)
            && self.band_min_m.is_finite()
            && self.band_min_m >= 0.0
            && self.min_ceiling_m.is_finite()
            && pos32(self.depth_step_rel)
            && pos32(self.normal_step_deg)
            && pos32(self.colour_step)
            && pos32(self.superpixel_k)
            && self.superpixel_min_px >= 1
            && self.superpixel_max_px > self.superpixel_min_px
            && self
                .cue_weights
                .iter()
                .all(|w| w.iter().all(|v| v.is_finite() && *v >= 0.0) && w.iter().any(|v| *v > 0.0))
            && pos32(self.max_level)
            && pos32(self.prim_tau)
            && self.min_pixels >= 1
            && self.extent_m[0].is_finite()
            && self.extent_m[0] >= 0.0
            && self.extent_m[1] > self.extent_m[0]
            && (0.0..=1.0).contains(&self.max_iou)
            && self.max_proposals >= 1;
        if ok {
            Ok(())
        } else {
            Err(SceneError::invalid("proposal parameters", format!("outside the ranges their docs state: {self:?}")))
        }
    }
}

/// How a proposal was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProposalSource {
    /// A region of the merging hierarchy of the cue weighting `hierarchy`
    /// (an index into [`ProposalParams::cue_weights`]), formed at dissimilarity `level`.
    Hierarchy {
        /// Which cue weighting.
        hierarchy: usize,
        /// The dissimilarity of the merge that formed it (0 for a single superpixel).
        level: f32,
    },
    /// A randomised Prim's tree, run `run`.
    Prim {
        /// Which run.
        run: usize,
    },
}

/// One object region proposal.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionProposal {
    /// Its index in the list [`propose_regions`] returns.
    pub id: usize,
    /// Pixel bounding box `[x0, y0, x1, y1]`, inclusive.
    pub bbox: [usize; 4],
    /// Its pixels, `y·W + x`, ascending: those of its superpixels, which have depth, and the
    /// pixels they enclose that have no depth, lie on a wall or in a speck (see the module docs).
    pub pixels: Vec<u32>,
    /// How distinct it is: the dissimilarity of its weakest outer boundary minus that of
    /// the strongest one merged inside it (higher first).
    pub score: f32,
    /// How it was found.
    pub source: ProposalSource,
}

impl RegionProposal {
    /// How many pixels it holds.
    pub fn pixel_count(&self) -> usize {
        self.pixels.len()
    }

    /// Its full-size mask (`w x h`, one channel), as
    /// [`crate::align::Region::new`] takes it. Pixels beyond `w·h` are ignored.
    pub fn mask(&self, w: usize, h: usize) -> Image<bool> {
        let mut m = Image::<bool>::new(w, h, 1);
        let data = m.data_mut();
        for &k in &self.pixels {
            if let Some(v) = data.get_mut(k as usize) {
                *v = true;
            }
        }
        m
    }

    /// The mask IoU with another proposal (both pixel lists ascending).
    pub fn iou(&self, other: &Self) -> f64 {
        select::sorted_iou(&self.pixels, &other.pixels)
    }
}

/// Proposes object regions in the frame `depth_m` (metres, 0 = no measurement) with
/// colour `color` (RGB, 8 bit, the depth's size) seen by `view` (its `world_from_camera` the
/// scene frame's), given the layout proposals `layout` of that frame (see the module docs).
///
/// # Errors
/// [`SceneError::ImageSize`] when the depth is not of the camera's size or the colour not
/// `W x H x 3`; those of [`PinholeView::validate`]; [`SceneError::Core`] for non-finite depth
/// values (NaN, infinities) or parameters out of range; [`SceneError::NoDepth`] when no pixel
/// has depth.
pub fn propose_regions(
    depth_m: &Image<f32>,
    color: &Image<u8>,
    view: &PinholeView,
    layout: &LayoutProposals,
    params: &ProposalParams,
) -> Result<Vec<RegionProposal>, SceneError> {
    params.validate()?;
    view.validate()?;
    let (w, h) = (view.camera.width, view.camera.height);
    check_image_size("depth", depth_m, (w, h), 1, "the camera's")?;
    check_image_size("colour image", color, (w, h), 3, "the depth's")?;
    depth_m.check_finite("depth")?;
    check_depth(depth_m, &view.camera)?;
    let samples = depth_normals(depth_m, &view.camera, &params.normals)?;
    let res = residual::residual(depth_m, view, layout, &samples, params);
    let normals = graph::GridNormals::new(&samples, w, h, params.normals.step_px);
    let sp = graph::superpixels(depth_m, color, &normals, &res, params);
    let candidates = merge::candidates(&sp, params);
    Ok(select::select(&sp, &res, candidates, params, w))
}

#[cfg(test)]
pub(crate) mod tests;
