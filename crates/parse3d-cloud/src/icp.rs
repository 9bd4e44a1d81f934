//! Iterative closest point registration: point-to-point (closed-form
//! Umeyama/Kabsch update by SVD), point-to-plane (linearised 6x6 normal
//! equations) and translation only.
//!
//! Each iteration transforms the source by the current pose, pairs every
//! source point with its nearest target point (a correspondence when closer
//! than `max_correspondence_distance`), and solves for the pose update that
//! minimises the error of those pairs. It stops after `max_iterations`, or
//! when both the fitness (fraction of source points with a correspondence)
//! and the inlier RMSE change by less than their relative tolerances between
//! two iterations. The returned fitness and RMSE are those of the final pose.
//!
//! The result is `dst_from_src`: `p_dst = dst_from_src · p_src` (see
//! CONVENTIONS.md, "Transforms").
//!
//! ```
//! use parse3d_cloud::icp::{IcpParams, icp};
//! let dst: Vec<[f32; 3]> = (0..1000)
//!     .map(|i| [(i % 10) as f32 * 0.1, ((i / 10) % 10) as f32 * 0.1, (i / 100) as f32 * 0.1])
//!     .collect();
//! let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] - 0.02, p[1] + 0.01, p[2]]).collect();
//! let fit = icp(&src, &dst, &IcpParams { max_correspondence_distance: 0.05, ..Default::default() }).unwrap();
//! assert!((fit.dst_from_src[0][3] - 0.02).abs() < 1e-4);
//! assert!(fit.rmse < 1e-4);
//! ```

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use rayon::prelude::*;

use crate::error::{CloudError, Pose, check_cloud, check_positive};
use crate::kdtree::KdTree;
use crate::linalg::{IDENTITY, compose, pose_from, transform_point};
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
}

impl IcpMode {
    /// The fewest correspondences from which this mode's update is determined.
    pub fn min_correspondences(self) -> usize {
        match self {
            Self::PointToPoint => 3,
            Self::PointToPlane => 6,
            Self::Translation => 1,
        }
    }
}

/// Parameters of [`icp`] and [`IcpTarget::align`].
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
    pub relative_rmse: f64,
    /// The starting pose `dst_from_src` (default identity).
    pub initial: Pose,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            mode: IcpMode::PointToPoint,
            max_correspondence_distance: 0.05,
            max_iterations: 30,
            relative_fitness: 1e-6,
            relative_rmse: 1e-6,
            initial: IDENTITY,
        }
    }
}

/// The outcome of a registration.
#[derive(Debug, Clone, PartialEq)]
pub struct IcpResult {
    /// The estimated pose, `p_dst = dst_from_src · p_src`.
    pub dst_from_src: Pose,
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
    points: &'a [[f32; 3]],
    tree: KdTree,
    normals: Option<Vec<[f32; 3]>>,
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

impl<'a> IcpTarget<'a> {
    /// A target without normals, for point-to-point and translation ICP
    /// (see [`IcpTarget::with_normals`] and
    /// [`IcpTarget::with_estimated_normals`] for point-to-plane).
    pub fn new(points: &'a [[f32; 3]]) -> Result<Self, CloudError> {
        check_cloud("icp target (dst)", points, 1)?;
        Ok(Self { points, tree: KdTree::new(points)?, normals: None })
    }

    /// A target with the given unit normals (one per point), for point-to-plane ICP.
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
        t.normals = Some(normals);
        Ok(t)
    }

    /// A target whose normals are estimated by [`crate::normals`] with the given parameters.
    pub fn with_estimated_normals(points: &'a [[f32; 3]], params: &NormalParams) -> Result<Self, CloudError> {
        let mut t = Self::new(points)?;
        t.normals = Some(estimate_normals_with_tree(points, &t.tree, params)?.normals);
        Ok(t)
    }

    /// Whether this target carries normals (needed for point-to-plane).
    pub fn has_normals(&self) -> bool {
        self.normals.is_some()
    }

