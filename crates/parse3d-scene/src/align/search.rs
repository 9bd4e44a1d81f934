//! The pose search of [`super::align_region`]: centroid translation, yaw ×
//! scale grid, the best models kept, ICP translation, Eq. 4.1 scores.

use nalgebra::Matrix4;
use parse3d_cloud::icp::{IcpMode, IcpParams, IcpTarget};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

use super::cost::{CostParams, FittingCost};
use super::region::{Region, Resolution};
use crate::SceneError;
use crate::library::index::{LibraryIndex, ModelEntry};
use crate::library::stand_on_floor;
use crate::render::{DepthScratch, Faces};

/// The parameters of [`super::align_region`]; the defaults are the seed's search, screened coarse to
/// fine first and polished by a local search after ICP (see [`crate::align`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignParams {
    /// The fitting cost (run-time weights by default).
    pub cost: CostParams,
    /// Yaw orientations tried, evenly over 360° from 0 (default 16).
    pub yaws: usize,
    /// Scales tried, relative to the base scale (default `[1.0, 0.9]`).
    pub scales: [f64; 2],
    /// Models kept after the coarse search for ICP refinement (default 5).
    pub keep_models: usize,
    /// The coarse-to-fine cascade: every pose of the grid is first scored on
    /// the region's screening crop ([`super::CropParams::screen_side_px`]),
    /// and only this many models, the best by their best screening pose, go
    /// on to the full crop (default 6; at least [`AlignParams::keep_models`]
    /// is used).
    pub screen_models: usize,
    /// Yaws of each screened-in model scored on the full crop, each at every
    /// scale: its best by screening cost, and the yaw opposite the best
    /// (default 4; [`AlignParams::yaws`] or more scores them all). With every
    /// model and every yaw kept the screening is skipped.
    pub screen_yaws: usize,
    /// Scales screened: the first this many of [`AlignParams::scales`]
    /// (default 1: the scales differ by a tenth, which the screening crop
    /// barely resolves; the kept yaws are scored at every scale on the full
    /// crop).
    pub screen_scales: usize,
    /// ICP pairs farther apart than this are ignored, metres (default 0.15).
    pub icp_max_distance_m: f32,
    /// ICP iterations at most (default 15).
    pub icp_iterations: usize,
    /// Visible model points ICP registers (default 300).
    pub icp_points: usize,
    /// Poses of each kept model refined by ICP: its best yaws by coarse cost,
    /// one pose (the better scale) per yaw (default 3), and the yaw opposite
    /// its best.
    pub refine_poses: usize,
    /// Poses given the local search after ICP: the best by their cost after
    /// ICP, over every kept model (default 6; the others keep their ICP pose).
    pub polish_poses: usize,
    /// First step of the local search over the floor position, metres
    /// (default 0.08, about half ICP's pairing distance: ICP has brought the model that near); the step halves down to [`AlignParams::polish_min_step_m`].
    pub polish_step_m: f64,
    /// Last step of the local search, metres (default 0.01, about the sensor's
    /// depth noise at 2–3 m).
    pub polish_min_step_m: f64,
}

impl Default for AlignParams {
    fn default() -> Self {
        Self {
            cost: CostParams::RUN_TIME,
            yaws: 16,
            scales: [1.0, 0.9],
            keep_models: 5,
            screen_models: 6,
            screen_yaws: 4,
            screen_scales: 1,
            icp_max_distance_m: 0.15,
            icp_iterations: 15,
            icp_points: 300,
            refine_poses: 3,
            polish_poses: 6,
            polish_step_m: 0.08,
            polish_min_step_m: 0.01,
        }
    }
}

