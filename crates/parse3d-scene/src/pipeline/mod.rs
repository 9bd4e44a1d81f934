//! The whole scene of one RGB-D frame: frame, layout proposals, a region per
//! object, models aligned to each region (Eq. 4.1), the two best per region
//! kept as candidates (Eq. 4.4), and the scene composed from them (Eq. 4.5).
//!
//! 1. **Frame and layout** ([`frame_and_layout`]): gravity, the Manhattan
//!    yaw and the floor from the depth normals, or the camera JSON's
//!    `world_from_camera`; then the layout plane proposals.
//! 2. **Regions**: the given instance mask (`--regions`, the seed's
//!    "GT-region" setting; [`regions_from_labels`]), one region per non-zero
//!    id; without one, the automatic proposals of [`propose_regions`] (the
//!    points no layout plane explains, segmented and merged at several
//!    thresholds). A region with fewer than
//!    [`SceneParams::min_region_pixels`] pixels of valid depth cannot be
//!    aligned and is skipped (and listed).
//! 3. **Alignment** ([`align_region`]): every library model, the
//!    [`AlignParams::keep_models`] best refined.
//! 4. **Candidate selection** (Eq. 4.4): `E = w_f·E_fit + w_c·log P(c|r) +
//!    w_b·log P(b|r)`. Without a region classifier — parse3d ships none yet —
//!    `E = E_fit`, the pose's Eq. 4.1 cost, and candidates come from every
//!    library class; the [`SceneParams::candidates_per_region`] (2) lowest
//!    are kept.
//! 5. **Composition** ([`compose`]), with P_object from the layout.
//!
//! [`output`] turns the result into the files of `parse3d scene`.

pub mod frame_files;
pub mod output;
mod regions;

use std::time::Instant;

use parse3d_core::Image;

use crate::SceneError;
use crate::align::{AlignParams, Alignment, CropParams, Region, align_region};

use crate::compose::{ComposeInput, ComposeParams, Composition, ObjectCandidate, compose};
use crate::error::check_image_size;
use crate::frame::{FrameParams, SceneFrame};
use crate::layout_planes::{LayoutParams, LayoutProposals, frame_and_layout};
use crate::library::index::LibraryIndex;
use crate::proposals::{ProposalParams, propose_regions};
use crate::render::{CameraJson, PinholeView};
pub use frame_files::{DepthSource, FrameFiles, FrameReport, parse_frame_files};
pub use regions::{SceneRegion, read_regions, regions_from_labels};

/// Parameters of every stage of [`parse_scene`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneParams {
    /// Gravity, Manhattan frame and floor.
    pub frame: FrameParams,
    /// Layout plane proposals.
    pub layout: LayoutParams,
    /// The alignment crop of each region.
    pub crop: CropParams,
    /// The pose search of Eq. 4.1.
    pub align: AlignParams,
    /// Eq. 4.5 and its search.
    pub compose: ComposeParams,
    /// Automatic region proposals (when no regions are given).
    pub proposals: ProposalParams,
    /// Candidates kept per region (default 2, the seed's; at least 1).
    pub candidates_per_region: usize,
    /// A region needs this many pixels of valid depth to be aligned (default 50).
    pub min_region_pixels: usize,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            frame: FrameParams::default(),
            layout: LayoutParams::default(),
            crop: CropParams::default(),
            align: AlignParams::default(),
            compose: ComposeParams::default(),
            proposals: ProposalParams::default(),
            candidates_per_region: 2,
            min_region_pixels: 50,
        }
    }
}

/// One candidate: a model aligned to a region, and its Eq. 4.4 score.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneCandidate {
    /// The index of its region in [`ParsedScene::regions`].
    pub region: usize,
    /// The model and its pose.
    pub alignment: Alignment,
    /// Eq. 4.4 (lower is better): `E_fit` without a classifier.
    pub score: f64,
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Frame and layout proposals.
    pub frame_layout_s: f64,
    /// Automatic region proposals (0 with given regions).
    pub proposals_s: f64,
    /// Region preparation and alignment, all regions.
    pub align_s: f64,
    /// Composition.
    pub compose_s: f64,
}

