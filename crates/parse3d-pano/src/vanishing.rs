//! Three orthogonal (Manhattan) vanishing directions from great-circle line
//! segments.
//!
//! A line of the scene pointing along direction `d` projects on the sphere
//! to a great circle through `±d`, so the segment's circle normal `n`
//! satisfies `n · d = 0`. [`manhattan_directions`] finds the orthonormal
//! triple that most segments agree with:
//!
//! 1. **Hypotheses** (seeded, hence deterministic): two length-weighted random
//!    segments give a first direction `d1 = n_i × n_j`; a third segment not
//!    through `d1` gives `d2 = n_k × d1` (on its circle and orthogonal to
//!    `d1`), and `d3 = d1 × d2`.
//! 2. **Voting**: each hypothesis scores `Σ w_i · max_k (1 − (n_i·d_k / s)²)₊`
//!    with `s = sin(inlier_angle_rad)`; the best one wins.
//! 3. **Refinement**: Gauss–Newton on the rotation (f64; residuals `n_i · d_k`
//!    of the inliers, each assigned to its nearest direction, weighted by
//!    `w_i²` (inverse variance: a fitted normal's error falls as 1/length)
//!    and Tukey's biweight), which keeps the triple exactly orthonormal.
//!
//! The vertical is the direction closest to the input's nominal up (`+z`, the
//! direction the top row of the panorama points to; `CONVENTIONS.md`,
//! "Panorama (equirectangular) frame"), returned first and with `z > 0`.
//!
//! ```
//! use parse3d_pano::lines::LineSegment;
//! use parse3d_pano::vanishing::{manhattan_directions, VanishingParams};
//! // Segments of a perfectly aligned box: lines along x, y and z seen from inside.
//! let mut segs = Vec::new();
//! for k in 0..40 {
//!     let t = k as f64 * 0.37;
//!     let (c, s) = (t.cos(), t.sin());
//!     // A vertical line at azimuth t, a line along x and one along y.
//!     let p = [2.0 * c, 2.0 * s, 0.3];
//!     for d in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
//!         let a = [p[0] - 0.2 * d[0], p[1] - 0.2 * d[1], p[2] - 0.2 * d[2]];
//!         let b = [p[0] + 0.2 * d[0], p[1] + 0.2 * d[1], p[2] + 0.2 * d[2]];
//!         segs.extend(LineSegment::from_rays(a, b));
//!     }
//! }
//! let frame = manhattan_directions(&segs, &VanishingParams::default()).unwrap();
//! assert!(frame.directions[0][2] > 0.9999);
//! ```

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::PanoError;
use crate::lines::LineSegment;
use parse3d_core::CoreError;

/// Parameters of [`manhattan_directions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VanishingParams {
    /// Number of random hypotheses voted on.
    pub hypotheses: usize,
    /// A segment supports a direction when its great circle passes within
    /// this angle of it, radians.
    pub inlier_angle_rad: f64,
    /// Gauss–Newton iterations of the refinement.
    pub refine_iterations: usize,
    /// Seed of the hypothesis generator (same seed, same result).
    pub seed: u64,
    /// At least two of the three directions need this many supporting
    /// segments, or the search fails with
    /// [`PanoError::NoVanishingDirections`].
    pub min_inliers: usize,
}

impl Default for VanishingParams {
    fn default() -> Self {
        Self {
            hypotheses: 2000,
            inlier_angle_rad: 2.0_f64.to_radians(),
            refine_iterations: 10,
            seed: 0x005e_ed0f_a11a,
            min_inliers: 8,
        }
    }
}

impl VanishingParams {
    /// Checks the ranges: at least one hypothesis, an inlier angle in
    /// (0°, 30°], at least two required inliers.
    ///
    /// # Errors
    /// [`PanoError::Core`] with [`CoreError::InvalidParameter`] naming the first
    /// parameter out of range.
    pub fn validate(&self) -> Result<(), PanoError> {
        if self.hypotheses == 0 {
            return Err(CoreError::invalid("vanishing hypotheses", "must be at least 1, got 0").into());
        }
        if !(self.inlier_angle_rad.is_finite() && self.inlier_angle_rad > 0.0 && self.inlier_angle_rad <= 0.53) {
            return Err(CoreError::invalid(
                "vanishing inlier angle",
                format!("must lie in (0°, 30°], got {}°", self.inlier_angle_rad.to_degrees()),
            )
            .into());
        }
        if self.min_inliers < 2 {
            return Err(CoreError::invalid(
                "vanishing min_inliers",
                format!("must be at least 2, got {}", self.min_inliers),
            )
            .into());
        }
        Ok(())
    }
}