impl AlignParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SceneError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    /// naming the field out of range.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.cost.validate()?;
        let counts = [("yaws", self.yaws), ("keep_models", self.keep_models), ("icp_iterations", self.icp_iterations)];
        let more = [
            ("icp_points", self.icp_points),
            ("refine_poses", self.refine_poses),
            ("screen_models", self.screen_models),
            ("screen_yaws", self.screen_yaws),
        ];
        for (what, v) in counts.into_iter().chain(more) {
            if v == 0 {
                return Err(SceneError::invalid(what, "expected at least 1, found 0"));
            }
        }
        if !self.scales.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(SceneError::invalid("scales", format!("expected finite scales > 0, found {:?}", self.scales)));
        }
        if !(self.icp_max_distance_m.is_finite() && self.icp_max_distance_m > 0.0) {
            return Err(SceneError::invalid(
                "icp_max_distance_m",
                format!("expected a finite distance > 0, found {}", self.icp_max_distance_m),
            ));
        }
        if !(self.polish_min_step_m.is_finite()
            && self.polish_min_step_m > 0.0
            && self.polish_step_m.is_finite()
            && self.polish_step_m >= self.polish_min_step_m
            && self.polish_step_m <= self.polish_min_step_m * MAX_POLISH_RATIO)
        {
            return Err(SceneError::invalid(
                "polish steps",
                format!(
                    "expected 0 < polish_min_step_m <= polish_step_m <= {MAX_POLISH_RATIO} polish_min_step_m, \
                     finite, found {} and {}",
                    self.polish_min_step_m, self.polish_step_m
                ),
            ));
        }
        Ok(())
    }
}

/// One model aligned to a region: its best pose and cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    /// The model's entry in the [`LibraryIndex`] (and index in the library).
    pub entry: usize,
    /// Its class.
    pub class: String,
    /// Its name (file stem).
    pub name: String,
    /// The yaw about the world's z axis, radians in `[0, 2π)`.
    pub yaw_rad: f64,
    /// The uniform scale from the library model frame to metres.
    pub scale: f64,
    /// Maps the library model frame to the world (scale included).
    pub world_from_model: Matrix4<f64>,
    /// Maps the library file's own vertices to the world:
    /// `world_from_model · model_from_file`.
    pub world_from_file: Matrix4<f64>,
    /// Eq. 4.1 at this pose.
    pub cost: FittingCost,
    /// Eq. 4.1 of the best pose before ICP.
    pub cost_before_icp: FittingCost,
}

/// `world_from_model` turning the model by `yaw` (radians) and scaling it by
/// `scale` about its anchor, which it stands on the floor at `at`
/// ([`stand_on_floor`]).
pub fn place(entry: &ModelEntry, yaw: f64, scale: f64, at: [f64; 2]) -> Matrix4<f64> {
    let (s, c) = yaw.sin_cos();
    stand_on_floor(entry.anchor, [c, s], scale, at)
}

/// One pose of one candidate: where it stands and what it costs.
#[derive(Debug, Clone)]
struct Pose {
    candidate: usize,
    yaw: f64,
    scale: f64,
    at: [f64; 2],
    cost: FittingCost,
    /// Visible points at this pose (ICP's source); empty once refined.
    points: Vec<[f32; 3]>,
}

