use std::path::Path;

use parse3d_core::testdata::shared_data;
use proptest::prelude::*;

use super::*;

#[test]
fn documented_formulas() {
    let nyu = DepthEncoding::NyuDisparity;
    assert!((nyu.metres(0) - (351.3 / 1092.5) as f32).abs() < 1e-7);
    assert!((nyu.metres(1000) - (351.3 / 92.5) as f32).abs() < 1e-6);
    assert_eq!(nyu.metres(2047), 0.0);
    assert_eq!(nyu.metres(1093), 0.0);
    // SUN RGB-D stores millimetres rotated left by 3 bits.
    assert_eq!(DepthEncoding::SunRgbd.metres(1500 << 3), 1.5);
    assert_eq!(DepthEncoding::SunRgbd.metres(((1500u16) << 3) | 0b101), (1500 + (0b101 << 13)) as f32 / 1000.0);
    assert_eq!(DepthEncoding::Tum.metres(5000), 1.0);
    assert_eq!(DepthEncoding::Millimetres.metres(2500), 2.5);
    assert_eq!(DepthEncoding::parse("scale:0.0002").unwrap(), DepthEncoding::Scaled { metres_per_unit: 0.0002 });
    assert!(DepthEncoding::parse("scale:-1").is_err());
    assert!(DepthEncoding::parse("kinect9").is_err());
}

#[test]
fn sizes_must_match_the_camera() {
    let cam = Pinhole::new(1.0, 1.0, 0.0, 0.0, 4, 3).unwrap();
    let depth = Image::<f32>::new(4, 2, 1);
    assert!(matches!(backproject(&depth, &cam), Err(SceneError::ImageSize { .. })));
    let depth = Image::<f32>::new(4, 3, 1);
    let color = Image::<u8>::new(3, 3, 3);
    assert!(matches!(rgbd_points(&depth, Some(&color), &cam, 10.0), Err(SceneError::ImageSize { .. })));
    assert!(rgbd_points(&depth, None, &cam, f32::NAN).is_err());
    assert!(matches!(read_depth(Path::new("/nonexistent/x.png"), DepthEncoding::Tum), Err(SceneError::Core(_))));
}

proptest! {
    #[test]
    fn backprojection_reprojects_to_its_pixel(i in 0usize..64, j in 0usize..48, z in 0.1f32..20.0) {
        let cam = Pinhole::new(60.0, 62.0, 31.0, 24.5, 64, 48).unwrap();
        let mut depth = Image::<f32>::new(64, 48, 1);
        depth.data_mut()[j * 64 + i] = z;
        let cloud = backproject(&depth, &cam).unwrap();
        let p = cloud.pixel(i, j);
        let (u, v) = cam.project([p[0] as f64, p[1] as f64, p[2] as f64]).unwrap();
        prop_assert!((u - i as f64).abs() < 1e-3 && (v - j as f64).abs() < 1e-3);
        prop_assert_eq!(cloud.data().iter().filter(|x| x.is_nan()).count(), 3 * (64 * 48 - 1));
        let pts = rgbd_points(&depth, None, &cam, 100.0).unwrap().points;
        prop_assert_eq!(pts.len(), 1);
    }
}

/// Valid range, median and valid fraction of a decoded depth image.
fn stats(d: &Image<f32>) -> (f32, f32, f32, f64) {
    let mut v: Vec<f32> = d.data().iter().copied().filter(|&z| z > 0.0).collect();
    v.sort_by(f32::total_cmp);
    let frac = v.len() as f64 / d.data().len() as f64;
    (v[0], v[v.len() - 1], v[v.len() / 2], frac)
}

