//! Region classification for Eq. 4.4: the crop a region classifier sees
//! (contract `region-class`, MODELS.md), the classifier interface, and the
//! candidate score `E = w_f·E_fit + w_c·log P(c|r) + w_b·log P(b|r)`.
//!
//! This module is pure geometry and arithmetic: the network itself runs in
//! `parse3d-infer` (`parse3d_infer::contract::region_class`), wrapped as a
//! [`RegionClassifier`] by the CLI (`parse3d scene --model`), so this crate
//! needs no ONNX Runtime.
//!
//! **The crop** ([`region_crop`]): the region's pixel bounding box grown by
//! [`CROP_MARGIN`] of its longer side on every side and made square about its
//! centre (the aspect is kept; the square may reach past the image), sampled
//! at `size x size` by the nearest pixel (output pixel `(i, j)` reads source
//! pixel `⌊o + (k + ½)·side/size⌋` per axis). Six planar channels: RGB in
//! [0, 1]; depth in metres / [`DEPTH_SCALE_M`]; height above the floor (world
//! z, "RGB-D scene frame") in metres / [`HEIGHT_SCALE_M`]; the region mask (1
//! inside). Every channel is 0 outside the image; depth and height are 0 where
//! the depth is missing. `python/parse3d_train/region_class.py` builds the
//! same crop for training.
//!
//! **The score** ([`candidate_score`]): `E_fit` is the seed's pixel sum, the
//! per-pixel Eq. 4.1 cost ([`FittingCost::total`](crate::align::FittingCost))
//! times the region's pixel count; `P(c|r)` the classifier's probability of
//! the candidate's class; `P(b|r)` its probability of the last, "non-object"
//! (background) class. Lower is better: `w_c < 0` penalises unlikely classes,
//! `w_b > 0` rewards regions unlikely to be background. (This reading of
//! `P(b|r)` is parse3d's: the seed's text was not at hand; the signs of the
//! issue's weights are consistent with it and with no other term of the
//! classifier's output.) `P(b|r)` is the same
//! for every candidate of a region, so it does not change which are kept; it
//! makes scores of different regions comparable.

use nalgebra::Matrix4;
use parse3d_core::{Image, Pinhole};

use crate::SceneError;
use crate::error::check_image_size;

/// The crop side the bundled classifier and the contract use, pixels.
pub const CROP_SIZE: usize = 64;
/// Channels of a crop: R, G, B, depth, height, mask.
pub const CROP_CHANNELS: usize = 6;
/// The bounding box grows by this fraction of its longer side on each side.
pub const CROP_MARGIN: f64 = 0.1;
/// Depth channel: metres divided by this.
pub const DEPTH_SCALE_M: f32 = 10.0;
/// Height channel: metres above the floor divided by this.
pub const HEIGHT_SCALE_M: f32 = 3.0;
/// Probabilities are clamped to at least this before the logarithm.
pub const MIN_PROBABILITY: f64 = 1e-6;

/// A region classifier: class probabilities of one crop.
pub trait RegionClassifier {
    /// The object classes, in output order; the output has one more entry,
    /// the non-object class, last.
    fn classes(&self) -> &[String];
    /// The crop side the classifier takes ([`CROP_SIZE`] for the contract).
    fn crop_size(&self) -> usize;
    /// Probabilities (summing to 1) of `classes()` then non-object, for a
    /// planar `[CROP_CHANNELS, size, size]` crop from [`region_crop`].
    ///
    /// # Errors
    /// [`SceneError::Classifier`] when the network fails or returns
    /// something else than `classes().len() + 1` finite values.
    fn classify(&mut self, crop: &[f32]) -> Result<Vec<f64>, SceneError>;
}

/// What a classifier says about one region.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionPosterior {
    /// `P(c|r)` for each classifier class, in the classifier's order.
    pub classes: Vec<f64>,
    /// `P(b|r)`: the non-object (background) probability.
    pub background: f64,
}

/// The weights of Eq. 4.4 and the class restriction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectionParams {
    /// `w_f`, on `E_fit` (default 1).
    pub w_fit: f64,
    /// `w_c`, on `log P(c|r)` (default −1500).
    pub w_class: f64,
    /// `w_b`, on `log P(b|r)` (default 1300).
    pub w_background: f64,
    /// With a classifier, only the library classes among the classifier's
    /// this many most probable (of those the library holds) are aligned
    /// (default 3; at least 1).
    pub top_classes: usize,
}

impl Default for SelectionParams {
    fn default() -> Self {
        Self { w_fit: 1.0, w_class: -1500.0, w_background: 1300.0, top_classes: 3 }
    }
}

/// Eq. 4.4 of one candidate: `fit_cost` is the per-pixel Eq. 4.1 total,
/// `region_pixels` the region's size, `p_class` and `p_background` the
/// classifier's probabilities (clamped to [`MIN_PROBABILITY`]).
pub fn candidate_score(
    fit_cost: f64,
    region_pixels: usize,
    p_class: f64,
    p_background: f64,
    w: &SelectionParams,
) -> f64 {
    let log = |p: f64| p.max(MIN_PROBABILITY).ln();
    w.w_fit * fit_cost * region_pixels as f64 + w.w_class * log(p_class) + w.w_background * log(p_background)
}

