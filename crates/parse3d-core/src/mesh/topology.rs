//! Whether a mesh bounds a solid: closed, consistently oriented, and wound outward.

use rayon::prelude::*;

use super::TriMesh;
use super::components::{connected_components, select_triangles};
use super::transform::signed_volume;

/// Whether `mesh` is closed and consistently oriented: it has triangles and every directed edge appears
/// exactly once with its reverse also present once (a watertight, manifold-edged, oriented surface).
///
/// ```
/// use parse3d_core::mesh::{TriMesh, topology::is_closed};
/// let mut m = TriMesh::cuboid([0.0; 3], [1.0; 3]);
/// assert!(is_closed(&m));
/// m.triangles.pop();
/// assert!(!is_closed(&m));
/// ```
pub fn is_closed(mesh: &TriMesh) -> bool {
    if mesh.triangles.is_empty() {
        return false;
    }
    let mut edges: Vec<(u32, u32)> =
        mesh.triangles.par_iter().flat_map_iter(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).collect();
    edges.par_sort_unstable();
    if edges.windows(2).any(|w| w[0] == w[1]) {
        return false;
    }
    edges.par_iter().all(|&(a, b)| edges.binary_search(&(b, a)).is_ok())
}

/// Whether `mesh` is closed and consistently oriented ([`is_closed`]) with every connected piece enclosing a
/// positive volume (its triangles wind counter-clockwise seen from outside, CONVENTIONS.md "Meshes"). Seen
/// from outside such a mesh, the nearest surface along any ray faces the camera.
pub fn closed_outward(mesh: &TriMesh) -> bool {
    if !is_closed(mesh) {
        return false;
    }
    let Ok(pieces) = connected_components(mesh, false) else { return false };
    (0..pieces.triangle_counts.len()).all(|k| {
        let keep: Vec<bool> = pieces.labels.iter().map(|&l| l as usize == k).collect();
        signed_volume(&select_triangles(mesh, &keep)) > 0.0
    })
}