/// The search; see [`super::align_region`].
pub(super) fn search(
    region: &Region,
    index: &LibraryIndex<'_>,
    candidates: &[usize],
    params: &AlignParams,
) -> Result<Vec<Alignment>, SceneError> {
    let jobs = screen(region, index, candidates, params)?;
    let coarse: Vec<Pose> = jobs
        .into_par_iter()
        .map_init(DepthScratch::default, |scratch, (c, y, s)| {
            grid_pose(region, index, candidates, (c, y, s), (Resolution::Full, params.icp_points), params, scratch)
        })
        .collect::<Result<_, _>>()?;
    // The poses of every candidate (contiguous: the jobs come candidate by candidate), its best, then the best candidates.
    let mut ranges: Vec<(usize, std::ops::Range<usize>)> = Vec::new();
    for (k, p) in coarse.iter().enumerate() {
        match ranges.last_mut() {
            Some((c, r)) if *c == p.candidate => r.end = k + 1,
            _ => ranges.push((p.candidate, k..k + 1)),
        }
    }
    let best_cost =
        |r: &std::ops::Range<usize>| coarse[r.clone()].iter().map(|p| p.cost.total).fold(f64::INFINITY, f64::min);
    let mut ranked: Vec<(usize, std::ops::Range<usize>, f64)> = ranges
        .into_iter()
        .map(|(c, r)| {
            let b = best_cost(&r);
            (c, r, b)
        })
        .collect();
    ranked.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
    ranked.truncate(params.keep_models);
    // The region's ICP target (its kd-tree) is built once and shared by every refined pose.
    let target = IcpTarget::new(&region.points)?;
    let kept: Vec<&Pose> =
        ranked.iter().flat_map(|(_, r, _)| best_yaws(&coarse[r.clone()], params.refine_poses)).collect();
    let mut refined: Vec<Pose> = kept
        .par_iter()
        .map_init(DepthScratch::default, |scratch, p| refine(region, index, candidates, &target, p, params, scratch))
        .collect::<Result<_, _>>()?;
    // The local search, on the best poses after ICP.
    let mut order: Vec<usize> = (0..refined.len()).collect();
    order.sort_by(|&a, &b| refined[a].cost.total.total_cmp(&refined[b].cost.total).then(a.cmp(&b)));
    let mut polished = vec![false; refined.len()];
    for &k in order.iter().take(params.polish_poses) {
        polished[k] = true;
    }
    refined.par_iter_mut().zip(polished).filter(|(_, p)| *p).try_for_each_init(
        DepthScratch::default,
        |scratch, (p, _)| {
            let entry = &index.entries[candidates[p.candidate]];
            polish(region, entry, shape(index, entry), p, params, scratch)
        },
    )?;
    let mut out = Vec::with_capacity(ranked.len());
    for (c, r, _) in &ranked {
        let best = refined.iter().filter(|p| p.candidate == *c).min_by(|a, b| a.cost.total.total_cmp(&b.cost.total));
        let before = coarse[r.clone()].iter().min_by(|a, b| a.cost.total.total_cmp(&b.cost.total));
        if let (Some(best), Some(before)) = (best, before) {
            out.push(alignment(index, candidates[*c], best, before.cost));
        }
    }
    out.sort_by(|a, b| a.cost.total.total_cmp(&b.cost.total).then(a.entry.cmp(&b.entry)));
    Ok(out)
}

/// The grid poses `(candidate, yaw, scale)` (indices) to score on the full
/// crop, candidate by candidate: the screening stage of the cascade
/// ([`AlignParams::screen_models`], [`AlignParams::screen_yaws`]). Every pose
/// of the grid is scored on the screening crop; the best models by their best
/// pose are kept, and of each its best yaws and the yaw opposite the best.
pub(super) fn screen(
    region: &Region,
    index: &LibraryIndex<'_>,
    candidates: &[usize],
    params: &AlignParams,
) -> Result<Vec<(usize, usize, usize)>, SceneError> {
    let (n_yaws, n_scales) = (params.yaws, params.scales.len());
    let per_model = n_yaws * n_scales;
    let keep_models = params.screen_models.max(params.keep_models);
    let every = |c: usize| (0..per_model).map(move |g| (c, g / n_scales, g % n_scales));
    if keep_models >= candidates.len() && params.screen_yaws >= n_yaws {
        return Ok((0..candidates.len()).flat_map(every).collect());
    }
    // The screened scales: the first `screen_scales` of the grid's.
    let ns = params.screen_scales.clamp(1, n_scales);
    let screened = n_yaws * ns;
    let costs: Vec<f64> = (0..candidates.len() * screened)
        .into_par_iter()
        .map_init(DepthScratch::default, |scratch, g| {
            let job = (g / screened, (g % screened) / ns, g % ns);
            let pose = grid_pose(region, index, candidates, job, (Resolution::Screen, 0), params, scratch)?;
            Ok(pose.cost.total)
        })
        .collect::<Result<_, SceneError>>()?;
    // Per candidate and yaw, the better screened scale's cost.
    let yaw_cost = |c: usize, y: usize| {
        costs[c * screened + y * ns..c * screened + (y + 1) * ns].iter().copied().fold(f64::INFINITY, f64::min)
    };
    let mut models: Vec<(usize, f64)> =
        (0..candidates.len()).map(|c| (c, (0..n_yaws).map(|y| yaw_cost(c, y)).fold(f64::INFINITY, f64::min))).collect();
    models.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    models.truncate(keep_models);
    models.sort_by_key(|m| m.0);
    let mut jobs = Vec::new();
    for (c, _) in models {
        let mut yaws: Vec<usize> = (0..n_yaws).collect();
        yaws.sort_by(|&a, &b| yaw_cost(c, a).total_cmp(&yaw_cost(c, b)).then(a.cmp(&b)));
        let opposite = (yaws[0] + n_yaws / 2) % n_yaws;
        yaws.truncate(params.screen_yaws);
        if !yaws.contains(&opposite) {
            yaws.push(opposite);
        }
        yaws.sort_unstable();
        jobs.extend(yaws.into_iter().flat_map(|y| (0..n_scales).map(move |s| (c, y, s))));
    }
    Ok(jobs)
}