/// The parse of one frame.
#[derive(Debug, Clone)]
pub struct ParsedScene {
    /// The scene frame.
    pub frame: SceneFrame,
    /// The camera, posed in the scene frame.
    pub view: PinholeView,
    /// The layout plane proposals.
    pub layout: LayoutProposals,
    /// The regions that were aligned.
    pub regions: Vec<SceneRegion>,
    /// Regions that were not, with the reason.
    pub skipped_regions: Vec<(u32, String)>,
    /// The candidates, region by region, best first within a region.
    pub candidates: Vec<SceneCandidate>,
    /// The composed scene: which candidates and layout planes were chosen.
    pub composition: Composition,
    /// Stage times.
    pub times: StageTimes,
}

impl ParsedScene {
    /// The chosen candidates, in candidate order.
    pub fn chosen(&self) -> impl Iterator<Item = &SceneCandidate> {
        self.composition.objects.iter().filter_map(|&i| self.candidates.get(i))
    }
}

/// Parses the RGB-D frame `color`, `depth_m` (metres, 0 = invalid) seen by
/// `camera` into a scene of `index`'s models, one per region at most: the
/// given `regions`, or automatic proposals when `None` (see the module docs).
///
/// # Errors
/// [`SceneError::ImageSize`] when the depth or the colour image is not of the camera's size;
/// those of [`frame_and_layout`] (no valid depth, no floor), of [`propose_regions`], of
/// [`align_region`] and of [`compose`].
pub fn parse_scene(
    color: &Image<u8>,
    depth_m: &Image<f32>,
    camera: &CameraJson,
    regions: Option<Vec<SceneRegion>>,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
) -> Result<ParsedScene, SceneError> {
    let size = (camera.view.camera.width, camera.view.camera.height);
    check_image_size("depth", depth_m, size, 1, "the camera's")?;
    check_image_size("colour image", color, size, 3, "the camera's")?;
    let t0 = Instant::now();
    let (frame, layout) = frame_and_layout(
        depth_m,
        &camera.view.camera,
        camera.world_from_camera.as_ref(),
        &params.frame,
        &params.layout,
    )?;
    let view = camera.view.with_pose(frame.world_from_camera);
    let t_proposals = Instant::now();
    let regions = match regions {
        Some(r) => r,
        None => propose_regions(depth_m, color, &view, &layout, &params.proposals)?
            .into_iter()
            .map(|p| SceneRegion { id: p.id as u32 + 1, pixels: p.pixels })
            .collect(),
    };
    let t1 = Instant::now();
    let all: Vec<usize> = (0..index.entries.len()).collect();
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    let mut candidates = Vec::new();
    for r in regions {
        let valid = r.pixels.iter().filter(|&&q| depth_m.data().get(q as usize).is_some_and(|&d| d > 0.0)).count();
        if valid < params.min_region_pixels.max(1) {
            skipped.push((r.id, format!("{valid} pixels of valid depth, {} needed", params.min_region_pixels.max(1))));
            continue;
        }
        let mask = r.mask(size.0, size.1);
        let region = Region::new(depth_m, &view, &mask, &params.crop)?;
        let aligned = align_region(&region, index, &all, &params.align)?;
        let k = kept.len();
        candidates.extend(aligned.into_iter().take(params.candidates_per_region.max(1)).map(|a| SceneCandidate {
            region: k,
            score: a.cost.total,
            alignment: a,
        }));
        kept.push(r);
    }
    let t2 = Instant::now();
    let pixels: Vec<Vec<u32>> = kept.iter().map(|r| r.pixels.clone()).collect();
    let objects: Vec<ObjectCandidate<'_>> = candidates
        .iter()
        .map(|c| ObjectCandidate {
            region: c.region,
            mesh: &index.model(c.alignment.entry).mesh,
            world_from_model: c.alignment.world_from_model,
        })
        .collect();
    let input =
        ComposeInput { depth_m, view: &view, layout: &layout, regions: &pixels, objects: &objects, p_object: None };
    let composition = compose(&input, &params.compose)?;
    let t3 = Instant::now();
    Ok(ParsedScene {
        frame,
        view,
        layout,
        regions: kept,
        skipped_regions: skipped,
        candidates,
        composition,
        times: StageTimes {
            frame_layout_s: (t_proposals - t0).as_secs_f64(),
            proposals_s: (t1 - t_proposals).as_secs_f64(),
            align_s: (t2 - t1).as_secs_f64(),
            compose_s: (t3 - t2).as_secs_f64(),
        },
    })
}

#[cfg(test)]
mod tests;
