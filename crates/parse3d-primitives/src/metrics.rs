//! The primitive metrics of the seed's Section 6.4.3.
//!
//! - **3D IoU** ([`iou`], the seed's protocol): the ground-truth mesh is
//!   voxelised (solid) on a 30³ grid over the cube holding its bounds
//!   ([`GridSpec::around_mesh`]); a voxel is predicted occupied when its
//!   centre falls inside a primitive.
//! - **3D IoU, both sides voxelised** ([`iou_voxelised`]): the same grid and
//!   ground truth, and the primitives' boxes voxelised by the same solid
//!   voxelisation. The two sides of [`iou`] are discretised differently: a
//!   ground-truth voxel counts when any surface touches it, a predicted one
//!   only when its centre is inside a box. A part thinner than a voxel (a
//!   table top, a cabinet's panels) then fills a whole layer of ground-truth
//!   voxels that its exact box may not reach with a single centre. The ground
//!   truth's own parts score 0.55 on average under [`iou`] on procedural
//!   furniture (0.02–0.22 on cabinets made of panels), and exactly 1 under
//!   this one (a test checks both). Use it to compare parses; use [`iou`] to
//!   compare with the seed's tables.
//! - **Surface-to-surface distance**: 5,000 area-weighted samples on each
//!   surface (the primitives' box meshes and the mesh), the symmetric mean
//!   nearest-sample distance divided by the diameter of the tight bounding
//!   sphere of both ([`parse3d_cloud::surface_distance`]).

use parse3d_cloud::surface_distance::{SurfaceDistance, SurfaceDistanceParams, surface_distance};
use parse3d_cloud::voxel::{GridSpec, occupancy_iou, voxelize};
use parse3d_core::TriMesh;
use parse3d_core::geometry::Cuboid;
use parse3d_core::mesh::transform::merged;
use rayon::prelude::*;

use crate::PrimitivesError;

/// Voxels per side of the IoU grid.
pub const IOU_RESOLUTION: usize = 30;

/// The 3D IoU of `primitives` against the solid of `mesh` at
/// [`IOU_RESOLUTION`]³ (see the module docs).
///
/// # Errors
/// [`PrimitivesError::Cloud`] for a mesh that is invalid, empty or collapsed
/// to a point, and when neither side occupies a voxel.
pub fn iou(primitives: &[Cuboid], mesh: &TriMesh) -> Result<f64, PrimitivesError> {
    inside_iou(|p| primitives.iter().any(|c| c.contains(p, 0.0)), mesh)
}

/// The 3D IoU of any solid given by its inside test against `mesh`, on the
/// grid of [`iou`] (used for the superquadric reference fits too).
///
/// # Errors
/// Those of [`iou`].
pub fn inside_iou(inside: impl Fn([f64; 3]) -> bool + Sync, mesh: &TriMesh) -> Result<f64, PrimitivesError> {
    let spec = GridSpec::around_mesh(mesh, IOU_RESOLUTION)?;
    let gt = voxelize(mesh, &spec, true)?;
    let [_, ny, nz] = spec.dims;
    let pred: Vec<bool> = (0..spec.len())
        .into_par_iter()
        .map(|idx| inside(spec.centre(idx / (ny * nz), idx / nz % ny, idx % nz)))
        .collect();
    Ok(occupancy_iou(&gt.occupied, &pred)?)
}

/// The 3D IoU of `primitives` against the solid of `mesh` at
/// [`IOU_RESOLUTION`]³, both voxelised by the same solid voxelisation (see the
/// module docs). No primitives score 0.
///
/// # Errors
/// Those of [`iou`].
pub fn iou_voxelised(primitives: &[Cuboid], mesh: &TriMesh) -> Result<f64, PrimitivesError> {
    let spec = GridSpec::around_mesh(mesh, IOU_RESOLUTION)?;
    let gt = voxelize(mesh, &spec, true)?;
    let pred = if primitives.is_empty() {
        vec![false; spec.len()]
    } else {
        let boxes: Vec<TriMesh> = primitives.iter().map(Cuboid::to_mesh).collect();
        voxelize(&merged(&boxes), &spec, true)?.occupied
    };
    Ok(occupancy_iou(&gt.occupied, &pred)?)
}

/// The surface-to-surface distance of `primitives` and `mesh` (see the module docs).
///
/// # Errors
/// [`PrimitivesError::Invalid`](PrimitivesError::Core) for no primitives, and
/// [`PrimitivesError::Cloud`] for a mesh without area.
pub fn surface_to_surface(primitives: &[Cuboid], mesh: &TriMesh) -> Result<SurfaceDistance, PrimitivesError> {
    if primitives.is_empty() {
        return Err(PrimitivesError::invalid("primitives for surface distance", "expected at least one, found none"));
    }
    let meshes: Vec<TriMesh> = primitives.iter().map(Cuboid::to_mesh).collect();
    let boxes = merged(&meshes);
    Ok(surface_distance(&boxes, mesh, &SurfaceDistanceParams::default())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_scores_itself_perfectly_and_half_a_box_half() {
        let mesh = TriMesh::cuboid([0.0; 3], [1.0, 1.0, 1.0]);
        let whole = Cuboid::axis_aligned([0.0; 3], [1.0; 3]).unwrap();
        assert!(iou(&[whole], &mesh).unwrap() > 0.999);
        let half = Cuboid::axis_aligned([0.0; 3], [0.5, 1.0, 1.0]).unwrap();
        assert!((iou(&[half], &mesh).unwrap() - 0.5).abs() < 0.04);
        let d = surface_to_surface(&[whole], &mesh).unwrap();
        assert!(d.normalised < 0.02, "{d:?}");
        let far = surface_to_surface(&[half], &mesh).unwrap();
        assert!(far.normalised > d.normalised);
        assert!(surface_to_surface(&[], &mesh).is_err());
        assert!(iou_voxelised(&[whole], &mesh).unwrap() > 0.999);
        assert!((iou_voxelised(&[half], &mesh).unwrap() - 0.5).abs() < 0.04);
        assert_eq!(iou_voxelised(&[], &mesh).unwrap(), 0.0);
    }

    #[test]
    fn furniture_scores_its_own_parts_perfectly_only_when_both_sides_are_voxelised() {
        use parse3d_furniture::{FurnitureClass, generate};
        // Cabinets are boards and panels, most of them thinner than a 30³ voxel.
        let (mut seed_protocol, mut voxelised) = (0.0, 0.0);
        for seed in 0..4 {
            let f = generate(FurnitureClass::Cabinet, seed);
            let mesh = f.mesh();
            let parts: Vec<Cuboid> = f.parts.iter().map(|p| p.cuboid).collect();
            let v = iou_voxelised(&parts, &mesh).unwrap();
            assert!(v > 0.999, "cabinet {seed}: its own parts score {v}");
            voxelised += v / 4.0;
            seed_protocol += iou(&parts, &mesh).unwrap() / 4.0;
        }
        assert!(seed_protocol < 0.6 && voxelised > 0.999, "{seed_protocol} / {voxelised}");
    }
}