    fn accumulate(&self, src: &[[f32; 3]], pose: &Pose, max_d2: f32, mode: IcpMode) -> Accum {
        let normals = self.normals.as_deref();
        src.par_iter()
            .with_min_len(512)
            .fold(Accum::zero, |mut acc, p| {
                let q = transform_point(pose, p);
                let (j, d2) = self.tree.nearest(q);
                if d2 > max_d2 {
                    return acc;
                }
                let t = &self.points[j as usize];
                acc.count += 1;
                acc.sq_err += d2 as f64;
                let qs = [q[0] as f64, q[1] as f64, q[2] as f64];
                let ts = [t[0] as f64, t[1] as f64, t[2] as f64];
                match (mode, normals) {
                    (IcpMode::PointToPlane, Some(nr)) => {
                        let n = &nr[j as usize];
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
                acc
            })
            .reduce(Accum::zero, Accum::merge)
    }

    /// Aligns `src` to this target (see the module docs).
    ///
    /// Errors: invalid parameters, a non-finite or empty source,
    /// point-to-plane without target normals, and
    /// [`CloudError::TooFewCorrespondences`] (carrying the last good pose)
    /// when the correspondences run out.
    pub fn align(&self, src: &[[f32; 3]], params: &IcpParams) -> Result<IcpResult, CloudError> {
        check_cloud("icp source (src)", src, 1)?;
        check_positive("icp max correspondence distance", params.max_correspondence_distance as f64)?;
        if params.max_iterations == 0 {
            return Err(CloudError::invalid("icp max iterations", "expected at least 1, found 0"));
        }
        for (what, v) in
            [("icp relative fitness", params.relative_fitness), ("icp relative rmse", params.relative_rmse)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CloudError::invalid(what, format!("expected a finite value >= 0, found {v}")));
            }
        }
        if !params.initial.iter().flatten().all(|v| v.is_finite()) {
            return Err(CloudError::invalid("icp initial pose", "expected a 4x4 matrix of finite values"));
        }
        if params.mode == IcpMode::PointToPlane && self.normals.is_none() {
            return Err(CloudError::invalid(
                "icp target normals",
                "point-to-plane ICP needs target normals; build the target with normals",
            ));
        }
        let mode = params.mode;
        let needed = mode.min_correspondences();
        let max_d = params.max_correspondence_distance;
        let max_d2 = max_d * max_d;
        let n_src = src.len() as f64;
        let mut pose = params.initial;
        let mut acc = self.accumulate(src, &pose, max_d2, mode);
        let mut prev: Option<(f64, f64)> = None;
        let mut iterations = 0;
        while iterations < params.max_iterations {
            if acc.count < needed {
                return Err(CloudError::TooFewCorrespondences {
                    iteration: iterations,
                    found: acc.count,
                    needed,
                    dst_from_src: Box::new(pose),
                });
            }
            let fitness = acc.count as f64 / n_src;
            let rmse = (acc.sq_err / acc.count as f64).sqrt();
            if let Some((pf, pr)) = prev
                && (fitness - pf).abs() <= params.relative_fitness * pf
                && (rmse - pr).abs() <= params.relative_rmse * pr.max(f64::MIN_POSITIVE)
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
            pose = compose(&update, &pose);
            iterations += 1;
            acc = self.accumulate(src, &pose, max_d2, mode);
        }
        if acc.count < needed {
            return Err(CloudError::TooFewCorrespondences {
                iteration: iterations,
                found: acc.count,
                needed,
                dst_from_src: Box::new(pose),
            });
        }
        Ok(IcpResult {
            dst_from_src: pose,
            rmse: (acc.sq_err / acc.count as f64).sqrt(),
            fitness: acc.count as f64 / n_src,
            correspondences: acc.count,
            iterations,
        })
    }
}

/// The pose update (applied on the left) from one iteration's sums.
fn solve_update(acc: &Accum, mode: IcpMode) -> Option<Pose> {
    let n = acc.count as f64;
    let mu_s = Vector3::new(acc.sum_src[0] / n, acc.sum_src[1] / n, acc.sum_src[2] / n);
    let mu_d = Vector3::new(acc.sum_dst[0] / n, acc.sum_dst[1] / n, acc.sum_dst[2] / n);
    match mode {
        IcpMode::Translation => Some(pose_from(&Matrix3::identity(), &(mu_d - mu_s))),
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
            r.iter().all(|v| v.is_finite()).then(|| pose_from(&r, &t))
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
            Some(pose_from(r.matrix(), &Vector3::new(x[3], x[4], x[5])))
        }
    }
}