/// The square crop of a region's pixels: `(origin x, origin y, side)` in
/// pixel-edge coordinates (pixel `x` spans `[x, x + 1)`), `None` for no pixels.
pub fn crop_box(pixels: &[u32], width: usize) -> Option<(f64, f64, f64)> {
    let w = width.max(1);
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for &q in pixels {
        let (x, y) = (q as usize % w, q as usize / w);
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x + 1), y0.min(y), y1.max(y + 1));
    }
    if x0 == usize::MAX {
        return None;
    }
    let side = (x1 - x0).max(y1 - y0) as f64 * (1.0 + 2.0 * CROP_MARGIN);
    Some(((x0 + x1) as f64 / 2.0 - side / 2.0, (y0 + y1) as f64 / 2.0 - side / 2.0, side))
}

/// The planar `[CROP_CHANNELS, size, size]` crop of the region `pixels`
/// (row-major indices) of a frame (module docs), with the camera posed in
/// the scene frame by `world_from_camera`.
///
/// # Errors
/// [`SceneError::ImageSize`] when `color` (3 channels) or `depth_m` (1) is
/// not of the camera's size; [`SceneError::Core`] with an invalid parameter
/// for an empty region, a pixel index outside the image, or `size` 0.
pub fn region_crop(
    color: &Image<u8>,
    depth_m: &Image<f32>,
    camera: &Pinhole,
    world_from_camera: &Matrix4<f64>,
    pixels: &[u32],
    size: usize,
) -> Result<Vec<f32>, SceneError> {
    let (w, h) = (camera.width, camera.height);
    check_image_size("colour image", color, (w, h), 3, "the camera's")?;
    check_image_size("depth", depth_m, (w, h), 1, "the camera's")?;
    if size == 0 {
        return Err(SceneError::invalid("crop size", "expected at least 1 pixel, found 0"));
    }
    if let Some(&q) = pixels.iter().find(|&&q| q as usize >= w * h) {
        return Err(SceneError::invalid("region pixels", format!("index {q} is outside the {w} x {h} image")));
    }
    let (ox, oy, side) =
        crop_box(pixels, w).ok_or_else(|| SceneError::invalid("region pixels", "expected at least one pixel"))?;
    let mut mask = vec![false; w * h];
    for &q in pixels {
        mask[q as usize] = true;
    }
    let sample = |o: f64, k: usize, n: usize| {
        let p = (o + (k as f64 + 0.5) * side / size as f64).floor();
        (p >= 0.0 && p < n as f64).then_some(p as usize)
    };
    let xs: Vec<Option<usize>> = (0..size).map(|j| sample(ox, j, w)).collect();
    let plane = size * size;
    let mut out = vec![0.0f32; CROP_CHANNELS * plane];
    let r = world_from_camera.row(2);
    for i in 0..size {
        let Some(y) = sample(oy, i, h) else { continue };
        let ray_y = (y as f64 - camera.cy) / camera.fy;
        for (j, x) in xs.iter().enumerate() {
            let Some(x) = *x else { continue };
            let q = y * w + x;
            let o = i * size + j;
            let rgb = color.pixel(x, y);
            for c in 0..3 {
                out[c * plane + o] = f32::from(rgb[c]) / 255.0;
            }
            let z = depth_m.data()[q];
            if z > 0.0 && z.is_finite() {
                let zf = f64::from(z);
                let ray_x = (x as f64 - camera.cx) / camera.fx;
                let height = r[0] * ray_x * zf + r[1] * ray_y * zf + r[2] * zf + r[3];
                out[3 * plane + o] = z / DEPTH_SCALE_M;
                out[4 * plane + o] = height as f32 / HEIGHT_SCALE_M;
            }
            out[5 * plane + o] = if mask[q] { 1.0 } else { 0.0 };
        }
    }
    Ok(out)
}

/// Runs `classifier` on the crop of one region and checks its answer.
///
/// # Errors
/// Those of [`region_crop`] and of the classifier;
/// [`SceneError::Classifier`] when it returns other than
/// `classes().len() + 1` finite probabilities in [0, 1].
pub fn classify_region(
    classifier: &mut dyn RegionClassifier,
    color: &Image<u8>,
    depth_m: &Image<f32>,
    camera: &Pinhole,
    world_from_camera: &Matrix4<f64>,
    pixels: &[u32],
) -> Result<RegionPosterior, SceneError> {
    let crop = region_crop(color, depth_m, camera, world_from_camera, pixels, classifier.crop_size())?;
    let p = classifier.classify(&crop)?;
    let n = classifier.classes().len();
    if p.len() != n + 1 || p.iter().any(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
        return Err(SceneError::Classifier {
            detail: format!("expected {} probabilities in [0, 1] ({n} classes and non-object), found {p:?}", n + 1),
        });
    }
    Ok(RegionPosterior { background: p[n], classes: p[..n].to_vec() })
}

/// The library classes a region's candidates come from: of the classes both
/// the classifier and the library know (`library_classes`), the `top` most
/// probable, each with its `P(c|r)`, most probable first.
pub fn plausible_classes<'a>(
    classifier_classes: &'a [String],
    posterior: &RegionPosterior,
    library_classes: &[&str],
    top: usize,
) -> Vec<(&'a str, f64)> {
    let mut known: Vec<(&str, f64)> = classifier_classes
        .iter()
        .zip(&posterior.classes)
        .filter(|(c, _)| library_classes.contains(&c.as_str()))
        .map(|(c, &p)| (c.as_str(), p))
        .collect();
    known.sort_by(|a, b| b.1.total_cmp(&a.1));
    known.truncate(top.max(1));
    known
}

#[cfg(test)]
mod tests;
