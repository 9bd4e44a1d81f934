//! Small floor-plan geometry shared by the fitters and the synthetic-output
//! generator: ray casting from the camera, polygon checks and the yawed
//! (Manhattan-aligned) frame.
//!
//! Frames: see `CONVENTIONS.md`, "Room layout frame". A direction of
//! longitude `lon` is `(sin lon, cos lon)` in the floor plane.

use crate::polygon;

/// Rotates `p` by `angle` radians counter-clockwise (seen from +z).
#[inline]
pub(crate) fn rotate(p: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Floor-plane unit direction of longitude `lon` (`CONVENTIONS.md`, "Unit ray").
#[inline]
pub(crate) fn dir_from_lon(lon: f64) -> [f64; 2] {
    let (s, c) = lon.sin_cos();
    [s, c]
}

/// Distance from the origin along unit direction `dir` to the first edge of
/// the closed polygon `poly`, with the index of that edge (edge `k` runs from
/// corner `k` to corner `k + 1`). `None` when the ray hits nothing.
pub(crate) fn ray_hit(poly: &[[f64; 2]], dir: [f64; 2]) -> Option<(f64, usize)> {
    let n = poly.len();
    let mut best: Option<(f64, usize)> = None;
    for k in 0..n {
        let p = poly[k];
        let q = poly[(k + 1) % n];
        let e = [q[0] - p[0], q[1] - p[1]];
        // Solve t·dir = p + s·e.
        let den = dir[0] * e[1] - dir[1] * e[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let t = (p[0] * e[1] - p[1] * e[0]) / den;
        let s = (p[0] * dir[1] - p[1] * dir[0]) / den;
        if t > 1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s) && best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, k));
        }
    }
    best
}

/// True when `poly` is a simple polygon (see [`polygon::is_simple`]) with
/// finite corners and no edge shorter than `min_edge`.
pub(crate) fn is_simple(poly: &[[f64; 2]], min_edge: f64) -> bool {
    let n = poly.len();
    n >= 3
        && poly.iter().all(|p| p[0].is_finite() && p[1].is_finite())
        && (0..n).all(|k| {
            let (p, q) = (poly[k], poly[(k + 1) % n]);
            (q[0] - p[0]).hypot(q[1] - p[1]) >= min_edge
        })
        && polygon::is_simple(poly)
}

/// True when the origin lies strictly inside `poly` (even-odd rule).
pub(crate) fn contains_origin(poly: &[[f64; 2]]) -> bool {
    polygon::contains_point(poly, [0.0, 0.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    #[test]
    fn ray_hits_the_nearest_wall() {
        let (t, k) = ray_hit(&SQUARE, dir_from_lon(0.0)).unwrap();
        assert!((t - 1.0).abs() < 1e-12);
        assert_eq!(k, 2);
        let (t, _) = ray_hit(&SQUARE, dir_from_lon(std::f64::consts::FRAC_PI_4)).unwrap();
        assert!((t - 2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn bow_tie_is_not_simple() {
        assert!(is_simple(&SQUARE, 1e-6));
        let bow = [[-1.0, -1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, 1.0]];
        assert!(!is_simple(&bow, 1e-6));
        assert!(contains_origin(&SQUARE));
        assert!(!contains_origin(&[[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]]));
    }

    #[test]
    fn rotation_preserves_length() {
        let p = rotate([3.0, 4.0], 0.7);
        assert!((p[0].hypot(p[1]) - 5.0).abs() < 1e-12);
        let back = rotate(p, -0.7);
        assert!((back[0] - 3.0).abs() < 1e-12 && (back[1] - 4.0).abs() < 1e-12);
    }
}
