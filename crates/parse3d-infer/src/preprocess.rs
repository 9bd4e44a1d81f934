//! Pre-processing of images into network tensors: resizing with the right
//! filter, left-right flips and the planar (`C x H x W`) layout ONNX models
//! take.
//!
//! Resizing is separable. Along an axis that shrinks, each output pixel is
//! the area-weighted mean of the input pixels it covers (a box filter, the
//! equivalent of OpenCV's `INTER_AREA`), so no input pixel is skipped and no
//! aliasing appears. Along an axis that grows (or keeps its size), output
//! pixels are bilinear samples at their centres, with pixel centres at
//! `i + 0.5` as in CONVENTIONS.md ("Panorama (equirectangular) frame"); the
//! same size is an exact copy. For panoramas the horizontal axis wraps around
//! (column −1 is column `W − 1`), the vertical axis is clamped at the poles.
//!
//! ```
//! use parse3d_core::Image;
//! use parse3d_infer::preprocess::{resize, Wrap};
//! let img = Image::from_vec(4, 1, 1, vec![0.0f32, 1.0, 2.0, 3.0])?;
//! let half = resize(&img, 2, 1, Wrap::Horizontal)?;
//! assert_eq!(half.data(), &[0.5, 2.5]);
//! # Ok::<(), parse3d_core::CoreError>(())
//! ```

use parse3d_core::{CoreError, Image};
use rayon::prelude::*;

/// How the resampler treats samples beyond the left and right edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// Clamp at every edge (perspective images).
    None,
    /// Wrap around horizontally, clamp vertically (equirectangular panoramas).
    Horizontal,
}

/// The taps of a 1-D resampling: for output `j`, `weights[offsets[j]..offsets[j + 1]]`
/// applied to input indices `indices[...]`.
#[derive(Debug, Clone)]
struct Taps {
    offsets: Vec<usize>,
    indices: Vec<usize>,
    weights: Vec<f32>,
}

impl Taps {
    fn new(src: usize, dst: usize, wrap: bool) -> Self {
        let mut offsets = Vec::with_capacity(dst + 1);
        let mut indices = Vec::new();
        let mut weights = Vec::new();
        offsets.push(0);
        let scale = src as f64 / dst as f64;
        for j in 0..dst {
            if dst < src {
                let (a, b) = (j as f64 * scale, (j + 1) as f64 * scale);
                let first = a.floor() as usize;
                let last = (b.ceil() as usize).min(src);
                for i in first..last {
                    let overlap = (b.min(i as f64 + 1.0) - a.max(i as f64)).max(0.0);
                    if overlap > 0.0 {
                        indices.push(i);
                        weights.push((overlap / scale) as f32);
                    }
                }
            } else {
                let x = (j as f64 + 0.5) * scale - 0.5;
                let i0 = x.floor();
                let t = x - i0;
                let i0 = i0 as i64;
                for (i, w) in [(i0, 1.0 - t), (i0 + 1, t)] {
                    if w <= 0.0 {
                        continue;
                    }
                    let n = src as i64;
                    let idx = if wrap { i.rem_euclid(n) } else { i.clamp(0, n - 1) };
                    indices.push(idx as usize);
                    weights.push(w as f32);
                }
            }
            offsets.push(indices.len());
        }
        Self { offsets, indices, weights }
    }

    #[inline]
    fn of(&self, j: usize) -> (&[usize], &[f32]) {
        let (a, b) = (self.offsets[j], self.offsets[j + 1]);
        (&self.indices[a..b], &self.weights[a..b])
    }
}

/// Resizes `img` to `width x height` (see the module docs for the filters).
///
/// # Errors
/// [`CoreError`] (shape or invalid value) on an empty image or an empty
/// target size.
pub fn resize(img: &Image<f32>, width: usize, height: usize, wrap: Wrap) -> Result<Image<f32>, CoreError> {
    if img.is_empty() {
        return Err(CoreError::shape("image to resize", "at least 1 x 1 pixels", "an empty image"));
    }
    if width == 0 || height == 0 {
        return Err(CoreError::invalid("resize target", format!("must be at least 1 x 1, got {width} x {height}")));
    }
    let (sw, sh, c) = (img.width(), img.height(), img.channels());
    if (sw, sh) == (width, height) {
        return Ok(img.clone());
    }
    let tx = Taps::new(sw, width, wrap == Wrap::Horizontal);
    let ty = Taps::new(sh, height, false);
    // Horizontal pass: sh rows of `width` pixels.
    let mut mid = vec![0f32; sh * width * c];
    mid.par_chunks_mut(width * c).enumerate().for_each(|(y, out)| {
        let row = img.row(y);
        for x in 0..width {
            let (idx, w) = tx.of(x);
            let o = &mut out[x * c..(x + 1) * c];
            for (&i, &wi) in idx.iter().zip(w) {
                for k in 0..c {
                    o[k] += wi * row[i * c + k];
                }
            }
        }
    });
    // Vertical pass.
    let mut out = vec![0f32; height * width * c];
    out.par_chunks_mut(width * c).enumerate().for_each(|(y, orow)| {
        let (idx, w) = ty.of(y);
        for (&i, &wi) in idx.iter().zip(w) {
            let src = &mid[i * width * c..(i + 1) * width * c];
            for (o, s) in orow.iter_mut().zip(src) {
                *o += wi * s;
            }
        }
    });
    Image::from_vec(width, height, c, out)
}

