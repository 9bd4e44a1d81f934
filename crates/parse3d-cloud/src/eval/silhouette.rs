//! Silhouette IoU on the full, visible and occluded parts of an object (the columns of the seed's Table 5.4).
//!
//! A mask is a one-channel `Image<f32>` of values in `[0, 1]`: binary, or a network's probabilities. A pixel is
//! inside when its value is at least [`MASK_THRESHOLD`]. With `P` the predicted silhouette, `G` the ground-truth
//! (complete) silhouette and `V` the visible mask the prediction was made from:
//! - `full = |P ∩ G| / |P ∪ G|`;
//! - `visible = IoU(P ∩ V, G ∩ V)`: the scores inside the visible mask;
//! - `occluded = IoU(P \ V, G \ V)`: the scores outside it, where `G \ V` is the part of the object the occluder
//!   hides. A prediction that copies `V` scores 0 there.
//!
//! `visible` is `None` when `G ∩ V` and `P ∩ V` are both empty, `occluded` when `G \ V` and `P \ V` are (nothing
//! hidden and nothing predicted there): the ratio is undefined, and means leave such files out.

use std::path::Path;

use parse3d_core::Image;
use parse3d_core::image::load_gray16;

use crate::error::CloudError;

/// A mask value at or above this is inside the silhouette.
pub const MASK_THRESHOLD: f32 = 0.5;

/// The three IoUs of one prediction (fractions in `[0, 1]`; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SilhouetteIou {
    /// IoU of the predicted and the ground-truth silhouettes.
    pub full: f64,
    /// IoU inside the visible mask; `None` when neither has a pixel there.
    pub visible: Option<f64>,
    /// IoU outside the visible mask (the occluded part); `None` when neither has a pixel there.
    pub occluded: Option<f64>,
}

fn check_mask(what: &str, mask: &Image<f32>, size: (usize, usize)) -> Result<(), CloudError> {
    if mask.channels() != 1 || (mask.width(), mask.height()) != size {
        return Err(CloudError::SizeMismatch {
            what: format!("{what} mask"),
            expected: format!("1 channel of {} x {} pixels (the ground truth's size)", size.0, size.1),
            found: format!("{} channel(s) of {} x {} pixels", mask.channels(), mask.width(), mask.height()),
        });
    }
    mask.check_finite(&format!("{what} mask"))?;
    Ok(())
}

fn ratio(inter: u64, union: u64) -> Option<f64> {
    (union > 0).then(|| inter as f64 / union as f64)
}

/// The silhouette IoUs of `pred` against `gt`, split by `visible` (all three one-channel, of one size).
///
/// # Errors
/// [`CloudError::SizeMismatch`] for a mask of another size than `gt`, or of more than one channel (resize or
/// convert it to grayscale), [`CloudError::Core`] with [`NonFinite`](parse3d_core::CoreError::NonFinite) for a NaN
/// value, and [`CloudError::Core`] with [`Degenerate`](parse3d_core::CoreError::Degenerate) for a ground truth
/// with no pixel inside (an empty mask cannot be scored).
pub fn silhouette_iou(pred: &Image<f32>, gt: &Image<f32>, visible: &Image<f32>) -> Result<SilhouetteIou, CloudError> {
    let size = (gt.width(), gt.height());
    check_mask("ground-truth", gt, size)?;
    check_mask("predicted", pred, size)?;
    check_mask("visible", visible, size)?;
    // Counts: [P∩G, P∪G] over the whole image, inside V and outside V.
    let mut c = [[0u64; 2]; 3];
    let mut gt_pixels = 0u64;
    for ((&p, &g), &v) in pred.data().iter().zip(gt.data()).zip(visible.data()) {
        let (p, g, v) = (p >= MASK_THRESHOLD, g >= MASK_THRESHOLD, v >= MASK_THRESHOLD);
        gt_pixels += u64::from(g);
        let part = if v { 1 } else { 2 };
        for k in [0, part] {
            c[k][0] += u64::from(p && g);
            c[k][1] += u64::from(p || g);
        }
    }
    if gt_pixels == 0 {
        return Err(CloudError::degenerate(
            "ground-truth mask",
            format!("no pixel is at or above {MASK_THRESHOLD}: an empty silhouette cannot be scored"),
        ));
    }
    Ok(SilhouetteIou {
        full: ratio(c[0][0], c[0][1]).unwrap_or(0.0),
        visible: ratio(c[1][0], c[1][1]),
        occluded: ratio(c[2][0], c[2][1]),
    })
}

/// Reads a mask PNG (8- or 16-bit grayscale) as values in `[0, 1]` (`v / 255` or `v / 65535`).
///
/// # Errors
/// [`CloudError::Core`] with [`Io`](parse3d_core::CoreError::Io) when the file cannot be read and
/// [`Format`](parse3d_core::CoreError::Format) when it is not a PNG the decoder reads.
pub fn read_mask(path: &Path) -> Result<Image<f32>, CloudError> {
    let img = load_gray16(path)?;
    let (w, h) = (img.width(), img.height());
    let data = img.into_vec().into_iter().map(|v| f32::from(v) / 65535.0).collect();
    Ok(Image::from_vec(w, h, 1, data)?)
}