/// `pose · p` for every point, in parallel (e.g. to apply an ICP result).
pub fn transform_points(pose: &Pose, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
    points.par_iter().map(|p| transform_point(pose, p)).collect()
}

/// Aligns `src` to `dst` in one call: builds the target (estimating its
/// normals with the default [`NormalParams`] for point-to-plane) and runs
/// [`IcpTarget::align`].
pub fn icp(src: &[[f32; 3]], dst: &[[f32; 3]], params: &IcpParams) -> Result<IcpResult, CloudError> {
    let target = if params.mode == IcpMode::PointToPlane {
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

    fn rigid(angle: f64, axis: [f64; 3], t: [f64; 3]) -> Pose {
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
        pose_from(r.matrix(), &Vector3::from(t))
    }

    fn invert(p: &Pose) -> Pose {
        let r = Matrix3::new(p[0][0], p[0][1], p[0][2], p[1][0], p[1][1], p[1][2], p[2][0], p[2][1], p[2][2]);
        let t = Vector3::new(p[0][3], p[1][3], p[2][3]);
        pose_from(&r.transpose(), &(-(r.transpose() * t)))
    }

    fn pose_error(a: &Pose, b: &Pose) -> f64 {
        a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn both_rigid_modes_recover_a_known_transform() {
        let dst = box_surface(8000, 1);
        let dst_from_src = rigid(0.08, [0.3, -0.5, 1.0], [0.03, -0.02, 0.015]);
        let src_from_dst = invert(&dst_from_src);
        let src: Vec<[f32; 3]> = box_surface(6000, 2).iter().map(|p| transform_point(&src_from_dst, p)).collect();
        for mode in [IcpMode::PointToPoint, IcpMode::PointToPlane] {
            let params =
                IcpParams { mode, max_correspondence_distance: 0.2, max_iterations: 100, ..Default::default() };
            let fit = icp(&src, &dst, &params).unwrap();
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
        let fit = icp(&src, &dst, &params).unwrap();
        let want = rigid(0.0, [0.0, 0.0, 1.0], [-0.01, 0.02, -0.005]);
        assert!(pose_error(&fit.dst_from_src, &want) < 1e-4, "{:?}", fit.dst_from_src);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(fit.dst_from_src[i][j], if i == j { 1.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn too_few_correspondences_carry_the_last_pose() {
        let dst = box_surface(500, 4);
        let src: Vec<[f32; 3]> = dst.iter().map(|p| [p[0] + 5.0, p[1], p[2]]).collect();
        let mut initial = IDENTITY;
        initial[1][3] = 0.25;
        let err = icp(&src, &dst, &IcpParams { initial, ..Default::default() }).unwrap_err();
        match err {
            CloudError::TooFewCorrespondences { iteration: 0, found: 0, needed: 3, dst_from_src } => {
                assert_eq!(*dst_from_src, initial)
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let dst = box_surface(100, 5);
        let base = IcpParams::default();
        assert!(icp(&dst, &dst, &IcpParams { max_correspondence_distance: 0.0, ..base }).is_err());
        assert!(icp(&dst, &dst, &IcpParams { max_correspondence_distance: -1.0, ..base }).is_err());
        assert!(icp(&dst, &dst, &IcpParams { max_iterations: 0, ..base }).is_err());
        assert!(icp(&dst, &dst, &IcpParams { relative_rmse: f64::NAN, ..base }).is_err());
        assert!(icp(&[], &dst, &base).is_err());
        assert!(icp(&[[f32::NAN; 3]], &dst, &base).is_err());
        let target = IcpTarget::new(&dst).unwrap();
        assert!(target.align(&dst, &IcpParams { mode: IcpMode::PointToPlane, ..base }).is_err());
        assert!(IcpTarget::with_normals(&dst, vec![[0.0, 0.0, 1.0]; 3]).is_err());
    }

    #[test]
    fn a_flat_target_is_degenerate_for_point_to_plane() {
        let dst: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.05, (i / 20) as f32 * 0.05, 0.0]).collect();
        let target = IcpTarget::with_normals(&dst, vec![[0.0, 0.0, 1.0]; 400]).unwrap();
        let params = IcpParams { mode: IcpMode::PointToPlane, max_correspondence_distance: 0.2, ..Default::default() };
        assert!(matches!(target.align(&dst, &params), Err(CloudError::Degenerate { .. })));
    }
}