/// Three orthonormal Manhattan directions in the frame of the segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManhattanFrame {
    /// Unit directions: the vertical first (with `z > 0`), then the two
    /// horizontal ones; right-handed (`d0 · (d1 × d2) = +1`).
    pub directions: [[f64; 3]; 3],
    /// Number of segments supporting each direction.
    pub inliers: [usize; 3],
    /// Root-mean-square angular residual of the inliers after refinement, radians.
    pub rms_residual_rad: f64,
}

/// Segments per chunk in the parallel, order-preserving reductions (fixed so
/// that results do not depend on thread scheduling).
const CHUNK: usize = 256;

/// Finds the three Manhattan directions most segments agree with; see the
/// module docs for the method.
///
/// # Errors
/// [`PanoError::NoVanishingDirections`] when there are too few segments or
/// fewer than two directions gather `params.min_inliers` of them (flat, dark
/// or featureless panoramas: check the image, or skip alignment), and
/// [`PanoError::Core`] with [`CoreError::InvalidParameter`] for `params` out of
/// range ([`VanishingParams::validate`]) or a segment with a non-finite or
/// non-unit normal or a negative weight.
pub fn manhattan_directions(segments: &[LineSegment], params: &VanishingParams) -> Result<ManhattanFrame, PanoError> {
    params.validate()?;
    for (i, s) in segments.iter().enumerate() {
        if !s.is_valid() {
            return Err(CoreError::invalid(
                "line segments",
                format!("segment {i} has a non-finite or non-unit normal, or a negative weight"),
            )
            .into());
        }
    }
    if segments.len() < 2 * params.min_inliers {
        return Err(PanoError::NoVanishingDirections(format!(
            "{} line segments found, at least {} needed",
            segments.len(),
            2 * params.min_inliers
        )));
    }
    let normals: Vec<Vector3<f64>> = segments.iter().map(|s| Vector3::from(s.normal)).collect();
    let weights: Vec<f64> = segments.iter().map(|s| s.weight).collect();
    let total: f64 = weights.iter().sum();
    if total <= 0.0 {
        return Err(PanoError::NoVanishingDirections("all line segments have zero weight".into()));
    }

    let hyps = hypotheses(&normals, &weights, params);
    if hyps.is_empty() {
        return Err(PanoError::NoVanishingDirections("all line segments lie on one great circle".into()));
    }
    let s = params.inlier_angle_rad.sin();
    let best = hyps
        .par_iter()
        .enumerate()
        .map(|(i, r)| (score(r, &normals, &weights, s), i))
        .reduce(|| (f64::NEG_INFINITY, usize::MAX), |a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a });
    let hyp = hyps[best.1];
    // Refine with a shrinking threshold: start wide to pull in the inliers of
    // a coarse hypothesis, end at the requested angle. The wide early steps
    // can also pull in clutter near the bands and drift off; when the result
    // keeps less than `KEPT_SUPPORT` of the hypothesis' inlier weight at the
    // requested angle, refine at that angle only instead, and fall back to the
    // hypothesis itself when that loses its support too.
    const KEPT_SUPPORT: f64 = 0.8;
    let support = inlier_weight(&hyp, &normals, &weights, s);
    let mut rot = refine_frame(hyp, &normals, &weights, params, true);
    if inlier_weight(&rot, &normals, &weights, s) < KEPT_SUPPORT * support {
        let narrow = refine_frame(hyp, &normals, &weights, params, false);
        rot = if inlier_weight(&narrow, &normals, &weights, s) >= KEPT_SUPPORT * support { narrow } else { hyp };
    }

    let dirs: [Vector3<f64>; 3] =
        [rot.matrix().row(0).transpose(), rot.matrix().row(1).transpose(), rot.matrix().row(2).transpose()];
    let mut inliers = [0usize; 3];
    let mut sq = 0.0;
    for n in &normals {
        let (k, a) = nearest(&dirs, n);
        if a < s {
            inliers[k] += 1;
            sq += a.asin().powi(2);
        }
    }
    let count: usize = inliers.iter().sum();
    if inliers.iter().filter(|&&c| c >= params.min_inliers).count() < 2 {
        return Err(PanoError::NoVanishingDirections(format!(
            "the best orthogonal triple is supported by {} / {} / {} segments, at least two directions need {}",
            inliers[0], inliers[1], inliers[2], params.min_inliers
        )));
    }
    // Vertical first: the direction closest to the nominal up (+z), pointing up.
    let v = (0..3).max_by(|&a, &b| dirs[a].z.abs().total_cmp(&dirs[b].z.abs())).unwrap_or(0);
    let (h1, h2) = ((v + 1) % 3, (v + 2) % 3);
    let up = if dirs[v].z >= 0.0 { dirs[v] } else { -dirs[v] };
    let a = dirs[h1];
    let b = up.cross(&a);
    Ok(ManhattanFrame {
        directions: [up.into(), a.into(), b.into()],
        inliers: [inliers[v], inliers[h1], inliers[h2]],
        rms_residual_rad: if count > 0 { (sq / count as f64).sqrt() } else { 0.0 },
    })
}

