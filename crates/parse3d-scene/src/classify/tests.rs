use nalgebra::Matrix4;
use parse3d_core::{Image, Pinhole};

use super::*;

/// A 40 x 30 frame whose pixel `(x, y)` has colour `color(x, y)` and depth `depth(x, y)`.
fn frame_of(
    color: impl Fn(usize, usize) -> [u8; 3],
    depth: impl Fn(usize, usize) -> f32,
) -> (Image<u8>, Image<f32>, Pinhole) {
    let (w, h) = (40, 30);
    let camera = Pinhole::new(50.0, 50.0, 19.5, 14.5, w, h).unwrap();
    let mut c = Vec::with_capacity(w * h * 3);
    let mut d = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            c.extend(color(x, y));
            d.push(depth(x, y));
        }
    }
    (Image::from_vec(w, h, 3, c).unwrap(), Image::from_vec(w, h, 1, d).unwrap(), camera)
}

/// A 40 x 30 frame: colour `(x, y, 7)`, depth 2 m except a missing column 5.
fn frame() -> (Image<u8>, Image<f32>, Pinhole) {
    frame_of(|x, y| [x as u8, y as u8, 7], |x, _| if x == 5 { 0.0 } else { 2.0 })
}

/// A level camera at 1.5 m looking along +y: world z = 1.5 − camera y.
fn level_pose() -> Matrix4<f64> {
    Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 1.5, 0.0, 0.0, 0.0, 1.0)
}

fn rect(x0: usize, x1: usize, y0: usize, y1: usize, w: usize) -> Vec<u32> {
    (y0..y1).flat_map(|y| (x0..x1).map(move |x| (y * w + x) as u32)).collect()
}

#[test]
fn crop_box_is_square_grown_and_centred() {
    // 10 wide, 4 tall, from (2, 3): side 10 · 1.2 = 12 about the centre (7, 5).
    let (ox, oy, side) = crop_box(&rect(2, 12, 3, 7, 40), 40).unwrap();
    assert!((side - 12.0).abs() < 1e-12);
    assert!((ox - 1.0).abs() < 1e-12 && (oy - (-1.0)).abs() < 1e-12, "{ox} {oy}");
    assert!(crop_box(&[], 40).is_none());
}

#[test]
fn crop_channels_hold_colour_depth_height_and_mask() {
    let (color, depth, camera) = frame();
    let pixels = rect(10, 20, 10, 20, 40);
    let n = 10;
    let crop = region_crop(&color, &depth, &camera, &level_pose(), &pixels, n).unwrap();
    assert_eq!(crop.len(), CROP_CHANNELS * n * n);
    // side 12 from (9, 9): output (i, j) reads pixel floor(9 + (k + 0.5) · 1.2).
    let src = |k: usize| (9.0 + (k as f64 + 0.5) * 1.2).floor() as usize;
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (src(j), src(i));
            let at = |c: usize| crop[c * n * n + i * n + j];
            assert_eq!(at(0), x as f32 / 255.0);
            assert_eq!(at(1), y as f32 / 255.0);
            assert_eq!(at(2), 7.0 / 255.0);
            assert!((at(3) - 0.2).abs() < 1e-6);
            let height = 1.5 - (y as f64 - 14.5) / 50.0 * 2.0;
            assert!((f64::from(at(4)) - height / 3.0).abs() < 1e-6, "{} vs {height}", at(4));
            let inside = (10..20).contains(&x) && (10..20).contains(&y);
            assert_eq!(at(5), if inside { 1.0 } else { 0.0 });
        }
    }
}

#[test]
fn crop_is_zero_outside_the_image_and_where_depth_is_missing() {
    let (color, depth, camera) = frame();
    // A region at the left edge: the square reaches past x = 0.
    let pixels = rect(0, 8, 0, 20, 40);
    let n = 16;
    let crop = region_crop(&color, &depth, &camera, &level_pose(), &pixels, n).unwrap();
    let (ox, oy, side) = crop_box(&pixels, 40).unwrap();
    for i in 0..n {
        for j in 0..n {
            let x = (ox + (j as f64 + 0.5) * side / n as f64).floor();
            let y = (oy + (i as f64 + 0.5) * side / n as f64).floor();
            let values: Vec<f32> = (0..CROP_CHANNELS).map(|c| crop[c * n * n + i * n + j]).collect();
            if x < 0.0 || y < 0.0 {
                assert!(values.iter().all(|&v| v == 0.0), "({i}, {j}): {values:?}");
            } else if x == 5.0 {
                assert_eq!((values[3], values[4]), (0.0, 0.0));
                assert!(values[2] > 0.0);
            } else {
                assert!(values[3] > 0.0);
            }
        }
    }
}

