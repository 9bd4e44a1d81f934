//! The room layout: a floor polygon with floor and ceiling heights, and its
//! measurements (areas, wall lengths, Manhattan and simplicity checks).
//!
//! ```
//! use parse3d_layout::Layout;
//! let room = Layout::new(vec![[-2.0, -1.0], [-2.0, 3.0], [1.0, 3.0], [1.0, -1.0]], 1.6, 1.2).unwrap();
//! assert!((room.floor_area_m2() - 12.0).abs() < 1e-12);
//! assert!((room.perimeter_m() - 14.0).abs() < 1e-12);
//! assert!(room.is_manhattan(1f64.to_radians()) && room.is_simple());
//! assert!((room.room_height_m() - 2.8).abs() < 1e-12);
//! ```

use crate::LayoutError;
use crate::polygon;

/// The winding of a floor polygon seen from above (z up, see `CONVENTIONS.md`,
/// "Room layout frame"). Corners in label_cor order (increasing panorama
/// column) run clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// Counter-clockwise seen from above (positive signed area).
    CounterClockwise,
    /// Clockwise seen from above (negative signed area).
    Clockwise,
    /// Zero signed area: the polygon is degenerate.
    Degenerate,
}

/// A room in the room layout frame (`CONVENTIONS.md`, "Room layout frame"):
/// the camera at the origin, z up, walls vertical between the floor plane
/// `z = -camera_height_m` and the ceiling plane `z = ceiling_z_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Floor-plan corners `(x, y)` in metres, in the order of the panorama's
    /// label_cor columns; wall `k` runs from corner `k` to corner `k + 1 (mod N)`.
    pub floor_xy_m: Vec<[f64; 2]>,
    /// Height of the camera above the floor, metres (> 0).
    pub camera_height_m: f64,
    /// Height of the ceiling above the camera, metres (> 0).
    pub ceiling_z_m: f64,
}

impl Layout {
    /// A validated layout; see [`Layout::validate`].
    ///
    /// # Errors
    /// Those of [`Layout::validate`].
    pub fn new(floor_xy_m: Vec<[f64; 2]>, camera_height_m: f64, ceiling_z_m: f64) -> Result<Self, LayoutError> {
        let l = Self { floor_xy_m, camera_height_m, ceiling_z_m };
        l.validate()?;
        Ok(l)
    }

