//! Surface normals by k-nearest-neighbour plane fits, and a per-point scale.
//!
//! The normal of a point is the eigenvector of the smallest eigenvalue of the
//! covariance of its `k` nearest neighbours (the point itself included),
//! computed in `f64`, then flipped to face a viewpoint. The scale of a point
//! is the mean distance to its two nearest other points, a local sampling
//! density used e.g. for splat radii and outlier thresholds.
//!
//! ```
//! use parse3d_cloud::normals::{NormalParams, estimate_normals};
//! // A small grid on the plane z = 1, seen from the origin.
//! let pts: Vec<[f32; 3]> = (0..100).map(|i| [(i % 10) as f32, (i / 10) as f32, 1.0]).collect();
//! let est = estimate_normals(&pts, &NormalParams::default()).unwrap();
//! assert!((est.normals[55][2] + 1.0).abs() < 1e-6); // faces the origin: -z
//! assert!((est.scales[55] - 1.0).abs() < 1e-6);
//! ```

use rayon::prelude::*;

use crate::error::{CloudError, check_cloud};
use crate::kdtree::KdTree;
use crate::linalg::{Moments, smallest_eigenvector};

/// Parameters of [`estimate_normals`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalParams {
    /// Neighbours per plane fit, the point itself included (at least 3; default 6).
    pub k: usize,
    /// Normals are flipped to point toward this position (default: the origin,
    /// the sensor centre in parse3d's frames).
    pub viewpoint: [f32; 3],
}

impl Default for NormalParams {
    fn default() -> Self {
        Self { k: 6, viewpoint: [0.0; 3] }
    }
}

/// Normals and scales of a cloud, one per point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointNormals {
    /// Unit normals, oriented toward the viewpoint.
    pub normals: Vec<[f32; 3]>,
    /// Mean distance to the two nearest other points.
    pub scales: Vec<f32>,
}

/// Estimates a normal and a scale for every point (see the module docs).
///
/// Needs at least 3 finite points and `3 <= k <= points.len()`.
///
/// # Errors
/// [`CloudError::TooFewPoints`] for fewer than 3 points, [`CloudError::Core`] with
/// [`NonFinite`](parse3d_core::CoreError::NonFinite) for a non-finite point, and
/// [`CloudError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for
/// `k` outside `3..=points.len()` or a non-finite viewpoint.
pub fn estimate_normals(points: &[[f32; 3]], params: &NormalParams) -> Result<PointNormals, CloudError> {
    check_cloud("normal estimation points", points, 3)?;
    let tree = KdTree::new(points)?;
    estimate_normals_with_tree(points, &tree, params)
}

