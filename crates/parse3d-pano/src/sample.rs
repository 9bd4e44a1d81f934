//! Pixel types and bilinear sampling of panoramas and plain images.
//!
//! [`Sample`] is the value type of an image that the projections of this
//! crate can resample: `u8` (rounded to the nearest value) and `f32`.
//! [`bilinear_equirect`] samples an equirectangular panorama at continuous
//! pixel-index coordinates (integers are pixel centres, see `CONVENTIONS.md`,
//! "Panorama (equirectangular) frame"), wrapping across the ±180° seam;
//! [`bilinear_clamped`] samples a plain image (a perspective view, a cube
//! face), clamping to its border.
//!
//! ```
//! use parse3d_core::Image;
//! use parse3d_pano::sample::bilinear_equirect;
//!
//! // A 4x2 panorama whose columns hold 0, 100, 200, 40.
//! let img = Image::from_vec(4, 2, 1, vec![0u8, 100, 200, 40, 0, 100, 200, 40]).unwrap();
//! let mut out = [0u8; 1];
//! bilinear_equirect(&img, 1.5, 0.0, &mut out);
//! assert_eq!(out[0], 150);
//! // Half-way between the last column and the first: wraps across the seam.
//! bilinear_equirect(&img, 3.5, 0.0, &mut out);
//! assert_eq!(out[0], 20);
//! ```

use std::f64::consts::{PI, TAU};

use parse3d_core::fast_math::{atan2 as fast_atan2, atan2_f32 as fast_atan2_f32};
use parse3d_core::{CoreError, Image};

use crate::PanoError;

/// A pixel value type that can be interpolated.
///
/// Interpolation runs in `f32`; [`Sample::from_f32`] converts back, rounding
/// to the nearest value and saturating for integer types.
pub trait Sample: Copy + Send + Sync + Default + 'static {
    /// The value as `f32`, unscaled (a `u8` 200 becomes 200.0).
    fn to_f32(self) -> f32;
    /// The nearest value of this type to `v`; integer types clamp to their
    /// range and map NaN to 0.
    fn from_f32(v: f32) -> Self;
    /// The index of the first NaN or infinite value of `values`, if any.
    fn first_non_finite(values: &[Self]) -> Option<usize>;

    /// Blends four pixels with bilinear weights `fx` (toward `p10`/`p11`) and `fy` (toward `p01`/`p11`), both in
    /// `[0, 1]`, into `out` (`out.len()` values). The default interpolates in `f32`.
    #[inline(always)]
    fn blend4(p00: &[Self], p10: &[Self], p01: &[Self], p11: &[Self], fx: f32, fy: f32, out: &mut [Self]) {
        let w00 = (1.0 - fx) * (1.0 - fy);
        let w10 = fx * (1.0 - fy);
        let w01 = (1.0 - fx) * fy;
        let w11 = fx * fy;
        for ((((o, a), b), c), d) in out.iter_mut().zip(p00).zip(p10).zip(p01).zip(p11) {
            *o = Self::from_f32(w00 * a.to_f32() + w10 * b.to_f32() + w01 * c.to_f32() + w11 * d.to_f32());
        }
    }

    /// [`Sample::blend4`] with the weights of a precomputed tap, which carries them both as `f32` (`fx`, `fy`)
    /// and in fixed point (`wx`, `wy`, in 1/2048 steps); each type reads the form it blends with.
    #[inline(always)]
    fn blend4_tap(p00: &[Self], p10: &[Self], p01: &[Self], p11: &[Self], tap: TapWeights, out: &mut [Self]) {
        Self::blend4(p00, p10, p01, p11, tap.fx, tap.fy, out);
    }
}

/// The bilinear weights of one precomputed tap, toward the right column (`x`) and the bottom row (`y`): as
/// `f32` in `[0, 1]`, and in fixed point with 11 fractional bits (steps of 1/2048).
#[derive(Clone, Copy, Debug)]
pub struct TapWeights {
    /// Weight toward the right column.
    pub fx: f32,
    /// Weight toward the bottom row.
    pub fy: f32,
    /// `fx` in fixed point, in `[0, 2048]`.
    pub wx: u32,
    /// `fy` in fixed point, in `[0, 2048]`.
    pub wy: u32,
}

