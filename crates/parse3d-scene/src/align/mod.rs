//! CAD model alignment by depth rendering: the fitting cost of Eq. 4.1 of
//! Zou et al., "Complete 3D Scene Parsing from an RGBD Image" (IJCV 2019,
//! arXiv 1710.09490), which takes it from Guo, Zou and Hoiem, "Predicting
//! complete 3D models of indoor scenes" (arXiv 1504.02437), and the seed's
//! pose search around it.
//!
//! # The fitting cost (Eq. 4.1)
//! A model at a pose is rendered into the frame's camera and compared with
//! the observed depth `d_o` over the region `R` (a pixel mask). Eq. 4.1 is a
//! weighted sum of three terms, `w_depth·C_depth + w_missing·C_missing +
//! w_occ·C_occ`:
//! - **C_depth**, depth agreement: where the model covers the region, how far
//!   its depth lies from the observed one;
//! - **C_missing**, unexplained region: the part of the region the model does
//!   not cover;
//! - **C_occ**, occlusion violation: the part of the model that lies in front
//!   of surfaces the sensor saw outside the region, which it would hide.
//!
//! The weights are the seed's: C_depth 1.0, C_missing 0.6, C_occ 0.9 at run
//! time ([`CostWeights::RUN_TIME`]); the seed annotates its ground truth with
//! 1.0, 0.9, 0.5 ([`CostWeights::ANNOTATION`], [`CostParams::ANNOTATION`]).
//! The papers name the terms and weights; the pages found for this work did not
//! give their per-pixel form, so the definition below is parse3d's choice,
//! made so that each term is a fraction in `[0, 1]` and the weights trade them
//! as the seed's do. With `d_r` the rendered depth (0 where the model is not
//! hit), only pixels of valid observed depth (`d_o > 0`) count, and
//! `R⁺ = {p ∈ R : d_o(p) > 0}`:
//! - `C_depth = mean over p ∈ R⁺ with d_r(p) > 0 of min(|d_r − d_o|, τ)/τ`,
//!   `τ = 0.1 m` ([`CostParams::depth_clip_m`]); 1 when the model covers no
//!   region pixel. A model behind or in front of the region surface is
//!   charged alike here.
//! - `C_missing = |{p ∈ R⁺ : d_r(p) = 0}| / |R⁺|`.
//! - `C_occ = |{p ∉ R : d_o(p) > 0, 0 < d_r(p) < d_o(p) − m}| / |R⁺|`,
//!   `m = 5 cm` ([`CostParams::occlusion_margin_m`]). A model pixel behind the
//!   observed surface outside the region is consistent (something in front
//!   hides it) and costs nothing; where the sensor saw nothing there is no
//!   evidence either way. Normalised by the region's size so that a model
//!   twice too large costs in proportion.
//!
//! Pixels are those of the region's crop ([`Region`]): the region's bounding
//! box grown by 25 % on each side, sampled every `k` pixels so that its
//! longer side has at most 64 samples (a cropped pinhole with `fx/k`, `fy/k`
//! and the principal point shifted, rendered by [`mod@crate::render`]; each
//! sample is exactly the ray of a full-resolution pixel, so a clean depth
//! rendered from the true pose costs 0). Model pixels beyond the crop are
//! not scored. [`fitting_cost`] evaluates the same terms on whole images.
//!
//! # The pose search ([`align_region`])
//! For each candidate model, as the seed does:
//! 1. **Scale.** A metric library ([`crate::library::LibraryUnits::Metres`])
//!    keeps each model's own size; otherwise the base scale gives the model the
//!    height of the region's top above the floor (its points' 98th
//!    percentile of z): the top of an object standing on the floor is the
//!    part a camera above it sees, whatever the occlusion in front. Scales
//!    `{1.0, 0.9}` of the base are tried.
//! 2. **Yaw.** 16 orientations over 360° about the world's z axis.
//! 3. **Translation by depth centroids.** The model stands on the floor
//!    (its anchor at z = 0, CONVENTIONS.md "Library model frame" and "RGB-D
//!    scene frame"), first behind the region's 3D centroid by half its turned
//!    footprint's extent along the horizontal line of sight (the centroid lies
//!    on the surfaces the camera sees, the anchor at the footprint's centre).
//!    It is rendered, and moved horizontally by the offset from its seen
//!    points' centroid to the region's (a model pixel counts as seen unless an
//!    observed surface outside the region lies in front of it). The pose is
//!    scored by Eq. 4.1.
//! 4. **Coarse to fine** (parse3d's addition, for speed). Steps 1–3 run first
//!    on a screening crop of the same box with at most
//!    [`CropParams::screen_side_px`] (24) samples per side, about a seventh
//!    of the full crop's, at the first scale only
//!    ([`AlignParams::screen_scales`]). The [`AlignParams::screen_models`] (6)
//!    models with the best screening pose go on, and of each its
//!    [`AlignParams::screen_yaws`] (4) best yaws and the yaw opposite the best,
//!    which steps 1–3 score again on the full crop at both scales. With every
//!    model and yaw kept this is the seed's full grid; BENCHMARKS.md compares
//!    the two.
//! 5. **The best models.** Candidates are ranked by their best full-crop
//!    pose's cost and the 5 best kept.
//! 6. **ICP.** For each kept model, its [`AlignParams::refine_poses`] (3)
//!    best yaws by coarse cost (each at its better scale), and the yaw
//!    opposite the best (front and back give similar depth centroids, so a
//!    turned-around model's coarse pose is the one most often too far off to
//!    rank), are refined; the other grid poses are not (the seed refines all
//!    32, at eight times the cost, and the others rarely win). ICP (`parse3d_cloud::icp`,
//!    translation-and-yaw mode, against a kd-tree of the region's points built
//!    once per region) registers the pose's seen points (step 3; rendered crop
//!    pixels, back-projected, at most [`AlignParams::icp_points`]) onto the
//!    region's points. Only the turn about the vertical and the horizontal
//!    part of the translation are applied: objects stand upright on the
//!    floor, so z is fixed by it (a floor-free z would let a model sink or
//!    float to explain occluded depth), and the turn takes up what the 22.5°
//!    yaw grid leaves. The pose is re-rendered and re-scored (unless ICP moved
//!    it less than a millimetre and turned it less than 0.1°); the ICP move is
//!    kept when it lowers the cost.
//! 7. **Local search.** ICP pairs seen points with their nearest region
//!    points, which a wrong start or an occluded part misleads; Eq. 4.1
//!    itself then decides: steps of ±8 cm along x and y are tried and kept
//!    while they lower the cost, then halved down to 1 cm
//!    ([`AlignParams::polish_step_m`], [`AlignParams::polish_min_step_m`]),
//!    for the [`AlignParams::polish_poses`] (6) best poses after ICP over all
//!    kept models. This is parse3d's addition to the seed's search.
//! 8. Each kept model's best pose is returned, best first ([`Alignment`]).
//!
//! A model whose mesh is closed and wound outward
//! ([`ModelEntry::closed`](crate::library::index::ModelEntry::closed); every
//! procedural model) is rendered by its front faces only
//! ([`Faces::Front`](crate::render::Faces::Front)): the same depth at about
//! half the rasterisation.
//!
//! Candidates are searched in parallel (rayon over model × yaw × scale on the
//! screening crop, then over the full-crop poses, then over the kept poses). Each worker renders through its own
//! [`DepthScratch`](crate::render::DepthScratch), so the per-pixel loops
//! allocate nothing; what a pose allocates is its list of ICP points.

