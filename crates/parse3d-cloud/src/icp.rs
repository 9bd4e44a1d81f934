//! Iterative closest point registration: point-to-point (closed-form
//! Umeyama/Kabsch update by SVD), point-to-plane (linearised 6x6 normal
//! equations), translation only, and translation with a turn about the z axis
//! (closed form, for objects standing on a z-up floor).
//!
//! Each iteration transforms the source by the current pose, pairs every
//! source point with its nearest target point (a correspondence when closer
//! than `max_correspondence_distance`), and solves for the pose update that
//! minimises the error of those pairs. It stops after `max_iterations`, or
//! when both the fitness (fraction of source points with a correspondence)
//! and the inlier RMSE change by less than their relative tolerances between
//! two iterations. The returned fitness and RMSE are those of the final pose.
//!
//! The nearest target points come from the kd-tree, but not at every
//! iteration: each source point keeps the 6 nearest target points of its
//! last query and how far every other target point was, and while it has
//! moved too little for another point to come nearer, those 6 answer exactly
//! (see `Pairing`). Late iterations move the points by fractions of a
//! millimetre, so most points skip their query (on two real depth frames of
//! 67k points, 270k queries instead of 1.4M over 20 iterations).
//!
//! The result is `dst_from_src`, a rigid `nalgebra::Matrix4<f64>`:
//! `p_dst = dst_from_src · p_src` (see CONVENTIONS.md, "Transforms").
//!
//! [`register`] is the one-call entry point (it estimates target normals when
//! the mode needs them); build an [`IcpTarget`] once to align many sources.
//!
//! ```
//! use parse3d_cloud::icp::{IcpParams, register};
//! let dst: Vec<[f32; 3]> = (0..1000)
//!     .map(|i| [(i % 10) as f32 * 0.1, ((i / 10) % 10) as f32 * 0.1, (i / 100) as f32 * 0.1])
//!     .collect();
//! let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] - 0.02, p[1] + 0.01, p[2]]).collect();
//! let fit = register(&src, &dst, &IcpParams { max_correspondence_distance: 0.05, ..Default::default() }).unwrap();
//! assert!((fit.dst_from_src[(0, 3)] - 0.02).abs() < 1e-4);
//! assert!(fit.rmse < 1e-4);
//! ```

use std::str::FromStr;

use std::marker::PhantomData;

use nalgebra::{Matrix3, Matrix4, Matrix6, Rotation3, Vector3, Vector6};
use parse3d_core::geometry::transform::{rigid, transform_point_f32};
use rayon::prelude::*;

use crate::error::{CloudError, check_cloud, check_positive};
use crate::kdtree::{KdTree, NearestK, dist2};
use crate::normals::{NormalParams, estimate_normals_with_tree};

/// What an ICP iteration minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IcpMode {
    /// Squared distances between paired points; rigid update by SVD.
    #[default]
    PointToPoint,
    /// Squared distances from source points to the tangent planes of their
    /// target points (needs target normals); linearised rigid update.
    PointToPlane,
    /// Squared distances between paired points; the update is a translation.
    Translation,
    /// Squared distances between paired points; the update is a rotation
    /// about the z axis and a translation (4 degrees of freedom: an object
    /// standing on a z-up floor). Closed form: the turn `θ = atan2(Σ (p_x q_y
    /// − p_y q_x), Σ (p_x q_x + p_y q_y))` over the centred pairs, then the
    /// translation between the centroids.
    TranslationYaw,
}

impl IcpMode {
    /// The fewest correspondences from which this mode's update is determined.
    pub fn min_correspondences(self) -> usize {
        match self {
            Self::PointToPoint => 3,
            Self::PointToPlane => 6,
            Self::Translation => 1,
            Self::TranslationYaw => 2,
        }
    }

    /// Whether this mode needs normals on the target (point-to-plane).
    pub fn needs_normals(self) -> bool {
        self == Self::PointToPlane
    }
}

impl FromStr for IcpMode {
    type Err = CloudError;

    /// Parses a mode name: `point_to_point`, `point_to_plane`,
    /// `translation` or `translation_yaw`, with the kebab-case spellings
    /// (`point-to-point`, `point-to-plane`, `translation-yaw`) accepted too.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "point_to_point" | "point-to-point" => Ok(Self::PointToPoint),
            "point_to_plane" | "point-to-plane" => Ok(Self::PointToPlane),
            "translation" => Ok(Self::Translation),
            "translation_yaw" | "translation-yaw" => Ok(Self::TranslationYaw),
            other => Err(CloudError::invalid(
                "icp mode",
                format!(
                    "expected 'point_to_point', 'point_to_plane', 'translation' or 'translation_yaw' \
                     (or kebab-case 'point-to-point', 'point-to-plane', 'translation-yaw'), found '{other}'"
                ),
            )),
        }
    }
}