// The expected figures below are the ones documented with the data
// (SOURCES-3d.md), computed there by the datasets' own decoding formulas.
#[test]
fn real_nyu_raw_disparity() {
    let Some(dir) = shared_data("rgbd/nyu") else { return };
    let d = read_depth(&dir.join("NYU_depth.pgm"), DepthEncoding::NyuDisparity).unwrap();
    assert_eq!((d.width(), d.height()), (640, 480));
    let (lo, hi, med, frac) = stats(&d);
    assert!((lo - 1.39).abs() < 0.01 && (hi - 6.69).abs() < 0.01, "{lo}..{hi}");
    assert!((med - 3.27).abs() < 0.01, "{med}");
    assert!((1.0 - frac - 0.072).abs() < 0.002, "{frac}");
    let color = read_color(&dir.join("NYU_color.ppm")).unwrap();
    assert_eq!((color.width(), color.height(), color.channels()), (640, 480, 3));
}

#[test]
fn real_sun_tum_redwood() {
    let Some(dir) = shared_data("rgbd") else { return };
    let sun = read_depth(&dir.join("sun/SUN_depth.png"), DepthEncoding::SunRgbd).unwrap();
    let (lo, hi, _, frac) = stats(&sun);
    assert!((lo - 1.06).abs() < 0.01 && (hi - 9.87).abs() < 0.01, "SUN {lo}..{hi}");
    assert!((frac - 0.82).abs() < 0.01, "SUN valid {frac}");
    let tum = read_depth(&dir.join("tum/TUM_depth.png"), DepthEncoding::Tum).unwrap();
    let (lo, hi, _, _) = stats(&tum);
    assert!((lo - 1.46).abs() < 0.01 && (hi - 9.33).abs() < 0.01, "TUM {lo}..{hi}");
    let red = read_depth(&dir.join("redwood_livingroom1/depth/00000.png"), DepthEncoding::Millimetres).unwrap();
    let (lo, hi, _, _) = stats(&red);
    assert!((0.9..1.0).contains(&lo) && (2.6..2.8).contains(&hi), "Redwood {lo}..{hi}");
    let cam = read_open3d_intrinsics(&dir.join("redwood_livingroom1/camera_primesense.json")).unwrap();
    assert_eq!(cam, intrinsics::PRIMESENSE_640X480);
    let color = read_color(&dir.join("redwood_livingroom1/color/00000.jpg")).unwrap();
    let frame = rgbd_points(&red, Some(&color), &cam, 3.0).unwrap();
    assert_eq!(frame.points.len(), red.data().iter().filter(|&&z| z > 0.0).count());
    assert_eq!(frame.colors.unwrap().len(), frame.points.len());
    // A wrong encoding is caught as a file error, not a panic.
    assert!(read_depth(&dir.join("nyu/NYU_color.ppm"), DepthEncoding::NyuDisparity).is_err());
    assert!(matches!(
        read_depth(&dir.join("tum/TUM_color.png"), DepthEncoding::Tum),
        Err(SceneError::DepthFile { .. })
    ));
}

#[test]
fn written_depth_reads_back_in_millimetres_and_npy_keeps_metres() {
    let dir = tempfile::tempdir().unwrap();
    let depth = Image::from_vec(3, 2, 1, vec![1.2344f32, 0.0, 70.0, -1.0, f32::NAN, 2.5]).unwrap();
    let png = dir.path().join("d.png");
    write_depth(&png, &depth).unwrap();
    let back = read_depth(&png, DepthEncoding::Millimetres).unwrap();
    // Millimetres round to the nearest; beyond 65.535 m, negative and NaN depths are "no measurement".
    assert_eq!(back.data(), &[1.234, 0.0, 0.0, 0.0, 0.0, 2.5]);
    let npy = dir.path().join("d.npy");
    write_depth(&npy, &depth).unwrap();
    let arr = parse3d_core::npy::read_npy(&npy).unwrap();
    assert_eq!(arr.shape, vec![2, 3]);
    assert_eq!(arr.data[..3], depth.data()[..3]);
    assert!(matches!(
        write_depth(&dir.path().join("d.exr"), &depth),
        Err(SceneError::Core(CoreError::InvalidParameter { .. }))
    ));
    let rgb = Image::from_vec(1, 1, 3, vec![1.0f32; 3]).unwrap();
    assert!(matches!(write_depth(&png, &rgb), Err(SceneError::Core(CoreError::Shape { .. }))));
}
