//! The seed's surface-based refinement (its Section 5.2.2) and the reconstruction it is built on:
//! points → normals and scales → surface → clean → smooth → Poisson-disk resampling.

use parse3d_core::TriMesh;
use parse3d_core::mesh::sampling::sample_poisson_disk;

use parse3d_cloud::error::check_cloud;
use parse3d_cloud::outliers::{select, statistical_outliers};

use crate::clean::{CleanParams, CleanReport, clean_mesh, is_closed};
use crate::oriented::MIN_POINTS;
use crate::{
    FssrParams, PoissonParams, SmoothParams, SurfaceError, orient_points, reconstruct_fssr, reconstruct_poisson,
    smooth_mesh,
};

/// The surface reconstruction method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The FSSR-like floating-scale implicit surface ([`crate::fssr`]; the seed's choice, the default).
    #[default]
    Fssr,
    /// Screened Poisson reconstruction ([`crate::poisson`]; the seed's second method).
    Poisson,
}

/// Parameters of [`reconstruct`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconstructParams {
    /// Neighbours per normal plane fit, the point itself included (default 6, the seed's kNN-6).
    pub normal_k: usize,
    /// The method (default FSSR).
    pub method: Method,
    /// FSSR's parameters (used with [`Method::Fssr`]).
    pub fssr: FssrParams,
    /// Poisson's parameters (used with [`Method::Poisson`]).
    pub poisson: PoissonParams,
    /// Cleaning of the raw contour.
    pub clean: CleanParams,
}

impl Default for ReconstructParams {
    fn default() -> Self {
        Self {
            normal_k: 6,
            method: Method::Fssr,
            fssr: FssrParams::default(),
            poisson: PoissonParams::default(),
            clean: CleanParams::default(),
        }
    }
}

/// A reconstructed surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// The cleaned mesh, oriented outward.
    pub mesh: TriMesh,
    /// Whether the mesh is closed (watertight and consistently oriented).
    pub closed: bool,
    /// The input points all lie on one plane, so no closed surface can be made: `mesh` is an open sheet.
    pub planar: bool,
    /// What cleaning removed.
    pub cleaning: CleanReport,
}

/// The surface through `points`: normals and scales ([`orient_points`]), the chosen method, then cleaning.
///
/// # Errors
/// Those of [`orient_points`] (fewer than 10 points, NaN, collinear points), of the method
/// ([`reconstruct_fssr`], [`reconstruct_poisson`]), of [`clean_mesh`], and [`SurfaceError::EmptySurface`]
/// when cleaning leaves nothing.
pub fn reconstruct(points: &[[f32; 3]], params: &ReconstructParams) -> Result<Surface, SurfaceError> {
    let samples = orient_points(points, params.normal_k)?;
    let raw = match params.method {
        Method::Fssr => reconstruct_fssr(&samples, &params.fssr)?,
        Method::Poisson => reconstruct_poisson(&samples, &params.poisson)?,
    };
    let (mut mesh, cleaning) = clean_mesh(&raw, &params.clean)?;
    if mesh.triangles.is_empty() {
        return Err(SurfaceError::EmptySurface {
            what: "reconstruction".into(),
            detail: "cleaning removed every triangle".into(),
        });
    }
    mesh.compute_vertex_normals();
    Ok(Surface { closed: is_closed(&mesh), planar: samples.planar, mesh, cleaning })
}

/// Parameters of [`refine_cloud`].
///
/// The defaults differ from [`ReconstructParams::default`] (the seed's kNN-6 normals) in ways measured on
/// noisy synthetic shapes (a box and a sphere with Gaussian noise of 1 % of the diagonal and 5 % outliers):
/// a statistical outlier filter first, and normals from 16 neighbours (without them the noisy normals and
/// the outliers' blobs make the surface worse than the raw points); and a grid of one `σ` per cell (FSSR's
/// `grid_factor` 1), since the surface only has to carry a few thousand resampled points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Neighbours of the statistical outlier filter run first (`parse3d_cloud::outliers`; 0 turns it off;
    /// default 16).
    pub outlier_k: usize,
    /// Points whose mean neighbour distance exceeds the cloud's mean by this many standard deviations are
    /// dropped (> 0; default 2, as in Open3D's examples).
    pub outlier_std_ratio: f64,
    /// Reconstruction (normals, method, cleaning; default normals from 16 neighbours).
    pub reconstruct: ReconstructParams,
    /// Curvature-flow smoothing of the surface.
    pub smooth: SmoothParams,
    /// Points in the refined cloud (≥ 1; default 2466, the Pixel2Mesh protocol's count).
    pub points: usize,
    /// Seed of the Poisson-disk resampling (default 0).
    pub seed: u64,
}

impl Default for RefineParams {
    fn default() -> Self {
        Self {
            outlier_k: 16,
            outlier_std_ratio: 2.0,
            reconstruct: ReconstructParams {
                normal_k: 16,
                fssr: FssrParams { grid_factor: 1.0, ..Default::default() },
                ..Default::default()
            },
            smooth: SmoothParams::default(),
            points: 2466,
            seed: 0,
        }
    }
}

/// A refined cloud and the surface it was sampled from.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// Poisson-disk samples of the smoothed surface.
    pub points: Vec<[f32; 3]>,
    /// The surface normal at each sample.
    pub normals: Vec<[f32; 3]>,
    /// The smoothed surface.
    pub surface: Surface,
}

/// Refines a cloud the seed's way: the outlier filter (unless `outlier_k` is 0), [`reconstruct`],
/// [`smooth_mesh`], then `params.points` Poisson-disk samples of the smoothed surface.
///
/// # Errors
/// [`SurfaceError::Core`] with `InvalidParameter` for `points` of 0 or a bad outlier parameter, and those of
/// [`reconstruct`], [`smooth_mesh`] and the sampling (a surface of zero area).
pub fn refine_cloud(points: &[[f32; 3]], params: &RefineParams) -> Result<Refined, SurfaceError> {
    if params.points == 0 {
        return Err(SurfaceError::invalid("refined point count", "expected at least 1 point, found 0"));
    }
    let filtered;
    let points = if params.outlier_k > 0 {
        check_cloud("refinement points", points, MIN_POINTS)?;
        let kept = statistical_outliers(points, params.outlier_k.min(points.len() - 1), params.outlier_std_ratio)?;
        filtered = select(points, &kept)?;
        &filtered[..]
    } else {
        points
    };
    let mut surface = reconstruct(points, &params.reconstruct)?;
    let mut mesh = smooth_mesh(&surface.mesh, &params.smooth)?;
    mesh.compute_vertex_normals();
    let samples = sample_poisson_disk(&mesh, params.points, params.seed)?;
    surface.mesh = mesh;
    Ok(Refined { points: samples.points, normals: samples.normals, surface })
}

#[cfg(test)]
mod tests;
