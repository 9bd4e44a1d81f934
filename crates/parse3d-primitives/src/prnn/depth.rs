//! The encoder input of a depth map, as `python/parse3d_train/prnn/data.py`
//! (`normalise_depth`) makes it for training: crop to the foreground's
//! bounding square enlarged by 10 %, nearest-neighbour resample to
//! 64 x 64, foreground depth mapped linearly to [0.2, 1] (nearest 1),
//! background (depth 0, or outside the image) 0.

use parse3d_core::Image;

use crate::PrimitivesError;

/// The encoder input side.
pub const SIZE: usize = 64;

/// The 64 x 64 row-major encoder input of a one-channel depth map in which 0
/// (or any value ≤ 0 or non-finite) is background.
///
/// # Errors
/// [`PrimitivesError::BadInput`] when the map has more than one channel or
/// no foreground pixel.
pub fn encoder_input(depth: &Image<f32>, what: &str) -> Result<Vec<f32>, PrimitivesError> {
    let bad = |detail: String| PrimitivesError::BadInput { what: what.to_string(), detail };
    if depth.channels() != 1 {
        return Err(bad(format!("expected a one-channel depth map, found {} channels", depth.channels())));
    }
    let (w, h) = (depth.width(), depth.height());
    let fg = |v: f32| v.is_finite() && v > 0.0;
    let (mut r0, mut r1, mut c0, mut c1) = (usize::MAX, 0, usize::MAX, 0);
    let (mut dmin, mut dmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for y in 0..h {
        for (x, &v) in depth.row(y).iter().enumerate() {
            if fg(v) {
                (r0, r1, c0, c1) = (r0.min(y), r1.max(y + 1), c0.min(x), c1.max(x + 1));
                (dmin, dmax) = (dmin.min(v), dmax.max(v));
            }
        }
    }
    if r0 == usize::MAX {
        return Err(bad(format!("the {w} x {h} depth map has no foreground (every pixel is 0); expected an object")));
    }
    let side = (r1 - r0).max(c1 - c0) as f64 * 1.1;
    let (cr, cc) = ((r0 + r1) as f64 / 2.0, (c0 + c1) as f64 / 2.0);
    let span = (dmax - dmin).max(1e-6);
    let index = |centre: f64, i: usize, n: usize| {
        let p = (centre + (i as f64 + 0.5) / SIZE as f64 * side - side / 2.0).floor();
        (p >= 0.0 && p < n as f64).then_some(p as usize)
    };
    let mut out = vec![0.0f32; SIZE * SIZE];
    for (i, row) in out.chunks_exact_mut(SIZE).enumerate() {
        let Some(y) = index(cr, i, h) else { continue };
        let src = depth.row(y);
        for (j, o) in row.iter_mut().enumerate() {
            if let Some(x) = index(cc, j, w) {
                let v = src[x];
                if fg(v) {
                    *o = 1.0 - 0.8 * (v - dmin) / span;
                }
            }
        }
    }
    Ok(out)
}