/// The coarse pose of grid point `(candidate, yaw, scale)` (indices), rendered at `resolution` with up to
/// `keep_points` ICP points.
fn grid_pose(
    region: &Region,
    index: &LibraryIndex<'_>,
    candidates: &[usize],
    (c, y, s): (usize, usize, usize),
    render: (Resolution, usize),
    params: &AlignParams,
    scratch: &mut DepthScratch,
) -> Result<Pose, SceneError> {
    let entry = &index.entries[candidates[c]];
    let yaw = TAU * y as f64 / params.yaws as f64;
    let scale = base_scale(region, index, entry) * params.scales[s];
    coarse_pose(region, index, (c, entry), (yaw, scale), render, params, scratch)
}

/// The `n` best yaws of one model's coarse poses, each with its better scale,
/// best first, and the yaw opposite the best when it is not among them: seen
/// from one side, a model's front and back give similar depth centroids, so
/// the coarse pose of the turned-around model is the one most often too far
/// off to rank.
fn best_yaws(poses: &[Pose], n: usize) -> Vec<&Pose> {
    let mut sorted: Vec<&Pose> = poses.iter().collect();
    sorted.sort_by(|a, b| a.cost.total.total_cmp(&b.cost.total));
    let mut out: Vec<&Pose> = Vec::with_capacity(n + 1);
    for &p in &sorted {
        if out.len() == n {
            break;
        }
        if out.iter().all(|q| q.yaw != p.yaw) {
            out.push(p);
        }
    }
    let same_yaw = |a: f64, b: f64| ((a - b).rem_euclid(TAU)).min((b - a).rem_euclid(TAU)) < 1e-9;
    if let Some(best) = out.first().map(|p| p.yaw + PI)
        && out.iter().all(|q| !same_yaw(q.yaw, best))
        && let Some(&p) = sorted.iter().find(|q| same_yaw(q.yaw, best))
    {
        out.push(p);
    }
    out
}

/// The scale the grid is centred on: 1 for a metric library, otherwise the
/// one that gives the model the region's height above the floor.
fn base_scale(region: &Region, index: &LibraryIndex<'_>, entry: &ModelEntry) -> f64 {
    if index.is_metric() || region.top_z.is_nan() || region.top_z <= 0.0 { 1.0 } else { region.top_z / entry.height() }
}

