//! The level frame of a panorama (`CONVENTIONS.md`, "Level frame"): the input
//! panorama turned by the smallest rotation that takes its estimated up
//! direction to `+z`, its yaw left as the input had it. Layout labels
//! (label_cor, HorizonNet JSON) are made in this frame; for a panorama taken
//! upright it is the input itself.
//!
//! The aligned frame differs from the level one by a pure yaw about the
//! vertical, `aligned_from_level = Rz(yaw)`, so a layout fitted in the aligned
//! frame is turned into the level frame about `z` alone.
//!
//! ```
//! use nalgebra::{Rotation3, Vector3};
//! use parse3d_pano::level::{level_from_input, tilt_rad, yaw_from_level_rad};
//! // An input tilted by 5° about x whose walls the alignment turns by 30° of yaw.
//! let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), 5f64.to_radians());
//! let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians());
//! let aligned_from_input = yaw * tilt;
//! let level = level_from_input(&aligned_from_input);
//! assert!((level.angle() - 5f64.to_radians()).abs() < 1e-12);
//! assert!((tilt_rad(&aligned_from_input) - 5f64.to_radians()).abs() < 1e-12);
//! assert!((yaw_from_level_rad(&aligned_from_input) - 30f64.to_radians()).abs() < 1e-12);
//! ```

use nalgebra::{Rotation3, Vector3};

/// The up direction of the input panorama in its own frame: the ray that
/// `aligned_from_input` maps to `+z` (the last row of the matrix).
fn input_up(aligned_from_input: &Rotation3<f64>) -> Vector3<f64> {
    aligned_from_input.inverse() * Vector3::z()
}

/// The smallest rotation taking the input's up direction (the one
/// `aligned_from_input` maps to `+z`) to `+z`: `level_from_input`, with
/// `r_level = L · r_input`. It keeps the input's yaw: its axis is horizontal.
/// An input seen upside down (up along `−z`) is turned by π about `x`.
pub fn level_from_input(aligned_from_input: &Rotation3<f64>) -> Rotation3<f64> {
    let up = input_up(aligned_from_input);
    Rotation3::rotation_between(&up, &Vector3::z())
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// The tilt of the input panorama: the angle between its up direction and
/// `+z`, radians in `[0, π]` (the angle of [`level_from_input`]).
pub fn tilt_rad(aligned_from_input: &Rotation3<f64>) -> f64 {
    input_up(aligned_from_input).z.clamp(-1.0, 1.0).acos()
}

/// `aligned_from_level`, the rotation from the level frame to the aligned
/// one: `aligned_from_input · level_from_inputᵀ`, a rotation about `z` alone.
pub fn aligned_from_level(aligned_from_input: &Rotation3<f64>) -> Rotation3<f64> {
    aligned_from_input * level_from_input(aligned_from_input).inverse()
}

/// The angle of [`aligned_from_level`] about `+z` (counter-clockwise seen
/// from above), radians in `(−π, π]`: `aligned_from_level = Rz(yaw)`.
pub fn yaw_from_level_rad(aligned_from_input: &Rotation3<f64>) -> f64 {
    let m = aligned_from_level(aligned_from_input);
    let m = m.matrix();
    m[(1, 0)].atan2(m[(0, 0)])
}

#[cfg(test)]
mod tests;
