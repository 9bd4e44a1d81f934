//! The evaluation protocols of single-view object reconstruction that the seed reports (issue 13, item 7), and
//! silhouette IoU ([`silhouette`]).
//!
//! Both point-cloud protocols bring each cloud to the protocol's point count with [`resample`] (farthest-point
//! sampling when there are more points, seeded padding when there are fewer; meshes are sampled by Poisson-disk
//! sample elimination in [`files::load_eval_cloud`]), then score with [`crate::metrics::chamfer`] and the exact
//! EMD [`crate::emd::emd_exact`] (the optimal one-to-one matching, where the papers used approximations):
//!
//! | protocol | points | frame | Chamfer reported | EMD reported |
//! |---|---|---|---|---|
//! | [`Protocol::Pixel2Mesh`] | 2466 | viewer-centred, as given | squared: `mean_P d(p, G)² + mean_G d(g, P)²` | mean matched distance |
//! | [`Protocol::Pix3d`] | 1024 | unit box, then translation-only ICP | Euclidean: `mean_P d(p, G) + mean_G d(g, P)` | mean matched distance |
//!
//! - **Pixel2Mesh** (Wang et al. 2018, `eval_testset.py`): the two clouds in the viewer-centred frame (CONVENTIONS.md,
//!   "Viewer-centred object frame"), no alignment. Its Chamfer is `mean(d1) + mean(d2)` of squared nearest
//!   distances (`nn_distance`), the sum of the two directional means, each direction counted once: our
//!   `Chamfer::squared`. Its tables print that ×1000. Its EMD (`approx_match`/`match_cost`) is the *sum* of matched
//!   distances of an approximate matching, printed ×0.01; ours is the mean of the optimal matching, so its figure
//!   is about `emd · 2466 · 0.01`.
//! - **Pix3D / 3D-LMNet** (Mandikal et al. 2018, `metrics.py`, `utils/metrics_utils.py`): both clouds normalised
//!   by [`normalise_unit_box`] (bounding-box centre to the origin, largest box side 1), then the prediction is
//!   aligned to the ground truth by ICP with a translation-only update (3D-LMNet's `utils/icp.py` fits a rigid
//!   motion; the seed and issue 13 ask for translation only, which keeps the viewer-centred rotation scored).
//!   Every point is a correspondence, as in its ICP (no distance cut-off; 200 iterations at most). Its Chamfer is
//!   `mean(√d1) + mean(√d2)`, the sum of the two directional mean Euclidean distances: our `Chamfer::l2`; its EMD
//!   (`auction_match`) is the mean matched Euclidean distance. Its tables print both ×100.
//!
//! Both directions are reported too (`pred_to_gt`, `gt_to_pred`, in the protocol's convention).
//!
//! ```
//! use parse3d_cloud::eval::{Protocol, evaluate};
//! let gt: Vec<[f32; 3]> = (0..1024).map(|i| {
//!     let t = i as f32 * 0.01;
//!     [t.sin(), (1.7 * t).cos(), 0.3 * (0.5 * t).sin()]
//! }).collect();
//! let shifted: Vec<[f32; 3]> = gt.iter().map(|p| [p[0] + 0.2, p[1], p[2]]).collect();
//! let p2m = evaluate(&shifted, &gt, Protocol::Pixel2Mesh, 0).unwrap();
//! let pix3d = evaluate(&shifted, &gt, Protocol::Pix3d, 0).unwrap();
//! assert!(p2m.chamfer > 1e-3 && pix3d.chamfer < 1e-5);
//! ```

pub mod files;
mod resample;
pub mod silhouette;
#[cfg(test)]
mod tests;

use std::str::FromStr;

use crate::emd::emd_exact;
use crate::error::CloudError;
use crate::icp::{IcpMode, IcpParams, register, transform_points};
use crate::metrics::chamfer;

pub use resample::{UnitBoxCloud, normalise_unit_box, resample};

/// The point count of the Pixel2Mesh protocol (the vertices of its final mesh).
pub const PIXEL2MESH_POINTS: usize = 2466;
/// The point count of the Pix3D protocol of 3D-LMNet.
pub const PIX3D_POINTS: usize = 1024;

/// An evaluation protocol (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// Viewer-centred, 2466 points, squared Chamfer.
    Pixel2Mesh,
    /// Unit box and translation-only ICP, 1024 points, Euclidean Chamfer.
    Pix3d,
}

