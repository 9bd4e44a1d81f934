//! The room layout: a floor polygon with floor and ceiling heights.

use crate::LayoutError;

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
    pub fn new(floor_xy_m: Vec<[f64; 2]>, camera_height_m: f64, ceiling_z_m: f64) -> Result<Self, LayoutError> {
        let l = Self { floor_xy_m, camera_height_m, ceiling_z_m };
        l.validate()?;
        Ok(l)
    }

    /// Checks at least 3 corners, finite coordinates and positive heights.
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
        if !(self.camera_height_m.is_finite() && self.camera_height_m > 0.0) {
            return Err(LayoutError::Heights(format!("camera height must be > 0, got {}", self.camera_height_m)));
        }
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
}