/// `f` in `[0, 1]` as a fixed-point weight in `[0, 2048]`, rounded to nearest; NaN gives 0.
#[inline(always)]
fn fixed_weight(f: f32) -> u32 {
    const ONE: f32 = (1 << U8_WEIGHT_BITS) as f32;
    let v = f * ONE;
    // NaN compares false and ends up at 0.
    let v = if v > 0.0 { if v < ONE { v } else { ONE } } else { 0.0 };
    let (i, frac) = floor_small(v);
    (i + (frac >= 0.5) as i32) as u32
}

/// 2²³: adding it to an `f32` in `[0, 2²²)` rounds the value to an integer held in the low mantissa bits.
const ROUNDING_MAGIC: f32 = 8_388_608.0;

/// The floor of `x` and the fraction `x − floor(x)`, for `x` in `[0, 2²²)`, with float adds and selects only
/// (Rust's saturating float-to-int casts keep such loops from vectorising). Any other `x`, NaN included,
/// gives some integer and fraction without panicking.
#[inline(always)]
fn floor_small(x: f32) -> (i32, f32) {
    let t = x + ROUNDING_MAGIC;
    // `t − 2²³` is `x` rounded to nearest (IEEE arithmetic, never reassociated); step down when it rounded up.
    let r = t - ROUNDING_MAGIC;
    let up = r > x;
    let i = (t.to_bits() as i32).wrapping_sub(ROUNDING_MAGIC.to_bits() as i32).wrapping_sub(up as i32);
    (i, x - if up { r - 1.0 } else { r })
}

/// The fixed-point bilinear blend of four `u8` pixels with weights `wx`, `wy` in `[0, 2048]`: exact integer
/// sums, rounded to nearest.
#[inline(always)]
fn blend4_fixed(p00: &[u8], p10: &[u8], p01: &[u8], p11: &[u8], wx: u32, wy: u32, out: &mut [u8]) {
    const ONE: u32 = 1 << U8_WEIGHT_BITS;
    let (w00, w10) = ((ONE - wx) * (ONE - wy), wx * (ONE - wy));
    let (w01, w11) = ((ONE - wx) * wy, wx * wy);
    let half = 1u32 << (2 * U8_WEIGHT_BITS - 1);
    for ((((o, &a), &b), &c), &d) in out.iter_mut().zip(p00).zip(p10).zip(p01).zip(p11) {
        let v = w00 * a as u32 + w10 * b as u32 + w01 * c as u32 + w11 * d as u32 + half;
        *o = (v >> (2 * U8_WEIGHT_BITS)) as u8;
    }
}

/// Fractional bits of the fixed-point bilinear weights of `u8` images: positions are resolved to 1/2048 pixel.
const U8_WEIGHT_BITS: u32 = 11;

impl Sample for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }

    #[inline(always)]
    fn from_f32(v: f32) -> Self {
        // `as` saturates and maps NaN to 0.
        (v + 0.5) as u8
    }

    fn first_non_finite(_values: &[Self]) -> Option<usize> {
        None
    }

    /// Fixed-point bilinear blend: weights in 1/2048 steps per axis, exact integer sums, rounded to nearest
    /// (within one level of the `f32` blend, and several times cheaper than four `u8` → `f32` conversions per
    /// channel). A NaN weight counts as 0.
    #[inline(always)]
    fn blend4(p00: &[Self], p10: &[Self], p01: &[Self], p11: &[Self], fx: f32, fy: f32, out: &mut [Self]) {
        blend4_fixed(p00, p10, p01, p11, fixed_weight(fx), fixed_weight(fy), out);
    }

    #[inline(always)]
    fn blend4_tap(p00: &[Self], p10: &[Self], p01: &[Self], p11: &[Self], tap: TapWeights, out: &mut [Self]) {
        blend4_fixed(p00, p10, p01, p11, tap.wx, tap.wy, out);
    }
}

impl Sample for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }

    #[inline(always)]
    fn from_f32(v: f32) -> Self {
        v
    }

    fn first_non_finite(values: &[Self]) -> Option<usize> {
        values.iter().position(|v| !v.is_finite())
    }
}

/// Blends four pixels with bilinear weights `fx` (toward the `*1*` column)
/// and `fy` (toward the `*_1` row) into `out`, by [`Sample::blend4`].
#[inline(always)]
pub(crate) fn blend4<T: Sample>(p00: &[T], p10: &[T], p01: &[T], p11: &[T], fx: f32, fy: f32, out: &mut [T]) {
    T::blend4(p00, p10, p01, p11, fx, fy, out);
}

