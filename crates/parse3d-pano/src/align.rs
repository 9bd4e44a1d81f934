//! Manhattan alignment of a panorama: detect line segments, find the three
//! vanishing directions, rotate the panorama so that the vertical becomes
//! `+z` and the walls are parallel to `±x` / `±y` (`CONVENTIONS.md`,
//! "Panorama (equirectangular) frame", "Aligned panorama").
//!
//! Among the four rotations that do this (they differ by multiples of 90° of
//! yaw), [`align`] returns the one closest to the identity, so an already
//! aligned panorama stays put.
//!
//! ```
//! use nalgebra::{Rotation3, Vector3};
//! use parse3d_pano::align::aligned_from_directions;
//! // A vertical tilted by 10° about x and walls yawed by 80°: the chosen
//! // rotation undoes the tilt and turns the walls by −10° (not by 80°).
//! let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), 10f64.to_radians());
//! let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), 80f64.to_radians());
//! let world = tilt * yaw;
//! let dirs = [world * Vector3::z(), world * Vector3::x(), world * Vector3::y()].map(|v| v.into());
//! let (r, vps) = aligned_from_directions(&dirs).unwrap();
//! assert!((r * Vector3::from(vps[0]) - Vector3::z()).norm() < 1e-12);
//! assert!(r.angle() < 15f64.to_radians());
//! ```

use std::path::Path;
use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, Vector3};
use parse3d_core::{CoreError, Image};

use crate::PanoError;
use crate::level;
use crate::lines::{LineParams, LineSegment, detect_segments};
use crate::rotate::rotate;
use crate::vanishing::{VanishingParams, manhattan_directions};

/// Parameters of [`align`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AlignParams {
    /// Line segment detection.
    pub lines: LineParams,
    /// Vanishing-direction search.
    pub vanishing: VanishingParams,
}

/// Wall-clock time of each stage of [`align`], seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AlignTimings {
    /// Perspective views and line segment detection.
    pub lines_s: f64,
    /// Vanishing-direction search and refinement.
    pub vanishing_s: f64,
    /// Rotation of the image.
    pub rotate_s: f64,
}

/// The result of [`align`].
#[derive(Debug, Clone)]
pub struct Alignment {
    /// Maps rays of the input panorama to rays of the aligned one
    /// (`r_aligned = R · r_input`, `CONVENTIONS.md`, "Transforms").
    pub aligned_from_input: Rotation3<f64>,
    /// Unit vanishing directions in the input frame: the vertical first
    /// (pointing up, `z > 0`), then the directions `R` maps to `+x` and to
    /// `+y`. Equivalently, the rows of `R` are `[vp[1], vp[2], vp[0]]`.
    pub vanishing_points: [[f64; 3]; 3],
    /// The aligned panorama (the input rotated by `aligned_from_input`).
    pub image: Image<u8>,
    /// The detected segments, in the input frame.
    pub segments: Vec<LineSegment>,
    /// Number of segments supporting each of `vanishing_points`.
    pub inliers: [usize; 3],
    /// Root-mean-square angular residual of the supporting segments, radians.
    pub rms_residual_rad: f64,
    /// Time spent in each stage.
    pub timings: AlignTimings,
}