/// Parameters of [`register`] and [`IcpTarget::align`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpParams {
    /// The cost to minimise.
    pub mode: IcpMode,
    /// Pairs farther apart than this are not correspondences (> 0, metres; default 0.05).
    pub max_correspondence_distance: f32,
    /// Iteration limit (>= 1; default 30).
    pub max_iterations: usize,
    /// Stop when the fitness changes by less than this fraction of itself (default 1e-6).
    pub relative_fitness: f64,
    /// Stop when the RMSE changes by less than this fraction of itself (default 1e-6).
    ///
    /// Both tolerances are relative. Open3D's `ICPConvergenceCriteria` compares its `relative_*` values with
    /// absolute changes: to stop where Open3D would, pass its values as [`IcpParams::absolute_fitness`] and
    /// [`IcpParams::absolute_rmse`].
    pub relative_rmse: f64,
    /// Also stop when the fitness changes by at most this much and the RMSE by at most
    /// [`IcpParams::absolute_rmse`], as Open3D's criteria do (>= 0; default 0: off unless either is set).
    pub absolute_fitness: f64,
    /// Also stop when the RMSE changes by at most this many metres and the fitness by at most
    /// [`IcpParams::absolute_fitness`] (>= 0; default 0: off unless either is set).
    pub absolute_rmse: f64,
    /// The starting pose `dst_from_src` (default identity).
    pub initial: Matrix4<f64>,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            mode: IcpMode::PointToPoint,
            max_correspondence_distance: 0.05,
            max_iterations: 30,
            relative_fitness: 1e-6,
            relative_rmse: 1e-6,
            absolute_fitness: 0.0,
            absolute_rmse: 0.0,
            initial: Matrix4::identity(),
        }
    }
}

/// Whether changes of `df` in the fitness (from `f`) and `dr` in the RMSE (from `r`) meet the stopping criteria:
/// both relative tolerances, or both absolute ones when either is set.
fn converged(params: &IcpParams, df: f64, f: f64, dr: f64, r: f64) -> bool {
    let relative = df <= params.relative_fitness * f && dr <= params.relative_rmse * r.max(f64::MIN_POSITIVE);
    let absolute_on = params.absolute_fitness > 0.0 || params.absolute_rmse > 0.0;
    relative || (absolute_on && df <= params.absolute_fitness && dr <= params.absolute_rmse)
}

/// The outcome of a registration.
#[derive(Debug, Clone, PartialEq)]
pub struct IcpResult {
    /// The estimated rigid pose, `p_dst = dst_from_src · p_src`.
    pub dst_from_src: Matrix4<f64>,
    /// Root mean square distance of the correspondences at the final pose
    /// (point-to-point distance in every mode).
    pub rmse: f64,
    /// Fraction of source points with a correspondence at the final pose.
    pub fitness: f64,
    /// Number of correspondences at the final pose.
    pub correspondences: usize,
    /// Number of pose updates performed.
    pub iterations: usize,
}

/// A registration target: the points, a kd-tree over them and, for
/// point-to-plane, their normals. Build it once to align many sources.
#[derive(Debug, Clone)]
pub struct IcpTarget<'a> {
    tree: KdTree,
    /// The normals in the tree's order ([`KdTree::ids_in_tree_order`]), as its points are: a pair's target
    /// point and normal are read at its tree slot, with no look-up of the input index.
    normals: Option<Vec<[f32; 3]>>,
    points: PhantomData<&'a [[f32; 3]]>,
}

/// Sums over the correspondences of one iteration, all in `f64`.
#[derive(Debug, Clone, Copy)]
struct Accum {
    count: usize,
    sq_err: f64,
    sum_src: [f64; 3],
    sum_dst: [f64; 3],
    /// Raw cross moments `Σ src_i dst_j`.
    cross: [[f64; 3]; 3],
    /// Upper triangle of the point-to-plane `AᵀA` (row-major 6x6) and `Aᵀb`.
    ata: [f64; 21],
    atb: [f64; 6],
}

impl Accum {
    fn zero() -> Self {
        Self {
            count: 0,
            sq_err: 0.0,
            sum_src: [0.0; 3],
            sum_dst: [0.0; 3],
            cross: [[0.0; 3]; 3],
            ata: [0.0; 21],
            atb: [0.0; 6],
        }
    }

