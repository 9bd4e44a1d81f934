//! Sequential cuboid parsing (the seed's Algorithm 6.2).
//!
//! The points are binned into the working grid ([`ShapeGrid`]), giving the
//! shape `Q` and the negative shape `Q⁻`. Then, one primitive per step:
//! 1. `Q` is split into the points no primitive explains yet (the field's
//!    positive set) and those already explained, which join `Q⁻`, so the
//!    next primitive is pushed off the parts already covered;
//! 2. [`ParseParams::initialisations`] random boxes (centred on a random
//!    unexplained voxel, half-sizes uniform in 1–3 voxels, axis-aligned) are
//!    each optimised in parallel (rayon) by the alternation of `(S, T)` and
//!    `θ` ([`optimise::alternate`]) at σ = 2, then at σ = 0.5 (voxels), the
//!    second stage starting from the draw itself when the first lost energy
//!    at σ = 0.5 (thin parts vanish under the σ = 2 kernel). Beside each
//!    random box, the box grown from the same voxel over the unexplained
//!    ones ([`grow`]) is optimised at σ = 0.5 only: it already spans its
//!    part, which a random start on a thin board seldom reaches. Every box
//!    is then trimmed to the voxels ([`trim::trim`]);
//! 3. the best by energy is kept if it explains at least
//!    [`ParseParams::min_new_fraction`] of `Q` not yet explained; its mirror
//!    image across the global symmetry plane ([`symmetry`]) is added too when it
//!    explains as much (a box on the plane is its own mirror);
//! 4. every [`ParseParams::refine_every`] primitives, each primitive is
//!    re-optimised at σ = 0.5 against the points the others do not explain
//!    (mirrors follow their source).
//!
//! Parsing stops at [`ParseParams::coverage`] of `Q` explained, at
//! [`ParseParams::max_primitives`], or when no box explains enough new points.
//! Then the faces move out while that raises the union's IoU with the shape
//! on the grid ([`expand`]: voxels of the shape left just beyond a face),
//! and last, each box's faces are taken in to the input points it explains
//! ([`trim::tighten`]; to their outermost filled layer with
//! [`ParseParams::tighten_to_layers`]), which are finer than the grid.
//! A voxel centre (or input point) is explained by a box that contains it
//! with a tolerance of half a voxel. Every random draw comes from a PCG
//! stream seeded by the seed and the step, and the initialisations are
//! reduced in their order, so a seed gives the same parse on any thread count.

pub mod expand;
pub mod grow;
pub mod symmetry;
pub mod trim;

use nalgebra::Matrix3;
use parse3d_core::geometry::Cuboid;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::PrimitivesError;
use crate::field::{BoxParams, Field, merge_for};
use crate::grid::ShapeGrid;
use crate::optimise;
use symmetry::SymmetryPlane;

/// Containment tolerance of the explained test (grid units: half a voxel).
const CONTAIN_TOL: f64 = 0.5;