/// Stands the model at [`start_position`], then moves it by the offset
/// between the region's centroid and its visible points' centroid.
fn coarse_pose(
    region: &Region,
    index: &LibraryIndex<'_>,
    (candidate, entry): (usize, &ModelEntry),
    (yaw, scale): (f64, f64),
    (resolution, keep_points): (Resolution, usize),
    params: &AlignParams,
    scratch: &mut DepthScratch,
) -> Result<Pose, SceneError> {
    let mesh = shape(index, entry);
    let start = start_position(region, entry, yaw, scale);
    let first = region.render_pose(mesh, &place(entry, yaw, scale, start), &params.cost, (resolution, 0), scratch)?;
    let at = match first.centroid {
        Some(c) => [start[0] + region.centroid[0] - c[0], start[1] + region.centroid[1] - c[1]],
        None => start,
    };
    let second =
        region.render_pose(mesh, &place(entry, yaw, scale, at), &params.cost, (resolution, keep_points), scratch)?;
    Ok(Pose { candidate, yaw, scale, at, cost: second.cost, points: second.points })
}
/// Where the coarse search first stands the model: the region's centroid is
/// on the surfaces the camera sees, so the anchor goes behind it, away from
/// the camera, by half the turned, scaled footprint's extent along the
/// horizontal line of sight.
fn start_position(region: &Region, entry: &ModelEntry, yaw: f64, scale: f64) -> [f64; 2] {
    let eye = region.view.world_from_camera;
    let (cx, cy) = (region.centroid[0], region.centroid[1]);
    let (ux, uy) = (cx - eye[(0, 3)], cy - eye[(1, 3)]);
    let len = ux.hypot(uy);
    if len.is_nan() || len <= 1e-9 {
        return [cx, cy];
    }
    let (u, (s, c)) = ([ux / len, uy / len], yaw.sin_cos());
    // The model's x and y axes, turned, against the line of sight.
    let extent = entry.size[0] * (c * u[0] + s * u[1]).abs() + entry.size[1] * (-s * u[0] + c * u[1]).abs();
    let behind = 0.5 * scale * extent;
    [cx + behind * u[0], cy + behind * u[1]]
}

/// ICP of the pose's visible points onto the region's, turning about the
/// vertical and translating ([`IcpMode::TranslationYaw`]: the model stays
/// upright and on the floor, so only the turn and the horizontal part of the
/// move apply; the coarse grid's yaw steps of 22.5° leave up to 11° for it to
/// take up). The better of the two poses is kept.
fn refine(
    region: &Region,
    index: &LibraryIndex<'_>,
    candidates: &[usize],
    target: &IcpTarget<'_>,
    pose: &Pose,
    params: &AlignParams,
    scratch: &mut DepthScratch,
) -> Result<Pose, SceneError> {
    let mut out = Pose { points: Vec::new(), ..*pose };
    if pose.points.is_empty() {
        return Ok(out);
    }
    let icp = IcpParams {
        mode: IcpMode::TranslationYaw,
        max_correspondence_distance: params.icp_max_distance_m,
        max_iterations: params.icp_iterations,
        relative_fitness: 1e-4,
        relative_rmse: 1e-4,
        initial: Matrix4::identity(),
        ..IcpParams::default()
    };
    let entry = &index.entries[candidates[pose.candidate]];
    let mesh = shape(index, entry);
    // Too few correspondences: the coarse pose stands.
    if let Ok(fit) = target.align(&pose.points, &icp) {
        // The anchor, on the floor at `at`, moves as every model point does.
        let t = &fit.dst_from_src;
        let at = [
            t[(0, 0)] * pose.at[0] + t[(0, 1)] * pose.at[1] + t[(0, 3)],
            t[(1, 0)] * pose.at[0] + t[(1, 1)] * pose.at[1] + t[(1, 3)],
        ];
        let yaw = pose.yaw + t[(1, 0)].atan2(t[(0, 0)]);
        // An ICP move below a millimetre and a tenth of a degree leaves the render, and so the cost, as it was.
        if (at[0] - pose.at[0]).hypot(at[1] - pose.at[1]) > 1e-3 || (yaw - pose.yaw).abs() > 1.7e-3 {
            let moved = region.render_pose(mesh, &place(entry, yaw, pose.scale, at), &params.cost, FULL, scratch)?;
            if moved.cost.total < pose.cost.total {
                out.at = at;
                out.yaw = yaw;
                out.cost = moved.cost;
            }
        }
    }
    Ok(out)
}

