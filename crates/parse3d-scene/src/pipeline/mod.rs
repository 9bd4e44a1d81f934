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
//!    w_b·log P(b|r)` ([`candidate_score`], weights 1, −1500, 1300). With a
//!    [`RegionClassifier`] ([`parse_scene_classified`]; the CLI's `--model`),
//!    each region's crop is classified first and only the library classes
//!    among its [`SelectionParams::top_classes`] (3) most probable are
//!    aligned (the "candidates from the plausible classes"; the
//!    count 3 is parse3d's choice, the seed's is not known here);
//!    `E_fit` is then the seed's pixel sum (the Eq. 4.1 cost times the
//!    region's pixel count). Without a classifier, `E = E_fit`, the pose's
//!    per-pixel Eq. 4.1 cost, and candidates come from every library class.
//!    Either way the [`SceneParams::candidates_per_region`] (2) lowest are
//!    kept.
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
use crate::classify::{
    RegionClassifier, RegionPosterior, SelectionParams, candidate_score, classify_region, plausible_classes,
};

use crate::compose::{ComposeInput, ComposeParams, Composition, ObjectCandidate, compose};
use crate::error::check_image_size;
use crate::frame::{FrameParams, SceneFrame};
use crate::layout_planes::{LayoutParams, LayoutProposals, frame_and_layout};
use crate::library::index::LibraryIndex;
use crate::proposals::{ProposalParams, propose_regions};
use crate::render::{CameraJson, PinholeView};
pub use frame_files::{DepthSource, FrameFiles, FrameReport, parse_frame_files, parse_frame_files_classified};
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
    /// Eq. 4.4's weights and the class restriction (used with a classifier).
    pub selection: SelectionParams,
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
            selection: SelectionParams::default(),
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
    /// `P(c|r)` of the candidate's class, with a classifier.
    pub p_class: Option<f64>,
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Frame and layout proposals.
    pub frame_layout_s: f64,
    /// Automatic region proposals (0 with given regions).
    pub proposals_s: f64,
    /// Region preparation and alignment, all regions (classification included).
    pub align_s: f64,
    /// Region classification alone, all regions (0 without a classifier).
    pub classify_s: f64,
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
    /// What the classifier said about each aligned region (empty without one).
    pub posteriors: Vec<RegionPosterior>,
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
/// No classifier: `E = E_fit` ([`parse_scene_classified`] with `None`).
///
/// # Errors
/// Those of [`parse_scene_classified`].
pub fn parse_scene(
    color: &Image<u8>,
    depth_m: &Image<f32>,
    camera: &CameraJson,
    regions: Option<Vec<SceneRegion>>,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
) -> Result<ParsedScene, SceneError> {
    parse_scene_classified(color, depth_m, camera, regions, index, params, None)
}

/// [`parse_scene`] with an optional region classifier for Eq. 4.4 (module docs).
///
/// # Errors
/// [`SceneError::ImageSize`] when the depth or the colour image is not of the camera's size;
/// [`SceneError::Classifier`] when the classifier fails or knows none of the library's classes;
/// those of [`frame_and_layout`] (no valid depth, no floor), of [`propose_regions`], of
/// [`align_region`] and of [`compose`].
pub fn parse_scene_classified(
    color: &Image<u8>,
    depth_m: &Image<f32>,
    camera: &CameraJson,
    regions: Option<Vec<SceneRegion>>,
    index: &LibraryIndex<'_>,
    params: &SceneParams,
    mut classifier: Option<&mut dyn RegionClassifier>,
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
    let ctx = RegionContext { color, depth_m, view: &view, frame: &frame, index, params };
    let mut sel = Selected::default();
    for r in regions {
        let valid = r.pixels.iter().filter(|&&q| depth_m.data().get(q as usize).is_some_and(|&d| d > 0.0)).count();
        if valid < params.min_region_pixels.max(1) {
            sel.skipped
                .push((r.id, format!("{valid} pixels of valid depth, {} needed", params.min_region_pixels.max(1))));
            continue;
        }
        ctx.region_candidates(r, classifier.as_deref_mut(), &mut sel)?;
    }
    let t2 = Instant::now();
    let pixels: Vec<Vec<u32>> = sel.kept.iter().map(|r| r.pixels.clone()).collect();
    let objects: Vec<ObjectCandidate<'_>> = sel
        .candidates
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
        regions: sel.kept,
        skipped_regions: sel.skipped,
        posteriors: sel.posteriors,
        candidates: sel.candidates,
        composition,
        times: StageTimes {
            frame_layout_s: (t_proposals - t0).as_secs_f64(),
            proposals_s: (t1 - t_proposals).as_secs_f64(),
            align_s: (t2 - t1).as_secs_f64(),
            classify_s: sel.classify_s,
            compose_s: (t3 - t2).as_secs_f64(),
        },
    })
}