    fn merge(mut self, o: Self) -> Self {
        self.count += o.count;
        self.sq_err += o.sq_err;
        for i in 0..3 {
            self.sum_src[i] += o.sum_src[i];
            self.sum_dst[i] += o.sum_dst[i];
            for j in 0..3 {
                self.cross[i][j] += o.cross[i][j];
            }
        }
        for i in 0..21 {
            self.ata[i] += o.ata[i];
        }
        for i in 0..6 {
            self.atb[i] += o.atb[i];
        }
        self
    }
}

/// Source points per parallel chunk of an iteration.
const CHUNK: usize = 512;

/// How far beyond the maximum correspondence distance a nearest-point query looks, as a multiple of it: a
/// point with no target point within that reach can move by the difference before it may gain one.
const QUERY_REACH: f32 = 1.5;

/// Target points a source point keeps from its last query ([`Pairing`]).
const KEPT: usize = 6;

/// The relative margin by which [`Pairing`]'s tests must hold (single-precision distances).
const MARGIN: f32 = 1e-4;

/// What one source point's last nearest-point query found: where the point was (`anchor`), its [`KEPT`]
/// nearest target points within the query's reach, and the distance `beyond` at least which every other
/// target point was.
///
/// A point that has moved by `δ` from the anchor is at least `beyond − δ` from every target point not kept.
/// So when the nearest kept point is closer than that, it is the nearest target point, and when both are
/// beyond the maximum distance, the point has no correspondence; only otherwise does it query the tree
/// again. The pairs are those of a fresh query at every iteration (up to ties and [`MARGIN`]). As ICP
/// converges the points move less and less, and most skip their query.
#[derive(Debug, Clone, Copy)]
struct Pairing {
    anchor: [f32; 3],
    kept: NearestK<KEPT>,
    beyond: f32,
}

impl Pairing {
    /// No query yet: the next iteration queries.
    const NONE: Self = Self {
        anchor: [f32::NAN; 3],
        kept: NearestK { slots: [u32::MAX; KEPT], d2: [f32::INFINITY; KEPT], len: 0, beyond_d2: 0.0 },
        beyond: 0.0,
    };

    /// The nearest target point to `q` (tree slot and squared distance) if it is within `max_d`, or `None`
    /// when no target point is; `Err(())` when the kept points cannot tell.
    #[inline]
    fn nearest(&self, tree: &KdTree, q: &[f32; 3], max_d: f32) -> Result<Option<(u32, f32)>, ()> {
        let delta = dist2(q, &self.anchor).sqrt();
        let free = self.beyond - delta;
        if free.is_nan() || free <= 0.0 {
            return Err(());
        }
        // The first kept point was the nearest at the anchor, and every other kept point was at least the
        // second distance from it, so is now at least that less `delta`; every target point not kept was at
        // least `beyond`, no less than the second distance. So when the first is nearer than this, it is the
        // nearest target point, without looking at the other kept ones.
        if self.kept.len >= 2
            && let Some((t, _)) = tree.at_slot(self.kept.slots[0])
        {
            let d2 = dist2(q, &t);
            if d2.sqrt() * (1.0 + MARGIN) < self.kept.d2[1].sqrt() - delta {
                return Ok((d2 <= max_d * max_d).then_some((self.kept.slots[0], d2)));
            }
        }
        let mut best = (u32::MAX, f32::INFINITY);
        for &slot in &self.kept.slots[..self.kept.len] {
            if let Some((t, _)) = tree.at_slot(slot) {
                let d2 = dist2(q, &t);
                if d2 < best.1 {
                    best = (slot, d2);
                }
            }
        }
        let d = best.1.sqrt();
        if d * (1.0 + MARGIN) < free {
            return Ok((best.1 <= max_d * max_d).then_some(best));
        }
        if d.min(free) > max_d * (1.0 + MARGIN) {
            return Ok(None);
        }
        Err(())
    }

    /// A fresh query at `q`, seeded with the points kept so far.
    fn requery(&mut self, tree: &KdTree, q: [f32; 3], reach: f32) {
        self.kept = tree.k_nearest_within::<KEPT>(q, reach * reach, &self.kept.slots[..self.kept.len]);
        self.anchor = q;
        self.beyond = self.kept.beyond_d2.sqrt();
    }
}

impl<'a> IcpTarget<'a> {
    /// A target without normals, for point-to-point and translation ICP
    /// (see [`IcpTarget::with_normals`] and
    /// [`IcpTarget::with_estimated_normals`] for point-to-plane).
    ///
    /// # Errors
    /// [`CloudError::TooFewPoints`] for an empty cloud, and [`CloudError::Core`] with
    /// [`NonFinite`](parse3d_core::CoreError::NonFinite) for a point with a NaN or infinite
    /// coordinate (drop such points first).
    pub fn new(points: &'a [[f32; 3]]) -> Result<Self, CloudError> {
        check_cloud("icp target (dst)", points, 1)?;
        Ok(Self { tree: KdTree::new(points)?, normals: None, points: PhantomData })
    }