impl Protocol {
    /// The number of points both clouds are brought to.
    pub fn points(self) -> usize {
        match self {
            Self::Pixel2Mesh => PIXEL2MESH_POINTS,
            Self::Pix3d => PIX3D_POINTS,
        }
    }

    /// The protocol's name as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pixel2Mesh => "pixel2mesh",
            Self::Pix3d => "pix3d",
        }
    }

    /// Whether the Chamfer distance this protocol reports is the squared one.
    pub fn squared_chamfer(self) -> bool {
        self == Self::Pixel2Mesh
    }
}

impl FromStr for Protocol {
    type Err = CloudError;

    /// Parses `pixel2mesh` or `pix3d`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "pixel2mesh" => Ok(Self::Pixel2Mesh),
            "pix3d" => Ok(Self::Pix3d),
            other => Err(CloudError::invalid(
                "evaluation protocol",
                format!("expected 'pixel2mesh' or 'pix3d', found '{other}'"),
            )),
        }
    }
}

/// The scores of one prediction under a protocol (distances in the units of the protocol's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudScores {
    /// The protocol.
    pub protocol: Protocol,
    /// The points each cloud was brought to.
    pub points: usize,
    /// The protocol's Chamfer distance (squared for Pixel2Mesh, Euclidean for Pix3D).
    pub chamfer: f64,
    /// Its prediction-to-ground-truth mean, in the same convention.
    pub pred_to_gt: f64,
    /// Its ground-truth-to-prediction mean, in the same convention.
    pub gt_to_pred: f64,
    /// The exact EMD: the mean Euclidean distance of the optimal one-to-one matching.
    pub emd: f64,
    /// The translation ICP applied to the normalised prediction (Pix3D; zero for Pixel2Mesh).
    pub icp_translation: [f64; 3],
}

/// Scores `pred` against `gt` (any sizes; see the module docs), resampling both with `seed` (one seed for both,
/// so two equal clouds give equal samples).
///
/// # Errors
/// [`CloudError::TooFewPoints`] for an empty cloud, [`CloudError::Core`] with
/// [`NonFinite`](parse3d_core::CoreError::NonFinite) for a NaN or infinite coordinate, and, for Pix3D,
/// [`CloudError::Core`] with [`Degenerate`](parse3d_core::CoreError::Degenerate) for a cloud whose points all
/// coincide (it has no size to normalise).
pub fn evaluate(pred: &[[f32; 3]], gt: &[[f32; 3]], protocol: Protocol, seed: u64) -> Result<CloudScores, CloudError> {
    let n = protocol.points();
    let pred = resample("predicted cloud", pred, n, seed)?;
    let gt = resample("ground-truth cloud", gt, n, seed)?;
    let (pred, gt, icp_translation) = match protocol {
        Protocol::Pixel2Mesh => (pred, gt, [0.0; 3]),
        Protocol::Pix3d => {
            let pred = normalise_unit_box("predicted cloud", &pred)?.points;
            let gt = normalise_unit_box("ground-truth cloud", &gt)?.points;
            let (aligned, t) = align_translation(&pred, &gt)?;
            (aligned, gt, t)
        }
    };
    let c = chamfer(&pred, &gt)?;
    let emd = emd_exact(&pred, &gt)?.mean_distance;
    let (pred_to_gt, gt_to_pred) =
        if protocol.squared_chamfer() { (c.a_to_b_squared, c.b_to_a_squared) } else { (c.a_to_b, c.b_to_a) };
    Ok(CloudScores {
        protocol,
        points: n,
        chamfer: pred_to_gt + gt_to_pred,
        pred_to_gt,
        gt_to_pred,
        emd,
        icp_translation,
    })
}

/// `pred` moved by the translation that translation-only ICP finds toward `gt`, with every point a
/// correspondence (the Pix3D protocol's alignment, on clouds of the unit box), and that translation.
///
/// # Errors
/// Those of [`register`] for empty or non-finite clouds.
pub fn align_translation(pred: &[[f32; 3]], gt: &[[f32; 3]]) -> Result<(Vec<[f32; 3]>, [f64; 3]), CloudError> {
    let params = IcpParams {
        mode: IcpMode::Translation,
        // Farther than any two points of two unit boxes can be apart after a translation of at most their size.
        max_correspondence_distance: 1e3,
        max_iterations: 200,
        relative_fitness: 1e-9,
        relative_rmse: 1e-9,
        ..IcpParams::default()
    };
    let fit = register(pred, gt, &params)?;
    let t = fit.dst_from_src;
    Ok((transform_points(&t, pred), [t[(0, 3)], t[(1, 3)], t[(2, 3)]]))
}
