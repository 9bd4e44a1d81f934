//! Arithmetic on 3-vectors stored as `[f64; 3]`.
//!
//! These are the plain-array forms of nalgebra's `Vector3` operations, for
//! loops over mesh vertices and rays where converting each element would cost
//! more than the operation itself.
//!
//! ```
//! use parse3d_core::geometry::vec3;
//! let x = [1.0, 0.0, 0.0];
//! let y = [0.0, 1.0, 0.0];
//! assert_eq!(vec3::cross(x, y), [0.0, 0.0, 1.0]);
//! assert_eq!(vec3::dot(x, vec3::add(x, y)), 1.0);
//! ```

/// A 3-vector.
pub type Vec3 = [f64; 3];

/// `a + b`.
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s · a`.
#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `−a`.
#[inline]
pub fn neg(a: Vec3) -> Vec3 {
    [-a[0], -a[1], -a[2]]
}

/// The dot product `a · b`.
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a × b` (right-handed).
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The Euclidean length `|a|`.
#[inline]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// The distance `|a − b|`.
#[inline]
pub fn dist(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b))
}

/// The squared distance `|a − b|²` of two `f32` points, in `f32` (what point-cloud searches compare).
#[inline]
pub fn dist2_f32(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// `a / |a|`, or `None` when `|a|` is zero or not finite.
#[inline]
pub fn normalize(a: Vec3) -> Option<Vec3> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

/// `a` widened from `f32`.
#[inline]
pub fn from_f32(a: [f32; 3]) -> Vec3 {
    [a[0] as f64, a[1] as f64, a[2] as f64]
}

/// `a` narrowed to `f32`.
#[inline]
pub fn to_f32(a: Vec3) -> [f32; 3] {
    [a[0] as f32, a[1] as f32, a[2] as f32]
}

/// The axis-aligned bounds `(lo, hi)` of `f32` points, widened to `f64`;
/// `([∞; 3], [−∞; 3])` for no points. NaN coordinates are passed over.
pub fn bounds_f32(points: &[[f32; 3]]) -> (Vec3, Vec3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] as f64);
            hi[a] = hi[a].max(p[a] as f64);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn bounds_of_points_and_of_none() {
        let pts = [[1.0f32, -2.0, 0.5], [-1.5, 3.0, 0.25], [0.0, 0.0, 4.0]];
        assert_eq!(bounds_f32(&pts), ([-1.5, -2.0, 0.25], [1.0, 3.0, 4.0]));
        assert_eq!(bounds_f32(&[]), ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]));
    }

    proptest! {
        #[test]
        fn cross_is_orthogonal_and_antisymmetric(a in prop::array::uniform3(-10.0f64..10.0),
                                                 b in prop::array::uniform3(-10.0f64..10.0)) {
            let c = cross(a, b);
            prop_assert!(dot(c, a).abs() < 1e-9 && dot(c, b).abs() < 1e-9);
            prop_assert_eq!(neg(c), cross(b, a));
            // |a × b|² + (a · b)² = |a|² |b|²
            let lhs = dot(c, c) + dot(a, b).powi(2);
            prop_assert!((lhs - dot(a, a) * dot(b, b)).abs() < 1e-9 * (1.0 + lhs));
        }

        #[test]
        fn normalize_gives_unit_length(a in prop::array::uniform3(-10.0f64..10.0)) {
            match normalize(a) {
                Some(u) => prop_assert!((norm(u) - 1.0).abs() < 1e-12),
                None => prop_assert_eq!(norm(a), 0.0),
            }
        }
    }

    #[test]
    fn known_answers() {
        assert_eq!(sub([3.0, 2.0, 1.0], [1.0, 1.0, 1.0]), [2.0, 1.0, 0.0]);
        assert_eq!(dist([0.0; 3], [3.0, 4.0, 0.0]), 5.0);
        assert_eq!(normalize([0.0; 3]), None);
        assert_eq!(normalize([f64::INFINITY, 0.0, 0.0]), None);
        assert_eq!(to_f32(from_f32([0.5, -1.5, 2.0])), [0.5, -1.5, 2.0]);
    }
}