/// Settings of [`parse`]; [`ParseParams::default`] gives the seed's values.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseParams {
    /// At most this many primitives (≥ 1; default 12).
    pub max_primitives: usize,
    /// Seed of the random initialisations (default 0).
    pub seed: u64,
    /// Random initialisations per step (≥ 1; default 10).
    pub initialisations: usize,
    /// Stop once this fraction of the shape is explained (default 0.97).
    pub coverage: f64,
    /// Refine all primitives after every this many (0: never; default 3).
    pub refine_every: usize,
    /// Voxels along the longest side of the bounding box (default 40: thin
    /// parts such as chair legs need at least two voxels across).
    pub resolution: usize,
    /// Kernel widths of the two stages, voxels (default 2 then 0.5).
    pub sigmas: [f64; 2],
    /// L-BFGS iterations per stage (default 15).
    pub max_iters: u64,
    /// A stage at the first kernel width stops once an iteration changes the
    /// energy by less than this fraction of its start's energy (default 1e-3;
    /// 0: run to `max_iters`). That stage only brings a box into its basin;
    /// the stages at the second width always run to `max_iters`.
    pub tolerance: f64,
    /// A box must explain at least this fraction of the shape's voxels that
    /// were unexplained (default 0.02).
    pub min_new_fraction: f64,
    /// Detect a global symmetry plane and mirror primitives across it (default true).
    pub symmetry: bool,
    /// The weight `α` of the negative shape; `None` (the default) takes the
    /// seed's `clamp(5·|Q|/|Q⁻|, 0.1, 10)`.
    pub negative_weight: Option<f64>,
    /// Count the space a closed surface encloses as shape (default false; see
    /// [`crate::grid`]): surface samples of a closed object then parse as its
    /// solid, as the seed's voxels do. Off by default: on the noisy real scans
    /// of BENCHMARKS.md (20 % outliers) the dilation that bridges sparse
    /// samples also encloses pockets between outliers; meshes are parsed from
    /// their solid voxels anyway ([`crate::input`]).
    pub fill_enclosed: bool,
    /// Move faces out before tightening while the union's IoU with the shape
    /// rises ([`expand`]; default true).
    pub expand_faces: bool,
    /// Tighten each face to the outermost filled layer of the input points it
    /// explains, rather than to the outermost point ([`trim::tighten`];
    /// default false). Boxes then take the thickness of their part, and
    /// score higher with both sides voxelised but lower by the seed's IoU
    /// protocol, which rewards boxes over every voxel the part touches.
    pub tighten_to_layers: bool,
}

impl Default for ParseParams {
    fn default() -> Self {
        Self {
            max_primitives: 12,
            seed: 0,
            initialisations: 10,
            coverage: 0.97,
            refine_every: 3,
            resolution: 40,
            sigmas: [2.0, 0.5],
            max_iters: 15,
            tolerance: 1e-3,
            min_new_fraction: 0.02,
            symmetry: true,
            negative_weight: None,
            fill_enclosed: false,
            expand_faces: true,
            tighten_to_layers: false,
        }
    }
}

impl ParseParams {
    fn validate(&self) -> Result<(), PrimitivesError> {
        let bad = |what: &str, detail: String| Err(PrimitivesError::invalid(format!("parse params: {what}"), detail));
        if self.max_primitives == 0 {
            return bad("max_primitives", "expected at least 1, found 0".into());
        }
        if self.initialisations == 0 {
            return bad("initialisations", "expected at least 1, found 0".into());
        }
        if !(self.coverage > 0.0 && self.coverage <= 1.0) {
            return bad("coverage", format!("expected a fraction in (0, 1], found {}", self.coverage));
        }
        if !self.sigmas.iter().all(|s| s.is_finite() && *s > 0.0) {
            return bad("sigmas", format!("expected finite widths > 0, found {:?}", self.sigmas));
        }
        if !(self.tolerance >= 0.0 && self.tolerance < 1.0) {
            return bad("tolerance", format!("expected a fraction in [0, 1), found {}", self.tolerance));
        }
        if !(self.min_new_fraction >= 0.0 && self.min_new_fraction < 1.0) {
            return bad("min_new_fraction", format!("expected a fraction in [0, 1), found {}", self.min_new_fraction));
        }
        Ok(())
    }
}

impl ParseParams {
    /// The budget of an L-BFGS stage at the first (coarse) kernel width.
    fn coarse_budget(&self) -> optimise::Budget {
        optimise::Budget { max_iters: self.max_iters, tolerance: self.tolerance }
    }

    /// The budget of an L-BFGS stage at the second (fine) kernel width.
    fn fine_budget(&self) -> optimise::Budget {
        optimise::Budget { max_iters: self.max_iters, tolerance: 0.0 }
    }
}

/// One fitted cuboid.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// The cuboid in the input's frame (metres; CONVENTIONS.md "Oriented cuboids").
    pub cuboid: Cuboid,
    /// The rotation as Euler angles `[θz, θy, θx]` (radians, each in
    /// `(−π, π]`): `rotation = Rz(θz)·Ry(θy)·Rx(θx)`.
    pub euler_zyx: [f64; 3],
    /// Input points this primitive explains (see [`ParseResult::assignment`]).
    pub points: usize,
    /// Its field energy at the last kernel width (grid units), before the
    /// faces were tightened to the input points.
    pub energy: f64,
    /// The primitive this one mirrors across the symmetry plane, if any.
    pub mirror_of: Option<usize>,
}