    /// A target with the given unit normals (one per point), for point-to-plane ICP.
    ///
    /// # Errors
    /// [`CloudError::SizeMismatch`] unless there is exactly one normal per point,
    /// [`CloudError::Core`] with [`NonFinite`](parse3d_core::CoreError::NonFinite) for a non-finite
    /// normal, and those of [`IcpTarget::new`].
    pub fn with_normals(points: &'a [[f32; 3]], normals: Vec<[f32; 3]>) -> Result<Self, CloudError> {
        if normals.len() != points.len() {
            return Err(CloudError::SizeMismatch {
                what: "icp target normals".into(),
                expected: format!("{} normals (one per target point)", points.len()),
                found: format!("{}", normals.len()),
            });
        }
        check_cloud("icp target normals", &normals, 0)?;
        let mut t = Self::new(points)?;
        t.normals = Some(t.in_tree_order(&normals));
        Ok(t)
    }

    /// A target whose normals are estimated by [`crate::normals`] with the given parameters.
    ///
    /// # Errors
    /// Those of [`IcpTarget::new`], and those of [`estimate_normals_with_tree`] (a cloud with fewer
    /// than 3 points, or `k` out of range).
    pub fn with_estimated_normals(points: &'a [[f32; 3]], params: &NormalParams) -> Result<Self, CloudError> {
        let mut t = Self::new(points)?;
        let normals = estimate_normals_with_tree(points, &t.tree, params)?.normals;
        t.normals = Some(t.in_tree_order(&normals));
        Ok(t)
    }

    /// Per-point values (in input order) put in the tree's order.
    fn in_tree_order(&self, values: &[[f32; 3]]) -> Vec<[f32; 3]> {
        self.tree.ids_in_tree_order().iter().map(|&i| values[i as usize]).collect()
    }

    /// Whether this target carries normals (needed for point-to-plane).
    pub fn has_normals(&self) -> bool {
        self.normals.is_some()
    }

    /// The sums of one iteration. `pairs` holds, per source point, what its last nearest-point query found
    /// ([`Pairing`]): a point that has moved little since keeps its nearest target point without a new query.
    /// The points go in chunks, each summed into one [`Accum`] in place.
    fn accumulate(
        &self,
        src: &[[f32; 3]],
        pairs: &mut [Pairing],
        pose: &Matrix4<f64>,
        max_d: f32,
        mode: IcpMode,
    ) -> Accum {
        src.par_chunks(CHUNK)
            .zip(pairs.par_chunks_mut(CHUNK))
            .map(|(src, pairs)| {
                let mut acc = Accum::zero();
                for (p, pair) in src.iter().zip(pairs) {
                    self.add_pair(&mut acc, p, pair, pose, max_d, mode);
                }
                acc
            })
            .reduce(Accum::zero, Accum::merge)
    }

    /// Adds the correspondence of source point `p` (if any) to `acc`.
    #[inline]
    fn add_pair(
        &self,
        acc: &mut Accum,
        p: &[f32; 3],
        pair: &mut Pairing,
        pose: &Matrix4<f64>,
        max_d: f32,
        mode: IcpMode,
    ) {
        let q = transform_point_f32(pose, p);
        let found = match pair.nearest(&self.tree, &q, max_d) {
            Ok(found) => found,
            Err(()) => {
                pair.requery(&self.tree, q, max_d * QUERY_REACH);
                let kept = &pair.kept;
                (kept.len > 0 && kept.d2[0] <= max_d * max_d).then(|| (kept.slots[0], kept.d2[0]))
            }
        };
        let Some((slot, d2)) = found else { return };
        let Some(&t) = self.tree.points_in_tree_order().get(slot as usize) else { return };
        acc.count += 1;
        acc.sq_err += d2 as f64;
        let qs = [q[0] as f64, q[1] as f64, q[2] as f64];
        let ts = [t[0] as f64, t[1] as f64, t[2] as f64];
        match (mode, self.normals.as_deref()) {
            (IcpMode::PointToPlane, Some(nr)) => {
                let n = &nr[slot as usize];
                let n = [n[0] as f64, n[1] as f64, n[2] as f64];
                let c = [qs[1] * n[2] - qs[2] * n[1], qs[2] * n[0] - qs[0] * n[2], qs[0] * n[1] - qs[1] * n[0]];
                let a = [c[0], c[1], c[2], n[0], n[1], n[2]];
                let b = (ts[0] - qs[0]) * n[0] + (ts[1] - qs[1]) * n[1] + (ts[2] - qs[2]) * n[2];
                let mut k = 0;
                for r in 0..6 {
                    for s in r..6 {
                        acc.ata[k] += a[r] * a[s];
                        k += 1;
                    }
                    acc.atb[r] += a[r] * b;
                }
            }
            _ => {
                for r in 0..3 {
                    acc.sum_src[r] += qs[r];
                    acc.sum_dst[r] += ts[r];
                    for s in 0..3 {
                        acc.cross[r][s] += qs[r] * ts[s];
                    }
                }
            }
        }
    }

