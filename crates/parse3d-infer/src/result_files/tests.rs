use nalgebra::{Matrix3, Vector3};
use parse3d_core::equirect;
use parse3d_pano::align::AlignTimings;

use super::*;

#[test]
fn safe_names() {
    assert_eq!(safe_file_name("a/b:c"), "a_b_c");
    assert_eq!(safe_file_name(".."), "output");
    assert_eq!(safe_file_name("1087"), "1087");
}

#[test]
fn unwritable_folder_is_reported() {
    assert!(check_writable(Path::new("/nonexistent-parse3d-dir")).is_err());
    let d = tempfile::tempdir().unwrap();
    assert!(check_writable(d.path()).is_ok());
}

/// The rotation of a tilted, yawed camera: `aligned_from_input`.
fn tilted(rx: f64, ry: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw) * Rotation3::from_euler_angles(rx, ry, 0.0)
}

#[test]
fn level_layout_is_the_aligned_one_with_its_3d_corners_rotated() {
    let aligned =
        Layout::new(vec![[-2.0, -1.5], [2.5, -1.5], [2.5, 1.0], [0.5, 1.0], [0.5, 3.0], [-2.0, 3.0]], 1.6, 1.1)
            .unwrap();
    let (w, h) = (1024usize, 512usize);
    for (rx, ry, yaw) in [(0.05, -0.03, 0.7), (-0.1, 0.08, -2.5), (0.0, 0.0, 0.3)] {
        let r = tilted(rx, ry, yaw);
        let level_from_aligned: Matrix3<f64> = *(level::level_from_input(&r) * r.inverse()).matrix();
        let level = layout_in_level_frame(&aligned, &r);
        let corners = level.to_corners(w, h).unwrap();
        // Each 3D corner of the aligned room, rotated into the level frame, is seen where the level layout puts it.
        for (k, p) in aligned.floor_xy_m.iter().enumerate() {
            for (i, z) in [(2 * k, aligned.ceiling_z_m), (2 * k + 1, -aligned.camera_height_m)] {
                let q = level_from_aligned * Vector3::new(p[0], p[1], z);
                let (px, py) = equirect::px_from_ray([q.x, q.y, q.z], w, h);
                let du = (corners[i][0] - px).rem_euclid(w as f64);
                assert!(
                    du.min(w as f64 - du) < 1e-6 && (corners[i][1] - py).abs() < 1e-6,
                    "{:?} vs {px} {py}",
                    corners[i]
                );
            }
        }
    }
}

fn alignment(r: Rotation3<f64>, image: Image<u8>) -> Alignment {
    let m = r.matrix();
    Alignment {
        aligned_from_input: r,
        vanishing_points: [2, 0, 1].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
        image,
        segments: Vec::new(),
        inliers: [0; 3],
        rms_residual_rad: 0.0,
        timings: AlignTimings::default(),
    }
}

#[test]
fn level_image_is_the_input_levelled_and_skipped_when_upright() {
    let (w, h) = (128usize, 64usize);
    let mut data = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let v =
                (127.0 + 100.0 * ((x as f64 / w as f64) * std::f64::consts::TAU).sin() * (y as f64 / h as f64)) as u8;
            data[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[v, 255 - v, (y * 4) as u8]);
        }
    }
    let input = Image::from_vec(w, h, 3, data).unwrap();
    let upright = tilted(0.0, 0.0, 0.4);
    assert!(level_image(&alignment(upright, rotate(&input, &upright).unwrap())).unwrap().is_none());
    let r = tilted(0.06, -0.04, 0.9);
    let got = level_image(&alignment(r, rotate(&input, &r).unwrap())).unwrap().unwrap();
    let want = rotate(&input, &level::level_from_input(&r)).unwrap();
    // Two resamplings against one: equal up to interpolation, away from the poles.
    let (mut sum, mut n) = (0.0, 0usize);
    for y in h / 4..3 * h / 4 {
        for x in 0..w {
            for c in 0..3 {
                sum += (f64::from(got.pixel(x, y)[c]) - f64::from(want.pixel(x, y)[c])).abs();
                n += 1;
            }
        }
    }
    assert!(sum / (n as f64) < 3.0, "mean difference {}", sum / n as f64);
}