/// Aligns an RGB (or gray, or RGBA) panorama; see the module docs.
///
/// # Errors
/// [`PanoError::ZeroSize`] for an empty image,
/// [`PanoError::NotEquirect`] unless `W = 2H`,
/// [`PanoError::NoVanishingDirections`] for a flat, dark or featureless
/// panorama (skip alignment for it), and [`PanoError::Core`] with
/// [`CoreError::InvalidParameter`] for `params` out of range
/// ([`LineParams::validate`](crate::lines::LineParams::validate),
/// [`VanishingParams::validate`](crate::vanishing::VanishingParams::validate)), and with
/// [`CoreError::Shape`] for a channel count other than 1, 3 or 4.
pub fn align(img: &Image<u8>, params: &AlignParams) -> Result<Alignment, PanoError> {
    params.vanishing.validate()?;
    let t0 = Instant::now();
    let segments = detect_segments(img, &params.lines)?;
    let t1 = Instant::now();
    let frame = manhattan_directions(&segments, &params.vanishing)?;
    let (aligned_from_input, vanishing_points) = aligned_from_directions(&frame.directions)?;
    // Keep each inlier count with its direction after the reordering.
    let inliers = vanishing_points.map(|vp| {
        let v = Vector3::from(vp);
        let k = (0..3)
            .max_by(|&a, &b| {
                v.dot(&Vector3::from(frame.directions[a]))
                    .abs()
                    .total_cmp(&v.dot(&Vector3::from(frame.directions[b])).abs())
            })
            .unwrap_or(0);
        frame.inliers[k]
    });
    let t2 = Instant::now();
    let image = rotate(img, &aligned_from_input)?;
    let t3 = Instant::now();
    Ok(Alignment {
        aligned_from_input,
        vanishing_points,
        image,
        segments,
        inliers,
        rms_residual_rad: frame.rms_residual_rad,
        timings: AlignTimings {
            lines_s: (t1 - t0).as_secs_f64(),
            vanishing_s: (t2 - t1).as_secs_f64(),
            rotate_s: (t3 - t2).as_secs_f64(),
        },
    })
}

impl Alignment {
    /// The alignment as a JSON document: `"aligned_from_input"` (3x3
    /// row-major, `CONVENTIONS.md`, "Transforms"; also under its older key
    /// `"rotation"`), `"level_from_input"` ([`level::level_from_input`], same
    /// layout), `"tilt_deg"` and `"yaw_from_level_deg"` (the angle of
    /// `aligned_from_level` about `+z`, `CONVENTIONS.md`, "Level frame"), `"vanishing_points"`
    /// (as [`Alignment::vanishing_points`]), the panorama size, the segment and
    /// inlier counts, the residual and `"timings_s"`: the stages of
    /// [`AlignTimings`] followed by `extra_timings_s` (e.g. a line map or the
    /// total). `input` names the source panorama.
    ///
    /// ```
    /// use nalgebra::Rotation3;
    /// use parse3d_core::Image;
    /// use parse3d_pano::align::{AlignTimings, Alignment};
    /// let a = Alignment {
    ///     aligned_from_input: Rotation3::identity(),
    ///     vanishing_points: [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    ///     image: Image::new(8, 4, 3),
    ///     segments: Vec::new(),
    ///     inliers: [0; 3],
    ///     rms_residual_rad: 0.0,
    ///     timings: AlignTimings::default(),
    /// };
    /// let doc = a.to_json("room.jpg", &[("total", 0.5)]);
    /// assert_eq!(doc["rotation"][1][1], 1.0);
    /// assert_eq!(doc["timings_s"]["total"], 0.5);
    /// ```
    pub fn to_json(&self, input: &str, extra_timings_s: &[(&str, f64)]) -> serde_json::Value {
        let rotation = rows_of(&self.aligned_from_input);
        let level = rows_of(&level::level_from_input(&self.aligned_from_input));
        let mut timings = serde_json::Map::new();
        timings.insert("lines".into(), self.timings.lines_s.into());
        timings.insert("vanishing".into(), self.timings.vanishing_s.into());
        timings.insert("rotate".into(), self.timings.rotate_s.into());
        for (name, s) in extra_timings_s {
            timings.insert((*name).into(), (*s).into());
        }
        serde_json::json!({
            "input": input,
            "width": self.image.width(),
            "height": self.image.height(),
            "aligned_from_input": rotation,
            "rotation": rotation,
            "rotation_convention": "aligned_from_input, row-major: aligned ray = R * input ray",
            "level_from_input": level,
            "level_convention": "level_from_input, row-major: the smallest rotation taking the input's up direction to +z (yaw kept)",
            "tilt_deg": level::tilt_rad(&self.aligned_from_input).to_degrees(),
            "yaw_from_level_deg": level::yaw_from_level_rad(&self.aligned_from_input).to_degrees(),
            "vanishing_points": self.vanishing_points,
            "vanishing_points_convention": "unit vectors in the input frame: vertical (up), then the directions mapped to +x and +y",
            "rotation_angle_deg": self.aligned_from_input.angle().to_degrees(),
            "segments": self.segments.len(),
            "inliers": self.inliers,
            "rms_residual_deg": self.rms_residual_rad.to_degrees(),
            "timings_s": timings,
        })
    }

