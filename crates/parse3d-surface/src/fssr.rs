//! An FSSR-like floating-scale implicit surface (Fuhrmann & Goesele 2014, "Floating Scale Surface
//! Reconstruction").
//!
//! Every oriented sample `i` (position `pᵢ`, normal `nᵢ`, scale `σᵢ`) contributes, in its local frame where
//! `x` runs along the normal and `r` is the distance from the normal line:
//! - the signed-distance basis `fᵢ = x / (2π σᵢ⁴) · exp(−(x² + r²) / (2σᵢ²))` (a Gaussian derivative along
//!   the normal: positive in front of the sample, negative behind);
//! - the compactly supported weight `wᵢ = w_x(x) · w_r(r)`, with `w_x = x²/(9σ²) + 2x/(3σ) + 1` on `[−3σ, 0)`,
//!   `w_x = 2x³/(27σ³) − x²/(3σ²) + 1` on `[0, 3σ)` and `w_r = 2r³/(27σ³) − r²/(3σ²) + 1` on `[0, 3σ)`, zero
//!   elsewhere.
//!
//! The implicit function is `F = Σ fᵢwᵢ / Σ wᵢ` and its confidence `W = Σ wᵢ`. Both are sampled at the
//! vertices of a hashed sparse grid (cell size `grid_factor` × the median scale) near the samples, and the
//! zero level set is contoured where `W > confidence_threshold` (marching tetrahedra, see the private `grid`
//! module), so regions no sample supports stay open instead of being hallucinated.

use parse3d_cloud::KdTree;

use crate::grid::{MAX_COORD, SparseGrid, vertices_near};
use crate::{OrientedPoints, SurfaceError};
use field::{Field, Sample};
use parse3d_core::TriMesh;

/// The grid origin's offset, in cells, from a whole number of cells below the samples' bounds.
const GRID_OFFSET: f64 = 0.381_966;

/// Parameters of [`reconstruct_fssr`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FssrParams {
    /// Each sample's `σ` is its scale (mean distance to its 2 nearest neighbours, as the seed sets it) times
    /// this (> 0; default 2: with 1, random gaps in a uniform sample already fall below any useful
    /// confidence).
    pub scale_factor: f64,
    /// Scales above this multiple of the median scale are clamped to it, so isolated outliers do not smear
    /// over the object (> 0; default 1.5). The grid is evaluated by gathering the samples within `3σ` of
    /// the largest `σ`, so this bounds the cost too.
    pub max_scale_ratio: f64,
    /// Grid cell size as a fraction of the median `σ` (> 0; default 0.75: 0.5 is about 30 % more accurate on
    /// a sphere and 2–3× slower).
    pub grid_factor: f64,
    /// Grid vertices whose confidence `W = Σ wᵢ` is at most this are not trusted and no surface passes
    /// through their cells (≥ 0; default 0.5: half of one sample's full weight).
    pub confidence_threshold: f64,
}

impl Default for FssrParams {
    fn default() -> Self {
        Self { scale_factor: 2.0, max_scale_ratio: 1.5, grid_factor: 0.75, confidence_threshold: 0.5 }
    }
}

impl FssrParams {
    fn check(&self) -> Result<(), SurfaceError> {
        crate::error::check_positive("FSSR scale_factor", self.scale_factor)?;
        crate::error::check_positive("FSSR max_scale_ratio", self.max_scale_ratio)?;
        crate::error::check_positive("FSSR grid_factor", self.grid_factor)?;
        let c = self.confidence_threshold;
        if !(c.is_finite() && c >= 0.0) {
            return Err(SurfaceError::invalid(
                "FSSR confidence_threshold",
                format!("expected a finite value >= 0, found {c}"),
            ));
        }
        Ok(())
    }
}

/// The median of `values` (which must not be empty).
pub(crate) fn median(values: &[f32]) -> f64 {
    let mut v = values.to_vec();
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f32::total_cmp);
    v[mid] as f64
}

/// The FSSR-like surface of oriented samples (see the module docs): the raw contour, before cleaning.
///
/// # Errors
/// [`SurfaceError::Core`] with `InvalidParameter` for a parameter out of range or a grid of more than 2²¹
/// cells along an axis (raise `grid_factor`), with `Degenerate` when the median scale is zero (most points
/// are duplicates), and [`SurfaceError::EmptySurface`] when no cell is confident enough.
pub fn reconstruct_fssr(samples: &OrientedPoints, params: &FssrParams) -> Result<TriMesh, SurfaceError> {
    params.check()?;
    let pts = &samples.points;
    let med = median(&samples.scales);
    if med.is_nan() || med <= 0.0 {
        return Err(
            parse3d_core::CoreError::degenerate("FSSR samples", "the median scale is zero (duplicate points)").into()
        );
    }
    let cap = params.max_scale_ratio * med;
    let sigmas: Vec<f64> =
        samples.scales.iter().map(|&s| params.scale_factor * (s as f64).clamp(0.1 * med, cap)).collect();
    let sigma_max = params.scale_factor * cap;
    let h = params.grid_factor * params.scale_factor * med;
    let (lo, hi) = parse3d_core::geometry::vec3::bounds_f32(pts);
    // The grid is offset by a fraction of a cell so that planar faces at the samples' bounds do not fall on
    // grid planes (where the function is exactly zero and the contour degenerates).
    let origin = lo.map(|v| v - 4.0 * sigma_max - GRID_OFFSET * h);
    let cells = (0..3).map(|d| ((hi[d] - origin[d] + 4.0 * sigma_max) / h).ceil() as i64).max().unwrap_or(0);
    if cells > MAX_COORD {
        return Err(SurfaceError::invalid(
            "FSSR grid_factor",
            format!(
                "the grid would need {cells} cells along an axis, at most {MAX_COORD} are possible; raise grid_factor"
            ),
        ));
    }
    // Vertices out to one median σ from the samples' cells: the surface passes within about σ of them.
    let reach = (params.scale_factor * med / h).ceil() as i64;
    let keys = vertices_near(pts, &origin, h, reach);
    let tree = KdTree::new(pts)?;
    // The samples in the tree's order: a query's neighbours then lie in a few contiguous runs.
    let by_slot: Vec<Sample> = tree
        .ids_in_tree_order()
        .iter()
        .map(|&i| {
            let i = i as usize;
            Sample::new(pts[i], samples.normals[i], sigmas[i])
        })
        .collect();
    let field = Field { keys: &keys, origin, h, tree: &tree, by_slot: &by_slot, radius: 3.0 * sigma_max };
    let (values, ok) = field.evaluate(params.confidence_threshold);
    let grid = SparseGrid { origin, h, keys, values, ok };
    let mesh = grid.contour(0.0);
    if mesh.triangles.is_empty() {
        return Err(SurfaceError::EmptySurface {
            what: "FSSR".into(),
            detail: format!("no grid cell has confidence above {}", params.confidence_threshold),
        });
    }
    Ok(mesh)
}

mod field;
#[cfg(test)]
mod tests;