#[test]
fn bad_crop_inputs_are_errors() {
    let (color, depth, camera) = frame();
    let pose = level_pose();
    assert!(region_crop(&color, &depth, &camera, &pose, &[], 8).is_err());
    assert!(region_crop(&color, &depth, &camera, &pose, &[1200], 8).is_err());
    assert!(region_crop(&color, &depth, &camera, &pose, &[3], 0).is_err());
    let small = Image::<f32>::new(20, 30, 1);
    assert!(matches!(region_crop(&color, &small, &camera, &pose, &[3], 8), Err(SceneError::ImageSize { .. })));
}

#[test]
fn score_follows_eq_4_4() {
    let w = SelectionParams::default();
    let base = candidate_score(0.2, 1000, 0.5, 0.1, &w);
    let expected = 0.2 * 1000.0 - 1500.0 * 0.5f64.ln() + 1300.0 * 0.1f64.ln();
    assert!((base - expected).abs() < 1e-9);
    // A likelier class lowers E; a likelier background raises it; a worse fit raises it.
    assert!(candidate_score(0.2, 1000, 0.9, 0.1, &w) < base);
    assert!(candidate_score(0.2, 1000, 0.5, 0.5, &w) > base);
    assert!(candidate_score(0.3, 1000, 0.5, 0.1, &w) > base);
    // Zero probabilities are clamped, not infinite.
    assert!(candidate_score(0.2, 1000, 0.0, 0.0, &w).is_finite());
}

#[test]
fn plausible_classes_are_the_top_library_classes() {
    let names: Vec<String> = ["chair", "table", "bed", "lamp"].iter().map(|s| s.to_string()).collect();
    let p = RegionPosterior { classes: vec![0.1, 0.2, 0.05, 0.6], background: 0.05 };
    let top = plausible_classes(&names, &p, &["chair", "table", "bed"], 2);
    assert_eq!(top, vec![("table", 0.2), ("chair", 0.1)]);
    assert!(plausible_classes(&names, &p, &["sofa"], 2).is_empty());
}

struct Fixed(Vec<String>, Vec<f64>);

impl RegionClassifier for Fixed {
    fn classes(&self) -> &[String] {
        &self.0
    }
    fn crop_size(&self) -> usize {
        8
    }
    fn classify(&mut self, crop: &[f32]) -> Result<Vec<f64>, SceneError> {
        assert_eq!(crop.len(), CROP_CHANNELS * 64);
        Ok(self.1.clone())
    }
}

#[test]
fn classifier_answers_are_checked() {
    let (color, depth, camera) = frame();
    let pixels = rect(10, 20, 10, 20, 40);
    let names = vec!["chair".to_string(), "bed".to_string()];
    let mut good = Fixed(names.clone(), vec![0.7, 0.2, 0.1]);
    let p = classify_region(&mut good, &color, &depth, &camera, &level_pose(), &pixels).unwrap();
    assert_eq!((p.classes, p.background), (vec![0.7, 0.2], 0.1));
    for bad in [vec![0.7, 0.3], vec![0.5, f64::NAN, 0.5], vec![1.5, -0.5, 0.0]] {
        let mut c = Fixed(names.clone(), bad);
        assert!(matches!(
            classify_region(&mut c, &color, &depth, &camera, &level_pose(), &pixels),
            Err(SceneError::Classifier { .. })
        ));
    }
}

#[test]
fn the_crop_equals_the_training_scripts() {
    // `python/parse3d_train/region_class.py`'s `write_crop_fixture` wrote this crop of the frame below.
    let expected = parse3d_core::npy::read_npy(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/classify/python_crop.npy"),
    )
    .unwrap();
    assert_eq!(expected.shape, [CROP_CHANNELS, 16, 16]);
    let (color, depth, camera) =
        frame_of(|x, y| [x as u8, (2 * y) as u8, 7], |x, _| if x == 5 { 0.0 } else { 1.0 + x as f32 / 40.0 });
    let w = color.width();
    let crop = region_crop(&color, &depth, &camera, &level_pose(), &rect(3, 15, 8, 24, w), 16).unwrap();
    let d = crop.iter().zip(&expected.data).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(d < 1e-5, "max |diff| = {d}");
}