    /// Checks `src` and `params` against this target (see [`IcpTarget::align`]).
    fn check(&self, src: &[[f32; 3]], params: &IcpParams) -> Result<(), CloudError> {
        check_cloud("icp source (src)", src, 1)?;
        check_positive("icp max correspondence distance", params.max_correspondence_distance as f64)?;
        if params.max_iterations == 0 {
            return Err(CloudError::invalid("icp max iterations", "expected at least 1, found 0"));
        }
        for (what, v) in [
            ("icp relative fitness", params.relative_fitness),
            ("icp relative rmse", params.relative_rmse),
            ("icp absolute fitness", params.absolute_fitness),
            ("icp absolute rmse", params.absolute_rmse),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CloudError::invalid(what, format!("expected a finite value >= 0, found {v}")));
            }
        }
        if !params.initial.iter().all(|v| v.is_finite()) {
            return Err(CloudError::invalid("icp initial pose", "expected a 4x4 matrix of finite values"));
        }
        if params.mode.needs_normals() && self.normals.is_none() {
            return Err(CloudError::invalid(
                "icp target normals",
                "point-to-plane ICP needs target normals; build the target with normals",
            ));
        }
        Ok(())
    }

    /// Aligns `src` to this target (see the module docs).
    ///
    /// # Errors
    /// - [`CloudError::TooFewPoints`] for an empty source, and [`CloudError::Core`] with
    ///   [`NonFinite`](parse3d_core::CoreError::NonFinite) for a source point with a NaN or
    ///   infinite coordinate.
    /// - [`CloudError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter)
    ///   for a maximum correspondence distance that is not finite and > 0, zero iterations,
    ///   negative or NaN relative tolerances, a non-finite initial pose, or point-to-plane on a
    ///   target built without normals (build it with [`IcpTarget::with_normals`] or
    ///   [`IcpTarget::with_estimated_normals`], or call [`register`]).
    /// - [`CloudError::TooFewCorrespondences`], carrying the last pose that had enough, when fewer
    ///   source points than the mode needs lie within the maximum distance of the target: increase
    ///   the distance or start from a better initial pose.
    /// - [`CloudError::Core`] with [`Degenerate`](parse3d_core::CoreError::Degenerate) when the
    ///   correspondences do not determine a rigid update (all on one plane or line): use
    ///   point-to-point or translation mode.
    pub fn align(&self, src: &[[f32; 3]], params: &IcpParams) -> Result<IcpResult, CloudError> {
        self.check(src, params)?;
        let mode = params.mode;
        let needed = mode.min_correspondences();
        let max_d = params.max_correspondence_distance;
        let n_src = src.len() as f64;
        let mut pose = params.initial;
        let mut pairs = vec![Pairing::NONE; src.len()];
        let mut acc = self.accumulate(src, &mut pairs, &pose, max_d, mode);
        let mut prev: Option<(f64, f64)> = None;
        let mut iterations = 0;
        while iterations < params.max_iterations {
            check_correspondences(acc.count, needed, iterations, &pose)?;
            let fitness = acc.count as f64 / n_src;
            let rmse = (acc.sq_err / acc.count as f64).sqrt();
            if let Some((pf, pr)) = prev
                && converged(params, (fitness - pf).abs(), pf, (rmse - pr).abs(), pr)
            {
                break;
            }
            prev = Some((fitness, rmse));
            let update = solve_update(&acc, mode).ok_or_else(|| {
                CloudError::degenerate(
                    "icp correspondences",
                    format!(
                        "iteration {iterations}: the {} correspondences do not determine a rigid update \
                         (all on one plane or line?); try point_to_point or translation mode",
                        acc.count
                    ),
                )
            })?;
            pose = update * pose;
            iterations += 1;
            acc = self.accumulate(src, &mut pairs, &pose, max_d, mode);
        }
        check_correspondences(acc.count, needed, iterations, &pose)?;
        Ok(IcpResult {
            dst_from_src: pose,
            rmse: (acc.sq_err / acc.count as f64).sqrt(),
            fitness: acc.count as f64 / n_src,
            correspondences: acc.count,
            iterations,
        })
    }
}