/// Row index and weight of a continuous row `py` clamped to `[0, h − 1]`.
#[inline(always)]
fn clamped_axis(p: f64, n: usize) -> (usize, usize, f32) {
    let max = (n - 1) as f64;
    // NaN compares false both ways and ends up at 0.
    let p = if p > 0.0 { if p < max { p } else { max } } else { 0.0 };
    let p0 = p.floor();
    let i0 = p0 as usize;
    let i1 = if i0 + 1 < n { i0 + 1 } else { i0 };
    (i0, i1, (p - p0) as f32)
}

/// Samples the equirectangular panorama `img` at continuous pixel-index
/// coordinates `(px, py)` (integers are pixel centres) with bilinear
/// interpolation, writing one value per channel into `out`.
///
/// Columns wrap across the ±180° seam; rows are clamped to the first and last
/// row. Only `min(out.len(), img.channels())` values are written. An empty
/// image writes `T::default()`; non-finite coordinates never panic (they give
/// NaN for `f32` and 0 for `u8`, or a clamped border value).
#[inline]
pub fn bilinear_equirect<T: Sample>(img: &Image<T>, px: f64, py: f64, out: &mut [T]) {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    if w == 0 || h == 0 {
        out.fill(T::default());
        return;
    }
    // Coordinates from the projections lie within one turn; wrap the rest (and NaN, which stays NaN) by the
    // floating-point remainder, as the row gather does.
    let wf = w as f64;
    let (x0, fx) = if (-1.0..wf).contains(&px) {
        let x0f = px.floor();
        (if x0f < 0.0 { w - 1 } else { x0f as usize }, (px - x0f) as f32)
    } else {
        let xw = px.rem_euclid(wf);
        let x0 = (xw as usize).min(w - 1);
        (x0, (xw - x0 as f64) as f32)
    };
    let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
    let (y0, y1, fy) = clamped_axis(py, h);
    let data = img.data();
    let (r0, r1) = (y0 * w, y1 * w);
    let n = c.min(out.len());
    let at = |o: usize| &data[o * c..o * c + n];
    blend4(at(r0 + x0), at(r0 + x1), at(r1 + x0), at(r1 + x1), fx, fy, &mut out[..n]);
}

/// Samples the plain image `img` at continuous coordinates `(x, y)` (OpenCV
/// convention: integers are pixel centres) with bilinear interpolation,
/// clamping both coordinates to the image. Writes
/// `min(out.len(), img.channels())` values; an empty image writes
/// `T::default()`.
///
/// ```
/// use parse3d_core::Image;
/// use parse3d_pano::sample::bilinear_clamped;
///
/// let img = Image::from_vec(2, 2, 1, vec![0.0f32, 1.0, 2.0, 3.0]).unwrap();
/// let mut out = [0.0f32];
/// bilinear_clamped(&img, 0.5, 0.5, &mut out);
/// assert!((out[0] - 1.5).abs() < 1e-6);
/// bilinear_clamped(&img, -3.0, 9.0, &mut out); // clamped to pixel (0, 1)
/// assert_eq!(out[0], 2.0);
/// ```
#[inline]
pub fn bilinear_clamped<T: Sample>(img: &Image<T>, x: f64, y: f64, out: &mut [T]) {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    if w == 0 || h == 0 {
        out.fill(T::default());
        return;
    }
    let (x0, x1, fx) = clamped_axis(x, w);
    let (y0, y1, fy) = clamped_axis(y, h);
    let data = img.data();
    let (r0, r1) = (y0 * w, y1 * w);
    let n = c.min(out.len());
    let at = |o: usize| &data[o * c..o * c + n];
    blend4(at(r0 + x0), at(r0 + x1), at(r1 + x0), at(r1 + x1), fx, fy, &mut out[..n]);
}

/// Continuous equirectangular pixel `(px, py)` of a ray of any non-zero
/// length, `px` in `[−0.5, w − 0.5)`; the fast counterpart of
/// [`parse3d_core::equirect::px_from_ray`] used in the per-pixel loops
/// (through [`parse3d_core::fast_math::atan2`]).
#[inline(always)]
pub(crate) fn fast_px_from_ray(r: [f64; 3], w: usize, h: usize) -> (f64, f64) {
    let lon = fast_atan2(r[0], r[1]);
    let lat = fast_atan2(r[2], (r[0] * r[0] + r[1] * r[1]).sqrt());
    let wf = w as f64;
    let mut px = (lon / TAU + 0.5) * wf - 0.5;
    if px < -0.5 {
        px += wf;
    } else if px >= wf - 0.5 {
        px -= wf;
    }
    (px, (0.5 - lat / PI) * h as f64 - 0.5)
}