/// Local search of Eq. 4.1 itself over the floor position: tries steps of
/// `±step` along x and y, moves while one lowers the cost (at most
/// [`POLISH_ROUNDS`] moves per step), then halves the step, from
/// [`AlignParams::polish_step_m`] down to [`AlignParams::polish_min_step_m`].
/// ICP matches the seen points to the nearest region points, which a wrong
/// start or occluded parts mislead; the cost, which ICP does not see, decides here.
///
/// Every position tried lies on the lattice of the last step around the start,
/// and one tried before is not rendered again: its cost was no lower than the
/// pose's then, and the pose's cost only falls, so it cannot be taken (a move
/// forward followed by the move back, most often).
fn polish(
    region: &Region,
    entry: &ModelEntry,
    mesh: (&parse3d_core::TriMesh, Faces),
    pose: &mut Pose,
    params: &AlignParams,
    scratch: &mut DepthScratch,
) -> Result<(), SceneError> {
    let mut steps = 1;
    while params.polish_step_m * 0.5f64.powi(steps) >= params.polish_min_step_m * (1.0 - 1e-9) {
        steps += 1;
    }
    let unit = params.polish_step_m * 0.5f64.powi(steps - 1);
    let origin = pose.at;
    let mut here = [0i64; 2];
    let mut tried = vec![here];
    for k in 0..steps {
        let step = 1i64 << (steps - 1 - k);
        for _ in 0..POLISH_ROUNDS {
            let mut moved = false;
            for d in [[step, 0], [-step, 0], [0, step], [0, -step]] {
                let key = [here[0] + d[0], here[1] + d[1]];
                if tried.contains(&key) {
                    continue;
                }
                tried.push(key);
                let at = [origin[0] + key[0] as f64 * unit, origin[1] + key[1] as f64 * unit];
                let c =
                    region.render_pose(mesh, &place(entry, pose.yaw, pose.scale, at), &params.cost, FULL, scratch)?;
                if c.cost.total < pose.cost.total {
                    here = key;
                    pose.at = at;
                    pose.cost = c.cost;
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
    }
    Ok(())
}

/// The largest ratio of [`AlignParams::polish_step_m`] to
/// [`AlignParams::polish_min_step_m`]: twenty halvings.
const MAX_POLISH_RATIO: f64 = 1_048_576.0;

/// The mesh of `entry` and the faces alignment renders of it: the front ones
/// of a closed, outward-wound mesh ([`ModelEntry::closed`]).
fn shape<'a>(index: &LibraryIndex<'a>, entry: &ModelEntry) -> (&'a parse3d_core::TriMesh, Faces) {
    (&index.library.models[entry.model].mesh, if entry.closed { Faces::Front } else { Faces::Both })
}

/// A render on the full crop without ICP points.
const FULL: (Resolution, usize) = (Resolution::Full, 0);

/// Sweeps of the four moves per step of [`polish`] at most, which bounds a
/// pose's renders at 8 per step: a sweep moves by up to one step per axis,
/// so two reach two steps, and the next (halved) step goes on from there.
const POLISH_ROUNDS: usize = 2;

fn alignment(index: &LibraryIndex<'_>, k: usize, pose: &Pose, before: FittingCost) -> Alignment {
    let entry = &index.entries[k];
    let model = index.model(k);
    let world_from_model = place(entry, pose.yaw, pose.scale, pose.at);
    Alignment {
        entry: k,
        class: model.class.clone(),
        name: model.name.clone(),
        yaw_rad: pose.yaw.rem_euclid(std::f64::consts::TAU),
        scale: pose.scale,
        world_from_file: world_from_model * model.model_from_file,
        world_from_model,
        cost: pose.cost,
        cost_before_icp: before,
    }
}