/// Like [`estimate_normals`], reusing a tree already built over `points`.
///
/// # Errors
/// Those of [`estimate_normals`], and [`CloudError::SizeMismatch`] when the tree was not built over
/// `points`.
pub fn estimate_normals_with_tree(
    points: &[[f32; 3]],
    tree: &KdTree,
    params: &NormalParams,
) -> Result<PointNormals, CloudError> {
    check_cloud("normal estimation points", points, 3)?;
    if tree.len() != points.len() {
        return Err(CloudError::SizeMismatch {
            what: "normal estimation kd-tree".into(),
            expected: format!("a tree over the {} points", points.len()),
            found: format!("a tree over {} points", tree.len()),
        });
    }
    if params.k < 3 || params.k > points.len() {
        return Err(CloudError::invalid(
            "normal estimation k",
            format!("expected 3..={} (the number of points), found {}", points.len(), params.k),
        ));
    }
    if !params.viewpoint.iter().all(|v| v.is_finite()) {
        return Err(CloudError::invalid("normal estimation viewpoint", "expected finite coordinates"));
    }
    let k = params.k;
    let vp = params.viewpoint;
    // The queries run in the tree's order (neighbouring queries share the nodes and points they visit, which stay
    // in cache), and the results go back to input order at the end.
    let order = tree.ids_in_tree_order();
    let mut normals_t = vec![[0f32; 3]; points.len()];
    let mut scales_t = vec![0f32; points.len()];
    normals_t.par_iter_mut().zip(scales_t.par_iter_mut()).zip(order.par_iter()).with_min_len(256).for_each_init(
        || Vec::with_capacity(k + 1),
        |buf, ((normal, scale), &id)| {
            let p = &points[id as usize];
            tree.knn_into(*p, k, buf);
            let mut m = Moments::default();
            for &(_, i) in buf.iter() {
                // Relative to the query point, so that far-from-origin clouds keep their precision.
                let q = &points[i as usize];
                m.add(&[q[0] - p[0], q[1] - p[1], q[2] - p[2]]);
            }
            let (n, _) = smallest_eigenvector(&m.covariance());
            let to_view = [vp[0] - p[0], vp[1] - p[1], vp[2] - p[2]];
            let dot = n[0] * to_view[0] as f64 + n[1] * to_view[1] as f64 + n[2] * to_view[2] as f64;
            let s = if dot < 0.0 { -1.0 } else { 1.0 };
            *normal = [(s * n[0]) as f32, (s * n[1]) as f32, (s * n[2]) as f32];
            *scale = 0.5 * (buf[1].0.sqrt() + buf[2].0.sqrt());
        },
    );
    let mut normals = vec![[0f32; 3]; points.len()];
    let mut scales = vec![0f32; points.len()];
    for ((&id, n), s) in order.iter().zip(normals_t).zip(scales_t) {
        normals[id as usize] = n;
        scales[id as usize] = s;
    }
    Ok(PointNormals { normals, scales })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parse3d_core::CoreError;

    fn sphere(n: usize, r: f32, seed: u64) -> Vec<[f32; 3]> {
        parse3d_core::testdata::sphere_points(n, [0.0; 3], r, seed)
    }

    #[test]
    fn sphere_normals_are_radial_and_face_the_centre() {
        let pts = sphere(20_000, 2.0, 5);
        let est = estimate_normals(&pts, &NormalParams { k: 10, viewpoint: [0.0; 3] }).unwrap();
        for (p, n) in pts.iter().zip(&est.normals) {
            let cos = -(p[0] * n[0] + p[1] * n[1] + p[2] * n[2]) / 2.0;
            assert!(cos > 0.98, "normal {n:?} at {p:?}");
        }
        // Mean spacing of 20k points on a sphere of area 16π is about sqrt(16π/20k) ≈ 0.05.
        let mean_scale = est.scales.iter().sum::<f32>() / est.scales.len() as f32;
        assert!(mean_scale > 0.01 && mean_scale < 0.06, "{mean_scale}");
    }

    #[test]
    fn viewpoint_flips_the_orientation() {
        let pts: Vec<[f32; 3]> = (0..64).map(|i| [(i % 8) as f32 * 0.1, (i / 8) as f32 * 0.1, 0.0]).collect();
        let up = estimate_normals(&pts, &NormalParams { k: 6, viewpoint: [0.3, 0.3, 5.0] }).unwrap();
        let down = estimate_normals(&pts, &NormalParams { k: 6, viewpoint: [0.3, 0.3, -5.0] }).unwrap();
        assert!(up.normals.iter().all(|n| (n[2] - 1.0).abs() < 1e-6));
        assert!(down.normals.iter().all(|n| (n[2] + 1.0).abs() < 1e-6));
    }

    #[test]
    fn bad_input_is_an_error() {
        let pts = sphere(10, 1.0, 1);
        assert!(estimate_normals(&pts[..2], &NormalParams::default()).is_err());
        assert!(estimate_normals(&pts, &NormalParams { k: 2, ..Default::default() }).is_err());
        assert!(estimate_normals(&pts, &NormalParams { k: 11, ..Default::default() }).is_err());
        let vp = NormalParams { viewpoint: [f32::NAN, 0.0, 0.0], ..Default::default() };
        assert!(estimate_normals(&pts, &vp).is_err());
        let mut bad = pts.clone();
        bad[4][1] = f32::NAN;
        assert!(matches!(
            estimate_normals(&bad, &NormalParams::default()),
            Err(CloudError::Core(CoreError::NonFinite { index: 4, .. }))
        ));
    }
}