/// The image mirrored left-right (column `i` becomes column `W − 1 − i`). For
/// a panorama this maps longitude `lon` to `−lon`.
pub fn flip_horizontal(img: &Image<f32>) -> Image<f32> {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    let mut out = vec![0f32; w * h * c];
    if w > 0 && h > 0 {
        out.par_chunks_mut(w * c).enumerate().for_each(|(y, orow)| {
            let row = img.row(y);
            for x in 0..w {
                orow[x * c..(x + 1) * c].copy_from_slice(&row[(w - 1 - x) * c..(w - x) * c]);
            }
        });
    }
    Image::from_vec(w, h, c, out).unwrap_or_else(|_| img.clone())
}

/// Mirrors every row of a planar C-order tensor whose last axis has `width`
/// values (a `[.., W]` network output) in place.
pub fn flip_last_axis(data: &mut [f32], width: usize) {
    if width > 1 {
        data.par_chunks_mut(width).for_each(|row| row.reverse());
    }
}

/// Appends the channels of `images` (all the same size) as planes of a planar
/// `C x H x W` tensor in `out`, which is cleared first. Returns the total
/// number of channels.
///
/// # Errors
/// [`CoreError`] when `images` is empty or the images differ in size.
pub fn to_planar(images: &[&Image<f32>], out: &mut Vec<f32>) -> Result<usize, CoreError> {
    out.clear();
    let Some(first) = images.first() else {
        return Err(CoreError::invalid("network input", "no image given"));
    };
    let (w, h) = (first.width(), first.height());
    let mut total = 0;
    for img in images {
        if (img.width(), img.height()) != (w, h) {
            return Err(CoreError::shape(
                "network input planes",
                format!("{w} x {h} like the first"),
                format!("{} x {}", img.width(), img.height()),
            ));
        }
        total += img.channels();
    }
    out.resize(total * w * h, 0.0);
    let mut plane = 0;
    for img in images {
        let c = img.channels();
        let data = img.data();
        for k in 0..c {
            let dst = &mut out[(plane + k) * w * h..(plane + k + 1) * w * h];
            dst.par_iter_mut().enumerate().for_each(|(p, v)| *v = data[p * c + k]);
        }
        plane += c;
    }
    Ok(total)
}