mod cost;
mod region;
mod search;

pub use cost::{CostParams, CostWeights, FittingCost, fitting_cost};
pub use region::{CropParams, Region};
pub use search::{AlignParams, Alignment, place};

use parse3d_core::Image;

use crate::SceneError;
use crate::library::index::LibraryIndex;

/// Aligns the `candidates` (entries of `index`) to `region` (see the module
/// docs) and returns the [`AlignParams::keep_models`] best, best first.
///
/// # Errors
/// [`SceneError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for
/// invalid `params`, no candidate, or a candidate that is not an entry of `index`, and
/// [`SceneError::Cloud`] when the region's points cannot be indexed for ICP.
pub fn align_region(
    region: &Region,
    index: &LibraryIndex<'_>,
    candidates: &[usize],
    params: &AlignParams,
) -> Result<Vec<Alignment>, SceneError> {
    params.validate()?;
    if candidates.is_empty() {
        return Err(SceneError::invalid("candidate models", "expected at least one library entry, found none"));
    }
    if let Some(&bad) = candidates.iter().find(|&&k| k >= index.entries.len()) {
        return Err(SceneError::invalid(
            "candidate models",
            format!("expected entries below {} (the library's size), found {bad}", index.entries.len()),
        ));
    }
    search::search(region, index, candidates, params)
}

/// The mask of instance `id` in an instance image (e.g. `instances.png`, or
/// `--regions`), for [`Region::new`].
pub fn region_mask(instances: &Image<u16>, id: u16) -> Image<bool> {
    let data = instances.data().iter().map(|&v| v == id).collect();
    Image::from_vec(instances.width(), instances.height(), 1, data)
        .unwrap_or_else(|_| Image::new(instances.width(), instances.height(), 1))
}

#[cfg(test)]
mod tests;
