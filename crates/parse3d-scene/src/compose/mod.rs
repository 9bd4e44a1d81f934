//! Scene composition (Eq. 4.5 of Zou et al., "Complete 3D Scene Parsing from
//! an RGBD Image", IJCV 2019, after Guo, Zou and Hoiem, arXiv 1504.02437):
//! choose, among the aligned object candidates of every region and the
//! layout plane proposals, the set that best explains the depth.
//!
//! # The energy
//! A selection (some object candidates; one layout plane per direction) is
//! rendered into a grid of every [`ComposeParams::step`]-th pixel. At each grid
//! pixel the selected objects give front and back depths along the ray (the
//! rasteriser's nearest and farthest surfaces) and the selected planes the
//! depth where the ray leaves the room (the room is the box of one plane
//! per direction, so that is the nearest selected plane the ray heads for).
//! The rendered depth `d_r` is the nearest of them. With `d_o` the observed
//! depth, the four terms of Eq. 4.5 are, per pixel:
//! 1. **Depth**: `min(max(|log₂(d_r / d_o)| − log₂(1.03), 0), c) / c`,
//!    the clipped log₂ depth error with the seed's 3 % noise allowance
//!    ([`ComposeParams::depth_allowance`]); `c` =
//!    [`ComposeParams::depth_clip_log2`] (1, a factor of two). A pixel with
//!    depth that nothing selected covers costs 1; one without depth costs 0.
//! 2. **Object**: `|isObject − P_object|`, `isObject` = the nearest rendered
//!    surface is an object's (not where an object's surface is exactly as
//!    near as the plane: the plane is taken); pixels with depth only. Without a P_object
//!    network, `P_object` is 1 minus how well the room's layout planes (the
//!    farthest proposal of each direction: nearer wall proposals are mostly
//!    the faces of furniture) explain the pixel's point: `1 − exp(−½ (d/s)²)`,
//!    `d` its distance to the nearest of those planes, `s` = [`ComposeParams::explain_sigmas`] × the sensor's
//!    σ at that depth + 1 cm.
//! 3. **Region overlap**: the number of selected objects whose region holds
//!    the pixel, minus one (0 when at most one does): two candidates of one
//!    region, or of regions that overlap, explain the same pixels twice.
//! 4. **3D overlap**: the length along the ray that selected objects share,
//!    pairwise (`|[f_a, b_a] ∩ [f_b, b_b]|`), plus the length of each object
//!    beyond the layout (behind a wall or under the floor), in metres, clipped
//!    at [`ComposeParams::overlap_clip_m`] and divided by it.
//!
//! `E = Σ_k w_k · mean_p term_k(p)` ([`EnergyWeights`], all 1 by default:
//! the pages found for this work name the seed's terms but not its weights,
//! so the defaults are parse3d's, each term being a per-pixel fraction).
//!
//! # The search
//! 1. **Greedy**: from the layout of the farthest proposal of each direction
//!    and no objects, add the object candidate that lowers E most, with the
//!    depth term weighted ×10 ([`ComposeParams::greedy_depth_factor`]), until
//!    none does.
//! 2. **Hill climbing**: with the plain weights, add or remove the single
//!    candidate that lowers E most, until none does.
//! 3. **Swaps**: replace a selected layout plane by another proposal of its
//!    direction, or a selected object by an unselected candidate of its
//!    region or of a region much like it (intersection over union at least
//!    [`ComposeParams::swap_region_iou`]); take the best that lowers E and
//!    climb again; at most [`ComposeParams::max_swap_rounds`].
//!
//! Every grid pixel keeps its four terms for the current selection and the
//! list of items that touch it (drawn there or holding it in their region).
//! A move toggles one or two items and is priced by recomputing only the
//! pixels those items touch, so it costs what its pixels cost; a test checks
//! that the kept totals equal a full recomputation after random moves.
//! Prices are cached between moves. After a move, the price of each
//! candidate sharing pixels with it is corrected on those pixels only (their
//! part after the move less their part before), so a move costs what its own
//! pixels cost times the candidates over them; a test checks the corrected
//! prices against fresh ones. Candidates are priced in parallel.

mod energy;
mod grid;
mod search;

use nalgebra::Matrix4;
use parse3d_core::{Image, TriMesh};

use crate::SceneError;
use crate::error::check_image_size;
use crate::frame::KINECT_SIGMA_Z;
use crate::layout_planes::LayoutProposals;
use crate::render::PinholeView;
use crate::synth::{LayoutKind, LayoutPlane};
use energy::{State, TermParams};
use grid::Grid;