/// Per-task scratch rows of the two-pass projection loops: ray components
/// (`x`, `y`, `z`) and the equirectangular coordinates (`px`, `py`) of one
/// output row, allocated once per rayon task and reused for every row.
pub(crate) struct RowScratch {
    /// Ray x components.
    pub(crate) x: Vec<f32>,
    /// Ray y components.
    pub(crate) y: Vec<f32>,
    /// Ray z components.
    pub(crate) z: Vec<f32>,
    /// Continuous panorama columns.
    pub(crate) px: Vec<f32>,
    /// Continuous panorama rows.
    pub(crate) py: Vec<f32>,
    /// Bilinear taps of `px`, `py`.
    taps: Taps,
}

/// The four bilinear taps of a row of sample positions: left and right columns, top and bottom row offsets
/// (`row · w`), and the weights toward the right column and the bottom row, as `f32` and in fixed point.
struct Taps {
    x0: Vec<u32>,
    x1: Vec<u32>,
    r0: Vec<u32>,
    r1: Vec<u32>,
    fx: Vec<f32>,
    fy: Vec<f32>,
    wx: Vec<u32>,
    wy: Vec<u32>,
}

impl Taps {
    fn new(n: usize) -> Self {
        let (x0, x1, r0, r1) = (vec![0; n], vec![0; n], vec![0; n], vec![0; n]);
        let (fx, fy, wx, wy) = (vec![0.0; n], vec![0.0; n], vec![0; n], vec![0; n]);
        Self { x0, x1, r0, r1, fx, fy, wx, wy }
    }

    /// Fills the taps of the positions `px`, `py` on a `w x h` panorama (columns wrap, rows clamp) in one
    /// branch-free, vectorisable pass. Returns false, leaving the taps unusable, when some column lies outside
    /// `[−1, w)` or is NaN (the projections never give one); the caller then samples pixel by pixel.
    #[inline(always)]
    fn fill(&mut self, px: &[f32], py: &[f32], w: usize, h: usize) -> bool {
        // Indices are i32 and floors come from `floor_small`, so that the loop vectorises; larger images take the
        // per-pixel path.
        if w >= 1 << 22 || h >= 1 << 22 || w.checked_mul(h).is_none_or(|n| n > i32::MAX as usize) {
            return false;
        }
        let (wi, hi) = (w as i32, h as i32);
        let (wf1, ymax) = ((w + 1) as f32, (h - 1) as f32);
        let n = px.len().min(py.len()).min(self.x0.len());
        // Two single-input passes with the slices cut to one length, so that each compiles to vector code.
        let (px, x0s, x1s) = (&px[..n], &mut self.x0[..n], &mut self.x1[..n]);
        let (fxs, wxs) = (&mut self.fx[..n], &mut self.wx[..n]);
        let mut outside = 0u32;
        for k in 0..n {
            // Shifted by one column, into the range of `floor_small` for every column in [-1, w).
            let xs = px[k] + 1.0;
            outside += !(xs >= 0.0 && xs < wf1) as u32;
            let (x0p, _) = floor_small(xs);
            // The fraction from the unshifted column, as the per-pixel gather takes it.
            let f = px[k] - (x0p - 1) as f32;
            let (x0p, f) = if f < 0.0 && x0p > 0 { (x0p - 1, f + 1.0) } else { (x0p, f) };
            fxs[k] = f;
            wxs[k] = fixed_weight(f);
            let c0 = if x0p <= 0 { wi - 1 } else { x0p - 1 };
            let c0 = if c0 < wi { c0 } else { wi - 1 };
            x0s[k] = c0 as u32;
            x1s[k] = if c0 + 1 == wi { 0 } else { c0 + 1 } as u32;
        }
        let (py, r0s, r1s) = (&py[..n], &mut self.r0[..n], &mut self.r1[..n]);
        let (fys, wys) = (&mut self.fy[..n], &mut self.wy[..n]);
        for k in 0..n {
            // NaN compares false both ways and ends up at 0.
            let y = py[k];
            let yc = if y > 0.0 { if y < ymax { y } else { ymax } } else { 0.0 };
            let (y0, f) = floor_small(yc);
            fys[k] = f;
            wys[k] = fixed_weight(f);
            r0s[k] = (y0 * wi) as u32;
            r1s[k] = (if y0 + 1 < hi { y0 + 1 } else { y0 } * wi) as u32;
        }
        outside == 0
    }
}