    /// Writes [`Alignment::to_json`] (pretty-printed) to `path`, atomically.
    ///
    /// # Errors
    /// [`PanoError::Core`] with [`CoreError::Io`] when the folder of `path` is
    /// missing or not writable (see [`parse3d_core::io::write_atomic`]).
    pub fn write_json(&self, path: &Path, input: &str, extra_timings_s: &[(&str, f64)]) -> Result<(), PanoError> {
        let doc = self.to_json(input, extra_timings_s);
        let text = serde_json::to_vec_pretty(&doc)
            .map_err(|e| CoreError::format(path, "JSON", format!("serialising the alignment: {e}")))?;
        parse3d_core::io::write_atomic(path, &text)?;
        Ok(())
    }
}

/// The rows of a rotation matrix (row-major, as the JSON records write it).
fn rows_of(r: &Rotation3<f64>) -> Vec<[f64; 3]> {
    let m = r.matrix();
    (0..3).map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]).collect()
}

/// The rotation closest to the identity that maps `directions[0]` (the
/// vertical) to `+z` and the two other (orthogonal) directions to `±x` and
/// `±y`, with the vanishing points reordered and signed as in
/// [`Alignment::vanishing_points`].
///
/// # Errors
/// [`PanoError::Core`] with [`CoreError::InvalidParameter`] unless the
/// directions are finite, unit and mutually orthogonal (to 1e-6), as
/// [`manhattan_directions`] returns them.
pub fn aligned_from_directions(directions: &[[f64; 3]; 3]) -> Result<(Rotation3<f64>, [[f64; 3]; 3]), PanoError> {
    let d = directions.map(Vector3::from);
    let ok = d.iter().all(|v| v.iter().all(|c| c.is_finite()) && (v.norm() - 1.0).abs() < 1e-6)
        && d[0].dot(&d[1]).abs() < 1e-6
        && d[0].dot(&d[2]).abs() < 1e-6
        && d[1].dot(&d[2]).abs() < 1e-6;
    if !ok {
        return Err(CoreError::invalid("vanishing directions", "must be three finite, unit, orthogonal vectors").into());
    }
    let up = if d[0].z >= 0.0 { d[0] } else { -d[0] };
    let mut best: Option<(f64, Matrix3<f64>)> = None;
    for x in [d[1], -d[1], d[2], -d[2]] {
        let y = up.cross(&x);
        let m = Matrix3::from_rows(&[x.transpose(), y.transpose(), up.transpose()]);
        let tr = m.trace();
        if best.as_ref().is_none_or(|(t, _)| tr > *t + 1e-12) {
            best = Some((tr, m));
        }
    }
    let m = best.map(|(_, m)| m).unwrap_or_else(Matrix3::identity);
    let rot = Rotation3::from_matrix_eps(&m, 1e-12, 100, Rotation3::identity());
    let rows = rot.matrix();
    let vps = [
        [rows[(2, 0)], rows[(2, 1)], rows[(2, 2)]],
        [rows[(0, 0)], rows[(0, 1)], rows[(0, 2)]],
        [rows[(1, 0)], rows[(1, 1)], rows[(1, 2)]],
    ];
    Ok((rot, vps))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn identity_stays_identity() {
        let dirs = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
        let (r, vps) = aligned_from_directions(&dirs).unwrap();
        assert!(r.angle() < 1e-12);
        assert_eq!(vps[1], [1.0, 0.0, 0.0]);
        assert_eq!(vps[2], [0.0, 1.0, 0.0]);
        // A downward vertical is flipped up.
        let dirs = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let (r, vps) = aligned_from_directions(&dirs).unwrap();
        assert!(r.angle() < 1e-12 && vps[0][2] > 0.0);
    }

    #[test]
    fn json_records_the_rotation_row_major_and_round_trips() {
        let r = Rotation3::from_euler_angles(0.1, -0.2, 0.7);
        let vps = [r.matrix().row(2), r.matrix().row(0), r.matrix().row(1)].map(|v| [v[0], v[1], v[2]]);
        let a = Alignment {
            aligned_from_input: r,
            vanishing_points: vps,
            image: Image::new(64, 32, 3),
            segments: Vec::new(),
            inliers: [5, 6, 7],
            rms_residual_rad: 0.01,
            timings: AlignTimings { lines_s: 1.0, vanishing_s: 2.0, rotate_s: 3.0 },
        };
        let path = std::env::temp_dir().join(format!("parse3d-align-json-{}.json", std::process::id()));
        a.write_json(&path, "in.png", &[("total", 6.5)]).unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        std::fs::remove_file(&path).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                // serde_json's default float parsing may differ in the last ulp.
                assert!((doc["rotation"][i][j].as_f64().unwrap() - r.matrix()[(i, j)]).abs() < 1e-14);
                assert_eq!(doc["aligned_from_input"][i][j], doc["rotation"][i][j]);
                let l = level::level_from_input(&r);
                assert!((doc["level_from_input"][i][j].as_f64().unwrap() - l.matrix()[(i, j)]).abs() < 1e-14);
                assert!((doc["vanishing_points"][i][j].as_f64().unwrap() - vps[i][j]).abs() < 1e-14);
            }
        }
        assert_eq!(doc["width"], 64);
        assert_eq!(doc["inliers"][2], 7);
        assert_eq!(doc["timings_s"]["rotate"], 3.0);
        assert_eq!(doc["timings_s"]["total"], 6.5);
        assert!(a.write_json(Path::new("/nonexistent-parse3d-dir/a.json"), "in.png", &[]).is_err());
    }

    #[test]
    fn bad_directions_are_rejected() {
        assert!(aligned_from_directions(&[[0.0; 3]; 3]).is_err());
        assert!(aligned_from_directions(&[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]).is_err());
        assert!(aligned_from_directions(&[[f64::NAN, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]).is_err());
    }

    #[test]
    fn flat_and_black_panoramas_have_no_vanishing_directions() {
        for v in [0u8, 128] {
            let img = Image::from_vec(256, 128, 3, vec![v; 256 * 128 * 3]).unwrap();
            assert!(matches!(align(&img, &AlignParams::default()), Err(PanoError::NoVanishingDirections(_))));
        }
    }

    #[test]
    fn non_equirect_and_empty_inputs_fail() {
        let img = Image::from_vec(300, 100, 3, vec![0u8; 300 * 100 * 3]).unwrap();
        assert!(matches!(align(&img, &AlignParams::default()), Err(PanoError::NotEquirect { .. })));
        let img = Image::<u8>::new(0, 0, 3);
        assert!(matches!(align(&img, &AlignParams::default()), Err(PanoError::ZeroSize { .. })));
    }

    proptest! {
        #[test]
        fn result_is_the_smallest_of_the_four_yaws(rx in -0.35f64..0.35, ry in -0.35f64..0.35, yaw in -3.1f64..3.1) {
            let world = Rotation3::from_euler_angles(rx, ry, 0.0) * Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
            let dirs = [world * Vector3::z(), world * Vector3::x(), world * Vector3::y()].map(|v| v.into());
            let (r, vps) = aligned_from_directions(&dirs).unwrap();
            // R maps the vanishing points to +z, +x, +y.
            prop_assert!((r * Vector3::from(vps[0]) - Vector3::z()).norm() < 1e-9);
            prop_assert!((r * Vector3::from(vps[1]) - Vector3::x()).norm() < 1e-9);
            prop_assert!((r * Vector3::from(vps[2]) - Vector3::y()).norm() < 1e-9);
            // No other quarter turn about the aligned z is closer to the identity.
            for k in 1..4 {
                let q = Rotation3::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::FRAC_PI_2) * r;
                prop_assert!(q.angle() >= r.angle() - 1e-9);
            }
        }
    }
}