/// The weights of Eq. 4.5's four terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyWeights {
    /// Depth error.
    pub depth: f64,
    /// `|isObject − P_object|`.
    pub object: f64,
    /// Region overlap.
    pub region: f64,
    /// 3D overlap.
    pub overlap: f64,
}

impl Default for EnergyWeights {
    fn default() -> Self {
        Self { depth: 1.0, object: 1.0, region: 1.0, overlap: 1.0 }
    }
}

impl EnergyWeights {
    fn as_array(&self) -> [f64; 4] {
        [self.depth, self.object, self.region, self.overlap]
    }
}

/// Parameters of [`compose`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComposeParams {
    /// The weights of the four terms.
    pub weights: EnergyWeights,
    /// The grid takes every `step`-th pixel in x and y (default 2: 320x240 of a 640x480 frame).
    pub step: usize,
    /// Relative depth error the sensor is allowed (default 0.03).
    pub depth_allowance: f64,
    /// Clip of the log₂ depth error above the allowance (default 1).
    pub depth_clip_log2: f64,
    /// Clip of a pixel's 3D overlap, metres (default 0.5).
    pub overlap_clip_m: f64,
    /// The depth weight's factor in the greedy phase (default 10).
    pub greedy_depth_factor: f64,
    /// At most this many swaps (default 50).
    pub max_swap_rounds: usize,
    /// An object may be swapped for the candidates of its own region and of
    /// regions whose intersection over union with it is at least this (default 0.5).
    pub swap_region_iou: f64,
    /// Depth noise `σ(z) = a + b·(z − c)²` of the sensor, for P_object ([`KINECT_SIGMA_Z`]).
    pub sigma_z: [f64; 3],
    /// P_object's plane band in σ (default 3).
    pub explain_sigmas: f64,
}

impl Default for ComposeParams {
    fn default() -> Self {
        Self {
            weights: EnergyWeights::default(),
            step: 2,
            depth_allowance: 0.03,
            depth_clip_log2: 1.0,
            overlap_clip_m: 0.5,
            greedy_depth_factor: 10.0,
            max_swap_rounds: 50,
            swap_region_iou: 0.5,
            sigma_z: KINECT_SIGMA_Z,
            explain_sigmas: 3.0,
        }
    }
}