/// Gauss-Newton refinement of the frame `rot` over `params.refine_iterations`
/// steps, at the requested inlier angle, or (`widen`) from three times it
/// down to it.
fn refine_frame(
    mut rot: Rotation3<f64>,
    normals: &[Vector3<f64>],
    weights: &[f64],
    params: &VanishingParams,
    widen: bool,
) -> Rotation3<f64> {
    for it in 0..params.refine_iterations {
        let factor = if widen { 1.0 + 2.0 * (1.0 - it as f64 / params.refine_iterations.max(1) as f64) } else { 1.0 };
        let thr = (params.inlier_angle_rad * factor).min(0.6).sin();
        match gauss_newton_step(&rot, normals, weights, thr) {
            Some(step) => {
                rot *= step.inverse();
                if step.angle() < 1e-10 {
                    break;
                }
            }
            None => break,
        }
    }
    rot
}

/// The direction (index) whose great-circle residual `|n · d|` is smallest.
#[inline]
fn nearest(dirs: &[Vector3<f64>; 3], n: &Vector3<f64>) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (k, d) in dirs.iter().enumerate() {
        let a = n.dot(d).abs();
        if a < best.1 {
            best = (k, a);
        }
    }
    best
}

/// Seeded hypotheses as rotations whose rows are the three directions.
fn hypotheses(normals: &[Vector3<f64>], weights: &[f64], params: &VanishingParams) -> Vec<Rotation3<f64>> {
    let mut cumulative = Vec::with_capacity(weights.len());
    let mut acc = 0.0;
    for w in weights {
        acc += w;
        cumulative.push(acc);
    }
    let pick = |rng: &mut Pcg64Mcg| -> usize {
        let t = rng.random::<f64>() * acc;
        cumulative.partition_point(|&c| c <= t).min(normals.len() - 1)
    };
    let mut rng = Pcg64Mcg::seed_from_u64(params.seed);
    let mut out = Vec::with_capacity(params.hypotheses);
    // Sine of the smallest angle between two circles (or a circle and a
    // direction) that still defines a stable intersection.
    let min_sin = 3.0_f64.to_radians().sin();
    let mut tries = 0;
    while out.len() < params.hypotheses && tries < 20 * params.hypotheses {
        tries += 1;
        let (i, j) = (pick(&mut rng), pick(&mut rng));
        let d1 = normals[i].cross(&normals[j]);
        if d1.norm() < min_sin {
            continue;
        }
        let d1 = d1.normalize();
        let k = pick(&mut rng);
        let d2 = normals[k].cross(&d1);
        let c = d2.norm();
        // c ≈ 0: circle k is the equator of d1, any point of it would do.
        // n_k · d1 ≈ 0: circle k passes through d1 and says nothing of d2.
        if c < min_sin || normals[k].dot(&d1).abs() < min_sin {
            continue;
        }
        let d2 = d2 / c;
        let d3 = d1.cross(&d2);
        let m = Matrix3::from_rows(&[d1.transpose(), d2.transpose(), d3.transpose()]);
        out.push(Rotation3::from_matrix_unchecked(m));
    }
    out
}