impl RowScratch {
    /// Scratch for rows of `n` pixels.
    pub(crate) fn new(n: usize) -> Self {
        let taps = Taps::new(n);
        Self { x: vec![0.0; n], y: vec![0.0; n], z: vec![0.0; n], px: vec![0.0; n], py: vec![0.0; n], taps }
    }

    /// First pass: the panorama coordinates of the rays in `x`, `y`, `z`
    /// (any non-zero length) into `px`, `py`, as [`fast_px_from_ray`] but in
    /// `f32` and vectorised. Second pass: the bilinear gather of `img` at
    /// those coordinates into `out` (one pixel of `img.channels()` values per
    /// ray).
    ///
    /// Both passes are compiled twice: for the baseline CPU, and with AVX2 and FMA, which runs wherever the CPU
    /// has them (the two give bit-identical results: the arithmetic is the same IEEE operations, never fused).
    pub(crate) fn project_and_gather<T: Sample>(&mut self, img: &Image<T>, out: &mut [T]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: `project_and_gather_avx2` only needs the CPU to have AVX2 and FMA, checked just above.
            #[allow(unsafe_code)]
            unsafe {
                self.project_and_gather_avx2(img, out)
            };
            return;
        }
        self.project_and_gather_portable(img, out);
    }

    /// [`RowScratch::project_and_gather`] compiled for CPUs with AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn project_and_gather_avx2<T: Sample>(&mut self, img: &Image<T>, out: &mut [T]) {
        self.project_and_gather_portable(img, out);
    }

    /// The two passes of [`RowScratch::project_and_gather`], inlined into each CPU-specific version.
    #[inline(always)]
    fn project_and_gather_portable<T: Sample>(&mut self, img: &Image<T>, out: &mut [T]) {
        let (w, h) = (img.width(), img.height());
        px_from_rays_row(&self.x, &self.y, &self.z, w, h, &mut self.px, &mut self.py);
        if w == 0 || h == 0 || img.channels() == 0 || !self.taps.fill(&self.px, &self.py, w, h) {
            gather_equirect_row(img, &self.px, &self.py, out);
            return;
        }
        match img.channels() {
            1 => gather_taps::<T, 1>(img, &self.taps, out),
            3 => gather_taps::<T, 3>(img, &self.taps, out),
            4 => gather_taps::<T, 4>(img, &self.taps, out),
            _ => gather_taps::<T, 0>(img, &self.taps, out),
        }
    }
}

/// The bilinear samples of `img` at the filled `taps` into `out` (`N` channels, or any count for `N = 0`).
#[inline(always)]
fn gather_taps<T: Sample, const N: usize>(img: &Image<T>, taps: &Taps, out: &mut [T]) {
    let c = if N == 0 { img.channels() } else { N };
    let data = img.data();
    let at = |k: usize| &data[k * c..k * c + c];
    let cols = taps.x0.iter().zip(&taps.x1);
    let rows = taps.r0.iter().zip(&taps.r1);
    let weights = taps.fx.iter().zip(&taps.fy).zip(taps.wx.iter().zip(&taps.wy));
    for (((o, (&x0, &x1)), (&r0, &r1)), ((&fx, &fy), (&wx, &wy))) in
        out.chunks_exact_mut(c).zip(cols).zip(rows).zip(weights)
    {
        let (x0, x1, r0, r1) = (x0 as usize, x1 as usize, r0 as usize, r1 as usize);
        let tap = TapWeights { fx, fy, wx, wy };
        T::blend4_tap(at(r0 + x0), at(r0 + x1), at(r1 + x0), at(r1 + x1), tap, o);
    }
}

/// Equirectangular coordinates (`px` in `[−0.5, w − 0.5)`, `py`) of the rays
/// `(x[i], y[i], z[i])`, written to `px[i]`, `py[i]`; a branch-free loop the
/// compiler vectorises. Columns are accurate to about 1e-4 pixel on a
/// 1024-wide panorama (the `f32` spacing there).
#[inline(always)]
pub(crate) fn px_from_rays_row(x: &[f32], y: &[f32], z: &[f32], w: usize, h: usize, px: &mut [f32], py: &mut [f32]) {
    use std::f32::consts::{PI, TAU};
    let wf = w as f32;
    let (sx, ox) = (wf / TAU, 0.5 * wf - 0.5);
    let (sy, oy) = (-(h as f32) / PI, 0.5 * h as f32 - 0.5);
    let rays = x.iter().zip(y).zip(z);
    for (((&rx, &ry), &rz), (qx, qy)) in rays.zip(px.iter_mut().zip(py.iter_mut())) {
        let lon = fast_atan2_f32(rx, ry);
        let lat = fast_atan2_f32(rz, (rx * rx + ry * ry).sqrt());
        let p = lon * sx + ox;
        let p = if p < -0.5 { p + wf } else { p };
        *qx = if p >= wf - 0.5 { p - wf } else { p };
        *qy = lat * sy + oy;
    }
}