impl ComposeParams {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`SceneError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    /// naming the field: negative or non-finite weights, a zero step, a negative allowance, a
    /// non-positive clip or factor, a negative σ.
    pub fn validate(&self) -> Result<(), SceneError> {
        let w = self.weights.as_array();
        let checks = [
            ("weights", w.iter().all(|v| v.is_finite() && *v >= 0.0)),
            ("step", (1..=64).contains(&self.step)),
            ("depth_allowance", self.depth_allowance.is_finite() && self.depth_allowance >= 0.0),
            ("depth_clip_log2", self.depth_clip_log2.is_finite() && self.depth_clip_log2 > 0.0),
            ("overlap_clip_m", self.overlap_clip_m.is_finite() && self.overlap_clip_m > 0.0),
            ("greedy_depth_factor", self.greedy_depth_factor.is_finite() && self.greedy_depth_factor > 0.0),
            ("sigma_z", self.sigma_z.iter().all(|v| v.is_finite() && *v >= 0.0)),
            ("explain_sigmas", self.explain_sigmas.is_finite() && self.explain_sigmas > 0.0),
            ("swap_region_iou", (0.0..=1.0).contains(&self.swap_region_iou)),
        ];
        match checks.iter().find(|(_, ok)| !ok) {
            Some((name, _)) => Err(SceneError::invalid(
                "composition parameters",
                format!("{name} is out of range (weights >= 0, step 1..=64, clips and factors > 0): {self:?}"),
            )),
            None => Ok(()),
        }
    }
}

/// One aligned model, a candidate for the scene.
#[derive(Debug, Clone, Copy)]
pub struct ObjectCandidate<'a> {
    /// The index of its region in [`ComposeInput::regions`].
    pub region: usize,
    /// Its mesh, in its own frame.
    pub mesh: &'a TriMesh,
    /// Maps the mesh's vertices to the world (scale included).
    pub world_from_model: Matrix4<f64>,
}

/// What [`compose`] chooses from.
#[derive(Debug, Clone, Copy)]
pub struct ComposeInput<'a> {
    /// Observed depth, metres (0 = none), of the camera's size.
    pub depth_m: &'a Image<f32>,
    /// The frame's camera with its `world_from_camera` (the scene frame).
    pub view: &'a PinholeView,
    /// The layout plane proposals.
    pub layout: &'a LayoutProposals,
    /// Each region's pixels, as row-major indices `y · width + x` of the full frame.
    pub regions: &'a [Vec<u32>],
    /// The object candidates.
    pub objects: &'a [ObjectCandidate<'a>],
    /// P_object per pixel in `[0, 1]`, of the camera's size, from a network;
    /// `None` for 1 minus the layout's explanation (module docs).
    pub p_object: Option<&'a Image<f32>>,
}

/// Eq. 4.5 of a selection: each term's mean over the grid pixels, and the weighted total.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyTerms {
    /// Mean depth term.
    pub depth: f64,
    /// Mean object term.
    pub object: f64,
    /// Mean region overlap term.
    pub region: f64,
    /// Mean 3D overlap term.
    pub overlap: f64,
    /// `Σ w_k · term_k`.
    pub total: f64,
}

impl EnergyTerms {
    fn from_sums(sums: &[f64; 4], pixels: usize, weights: &[f64; 4]) -> Self {
        let n = pixels.max(1) as f64;
        let m = sums.map(|s| s / n);
        let total = (0..4).map(|k| weights[k] * m[k]).sum();
        Self { depth: m[0], object: m[1], region: m[2], overlap: m[3], total }
    }
}

/// How the search went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SearchStats {
    /// Candidates added by the greedy phase.
    pub greedy_moves: usize,
    /// Additions and removals taken by hill climbing (all rounds).
    pub hill_moves: usize,
    /// Swaps taken.
    pub swap_moves: usize,
    /// Moves priced in full (the corrections of cached prices after a move are not counted).
    pub evaluations: usize,
}

/// The chosen scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Composition {
    /// The selected object candidates (indices into [`ComposeInput::objects`]), ascending.
    pub objects: Vec<usize>,
    /// The layout planes the search chose from: the proposals, then, for a
    /// direction without any, the side of the proposals' room box.
    pub planes: Vec<LayoutPlane>,
    /// The selected planes (indices into `planes`), one per direction.
    pub layout: Vec<usize>,
    /// Eq. 4.5 of the selection.
    pub energy: EnergyTerms,
    /// Eq. 4.5 of the start (the farthest layout, no objects).
    pub start_energy: EnergyTerms,
    /// The search's counts.
    pub stats: SearchStats,
}

/// The inward normals of the six directions: floor, ceiling, then walls.
const DIRECTIONS: [[f64; 3]; 6] =
    [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];

/// Composes the scene of `input` (see the module docs).
///
/// # Errors
/// [`SceneError::ImageSize`] when the depth or P_object is not of the camera's size, those of
/// [`PinholeView::validate`] and [`ComposeParams::validate`], [`SceneError::Core`] with
/// [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for a candidate naming a
/// region that does not exist, a region pixel outside the frame, or a `world_from_model` that is
/// not a finite invertible affine map, and [`SceneError::Core`] for a mesh that fails validation.
pub fn compose(input: &ComposeInput<'_>, params: &ComposeParams) -> Result<Composition, SceneError> {
    let (grid, planes, dirs) = prepare(input, params)?;
    let start = start_selection(&grid, &planes, &dirs);
    let w = params.weights.as_array();
    let mut state = State::new(&grid, start, TermParams::new(params));
    let start_energy = state.energy(&w);
    let stats = search::search(&mut state, params, &dirs);
    let n = grid.n_objects;
    Ok(Composition {
        objects: (0..n).filter(|&i| state.selected[i]).collect(),
        layout: (0..planes.len()).filter(|&k| state.selected[n + k]).collect(),
        energy: state.energy(&w),
        start_energy,
        planes,
        stats,
    })
}

/// Eq. 4.5 of the selection `objects` (candidate indices) and `layout`
/// (indices into the planes [`compose`] reports: the proposals, then the
/// room box's sides for directions without one), computed from scratch.
///
/// # Errors
/// Those of [`compose`], and [`SceneError::Core`] with
/// [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for an index out of range.
pub fn scene_energy(
    input: &ComposeInput<'_>,
    params: &ComposeParams,
    objects: &[usize],
    layout: &[usize],
) -> Result<EnergyTerms, SceneError> {
    let (grid, planes, _) = prepare(input, params)?;
    let n = grid.n_objects;
    let mut selected = vec![false; n + planes.len()];
    for &i in objects {
        let bad = || SceneError::invalid("selected objects", format!("expected indices below {n}, found {i}"));
        *selected.get_mut(i).filter(|_| i < n).ok_or_else(bad)? = true;
    }
    for &k in layout {
        let bad =
            || SceneError::invalid("selected layout", format!("expected indices below {}, found {k}", planes.len()));
        *selected.get_mut(n + k).ok_or_else(bad)? = true;
    }
    Ok(State::new(&grid, selected, TermParams::new(params)).energy(&params.weights.as_array()))
}

/// Checks the input and builds the grid, the planes and their directions.
fn prepare(
    input: &ComposeInput<'_>,
    params: &ComposeParams,
) -> Result<(Grid, Vec<LayoutPlane>, Vec<usize>), SceneError> {
    params.validate()?;
    input.view.validate()?;
    let size = (input.view.camera.width, input.view.camera.height);
    check_image_size("depth", input.depth_m, size, 1, "the camera's")?;
    input.depth_m.check_finite("depth")?;
    if let Some(p) = input.p_object {
        check_image_size("P_object", p, size, 1, "the camera's")?;
        p.check_finite("P_object")?;
    }
    let pixels = (size.0 * size.1) as u32;
    for (k, r) in input.regions.iter().enumerate() {
        if let Some(&q) = r.iter().find(|&&q| q >= pixels) {
            return Err(SceneError::invalid(
                "region pixels",
                format!("region {k}: expected indices below {pixels} (the frame's pixel count), found {q}"),
            ));
        }
    }
    for (k, o) in input.objects.iter().enumerate() {
        if o.region >= input.regions.len() {
            return Err(SceneError::invalid(
                "object candidate",
                format!("candidate {k} names region {}, expected one below {}", o.region, input.regions.len()),
            ));
        }
        parse3d_core::geometry::transform::check_affine(&o.world_from_model, "candidate world_from_model")?;
    }
    let (planes, dirs) = layout_items(input.layout);
    let room: Vec<LayoutPlane> = room_planes(&planes, &dirs).into_iter().map(|k| planes[k].clone()).collect();
    let grid = Grid::build(input, &planes, &room, params)?;
    Ok((grid, planes, dirs))
}

/// The proposals' planes and, for a direction without any, the room box's
/// side; with each plane's direction index.
fn layout_items(layout: &LayoutProposals) -> (Vec<LayoutPlane>, Vec<usize>) {
    let dir_of = |n: [f64; 3]| DIRECTIONS.iter().position(|d| (0..3).all(|k| (d[k] - n[k]).abs() < 1e-6));
    let mut planes = Vec::new();
    let mut dirs = Vec::new();
    for p in &layout.proposals {
        if let Some(d) = dir_of(p.plane.normal) {
            planes.push(p.plane.clone());
            dirs.push(d);
        }
    }
    let r = &layout.room;
    let sides = [0.0, -r.ceiling_z, r.min_xy[0], -r.max_xy[0], r.min_xy[1], -r.max_xy[1]];
    for (d, normal) in DIRECTIONS.iter().enumerate() {
        if !dirs.contains(&d) {
            let kind = match d {
                0 => LayoutKind::Floor,
                1 => LayoutKind::Ceiling,
                _ => LayoutKind::Wall,
            };
            planes.push(LayoutPlane { kind, normal: *normal, offset_m: sides[d], polygon: Vec::new() });
            dirs.push(d);
        }
    }
    (planes, dirs)
}

/// The room box: per direction the farthest plane (the room is `n·p >= o`
/// for the inward normal `n`, so the farthest plane has the smallest `o`).
fn room_planes(planes: &[LayoutPlane], dirs: &[usize]) -> Vec<usize> {
    (0..DIRECTIONS.len())
        .filter_map(|d| {
            (0..planes.len())
                .filter(|&k| dirs[k] == d)
                .min_by(|&a, &b| planes[a].offset_m.total_cmp(&planes[b].offset_m))
        })
        .collect()
}

/// The start: no objects, and the room box's planes.
fn start_selection(grid: &Grid, planes: &[LayoutPlane], dirs: &[usize]) -> Vec<bool> {
    let n = grid.n_objects;
    let mut selected = vec![false; n + planes.len()];
    for k in room_planes(planes, dirs) {
        selected[n + k] = true;
    }
    selected
}

#[cfg(test)]
mod tests;