/// The total weight of the segments within `s` (a sine) of one of the
/// frame's three great-circle bands.
fn inlier_weight(rot: &Rotation3<f64>, normals: &[Vector3<f64>], weights: &[f64], s: f64) -> f64 {
    let m = rot.matrix();
    let dirs = [m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose()];
    normals.iter().zip(weights).filter(|(n, _)| nearest(&dirs, n).1 < s).map(|(_, w)| w).sum()
}

/// The truncated-quadratic vote of all segments for a hypothesis.
fn score(rot: &Rotation3<f64>, normals: &[Vector3<f64>], weights: &[f64], s: f64) -> f64 {
    let m = rot.matrix();
    let dirs = [m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose()];
    let inv = 1.0 / (s * s);
    let mut total = 0.0;
    for (n, w) in normals.iter().zip(weights) {
        let a = n.dot(&dirs[0]).abs().min(n.dot(&dirs[1]).abs()).min(n.dot(&dirs[2]).abs());
        if a < s {
            total += w * (1.0 - a * a * inv);
        }
    }
    total
}

/// One Tukey-weighted Gauss–Newton step: the left rotation `exp(ω)` that
/// reduces `Σ w ρ(n · d_k)` over the inliers within `thr` (a sine).
fn gauss_newton_step(
    rot: &Rotation3<f64>,
    normals: &[Vector3<f64>],
    weights: &[f64],
    thr: f64,
) -> Option<Rotation3<f64>> {
    let m = rot.matrix();
    let dirs = [m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose()];
    let inv = 1.0 / (thr * thr);
    let parts: Vec<(Matrix3<f64>, Vector3<f64>, usize)> = normals
        .par_chunks(CHUNK)
        .zip(weights.par_chunks(CHUNK))
        .map(|(ns, ws)| {
            let mut h = Matrix3::zeros();
            let mut g = Vector3::zeros();
            let mut count = 0;
            for (n, w) in ns.iter().zip(ws) {
                let (k, _) = nearest(&dirs, n);
                let r = n.dot(&dirs[k]);
                if r.abs() >= thr {
                    continue;
                }
                // The error of a circle normal fitted to a segment falls as
                // 1/length, so the inverse variance of r grows as weight².
                let t = 1.0 - r * r * inv;
                let wt = w * w * t * t;
                // d(n · exp(ω) d)/dω at ω = 0 is (d × n).
                let j = dirs[k].cross(n);
                h += wt * j * j.transpose();
                g += wt * r * j;
                count += 1;
            }
            (h, g, count)
        })
        .collect();
    let (mut h, mut g, mut count) = (Matrix3::zeros(), Vector3::zeros(), 0);
    for (ph, pg, pc) in parts {
        h += ph;
        g += pg;
        count += pc;
    }
    if count < 3 {
        return None;
    }
    // Levenberg damping keeps the step defined when one axis is unconstrained.
    let damp = 1e-9 * h.trace().max(1e-300);
    let hd = h + Matrix3::identity() * damp;
    let omega = hd.lu().solve(&(-g))?;
    if !omega.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(Rotation3::new(omega))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Segments of lines along the columns of `rot`, seen from the origin,
    /// plus `clutter` short segments in random directions.
    fn box_segments(rot: &Rotation3<f64>, n: usize, clutter: usize, seed: u64) -> Vec<LineSegment> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut out = Vec::new();
        for _ in 0..n {
            for axis in 0..3 {
                let mut p =
                    Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-1.5..1.5));
                if p.norm() < 0.5 {
                    p += Vector3::new(1.0, 1.0, 0.0);
                }
                let d = rot * Vector3::ith(axis, 1.0);
                let p = rot * p;
                let a = p - 0.3 * d;
                let b = p + 0.3 * d;
                out.extend(LineSegment::from_rays(a.into(), b.into()));
            }
        }
        for _ in 0..clutter {
            // Arcs in random directions, about as long as the true ones: a
            // step of at most 0.1 seen from 1 away spans ≤ ~10°.
            // (From near the origin the same step would span a long arc,
            // weighted far above every true segment.)
            let mut a: Vector3<f64> =
                Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let step =
                Vector3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
            a /= a.norm().max(1e-9);
            let b = a + step;
            out.extend(LineSegment::from_rays(a.into(), b.into()));
        }
        out
    }

    fn angle(a: [f64; 3], b: Vector3<f64>) -> f64 {
        Vector3::from(a).dot(&b).abs().min(1.0).acos()
    }

    #[test]
    fn recovers_a_tilted_frame_among_clutter() {
        let rot = Rotation3::from_euler_angles(0.2, -0.15, 0.7);
        let segs = box_segments(&rot, 60, 80, 1);
        let f = manhattan_directions(&segs, &VanishingParams::default()).unwrap();
        let up = rot * Vector3::z();
        // Clutter inside the inlier band biases the fit slightly.
        let tol = 0.1f64.to_radians();
        assert!(angle(f.directions[0], up) < tol, "{:?} vs {up:?}", f.directions[0]);
        assert!(f.directions[0][2] > 0.0);
        for h in [rot * Vector3::x(), rot * Vector3::y()] {
            let best = angle(f.directions[1], h).min(angle(f.directions[2], h));
            assert!(best < tol);
        }
        assert!(f.inliers.iter().all(|&c| c >= 60));
    }

    #[test]
    fn exact_segments_give_the_exact_frame() {
        let rot = Rotation3::from_euler_angles(-0.3, 0.2, -1.2);
        let segs = box_segments(&rot, 20, 0, 4);
        let f = manhattan_directions(&segs, &VanishingParams::default()).unwrap();
        assert!(angle(f.directions[0], rot * Vector3::z()) < 1e-9);
        assert!(f.rms_residual_rad < 1e-9);
    }

    #[test]
    fn is_deterministic_and_right_handed() {
        let rot = Rotation3::from_euler_angles(-0.1, 0.05, 2.0);
        let segs = box_segments(&rot, 30, 40, 2);
        let p = VanishingParams::default();
        let a = manhattan_directions(&segs, &p).unwrap();
        let b = manhattan_directions(&segs, &p).unwrap();
        assert_eq!(a, b);
        let [d0, d1, d2] = a.directions.map(Vector3::from);
        assert!((d0.dot(&d1.cross(&d2)) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_or_degenerate_segments_fail() {
        let p = VanishingParams::default();
        assert!(matches!(manhattan_directions(&[], &p), Err(PanoError::NoVanishingDirections(_))));
        // Many segments of one great circle only.
        let segs: Vec<LineSegment> = (0..50)
            .filter_map(|k| {
                let t = k as f64 * 0.1;
                LineSegment::from_rays([t.cos(), t.sin(), 0.0], [(t + 0.05).cos(), (t + 0.05).sin(), 0.0])
            })
            .collect();
        assert!(matches!(manhattan_directions(&segs, &p), Err(PanoError::NoVanishingDirections(_))));
    }

    #[test]
    fn bad_params_and_segments_are_rejected() {
        let segs = box_segments(&Rotation3::identity(), 10, 0, 3);
        let p = VanishingParams { inlier_angle_rad: f64::NAN, ..Default::default() };
        assert!(matches!(manhattan_directions(&segs, &p), Err(PanoError::Core(_))));
        let p = VanishingParams { hypotheses: 0, ..Default::default() };
        assert!(manhattan_directions(&segs, &p).is_err());
        let mut bad = segs.clone();
        bad[0].normal = [f64::NAN, 0.0, 0.0];
        assert!(matches!(manhattan_directions(&bad, &VanishingParams::default()), Err(PanoError::Core(_))));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn recovers_any_tilt_up_to_30_degrees(rx in -0.5f64..0.5, ry in -0.5f64..0.5, yaw in -3.1f64..3.1, seed in 0u64..1000) {
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
            let tilt = Rotation3::from_euler_angles(rx * 0.7, ry * 0.7, 0.0);
            let rot = tilt * rot;
            let segs = box_segments(&rot, 25, 30, seed);
            let f = manhattan_directions(&segs, &VanishingParams::default()).unwrap();
            // Random clutter arcs inside the inlier bands bias the fit a little.
            prop_assert!(angle(f.directions[0], rot * Vector3::z()) < 0.5f64.to_radians(), "{}", angle(f.directions[0], rot * Vector3::z()).to_degrees());
            prop_assert!(f.directions[0][2] > 0.0);
        }
    }
}