    /// Checks at least 3 corners, finite coordinates and positive heights.
    ///
    /// # Errors
    /// [`LayoutError::TooFewWalls`] for fewer than 3 corners; [`LayoutError::Core`] with
    /// [`CoreError::NonFinite`](parse3d_core::CoreError::NonFinite) for a NaN or infinite corner;
    /// [`LayoutError::Heights`] when `camera_height_m` or `ceiling_z_m` is not finite and above 0 (the floor is
    /// below the camera, the ceiling above it).
    pub fn validate(&self) -> Result<(), LayoutError> {
        if self.floor_xy_m.len() < 3 {
            return Err(LayoutError::TooFewWalls {
                what: "floor polygon".into(),
                min: 3,
                found: self.floor_xy_m.len(),
            });
        }
        if let Some(i) = self.floor_xy_m.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(parse3d_core::CoreError::NonFinite { what: "floor polygon corners".into(), index: i }.into());
        }
        check_camera_height(self.camera_height_m)?;
        if !(self.ceiling_z_m.is_finite() && self.ceiling_z_m > 0.0) {
            return Err(LayoutError::Heights(format!("ceiling must be above the camera, got {}", self.ceiling_z_m)));
        }
        Ok(())
    }

    /// Number of walls (= corners).
    pub fn wall_count(&self) -> usize {
        self.floor_xy_m.len()
    }

    /// Floor-to-ceiling height, metres.
    pub fn room_height_m(&self) -> f64 {
        self.camera_height_m + self.ceiling_z_m
    }

    /// The floor polygon's shoelace area, m²: positive when counter-clockwise
    /// seen from above.
    pub fn signed_area_m2(&self) -> f64 {
        polygon::signed_area(&self.floor_xy_m)
    }

    /// The floor area, m² (absolute value of [`Layout::signed_area_m2`]).
    pub fn floor_area_m2(&self) -> f64 {
        self.signed_area_m2().abs()
    }

    /// The winding of the floor polygon.
    pub fn orientation(&self) -> Orientation {
        let a = self.signed_area_m2();
        if a > 0.0 {
            Orientation::CounterClockwise
        } else if a < 0.0 {
            Orientation::Clockwise
        } else {
            Orientation::Degenerate
        }
    }

    /// The length of every wall, metres; wall `k` runs from corner `k` to
    /// corner `k + 1 (mod N)`.
    pub fn wall_lengths_m(&self) -> Vec<f64> {
        let n = self.floor_xy_m.len();
        (0..n)
            .map(|k| {
                let p = self.floor_xy_m[k];
                let q = self.floor_xy_m[(k + 1) % n];
                (q[0] - p[0]).hypot(q[1] - p[1])
            })
            .collect()
    }

    /// The floor polygon's perimeter, metres.
    pub fn perimeter_m(&self) -> f64 {
        self.wall_lengths_m().iter().sum()
    }

    /// The room's volume, m³ (floor area times floor-to-ceiling height).
    pub fn volume_m3(&self) -> f64 {
        self.floor_area_m2() * self.room_height_m()
    }

    /// Whether the floor polygon is simple (no two walls cross or touch except
    /// consecutive walls at their shared corner).
    pub fn is_simple(&self) -> bool {
        polygon::is_simple(&self.floor_xy_m)
    }

    /// The room turned about the vertical through the camera by `angle_rad`
    /// (counter-clockwise seen from above): every corner `p` becomes
    /// `Rz(angle_rad) · p`, heights unchanged. In the panorama this shifts
    /// every corner's column by `−angle_rad` of longitude and keeps its row
    /// (`CONVENTIONS.md`, "Level frame"), so a layout in the aligned frame
    /// is turned into the level frame by `rotated_about_z(−yaw)`.
    #[must_use]
    pub fn rotated_about_z(&self, angle_rad: f64) -> Self {
        let (s, c) = angle_rad.sin_cos();
        Self {
            floor_xy_m: self.floor_xy_m.iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]]).collect(),
            ..*self
        }
    }

    /// Whether every pair of consecutive walls is perpendicular within
    /// `tolerance_rad`. Zero-length walls fail the check.
    pub fn is_manhattan(&self, tolerance_rad: f64) -> bool {
        let n = self.floor_xy_m.len();
        if n < 4 {
            return false;
        }
        let max_cos = tolerance_rad.clamp(0.0, std::f64::consts::FRAC_PI_2).sin();
        (0..n).all(|k| {
            let a = self.floor_xy_m[k];
            let b = self.floor_xy_m[(k + 1) % n];
            let c = self.floor_xy_m[(k + 2) % n];
            let u = [b[0] - a[0], b[1] - a[1]];
            let v = [c[0] - b[0], c[1] - b[1]];
            let (lu, lv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
            lu > 0.0 && lv > 0.0 && ((u[0] * v[0] + u[1] * v[1]) / (lu * lv)).abs() <= max_cos
        })
    }
}