/// [`CloudError::TooFewCorrespondences`] at `iteration`, carrying `pose`, when `found` is below `needed`.
fn check_correspondences(found: usize, needed: usize, iteration: usize, pose: &Matrix4<f64>) -> Result<(), CloudError> {
    if found < needed {
        return Err(CloudError::TooFewCorrespondences { iteration, found, needed, dst_from_src: Box::new(*pose) });
    }
    Ok(())
}

/// The pose update (applied on the left) from one iteration's sums.
fn solve_update(acc: &Accum, mode: IcpMode) -> Option<Matrix4<f64>> {
    let n = acc.count as f64;
    let mu_s = Vector3::new(acc.sum_src[0] / n, acc.sum_src[1] / n, acc.sum_src[2] / n);
    let mu_d = Vector3::new(acc.sum_dst[0] / n, acc.sum_dst[1] / n, acc.sum_dst[2] / n);
    match mode {
        IcpMode::Translation => Some(rigid(&Matrix3::identity(), &(mu_d - mu_s))),
        IcpMode::TranslationYaw => {
            // Centred cross moments of the x and y coordinates.
            let h = |r: usize, c: usize| acc.cross[r][c] / n - mu_s[r] * mu_d[c];
            let theta = (h(0, 1) - h(1, 0)).atan2(h(0, 0) + h(1, 1));
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), theta).into_inner();
            Some(rigid(&r, &(mu_d - r * mu_s)))
        }
        IcpMode::PointToPoint => {
            // Cross-covariance Σ (s - μs)(d - μd)ᵀ / n.
            let mut h = Matrix3::zeros();
            for r in 0..3 {
                for s in 0..3 {
                    h[(r, s)] = acc.cross[r][s] / n - mu_s[r] * mu_d[s];
                }
            }
            let svd = h.svd(true, true);
            let (u, v_t) = (svd.u?, svd.v_t?);
            let mut d = Matrix3::identity();
            if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
                d[(2, 2)] = -1.0;
            }
            let r = v_t.transpose() * d * u.transpose();
            let t = mu_d - r * mu_s;
            r.iter().all(|v| v.is_finite()).then(|| rigid(&r, &t))
        }
        IcpMode::PointToPlane => {
            let mut ata = Matrix6::zeros();
            let mut k = 0;
            for r in 0..6 {
                for s in r..6 {
                    ata[(r, s)] = acc.ata[k];
                    ata[(s, r)] = acc.ata[k];
                    k += 1;
                }
            }
            let atb = Vector6::from_column_slice(&acc.atb);
            // Reject near-singular systems: relative pivot size via the eigenvalues' spread.
            let eig = ata.symmetric_eigenvalues();
            let (lo, hi) = (eig.min(), eig.max());
            if hi.is_nan() || hi <= 0.0 || lo <= hi * 1e-12 {
                return None;
            }
            let x = ata.cholesky()?.solve(&atb);
            let r = Rotation3::from_scaled_axis(Vector3::new(x[0], x[1], x[2]));
            Some(rigid(r.matrix(), &Vector3::new(x[3], x[4], x[5])))
        }
    }
}

/// `pose · p` for every point, in parallel (e.g. to apply an ICP result).
pub fn transform_points(pose: &Matrix4<f64>, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
    points.par_iter().map(|p| transform_point_f32(pose, p)).collect()
}

