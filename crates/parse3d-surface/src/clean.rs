//! Mesh cleaning after contouring: degenerate and duplicate faces, short edges (`collapse`), small
//! components, unreferenced vertices; and a closedness test.

mod collapse;

use parse3d_core::TriMesh;
use parse3d_core::mesh::components::remove_small_components;
pub use parse3d_core::mesh::topology::is_closed;
use rayon::prelude::*;

use crate::SurfaceError;

/// Parameters of [`clean_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CleanParams {
    /// Components with fewer triangles than this fraction of the largest component's are removed
    /// (in `[0, 1]`; default 0.01: outliers leave debris of a few triangles, while thin parts of an object,
    /// such as chair legs, can come out as pieces of a few percent).
    pub min_component_fraction: f64,
    /// Edges shorter than this fraction of the mean edge length are collapsed where that keeps the surface's
    /// topology (in `[0, 1)`; 0 turns it off; default 0.2). A contour passing near a grid vertex leaves
    /// slivers there; they ill-condition the smoothing's system (2–3 times its iterations) and carry no shape.
    pub short_edge_ratio: f64,
}

impl Default for CleanParams {
    fn default() -> Self {
        Self { min_component_fraction: 0.01, short_edge_ratio: 0.2 }
    }
}

/// What [`clean_mesh`] removed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CleanReport {
    /// Triangles with a repeated corner or zero area.
    pub degenerate_triangles: usize,
    /// Triangles over the same three vertices as an earlier one (whatever their winding).
    pub duplicate_triangles: usize,
    /// Short edges collapsed (each removes one vertex and the one or two triangles on the edge).
    pub edges_collapsed: usize,
    /// Components removed for being small.
    pub components_removed: usize,
}

/// Removes degenerate triangles and duplicate triangles, collapses short edges, then removes small
/// components (and the vertices no triangle uses any more).
///
/// # Errors
/// [`SurfaceError::Core`] with `InvalidParameter` for `min_component_fraction` outside `[0, 1]` or
/// `short_edge_ratio` outside `[0, 1)`, and the errors of [`TriMesh::validate`] for an invalid mesh.
pub fn clean_mesh(mesh: &TriMesh, params: &CleanParams) -> Result<(TriMesh, CleanReport), SurfaceError> {
    let f = params.min_component_fraction;
    if !(0.0..=1.0).contains(&f) {
        return Err(SurfaceError::invalid("min_component_fraction", format!("expected a value in [0, 1], found {f}")));
    }
    let r = params.short_edge_ratio;
    if !(0.0..1.0).contains(&r) {
        return Err(SurfaceError::invalid("short_edge_ratio", format!("expected a value in [0, 1), found {r}")));
    }
    mesh.validate()?;
    let mut m =
        TriMesh { positions: mesh.positions.clone(), triangles: mesh.triangles.clone(), normals: None, uvs: None };
    let degenerate_triangles = m.remove_degenerate_triangles();
    let mut order: Vec<(u32, [u32; 3])> =
        m.triangles.par_iter().enumerate().map(|(i, t)| (i as u32, sorted(*t))).collect();
    order.par_sort_unstable_by_key(|&(i, t)| (t, i));
    let mut keep = vec![true; m.triangles.len()];
    for w in order.windows(2) {
        if w[0].1 == w[1].1 {
            keep[w[1].0 as usize] = false;
        }
    }
    let duplicate_triangles = keep.iter().filter(|&&k| !k).count();
    let mut i = 0;
    m.triangles.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    let edges_collapsed = if r > 0.0 && !m.triangles.is_empty() {
        let positions: Vec<[f64; 3]> = m.positions.iter().map(|p| p.map(f64::from)).collect();
        let min_length = r * crate::smooth::mean_edge_length(&positions, &m.triangles);
        collapse::collapse_short_edges(&mut m, min_length as f32)
    } else {
        0
    };
    let components = parse3d_core::mesh::components::connected_components(&m, false)?;
    let largest = components.triangle_counts.first().copied().unwrap_or(0);
    let min = ((f * largest as f64).ceil() as usize).max(1);
    let (cleaned, components_removed) = remove_small_components(&m, min, false)?;
    Ok((cleaned, CleanReport { degenerate_triangles, duplicate_triangles, edges_collapsed, components_removed }))
}

fn sorted(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

#[cfg(test)]
mod tests;