/// Bilinear samples of the panorama `img` at `(px[i], py[i])` into pixel `i`
/// of `out` (`img.channels()` values each), as [`bilinear_equirect`]: columns
/// wrap, rows clamp, non-finite coordinates never panic.
pub(crate) fn gather_equirect_row<T: Sample>(img: &Image<T>, px: &[f32], py: &[f32], out: &mut [T]) {
    match img.channels() {
        1 => gather_equirect_row_n::<T, 1>(img, px, py, out),
        3 => gather_equirect_row_n::<T, 3>(img, px, py, out),
        4 => gather_equirect_row_n::<T, 4>(img, px, py, out),
        _ => gather_equirect_row_n::<T, 0>(img, px, py, out),
    }
}

/// [`gather_equirect_row`] for `N` channels known at compile time (`N = 0`:
/// any channel count, read from the image).
#[inline(always)]
fn gather_equirect_row_n<T: Sample, const N: usize>(img: &Image<T>, px: &[f32], py: &[f32], out: &mut [T]) {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    let c = if N == 0 { c } else { N };
    if w == 0 || h == 0 || c == 0 {
        out.fill(T::default());
        return;
    }
    let data = img.data();
    let ymax = (h - 1) as f32;
    let wf1 = (w + 1) as f32;
    for ((&x, &y), o) in px.iter().zip(py).zip(out.chunks_exact_mut(c)) {
        // Shifted by one column so that truncation is the floor for every x >= -1; the projections give x in
        // [-0.5, w - 0.5), anything else (far columns, NaN) takes the slow wrap.
        let xs = x + 1.0;
        let (x0, fx) = if xs >= 0.0 && xs < wf1 {
            let mut x0p = xs as usize;
            // The fraction comes from the unshifted column, exactly: `x + 1` may have rounded (it has one bit less
            // just below a power of two), and may have rounded up to the next integer.
            let mut f = x - (x0p as f32 - 1.0);
            if f < 0.0 && x0p > 0 {
                x0p -= 1;
                f += 1.0;
            }
            (if x0p == 0 { w - 1 } else { x0p - 1 }, f)
        } else {
            let xw = x.rem_euclid(w as f32);
            // `as` saturates and maps NaN to 0 (the NaN weight then gives NaN, or 0 for u8).
            let x0 = (xw as usize).min(w - 1);
            (x0, xw - x0 as f32)
        };
        let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
        // NaN compares false both ways and ends up at 0; truncation is the floor of the clamped, non-negative row.
        let yc = if y > 0.0 { if y < ymax { y } else { ymax } } else { 0.0 };
        let y0 = yc as usize;
        let fy = yc - y0 as f32;
        let y1 = if y0 + 1 < h { y0 + 1 } else { y0 };
        let (r0, r1) = (y0 * w, y1 * w);
        let at = |k: usize| &data[k * c..k * c + c];
        blend4(at(r0 + x0), at(r0 + x1), at(r1 + x0), at(r1 + x1), fx, fy, o);
    }
}

/// Fails unless `img` is non-empty and finite, naming `what`.
pub(crate) fn check_image<T: Sample>(img: &Image<T>, what: &str) -> Result<(), PanoError> {
    if img.width() == 0 || img.height() == 0 {
        return Err(PanoError::ZeroSize { what: what.to_string(), width: img.width(), height: img.height() });
    }
    if let Some(index) = T::first_non_finite(img.data()) {
        return Err(CoreError::NonFinite { what: what.to_string(), index }.into());
    }
    Ok(())
}

/// Fails unless `img` is a non-empty, finite, 2:1 panorama, naming `what`.
pub(crate) fn check_equirect<T: Sample>(img: &Image<T>, what: &str) -> Result<(), PanoError> {
    check_equirect_size(img.width(), img.height(), what)?;
    check_image(img, what)
}