/// Checks that a panorama has the 2:1 aspect ratio of an equirectangular
/// image (within one pixel), naming `what` in the error.
///
/// # Errors
/// [`CoreError::InvalidParameter`] when `width` is not
/// `2 x height` within one pixel (or the image is empty); resize or
/// re-project the image.
pub fn check_equirect(what: &str, width: usize, height: usize) -> Result<(), CoreError> {
    if height == 0 || width.abs_diff(2 * height) > 1 {
        return Err(CoreError::invalid(
            what,
            format!(
                "{width} x {height} is not an equirectangular panorama, which has width = 2 x height (e.g. \
                 1024 x 512); resize or re-project it, or for a perspective photo use a perspective contract"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn row(v: &[f32]) -> Image<f32> {
        Image::from_vec(v.len(), 1, 1, v.to_vec()).unwrap()
    }

    #[test]
    fn area_downscale_known_answers() {
        let r = resize(&row(&[0.0, 1.0, 2.0, 3.0]), 2, 1, Wrap::None).unwrap();
        assert_eq!(r.data(), &[0.5, 2.5]);
        // 3 -> 2: [0, 1.5) and [1.5, 3).
        let r = resize(&row(&[0.0, 3.0, 6.0]), 2, 1, Wrap::None).unwrap();
        assert!((r.data()[0] - (0.0 + 0.5 * 3.0) / 1.5).abs() < 1e-6);
        assert!((r.data()[1] - (0.5 * 3.0 + 6.0) / 1.5).abs() < 1e-6);
    }

    #[test]
    fn bilinear_upscale_wraps_or_clamps() {
        let wrapped = resize(&row(&[0.0, 1.0]), 4, 1, Wrap::Horizontal).unwrap();
        assert_eq!(wrapped.data(), &[0.25, 0.25, 0.75, 0.75]);
        let clamped = resize(&row(&[0.0, 1.0]), 4, 1, Wrap::None).unwrap();
        assert_eq!(clamped.data(), &[0.0, 0.25, 0.75, 1.0]);
    }

    #[test]
    fn vertical_axis_is_clamped_even_for_panoramas() {
        let col = Image::from_vec(1, 2, 1, vec![0.0, 1.0]).unwrap();
        let r = resize(&col, 1, 4, Wrap::Horizontal).unwrap();
        assert_eq!(r.data(), &[0.0, 0.25, 0.75, 1.0]);
    }

    #[test]
    fn empty_inputs_are_errors() {
        let empty = Image::<f32>::from_vec(0, 0, 3, vec![]).unwrap();
        assert!(resize(&empty, 4, 2, Wrap::None).is_err());
        assert!(resize(&row(&[1.0]), 0, 1, Wrap::None).is_err());
        assert!(to_planar(&[], &mut Vec::new()).is_err());
    }

    #[test]
    fn planar_layout() {
        let a = Image::from_vec(2, 1, 2, vec![1.0, 2.0, 3.0, 4.0]).unwrap();
        let b = Image::from_vec(2, 1, 1, vec![5.0, 6.0]).unwrap();
        let mut out = Vec::new();
        assert_eq!(to_planar(&[&a, &b], &mut out).unwrap(), 3);
        assert_eq!(out, vec![1.0, 3.0, 2.0, 4.0, 5.0, 6.0]);
        let c = Image::from_vec(1, 1, 1, vec![0.0]).unwrap();
        assert!(to_planar(&[&a, &c], &mut out).is_err());
    }

    #[test]
    fn aspect_check() {
        assert!(check_equirect("pano", 1024, 512).is_ok());
        assert!(check_equirect("pano", 1025, 512).is_ok());
        let e = check_equirect("pano", 640, 480).unwrap_err().to_string();
        assert!(e.contains("640 x 480 is not an equirectangular") && e.contains("width = 2 x height"), "{e}");
        assert!(!e.contains("expected shape"), "{e}");
    }

    proptest! {
        #[test]
        fn resize_preserves_constants_and_mean(w in 1usize..40, h in 1usize..20, tw in 1usize..40, th in 1usize..20,
                                               v in 0.0f32..1.0) {
            let img = Image::from_vec(w, h, 3, vec![v; w * h * 3]).unwrap();
            let r = resize(&img, tw, th, Wrap::Horizontal).unwrap();
            prop_assert_eq!((r.width(), r.height(), r.channels()), (tw, th, 3));
            for x in r.data() {
                prop_assert!((x - v).abs() < 1e-5);
            }
        }

        #[test]
        fn area_downscale_keeps_the_mean(w in 2usize..64, k in 1usize..4, seed in 0u32..1000) {
            // Integer-ratio downscales keep the image mean exactly (box filter).
            let src_w = w * k;
            let data: Vec<f32> = (0..src_w).map(|i| (((i as u32).wrapping_mul(2654435761u32) ^ seed) % 1000) as f32 / 1000.0).collect();
            let r = resize(&row(&data), w, 1, Wrap::Horizontal).unwrap();
            let m0: f32 = data.iter().sum::<f32>() / src_w as f32;
            let m1: f32 = r.data().iter().sum::<f32>() / w as f32;
            prop_assert!((m0 - m1).abs() < 1e-4);
        }

        #[test]
        fn flip_commutes_with_panorama_resize(w in 1usize..30, tw in 1usize..30, seed in 0u32..1000) {
            let data: Vec<f32> = (0..w).map(|i| (((i as u32).wrapping_mul(2654435761u32) ^ seed) % 997) as f32 / 997.0).collect();
            let img = row(&data);
            let a = flip_horizontal(&resize(&img, tw, 1, Wrap::Horizontal).unwrap());
            let b = resize(&flip_horizontal(&img), tw, 1, Wrap::Horizontal).unwrap();
            for (x, y) in a.data().iter().zip(b.data()) {
                prop_assert!((x - y).abs() < 1e-5);
            }
        }

        #[test]
        fn double_flip_is_identity(w in 1usize..30, h in 1usize..5) {
            let data: Vec<f32> = (0..w * h * 3).map(|i| i as f32).collect();
            let img = Image::from_vec(w, h, 3, data.clone()).unwrap();
            let twice = flip_horizontal(&flip_horizontal(&img));
            prop_assert_eq!(twice.data(), &data[..]);
            let mut d = data.clone();
            flip_last_axis(&mut d, w);
            flip_last_axis(&mut d, w);
            prop_assert_eq!(d, data);
        }
    }
}