/// Aligns `src` to `dst` in one call: builds the target (estimating its
/// normals with the default [`NormalParams`] when [`IcpMode::needs_normals`])
/// and runs [`IcpTarget::align`]. The CLI's `parse3d icp` and Python's
/// `geometry.icp` call this.
///
/// # Errors
/// Those of [`IcpTarget::new`] for the target (`dst`), of [`IcpTarget::with_estimated_normals`] for
/// point-to-plane (a target of fewer than 3 points), and of [`IcpTarget::align`].
pub fn register(src: &[[f32; 3]], dst: &[[f32; 3]], params: &IcpParams) -> Result<IcpResult, CloudError> {
    let target = if params.mode.needs_normals() {
        IcpTarget::with_estimated_normals(dst, &NormalParams::default())?
    } else {
        IcpTarget::new(dst)?
    };
    target.align(src, params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::box_surface;
    use parse3d_core::CoreError;

    use parse3d_core::geometry::transform::invert_rigid;

    fn pose(angle: f64, axis: [f64; 3], t: [f64; 3]) -> Matrix4<f64> {
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
        rigid(r.matrix(), &Vector3::from(t))
    }

    fn pose_error(a: &Matrix4<f64>, b: &Matrix4<f64>) -> f64 {
        (a - b).abs().max()
    }

    #[test]
    fn kept_pairs_match_a_fresh_query_at_every_step() {
        let dst = box_surface(3000, 5);
        let tree = KdTree::new(&dst).unwrap();
        let src = box_surface(2000, 6);
        let (max_d, reach) = (0.05f32, 0.05 * QUERY_REACH);
        let mut pairs = vec![Pairing::NONE; src.len()];
        let mut at = Matrix4::identity();
        let (mut kept_answers, mut checked) = (0, 0);
        for step in 0..40 {
            // Large moves first, then the shrinking ones of a converging ICP.
            let scale = 0.03 / (1.0 + step as f64);
            at = pose(scale, [1.0, (step % 3) as f64 - 1.0, 0.5], [scale, -0.5 * scale, 0.3 * scale]) * at;
            for (p, pair) in src.iter().zip(pairs.iter_mut()) {
                let q = transform_point_f32(&at, p);
                let want = tree.nearest_within(q, max_d * max_d).map(|(_, d2)| d2);
                let got = match pair.nearest(&tree, &q, max_d) {
                    Ok(found) => {
                        kept_answers += 1;
                        found.map(|(_, d2)| d2)
                    }
                    Err(()) => {
                        pair.requery(&tree, q, reach);
                        let k = &pair.kept;
                        (k.len > 0 && k.d2[0] <= max_d * max_d).then_some(k.d2[0])
                    }
                };
                assert_eq!(got, want, "step {step}");
                checked += 1;
            }
        }
        assert!(kept_answers > checked / 2, "only {kept_answers} of {checked} answers came from the kept points");
    }

    #[test]
    fn both_rigid_modes_recover_a_known_transform() {
        let dst = box_surface(8000, 1);
        let dst_from_src = pose(0.08, [0.3, -0.5, 1.0], [0.03, -0.02, 0.015]);
        let src_from_dst = invert_rigid(&dst_from_src);
        let src: Vec<[f32; 3]> = box_surface(6000, 2).iter().map(|p| transform_point_f32(&src_from_dst, p)).collect();
        for mode in [IcpMode::PointToPoint, IcpMode::PointToPlane] {
            let params =
                IcpParams { mode, max_correspondence_distance: 0.2, max_iterations: 100, ..Default::default() };
            let fit = register(&src, &dst, &params).unwrap();
            assert!(pose_error(&fit.dst_from_src, &dst_from_src) < 5e-3, "{mode:?}: {:?}", fit.dst_from_src);
            assert!(fit.fitness > 0.99, "{mode:?}: {}", fit.fitness);
            assert!(fit.rmse < 0.02, "{mode:?}: {}", fit.rmse);
        }
    }

    #[test]
    fn translation_mode_keeps_the_rotation() {
        let dst = box_surface(5000, 3);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] + 0.01, p[1] - 0.02, p[2] + 0.005]).collect();
        let params = IcpParams { mode: IcpMode::Translation, max_correspondence_distance: 0.1, ..Default::default() };
        let fit = register(&src, &dst, &params).unwrap();
        let want = pose(0.0, [0.0, 0.0, 1.0], [-0.01, 0.02, -0.005]);
        assert!(pose_error(&fit.dst_from_src, &want) < 1e-4, "{:?}", fit.dst_from_src);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(fit.dst_from_src[(i, j)], if i == j { 1.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn absolute_tolerances_stop_as_open3d_does_and_are_off_by_default() {
        let dst = box_surface(5000, 3);
        let want = pose(0.08, [0.0, 0.0, 1.0], [0.02, -0.01, 0.01]);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| transform_point_f32(&invert_rigid(&want), p)).collect();
        let base = IcpParams { max_correspondence_distance: 0.2, max_iterations: 100, ..Default::default() };
        let strict = register(&src, &dst, &base).unwrap();
        // Relative tolerances only (the default) and absolute ones of zero are the same.
        let zero = register(&src, &dst, &IcpParams { absolute_fitness: 0.0, absolute_rmse: 0.0, ..base }).unwrap();
        assert_eq!(strict, zero);
        // Loose absolute tolerances stop earlier, once the changes fall under them.
        let loose = IcpParams {
            relative_fitness: 0.0,
            relative_rmse: 0.0,
            absolute_fitness: 1e-3,
            absolute_rmse: 1e-4,
            ..base
        };
        let early = register(&src, &dst, &loose).unwrap();
        assert!(early.iterations < strict.iterations, "{} vs {}", early.iterations, strict.iterations);
        assert!((1..=100).contains(&early.iterations));
        // Absolute tolerances as large as the first change stop after one update.
        let huge = register(&src, &dst, &IcpParams { absolute_fitness: 1.0, absolute_rmse: 1.0, ..loose }).unwrap();
        assert_eq!(huge.iterations, 1);
    }

    #[test]
    fn translation_yaw_mode_turns_about_z_only() {
        let dst = box_surface(5000, 3);
        let want = pose(0.15, [0.0, 0.0, 1.0], [0.03, -0.02, 0.01]);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| transform_point_f32(&invert_rigid(&want), p)).collect();
        let params = IcpParams {
            mode: IcpMode::TranslationYaw,
            max_correspondence_distance: 0.2,
            max_iterations: 100,
            ..Default::default()
        };
        let fit = register(&src, &dst, &params).unwrap();
        assert!(pose_error(&fit.dst_from_src, &want) < 1e-3, "{:?}", fit.dst_from_src);
        assert_eq!(fit.dst_from_src[(2, 2)], 1.0);
        assert_eq!((fit.dst_from_src[(0, 2)], fit.dst_from_src[(2, 0)]), (0.0, 0.0));
        // A tilt it cannot represent leaves a residual that point-to-point removes.
        let tilted = pose(0.1, [1.0, 0.0, 0.0], [0.0; 3]);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| transform_point_f32(&tilted, p)).collect();
        let yaw_only = register(&src, &dst, &params).unwrap();
        let full = register(&src, &dst, &IcpParams { mode: IcpMode::PointToPoint, ..params }).unwrap();
        assert!(full.rmse < 0.5 * yaw_only.rmse, "{} vs {}", full.rmse, yaw_only.rmse);
    }

    #[test]
    fn too_few_correspondences_carry_the_last_pose() {
        let dst = box_surface(500, 4);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] + 5.0, p[1], p[2]]).collect();
        let mut initial = Matrix4::identity();
        initial[(1, 3)] = 0.25;
        let err = register(&src, &dst, &IcpParams { initial, ..Default::default() }).unwrap_err();
        match err {
            CloudError::TooFewCorrespondences { iteration: 0, found: 0, needed: 3, dst_from_src } => {
                assert_eq!(*dst_from_src, initial)
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn modes_parse_from_snake_and_kebab_case() {
        let cases: [(&[&str], IcpMode); 4] = [
            (&["point_to_point", "point-to-point"], IcpMode::PointToPoint),
            (&["point_to_plane", "point-to-plane"], IcpMode::PointToPlane),
            (&["translation"], IcpMode::Translation),
            (&["translation_yaw", "translation-yaw"], IcpMode::TranslationYaw),
        ];
        for (names, mode) in cases {
            for name in names {
                assert_eq!(name.parse::<IcpMode>().unwrap(), mode);
            }
        }
        assert!(IcpMode::PointToPlane.needs_normals() && !IcpMode::PointToPoint.needs_normals());
        let err = "nope".parse::<IcpMode>().unwrap_err();
        assert!(matches!(err, CloudError::Core(CoreError::InvalidParameter { .. })), "{err}");
        assert!(err.to_string().contains("icp mode") && err.to_string().contains("'nope'"), "{err}");
    }

    #[test]
    fn bad_parameters_are_errors() {
        let dst = box_surface(100, 5);
        let base = IcpParams::default();
        assert!(register(&dst, &dst, &IcpParams { max_correspondence_distance: 0.0, ..base }).is_err());
        assert!(register(&dst, &dst, &IcpParams { max_correspondence_distance: -1.0, ..base }).is_err());
        assert!(register(&dst, &dst, &IcpParams { max_iterations: 0, ..base }).is_err());
        assert!(register(&dst, &dst, &IcpParams { relative_rmse: f64::NAN, ..base }).is_err());
        assert!(register(&dst, &dst, &IcpParams { absolute_rmse: -1e-3, ..base }).is_err());
        assert!(register(&dst, &dst, &IcpParams { absolute_fitness: f64::INFINITY, ..base }).is_err());
        assert!(register(&[], &dst, &base).is_err());
        assert!(register(&[[f32::NAN; 3]], &dst, &base).is_err());
        let target = IcpTarget::new(&dst).unwrap();
        assert!(target.align(&dst, &IcpParams { mode: IcpMode::PointToPlane, ..base }).is_err());
        assert!(IcpTarget::with_normals(&dst, vec![[0.0, 0.0, 1.0]; 3]).is_err());
    }

    #[test]
    fn a_flat_target_is_degenerate_for_point_to_plane() {
        let dst: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.05, (i / 20) as f32 * 0.05, 0.0]).collect();
        let target = IcpTarget::with_normals(&dst, vec![[0.0, 0.0, 1.0]; 400]).unwrap();
        let params = IcpParams { mode: IcpMode::PointToPlane, max_correspondence_distance: 0.2, ..Default::default() };
        assert!(matches!(target.align(&dst, &params), Err(CloudError::Core(CoreError::Degenerate { .. }))));
    }
}