/// Fails unless `width x height` is a non-empty 2:1 size, naming `what`.
pub(crate) fn check_equirect_size(width: usize, height: usize, what: &str) -> Result<(), PanoError> {
    if width == 0 || height == 0 {
        return Err(PanoError::ZeroSize { what: what.to_string(), width, height });
    }
    if width != 2 * height {
        return Err(PanoError::NotEquirect { what: what.to_string(), width, height });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use parse3d_core::equirect;
    use proptest::prelude::*;

    #[test]
    fn u8_rounds_and_saturates() {
        assert_eq!(u8::from_f32(127.49), 127);
        assert_eq!(u8::from_f32(127.5), 128);
        assert_eq!(u8::from_f32(300.0), 255);
        assert_eq!(u8::from_f32(-4.0), 0);
        assert_eq!(u8::from_f32(f32::NAN), 0);
        assert_eq!(f32::first_non_finite(&[0.0, 1.0, f32::INFINITY]), Some(2));
        assert_eq!(u8::first_non_finite(&[0, 1]), None);
    }

    #[test]
    fn equirect_sampling_wraps_and_clamps() {
        let img = Image::from_vec(4, 2, 2, (0..16).map(|v| v as f32).collect()).unwrap();
        let mut out = [0.0f32; 2];
        // Exactly on a pixel centre.
        bilinear_equirect(&img, 2.0, 1.0, &mut out);
        assert_eq!(out, [12.0, 13.0]);
        // Left of column 0 wraps to column 3.
        bilinear_equirect(&img, -0.5, 0.0, &mut out);
        assert!((out[0] - 3.0).abs() < 1e-6, "{out:?}");
        // Rows clamp.
        bilinear_equirect(&img, 1.0, -7.0, &mut out);
        assert_eq!(out, [2.0, 3.0]);
        bilinear_equirect(&img, 1.0, 9.0, &mut out);
        assert_eq!(out, [10.0, 11.0]);
        // A whole turn is the same column.
        bilinear_equirect(&img, 1.0 + 4.0 * 1000.0, 0.0, &mut out);
        assert_eq!(out, [2.0, 3.0]);
    }

    #[test]
    fn bad_coordinates_and_empty_images_do_not_panic() {
        let img = Image::from_vec(4, 2, 1, vec![7u8; 8]).unwrap();
        let mut out = [1u8];
        for (x, y) in [(f64::NAN, 0.0), (0.0, f64::NAN), (f64::INFINITY, f64::NEG_INFINITY), (1e300, -1e300)] {
            bilinear_equirect(&img, x, y, &mut out);
            bilinear_clamped(&img, x, y, &mut out);
        }
        let empty = Image::<f32>::new(0, 0, 3);
        let mut out = [5.0f32; 3];
        bilinear_equirect(&empty, 1.0, 1.0, &mut out);
        assert_eq!(out, [0.0; 3]);
        bilinear_clamped(&empty, 1.0, 1.0, &mut out);
        // A short output buffer gets the first channels only.
        let img3 = Image::from_vec(1, 1, 3, vec![1u8, 2, 3]).unwrap();
        let mut short = [0u8; 2];
        bilinear_clamped(&img3, 0.0, 0.0, &mut short);
        assert_eq!(short, [1, 2]);
    }

    #[test]
    fn gather_handles_bad_coordinates_like_the_scalar_sampler() {
        let img = Image::from_vec(4, 2, 2, (0..16).map(|v| v as f32).collect()).unwrap();
        let xs = [f32::NAN, 0.0, f32::INFINITY, 1e30, -4.5, 9.0];
        let ys = [0.0, f32::NAN, f32::NEG_INFINITY, -1e30, 0.25, 1.0];
        let mut got = [0.0f32; 12];
        gather_equirect_row(&img, &xs, &ys, &mut got);
        for (k, (&x, &y)) in xs.iter().zip(&ys).enumerate() {
            let mut want = [0.0f32; 2];
            bilinear_equirect(&img, x as f64, y as f64, &mut want);
            for (g, e) in got[2 * k..2 * k + 2].iter().zip(want) {
                assert!(g == &e || (g.is_nan() && e.is_nan()), "({x}, {y}): {g} vs {e}");
            }
        }
    }

    #[test]
    fn validation() {
        assert!(matches!(check_equirect(&Image::<u8>::new(0, 0, 1), "p"), Err(PanoError::ZeroSize { .. })));
        assert!(matches!(check_equirect(&Image::<u8>::new(5, 2, 1), "p"), Err(PanoError::NotEquirect { .. })));
        let mut img = Image::<f32>::new(4, 2, 1);
        img.data_mut()[3] = f32::NAN;
        assert!(matches!(check_equirect(&img, "p"), Err(PanoError::Core(CoreError::NonFinite { index: 3, .. }))));
        assert!(check_equirect(&Image::<u8>::new(4, 2, 3), "p").is_ok());
    }

    proptest! {
        #[test]
        fn fast_px_from_ray_matches_core(px in -0.49f64..2047.49, py in 0.0f64..1023.0, s in 0.1f64..10.0) {
            let r = equirect::ray_from_px(px, py, 2048, 1024);
            let (qx, qy) = fast_px_from_ray([r[0] * s, r[1] * s, r[2] * s], 2048, 1024);
            let (ex, ey) = equirect::px_from_ray(r, 2048, 1024);
            // Columns may differ by a whole turn right at the seam.
            let dx = (qx - ex).abs();
            prop_assert!(dx.min((dx - 2048.0).abs()) < 1e-3, "{} vs {}", qx, ex);
            prop_assert!((qy - ey).abs() < 1e-3);
        }

        #[test]
        fn row_kernels_match_the_scalar_path(px in -0.49f64..1023.49, py in 0.0f64..511.0, s in 0.1f64..10.0,
                                             c in 1usize..6) {
            let (w, h) = (1024, 512);
            let r = equirect::ray_from_px(px, py, w, h);
            let mut rows = RowScratch::new(1);
            rows.x[0] = (r[0] * s) as f32;
            rows.y[0] = (r[1] * s) as f32;
            rows.z[0] = (r[2] * s) as f32;
            px_from_rays_row(&rows.x, &rows.y, &rows.z, w, h, &mut rows.px, &mut rows.py);
            let (ex, ey) = equirect::px_from_ray(r, w, h);
            let dx = (rows.px[0] as f64 - ex).abs();
            prop_assert!(dx.min((dx - w as f64).abs()) < 1e-3, "{} vs {}", rows.px[0], ex);
            prop_assert!((rows.py[0] as f64 - ey).abs() < 1e-3);
            // The gather equals the scalar sampler at the same coordinates, for every channel count.
            let img = Image::from_vec(w, h, c, (0..w * h * c).map(|k| (k * 7919 % 256) as u8).collect()).unwrap();
            let mut got = vec![0u8; c];
            let mut want = vec![0u8; c];
            gather_equirect_row(&img, &rows.px, &rows.py, &mut got);
            bilinear_equirect(&img, rows.px[0] as f64, rows.py[0] as f64, &mut want);
            prop_assert_eq!(got, want);
        }

        #[test]
        fn tap_gather_matches_the_per_pixel_gather(seed in 0u64..1000, c in 1usize..6) {
            // Rays of every direction, including the seam, the poles and unnormalised lengths.
            let (w, h, n) = (64, 32, 257);
            let img = Image::from_vec(w, h, c, (0..w * h * c).map(|k| (k * 7919 % 251) as u8).collect()).unwrap();
            let mut rows = RowScratch::new(n);
            let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let mut next = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            };
            for k in 0..n {
                rows.x[k] = next();
                rows.y[k] = if k % 17 == 0 { -0.0 } else { next() };
                rows.z[k] = if k % 29 == 0 { 1.0 } else { next() };
            }
            let mut got = vec![0u8; n * c];
            rows.project_and_gather(&img, &mut got);
            let mut want = vec![0u8; n * c];
            gather_equirect_row(&img, &rows.px, &rows.py, &mut want);
            prop_assert_eq!(&got, &want);
            // The CPU-specific build of the passes (AVX2 where the CPU has it) equals the baseline build.
            let (px, py) = (rows.px.clone(), rows.py.clone());
            let mut portable = vec![0u8; n * c];
            rows.project_and_gather_portable(&img, &mut portable);
            prop_assert_eq!(&got, &portable);
            prop_assert!(px.iter().zip(&rows.px).all(|(a, b)| a.to_bits() == b.to_bits()));
            prop_assert!(py.iter().zip(&rows.py).all(|(a, b)| a.to_bits() == b.to_bits()));
        }

        #[test]
        fn bilinear_reproduces_linear_ramps(x in 0.0f64..9.0, y in 0.0f64..5.0) {
            // A planar image is reproduced exactly by bilinear interpolation.
            let (w, h) = (10usize, 6usize);
            let data: Vec<f32> = (0..w * h).map(|k| (2 * (k % w) + 3 * (k / w)) as f32).collect();
            let img = Image::from_vec(w, h, 1, data).unwrap();
            let mut out = [0.0f32];
            bilinear_clamped(&img, x, y, &mut out);
            prop_assert!((out[0] as f64 - (2.0 * x + 3.0 * y)).abs() < 1e-4);
        }
    }
}
