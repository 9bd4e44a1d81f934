use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

use super::*;

#[test]
fn an_upright_input_is_its_own_level_frame() {
    let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), -0.4);
    assert!(level_from_input(&yaw).angle() < 1e-12);
    assert!(tilt_rad(&yaw) < 1e-12);
    assert!((yaw_from_level_rad(&yaw) + 0.4).abs() < 1e-12);
    assert!(level_from_input(&Rotation3::identity()).angle() < 1e-12);
}

#[test]
fn an_upside_down_input_is_turned_over() {
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
    let l = level_from_input(&r);
    assert!((l * (r.inverse() * Vector3::z()) - Vector3::z()).norm() < 1e-12);
    assert!((tilt_rad(&r) - std::f64::consts::PI).abs() < 1e-12);
}

proptest! {
    #[test]
    fn level_is_the_smallest_levelling_rotation(rx in -0.4f64..0.4, ry in -0.4f64..0.4, yaw in -3.1f64..3.1) {
        let tilt = Rotation3::from_euler_angles(rx, ry, 0.0);
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw) * tilt;
        let l = level_from_input(&r);
        // It takes the up direction to +z ...
        prop_assert!((l * (r.inverse() * Vector3::z()) - Vector3::z()).norm() < 1e-9);
        // ... about a horizontal axis (it keeps the yaw), by the tilt angle.
        if let Some(axis) = l.axis() {
            prop_assert!(axis.z.abs() < 1e-9);
        }
        prop_assert!((l.angle() - tilt_rad(&r)).abs() < 1e-9);
        prop_assert!(l.angle() <= tilt.angle() + 1e-9);
        // aligned_from_level is a pure yaw, of the angle yaw_from_level_rad gives.
        let a = aligned_from_level(&r);
        prop_assert!((a * Vector3::z() - Vector3::z()).norm() < 1e-9);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_from_level_rad(&r));
        prop_assert!((rz.matrix() - a.matrix()).norm() < 1e-9);
    }
}