/// The result of [`parse`].
#[derive(Debug, Clone, PartialEq)]
pub struct ParseResult {
    /// The primitives in fitting order.
    pub primitives: Vec<Primitive>,
    /// For each input point, the first primitive (in fitting order) that
    /// contains it within half a voxel, or `None`.
    pub assignment: Vec<Option<u32>>,
    /// Fraction of the shape's voxels the primitives explain.
    pub coverage: f64,
    /// The global symmetry plane used for mirroring, if one was found.
    pub symmetry: Option<SymmetryPlane>,
    /// The working grid's voxel side (metres).
    pub voxel_m: f64,
}

#[derive(Debug, Clone, Copy)]
struct Fit {
    p: BoxParams,
    energy: f64,
    mirror_of: Option<usize>,
}

/// Whether the box `p` (with `rt = Rᵀ`) contains the grid point `q` within `tol`.
#[inline]
fn contains(p: &BoxParams, rt: &Matrix3<f64>, q: [f64; 3], tol: f64) -> bool {
    let (c, h) = (p.centre(), p.half_sizes());
    let local = rt * nalgebra::Vector3::new(q[0] - c[0], q[1] - c[1], q[2] - c[2]);
    (0..3).all(|k| local[k].abs() <= h[k] + tol)
}

/// For each grid point, the first fit containing it.
fn owners(fits: &[Fit], points: &[[f64; 3]]) -> Vec<Option<u32>> {
    let rts: Vec<Matrix3<f64>> = fits.iter().map(|f| f.p.rotation().transpose()).collect();
    points
        .par_iter()
        .with_min_len(512)
        .map(|&q| (0..fits.len()).find(|&i| contains(&fits[i].p, &rts[i], q, CONTAIN_TOL)).map(|i| i as u32))
        .collect()
}

fn grid_points(points: &[[f32; 3]]) -> Vec<[f64; 3]> {
    points.iter().map(|q| [f64::from(q[0]), f64::from(q[1]), f64::from(q[2])]).collect()
}

/// Unexplained voxels that `p` would explain.
fn new_points(p: &BoxParams, q: &[[f64; 3]], owner: &[Option<u32>]) -> usize {
    let rt = p.rotation().transpose();
    q.iter().zip(owner).filter(|(x, o)| o.is_none() && contains(p, &rt, **x, CONTAIN_TOL)).count()
}

/// SplitMix64 of the seed and the step: unrelated streams for neighbouring steps.
fn step_rng(seed: u64, step: u64) -> Pcg64Mcg {
    let mut z = seed ^ step.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Pcg64Mcg::seed_from_u64(z ^ (z >> 31))
}

/// The voxels of `Q` that `keep` selects (those no primitive explains yet).
fn unexplained(grid: &ShapeGrid, keep: impl Fn(usize) -> bool) -> Vec<[f32; 3]> {
    grid.positive.iter().enumerate().filter(|&(i, _)| keep(i)).map(|(_, &q)| q).collect()
}