/// [`LayoutError::Heights`] when `camera_height_m` is not finite and above 0.
pub(crate) fn check_camera_height(camera_height_m: f64) -> Result<(), LayoutError> {
    if !(camera_height_m.is_finite() && camera_height_m > 0.0) {
        return Err(LayoutError::Heights(format!("camera height must be > 0, got {camera_height_m}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn l_room() -> Layout {
        Layout::new(vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [2.0, 2.0], [2.0, 4.0], [0.0, 4.0]], 1.5, 1.0).unwrap()
    }

    #[test]
    fn measurements_of_an_l_room() {
        let r = l_room();
        assert_eq!(r.wall_count(), 6);
        assert!((r.floor_area_m2() - 12.0).abs() < 1e-12);
        assert_eq!(r.orientation(), Orientation::CounterClockwise);
        assert_eq!(r.wall_lengths_m(), vec![4.0, 2.0, 2.0, 2.0, 2.0, 4.0]);
        assert!((r.perimeter_m() - 16.0).abs() < 1e-12);
        assert!((r.volume_m3() - 30.0).abs() < 1e-12);
        assert!(r.is_manhattan(1e-6) && r.is_simple());
    }

    #[test]
    fn non_manhattan_and_self_intersecting() {
        let skew = Layout::new(vec![[0.0, 0.0], [4.0, 0.0], [4.5, 3.0], [0.0, 3.0]], 1.6, 1.0).unwrap();
        assert!(!skew.is_manhattan(5f64.to_radians()));
        assert!(skew.is_manhattan(10f64.to_radians()));
        let bowtie = Layout::new(vec![[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]], 1.6, 1.0).unwrap();
        assert!(!bowtie.is_simple());
    }

    #[test]
    fn bad_layouts_are_rejected() {
        assert!(matches!(Layout::new(vec![[0.0, 0.0], [1.0, 0.0]], 1.6, 1.0), Err(LayoutError::TooFewWalls { .. })));
        assert!(Layout::new(vec![[0.0, 0.0], [1.0, f64::NAN], [1.0, 1.0]], 1.6, 1.0).is_err());
        assert!(matches!(Layout::new(l_room().floor_xy_m, -1.0, 1.0), Err(LayoutError::Heights(_))));
        assert!(matches!(Layout::new(l_room().floor_xy_m, 1.6, f64::INFINITY), Err(LayoutError::Heights(_))));
    }

    #[test]
    fn turning_about_z_shifts_columns_and_keeps_rows() {
        // The L room moved so the camera is inside it, off every corner.
        let r = Layout::new(vec![[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.0, 1.0], [0.0, 3.0], [-2.0, 3.0]], 1.5, 1.0)
            .unwrap();
        let (w, h) = (1024usize, 512usize);
        let angle = 0.3;
        let turned = r.rotated_about_z(angle);
        assert!((turned.floor_area_m2() - r.floor_area_m2()).abs() < 1e-9);
        assert_eq!((turned.camera_height_m, turned.ceiling_z_m), (r.camera_height_m, r.ceiling_z_m));
        let a = r.to_corners(w, h).unwrap();
        let b = turned.to_corners(w, h).unwrap();
        assert_eq!(a.len(), b.len());
        // A turn by +angle about z moves longitudes by -angle: columns shift left by angle/2π of the width.
        let shift = -angle / std::f64::consts::TAU * w as f64;
        let mut bs: Vec<_> = b.iter().map(|c| (c[0], c[1])).collect();
        for c in &a {
            let want = (c[0] + shift).rem_euclid(w as f64);
            let k = bs
                .iter()
                .position(|d| {
                    let du = (d.0 - want).rem_euclid(w as f64);
                    du.min(w as f64 - du) < 1e-6 && (d.1 - c[1]).abs() < 1e-6
                })
                .unwrap_or_else(|| panic!("corner {c:?} not found shifted in {b:?}"));
            bs.swap_remove(k);
        }
    }

    proptest! {
        #[test]
        fn measurements_are_rotation_invariant(th in 0.0f64..6.2, dx in -2.0f64..2.0) {
            let r = l_room();
            let (s, c) = th.sin_cos();
            let moved = Layout::new(
                r.floor_xy_m.iter().map(|p| [c * p[0] - s * p[1] + dx, s * p[0] + c * p[1]]).collect(),
                r.camera_height_m,
                r.ceiling_z_m,
            ).unwrap();
            prop_assert!((moved.floor_area_m2() - r.floor_area_m2()).abs() < 1e-9);
            prop_assert!((moved.perimeter_m() - r.perimeter_m()).abs() < 1e-9);
            prop_assert!(moved.is_manhattan(1e-6));
            prop_assert_eq!(moved.orientation(), r.orientation());
        }
    }
}
