//! Bringing a cloud to a protocol's point count, and the unit-box normalisation of 3D-LMNet's evaluation.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::error::{CloudError, check_cloud};

/// Exactly `n` points of `points` (non-empty, finite), deterministic for a given `seed`:
/// - as many points as `n`: the cloud as it is;
/// - more: farthest-point sampling, started from the point the seed picks; each next point is the one farthest
///   from those kept (ties to the lower index), so the kept points spread evenly over the cloud;
/// - fewer: every point once, then `n − len` more drawn uniformly with replacement by the seeded generator (the
///   padding PSGN-style evaluations use; duplicates add zero-distance pairs to nothing but themselves).
///
/// # Errors
/// [`CloudError::TooFewPoints`] for an empty cloud, [`CloudError::Core`] with
/// [`NonFinite`](parse3d_core::CoreError::NonFinite) for a NaN or infinite coordinate, and
/// [`CloudError::Core`] with [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for `n` of 0.
pub fn resample(what: &str, points: &[[f32; 3]], n: usize, seed: u64) -> Result<Vec<[f32; 3]>, CloudError> {
    check_cloud(what, points, 1)?;
    if n == 0 {
        return Err(CloudError::invalid("resampled point count", "expected at least 1 point, found 0"));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    if points.len() <= n {
        let mut out = points.to_vec();
        out.extend((points.len()..n).map(|_| points[rng.random_range(0..points.len())]));
        return Ok(out);
    }
    let first = rng.random_range(0..points.len());
    Ok(farthest_point_indices(points, n, first).into_iter().map(|i| points[i]).collect())
}

/// Squared distance in `f32`.
#[inline]
fn d2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Clouds up to this size are farthest-point sampled on the calling thread: a pass over them is far shorter than
/// handing it to the thread pool and waiting for it, once per sample (seconds on a loaded machine).
const FPS_SEQUENTIAL_MAX: usize = 1 << 18;
/// Points per parallel task of farthest-point sampling above [`FPS_SEQUENTIAL_MAX`].
const FPS_CHUNK: usize = 1 << 16;

/// The farther of two `(index, squared distance)` candidates; ties to the lower index, so the order of the
/// samples does not depend on the number of threads.
#[inline]
fn farther(a: (usize, f32), b: (usize, f32)) -> (usize, f32) {
    if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a }
}

/// Lowers each distance of `near` (of the points `pts`, the first at index `offset`) to the kept set by the new
/// sample `q`, and returns the farthest of them.
fn update_and_find_farthest(near: &mut [f32], pts: &[[f32; 3]], offset: usize, q: &[f32; 3]) -> (usize, f32) {
    let mut best = (usize::MAX, f32::NEG_INFINITY);
    for (i, (m, p)) in near.iter_mut().zip(pts).enumerate() {
        *m = m.min(d2(p, q));
        best = farther(best, (offset + i, *m));
    }
    best
}

/// The indices of `n < points.len()` farthest-point samples starting at `first`.
fn farthest_point_indices(points: &[[f32; 3]], n: usize, first: usize) -> Vec<usize> {
    farthest_point_indices_with(points, n, first, FPS_SEQUENTIAL_MAX)
}

/// [`farthest_point_indices`] on the calling thread when `points.len() <= sequential_max`, else in parallel.
pub(super) fn farthest_point_indices_with(
    points: &[[f32; 3]],
    n: usize,
    first: usize,
    sequential_max: usize,
) -> Vec<usize> {
    let mut nearest = vec![f32::INFINITY; points.len()];
    let mut kept = Vec::with_capacity(n);
    let mut next = first;
    loop {
        kept.push(next);
        if kept.len() == n {
            return kept;
        }
        let q = points[next];
        next = if points.len() <= sequential_max {
            update_and_find_farthest(&mut nearest, points, 0, &q).0
        } else {
            nearest
                .par_chunks_mut(FPS_CHUNK)
                .zip(points.par_chunks(FPS_CHUNK))
                .enumerate()
                .map(|(c, (near, pts))| update_and_find_farthest(near, pts, c * FPS_CHUNK, &q))
                .reduce(|| (usize::MAX, f32::NEG_INFINITY), farther)
                .0
        };
    }
}

/// A cloud normalised by [`normalise_unit_box`].
#[derive(Debug, Clone, PartialEq)]
pub struct UnitBoxCloud {
    /// The normalised points.
    pub points: Vec<[f32; 3]>,
    /// The centre of the input's bounding box.
    pub centre: [f64; 3],
    /// The largest side of the input's bounding box.
    pub side: f64,
}

/// `points` moved so the centre of their axis-aligned bounding box is the origin and scaled so the box's
/// largest side is 1 (3D-LMNet's `scale`; CONVENTIONS.md, "Viewer-centred object frame"), with the box centre
/// and largest side of the input.
///
/// # Errors
/// Those of [`check_cloud`] for an empty or non-finite cloud, and [`CloudError::Core`] with
/// [`Degenerate`](parse3d_core::CoreError::Degenerate) when every point is the same (a box of size 0).
pub fn normalise_unit_box(what: &str, points: &[[f32; 3]]) -> Result<UnitBoxCloud, CloudError> {
    check_cloud(what, points, 1)?;
    let (lo, hi) = parse3d_core::geometry::vec3::bounds_f32(points);
    let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let side = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    if side <= 0.0 {
        return Err(CloudError::degenerate(what, "all points coincide: the bounding box has no size to normalise"));
    }
    let out: Vec<[f32; 3]> =
        points.par_iter().map(|p| std::array::from_fn(|k| ((p[k] as f64 - centre[k]) / side) as f32)).collect();
    Ok(UnitBoxCloud { points: out, centre, side })
}