/// Step 2 of the module docs: the best of the random initialisations, or
/// `None` when no box has positive energy.
fn fit_next(
    grid: &ShapeGrid,
    owner: &[Option<u32>],
    params: &ParseParams,
    step: u64,
) -> Result<Option<Fit>, PrimitivesError> {
    let pos = unexplained(grid, |i| owner[i].is_none());
    if pos.is_empty() {
        return Ok(None);
    }
    let labels = grid.labels(|i| owner[i].is_none())?;
    let field = |sigma: f64| -> Result<Field, PrimitivesError> {
        let f = Field::on_voxels(&labels, sigma, merge_for(sigma))?;
        Ok(match params.negative_weight {
            Some(a) => f.with_alpha(a),
            None => f,
        })
    };
    let (coarse, fine) = (field(params.sigmas[0])?, field(params.sigmas[1])?);
    let pos_f64 = grid_points(&pos);
    let counts = grow::VolumeCounts::new(labels.dims(), labels.as_slice());
    let mut rng = step_rng(params.seed, step);
    let mut inits: Vec<(BoxParams, bool)> = Vec::with_capacity(2 * params.initialisations);
    for _ in 0..params.initialisations {
        let c = pos[rng.random_range(0..pos.len())];
        let h: [f64; 3] = std::array::from_fn(|_| rng.random_range(1.0..3.0));
        let centre = [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])];
        inits.push((BoxParams::from_half_sizes(h, centre, [0.0; 3]), false));
        inits.push((grow::grown_box(&counts, c.map(|v| v as usize)), true));
    }
    let fits: Vec<Fit> = inits
        .par_iter()
        .map(|&(init, grown)| {
            // A grown box already spans its part: the coarse stage would only
            // widen it by about σ.
            let p = if grown {
                init
            } else {
                let p = optimise::alternate(&coarse, init, 1, params.coarse_budget());
                // Thin parts have no positive energy at σ = 2 (the kernel sees more
                // empty space than part): the fine stage then starts from the draw.
                if fine.energy(&p) >= fine.energy(&init) { p } else { init }
            };
            let p = optimise::alternate(&fine, p, 1, params.fine_budget());
            let p = trim::trim(&p, &pos_f64);
            Fit { p, energy: fine.energy(&p), mirror_of: None }
        })
        .collect();
    let best = fits.into_iter().reduce(|a, b| if b.energy > a.energy { b } else { a });
    Ok(best.filter(|f| f.energy > 0.0))
}

/// Step 4 of the module docs.
fn refine(grid: &ShapeGrid, q: &[[f64; 3]], fits: &mut [Fit], params: &ParseParams, plane: Option<&SymmetryPlane>) {
    let snapshot = fits.to_vec();
    let refined: Vec<Option<BoxParams>> = (0..snapshot.len())
        .into_par_iter()
        .map(|i| {
            if snapshot[i].mirror_of.is_some() {
                return None;
            }
            let others: Vec<Fit> = snapshot
                .iter()
                .enumerate()
                .filter(|&(j, f)| j != i && f.mirror_of != Some(i))
                .map(|(_, f)| *f)
                .collect();
            let owner = owners(&others, q);
            let pos = unexplained(grid, |k| owner[k].is_none());
            let labels = grid.labels(|k| owner[k].is_none()).ok()?;
            let field = Field::on_voxels(&labels, params.sigmas[1], merge_for(params.sigmas[1])).ok()?;
            let field = match params.negative_weight {
                Some(a) => field.with_alpha(a),
                None => field,
            };
            let p = optimise::alternate(&field, snapshot[i].p, 1, params.fine_budget());
            Some(trim::trim(&p, &grid_points(&pos)))
        })
        .collect();
    for (i, r) in refined.into_iter().enumerate() {
        if let Some(p) = r {
            fits[i].p = p;
        }
    }
    if let Some(plane) = plane {
        for i in 0..fits.len() {
            if let Some(src) = fits[i].mirror_of {
                fits[i].p = plane.mirror(&fits[src].p);
            }
        }
    }
}

