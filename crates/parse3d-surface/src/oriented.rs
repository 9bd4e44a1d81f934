//! Oriented points: a kNN plane-fit normal and a scale per point (`parse3d_cloud::normals`, k = 6 and the mean
//! distance to the 2 nearest, as the seed sets them), oriented consistently by propagation along a minimum
//! spanning tree of the kNN graph (Hoppe et al. 1992), outward from the cloud's centroid.
//!
//! The cloud's shape is checked first: all points on a line is an error ([`SurfaceError::Collinear`]); all on a
//! plane sets [`OrientedPoints::planar`] (no closed surface can pass through them; the reconstructions return
//! an open sheet).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::{Matrix3, SymmetricEigen};
use parse3d_cloud::KdTree;
use parse3d_cloud::error::check_cloud;
use parse3d_cloud::normals::{NormalParams, estimate_normals_with_tree};

use crate::SurfaceError;

/// The fewest points a surface is reconstructed from.
pub const MIN_POINTS: usize = 10;

/// Neighbours per point in the orientation graph.
const GRAPH_K: usize = 8;

/// Relative extent below which a principal axis counts as flat (collinear or coplanar input).
const FLAT: f64 = 1e-4;

/// Points with a consistently oriented unit normal and a scale each.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientedPoints {
    /// The positions.
    pub points: Vec<[f32; 3]>,
    /// Unit normals, oriented consistently (outward for a closed shape).
    pub normals: Vec<[f32; 3]>,
    /// Mean distance to the two nearest other points (metres).
    pub scales: Vec<f32>,
    /// All points lie on one plane: no closed surface passes through them.
    pub planar: bool,
}

/// Standard deviations of `points` along their principal axes, largest first.
fn principal_extents(points: &[[f32; 3]]) -> [f64; 3] {
    let n = points.len() as f64;
    let mut c = [0.0f64; 3];
    for p in points {
        for d in 0..3 {
            c[d] += p[d] as f64 / n;
        }
    }
    let mut m = Matrix3::<f64>::zeros();
    for p in points {
        let q = [p[0] as f64 - c[0], p[1] as f64 - c[1], p[2] as f64 - c[2]];
        for r in 0..3 {
            for s in 0..3 {
                m[(r, s)] += q[r] * q[s] / n;
            }
        }
    }
    let mut e: Vec<f64> = SymmetricEigen::new(m).eigenvalues.iter().map(|v| v.max(0.0).sqrt()).collect();
    e.sort_by(|a, b| b.total_cmp(a));
    [e[0], e[1], e[2]]
}

/// Normals, scales and a consistent orientation for `points` (see the module docs). `k` is the number of
/// neighbours per plane fit (the point itself included; the seed's 6).
///
/// # Errors
/// [`SurfaceError::Cloud`] with `TooFewPoints` for fewer than [`MIN_POINTS`] points or with `NonFinite` for a
/// NaN or infinite coordinate, [`SurfaceError::Collinear`] when the points lie on a line (or at one position),
/// and [`SurfaceError::Core`] with `InvalidParameter` for `k` outside `3..=points.len()`.
pub fn orient_points(points: &[[f32; 3]], k: usize) -> Result<OrientedPoints, SurfaceError> {
    check_cloud("surface reconstruction points", points, MIN_POINTS)?;
    let extents = principal_extents(points);
    if extents[0].is_nan() || extents[0] <= 0.0 || extents[1] <= FLAT * extents[0] {
        return Err(SurfaceError::Collinear { what: "surface reconstruction points".into(), extents });
    }
    let planar = extents[2] <= FLAT * extents[0];
    let tree = KdTree::new(points)?;
    let est = estimate_normals_with_tree(points, &tree, &NormalParams { k, viewpoint: [0.0; 3] })?;
    let mut normals = est.normals;
    let graph = tree.knn_batch(points, GRAPH_K.min(points.len()))?;
    propagate_orientation(points, &graph, &mut normals);
    Ok(OrientedPoints { points: points.to_vec(), normals, scales: est.scales, planar })
}

#[derive(PartialEq)]
struct Edge {
    cost: f32,
    to: u32,
    from: u32,
}

impl Eq for Edge {}

impl Ord for Edge {
    fn cmp(&self, other: &Self) -> Ordering {
        // Lowest cost first in the max-heap.
        other.cost.total_cmp(&self.cost).then(other.to.cmp(&self.to))
    }
}

impl PartialOrd for Edge {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Prim's minimum spanning tree over the kNN graph with cost `1 − |nᵢ·nⱼ|`, flipping each reached normal to
/// agree with its parent. Each component starts at its point farthest from the centroid, whose normal is
/// turned away from the centroid.
fn propagate_orientation(points: &[[f32; 3]], graph: &parse3d_cloud::Neighbours, normals: &mut [[f32; 3]]) {
    let n = points.len();
    let mut c = [0.0f64; 3];
    for p in points {
        for d in 0..3 {
            c[d] += p[d] as f64 / n as f64;
        }
    }
    let off = |i: usize| [points[i][0] as f64 - c[0], points[i][1] as f64 - c[1], points[i][2] as f64 - c[2]];
    let mut by_distance: Vec<u32> = (0..n as u32).collect();
    let r2 = |i: u32| {
        let o = off(i as usize);
        o[0] * o[0] + o[1] * o[1] + o[2] * o[2]
    };
    by_distance.sort_by(|&a, &b| r2(b).total_cmp(&r2(a)));
    let dot = |a: &[f32; 3], b: &[f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    for &root in &by_distance {
        let root = root as usize;
        if done[root] {
            continue;
        }
        let o = off(root);
        let nr = normals[root];
        if nr[0] as f64 * o[0] + nr[1] as f64 * o[1] + nr[2] as f64 * o[2] < 0.0 {
            normals[root] = nr.map(|v| -v);
        }
        heap.push(Edge { cost: 0.0, to: root as u32, from: root as u32 });
        while let Some(Edge { to, from, .. }) = heap.pop() {
            let (to, from) = (to as usize, from as usize);
            if done[to] {
                continue;
            }
            done[to] = true;
            if dot(&normals[to], &normals[from]) < 0.0 {
                normals[to] = normals[to].map(|v| -v);
            }
            for &j in graph.indices_of(to) {
                if !done[j as usize] {
                    let cost = 1.0 - dot(&normals[to], &normals[j as usize]).abs();
                    heap.push(Edge { cost, to: j, from: to as u32 });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