/// What the per-region loop of [`parse_scene_classified`] collects.
#[derive(Default)]
struct Selected {
    kept: Vec<SceneRegion>,
    skipped: Vec<(u32, String)>,
    posteriors: Vec<RegionPosterior>,
    candidates: Vec<SceneCandidate>,
    classify_s: f64,
}

/// The frame-wide inputs of one region's alignment.
struct RegionContext<'a, 'l> {
    color: &'a Image<u8>,
    depth_m: &'a Image<f32>,
    view: &'a PinholeView,
    frame: &'a SceneFrame,
    index: &'a LibraryIndex<'l>,
    params: &'a SceneParams,
}

impl RegionContext<'_, '_> {
    /// Classifies (when a classifier is given) and aligns region `r`, and
    /// adds its region and its best candidates by Eq. 4.4 to `sel`.
    fn region_candidates(
        &self,
        r: SceneRegion,
        classifier: Option<&mut (dyn RegionClassifier + '_)>,
        sel: &mut Selected,
    ) -> Result<(), SceneError> {
        let (width, height) = (self.view.camera.width, self.view.camera.height);
        let mut entries: Vec<usize> = (0..self.index.entries.len()).collect();
        let mut posterior = None;
        if let Some(c) = classifier {
            let t = Instant::now();
            let p = classify_region(
                c,
                self.color,
                self.depth_m,
                &self.view.camera,
                &self.frame.world_from_camera,
                &r.pixels,
            )?;
            sel.classify_s += t.elapsed().as_secs_f64();
            let library: Vec<&str> = entries.iter().map(|&e| self.index.model(e).class.as_str()).collect();
            let plausible = plausible_classes(c.classes(), &p, &library, self.params.selection.top_classes);
            if plausible.is_empty() {
                return Err(SceneError::Classifier {
                    detail: format!("none of its classes ({}) is a class of the library", c.classes().join(", ")),
                });
            }
            entries.retain(|&e| plausible.iter().any(|(name, _)| *name == self.index.model(e).class));
            posterior = Some((p, plausible.into_iter().map(|(n, p)| (n.to_string(), p)).collect::<Vec<_>>()));
        }
        let mask = r.mask(width, height);
        let region = Region::new(self.depth_m, self.view, &mask, &self.params.crop)?;
        let aligned = align_region(&region, self.index, &entries, &self.params.align)?;
        let k = sel.kept.len();
        let mut scored: Vec<SceneCandidate> = aligned
            .into_iter()
            .map(|a| {
                let (score, p_class) = match &posterior {
                    None => (a.cost.total, None),
                    Some((p, classes)) => {
                        let pc = classes.iter().find(|(n, _)| *n == a.class).map_or(0.0, |c| c.1);
                        let s = candidate_score(a.cost.total, r.pixels.len(), pc, p.background, &self.params.selection);
                        (s, Some(pc))
                    }
                };
                SceneCandidate { region: k, alignment: a, score, p_class }
            })
            .collect();
        scored.sort_by(|a, b| a.score.total_cmp(&b.score));
        scored.truncate(self.params.candidates_per_region.max(1));
        sel.candidates.extend(scored);
        if let Some((p, _)) = posterior {
            sel.posteriors.push(p);
        }
        sel.kept.push(r);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