/// Parses `points` (metres, any frame) into oriented cuboids; see the module docs.
///
/// # Errors
/// [`PrimitivesError::Cloud`] for an empty cloud or a non-finite point,
/// [`PrimitivesError::TooFewPoints`] for a cloud that fills fewer than two
/// voxels (one point), and [`PrimitivesError::Core`] with `InvalidParameter`
/// for settings out of range (each named).
pub fn parse(points: &[[f32; 3]], params: &ParseParams) -> Result<ParseResult, PrimitivesError> {
    params.validate()?;
    let grid = ShapeGrid::new(points, params.resolution, params.fill_enclosed)?;
    let q = grid_points(&grid.positive);
    let plane = if params.symmetry { symmetry::detect(&grid.positive)? } else { None };
    let min_new = ((params.min_new_fraction * q.len() as f64).ceil() as usize).max(2);
    let mut fits: Vec<Fit> = Vec::new();
    let mut owner = vec![None; q.len()];
    let (mut step, mut refined_at) = (0u64, 0usize);
    while fits.len() < params.max_primitives && coverage(&owner) < params.coverage {
        let Some(fit) = fit_next(&grid, &owner, params, step)? else { break };
        step += 1;
        if new_points(&fit.p, &q, &owner) < min_new {
            break;
        }
        fits.push(fit);
        owner = owners(&fits, &q);
        if let Some(plane) = &plane {
            let m = Fit { p: plane.mirror(&fit.p), energy: fit.energy, mirror_of: Some(fits.len() - 1) };
            if fits.len() < params.max_primitives && !plane.straddles(&fit.p) && new_points(&m.p, &q, &owner) >= min_new
            {
                fits.push(m);
                owner = owners(&fits, &q);
            }
        }
        if params.refine_every > 0 && fits.len() >= refined_at + params.refine_every {
            refine(&grid, &q, &mut fits, params, plane.as_ref());
            owner = owners(&fits, &q);
            refined_at = fits.len();
        }
    }
    if params.expand_faces && !fits.is_empty() {
        fits = expanded(&grid, &fits, plane.as_ref());
        owner = owners(&fits, &q);
    }
    finish(&grid, points, &fits, coverage(&owner), plane, params.tighten_to_layers)
}

/// The fits after [`expand::expand`].
fn expanded(grid: &ShapeGrid, fits: &[Fit], plane: Option<&SymmetryPlane>) -> Vec<Fit> {
    let boxes: Vec<BoxParams> = fits.iter().map(|f| f.p).collect();
    let mirror_of: Vec<Option<usize>> = fits.iter().map(|f| f.mirror_of).collect();
    let boxes = expand::expand(grid, &boxes, &mirror_of, plane);
    fits.iter().zip(boxes).map(|(f, p)| Fit { p, ..*f }).collect()
}

fn coverage(owner: &[Option<u32>]) -> f64 {
    owner.iter().filter(|o| o.is_some()).count() as f64 / owner.len().max(1) as f64
}

fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI { w - std::f64::consts::TAU } else { w }
}

/// The fits in the world, with the per-point assignment.
fn finish(
    grid: &ShapeGrid,
    points: &[[f32; 3]],
    fits: &[Fit],
    coverage: f64,
    plane: Option<SymmetryPlane>,
    layers: bool,
) -> Result<ParseResult, PrimitivesError> {
    let input: Vec<[f64; 3]> =
        points.iter().map(|p| grid.to_grid([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])).collect();
    let fits: Vec<Fit> =
        fits.iter().map(|f| Fit { p: trim::tighten(&f.p, &input, CONTAIN_TOL, layers), ..*f }).collect();
    let assignment = owners(&fits, &input);
    let mut counts = vec![0usize; fits.len()];
    for a in assignment.iter().flatten() {
        counts[*a as usize] += 1;
    }
    let mut primitives = Vec::with_capacity(fits.len());
    for (f, &n) in fits.iter().zip(&counts) {
        let h = f.p.half_sizes();
        let r = f.p.rotation();
        let rotation: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
        let size = [2.0 * h[0] * grid.voxel, 2.0 * h[1] * grid.voxel, 2.0 * h[2] * grid.voxel];
        let cuboid = Cuboid::new(grid.to_world(f.p.centre()), size, rotation)?;
        let a = f.p.angles();
        primitives.push(Primitive {
            cuboid,
            euler_zyx: [wrap(a[2]), wrap(a[1]), wrap(a[0])],
            points: n,
            energy: f.energy,
            mirror_of: f.mirror_of,
        });
    }
    let symmetry = plane.map(|p| p.to_world(grid));
    Ok(ParseResult { primitives, assignment, coverage, symmetry, voxel_m: grid.voxel })
}

#[cfg(test)]
mod tests;
