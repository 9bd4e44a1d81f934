//! The parser's working grid: the shape `Q` and its negative `Q⁻` as voxel
//! centres, in grid units (one unit per voxel).
//!
//! The points' bounding box is split into cubic voxels, `resolution` of them
//! along its longest side, with a margin of [`MARGIN`] empty voxels on every
//! side so that a box pushed past the shape still meets negative space.
//! A point `x` (metres) is at `(x − origin) / voxel` in grid units; voxel
//! `(i, j, k)` has its centre at `(i + ½, j + ½, k + ½)`. `Q` holds the
//! centres of the voxels with a point in them, `Q⁻` the centres of all other
//! voxels of the grid (the seed's "unoccupied space of the bounding box").
//!
//! **Enclosed space can be occupied** (`ParseParams::fill_enclosed`). The seed parses solid voxels. A point
//! cloud, or a mesh's surface samples, only marks the surface, which would put
//! the inside of a closed shape into `Q⁻` and push every box onto a thin slab
//! of its skin. So the voxels that the surface encloses join `Q`
//! ([`fill_enclosed`]): the occupied voxels are dilated by `r` (a cube of side
//! `2r + 1`, which bridges the gaps between sparse samples), the empty space
//! reachable from the grid's border through the complement of that dilation
//! is the outside, what is neither is the enclosed space `I`, and `I` dilated
//! by `r` (which reaches back to the surface, never to the outside: the
//! dilated band between them is `2r + 1` thick) is added. `r` is 1 when the
//! points average at least [`DENSE_POINTS_PER_VOXEL`] per occupied voxel, 2
//! otherwise. A solid, or an open surface (a partial scan), encloses nothing
//! and is left as it is; gaps between parts that are open to the outside (a
//! chair's slats) are not filled.

use parse3d_cloud::error::check_cloud;
use parse3d_core::geometry::vec3::bounds_f32;

use crate::PrimitivesError;
use crate::field::VoxelLabels;

/// Empty voxels around the points' bounding box, on every side.
pub const MARGIN: usize = 2;

/// Points per occupied voxel from which a surface counts as densely sampled
/// (closing radius 1 instead of 2; module docs).
pub const DENSE_POINTS_PER_VOXEL: f64 = 2.0;

/// The grid and the two point sets of one shape.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeGrid {
    /// World position of the grid's minimum corner (metres).
    pub origin: [f64; 3],
    /// Voxel side (metres).
    pub voxel: f64,
    /// Voxels along each axis.
    pub dims: [usize; 3],
    /// `Q`: centres of the occupied voxels, grid units, in flat-index order.
    pub positive: Vec<[f32; 3]>,
    /// `Q⁻`: centres of the empty voxels, grid units, in flat-index order.
    pub negative: Vec<[f32; 3]>,
}

impl ShapeGrid {
    /// The grid of `points` (metres) with `resolution` voxels (≥ 2) along
    /// the longest side of their bounding box; `fill` adds the enclosed space
    /// to `Q` (module docs).
    ///
    /// # Errors
    /// [`PrimitivesError::Cloud`] for an empty cloud or a non-finite point,
    /// [`PrimitivesError::Core`] with `InvalidParameter` for a resolution
    /// below 2 or above 256, and [`PrimitivesError::TooFewPoints`] when the
    /// points fill fewer than 2 voxels (a single point, or all points at one
    /// place).
    pub fn new(points: &[[f32; 3]], resolution: usize, fill: bool) -> Result<Self, PrimitivesError> {
        check_cloud("points to parse", points, 1)?;
        if !(2..=256).contains(&resolution) {
            return Err(PrimitivesError::invalid(
                "parse resolution",
                format!("expected 2 to 256 voxels along the longest side, found {resolution}"),
            ));
        }
        let (lo, hi) = bounds_f32(points);
        let longest = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        if longest.is_nan() || longest <= 0.0 {
            return Err(PrimitivesError::TooFewPoints {
                what: "points to parse (all at one place)".into(),
                needed: 2,
                found: 1,
            });
        }
        let voxel = longest * (1.0 + 1e-6) / resolution as f64;
        let mut dims = [0usize; 3];
        let mut origin = [0.0; 3];
        for a in 0..3 {
            let inner = (((hi[a] - lo[a]) / voxel).ceil() as usize).max(1);
            dims[a] = inner + 2 * MARGIN;
            let centre = 0.5 * (lo[a] + hi[a]);
            origin[a] = centre - 0.5 * dims[a] as f64 * voxel;
        }
        let mut occupied = vec![false; dims[0] * dims[1] * dims[2]];
        for p in points {
            let ijk: [usize; 3] = std::array::from_fn(|a| {
                let g = (f64::from(p[a]) - origin[a]) / voxel;
                (g.floor().max(0.0) as usize).min(dims[a] - 1)
            });
            occupied[(ijk[0] * dims[1] + ijk[1]) * dims[2] + ijk[2]] = true;
        }
        let filled = occupied.iter().filter(|&&o| o).count();
        let radius = if points.len() as f64 >= DENSE_POINTS_PER_VOXEL * filled as f64 { 1 } else { 2 };
        if fill {
            fill_enclosed(&mut occupied, dims, radius);
        }
        let (mut positive, mut negative) = (Vec::new(), Vec::new());
        for (idx, &occ) in occupied.iter().enumerate() {
            let (i, j, k) = (idx / (dims[1] * dims[2]), idx / dims[2] % dims[1], idx % dims[2]);
            let c = [i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5];
            if occ { positive.push(c) } else { negative.push(c) }
        }
        if positive.len() < 2 {
            return Err(PrimitivesError::TooFewPoints {
                what: "points to parse (distinct voxels)".into(),
                needed: 2,
                found: positive.len(),
            });
        }
        Ok(Self { origin, voxel, dims, positive, negative })
    }

    /// The labels of the field on this grid ([`crate::field::Field::on_voxels`]):
    /// the voxels of `Q` whose index in [`ShapeGrid::positive`] `keep`
    /// accepts are positive, every other voxel negative.
    ///
    /// # Errors
    /// [`PrimitivesError::Core`] with `InvalidParameter` when the grid's
    /// fields have been edited out of step (a `dims` that does not hold the
    /// voxels of [`ShapeGrid::positive`]).
    pub fn labels(&self, keep: impl Fn(usize) -> bool) -> Result<VoxelLabels, PrimitivesError> {
        let mut positive = vec![false; self.dims.iter().product()];
        for (n, c) in self.positive.iter().enumerate() {
            let [i, j, k] = c.map(|v| v as usize);
            let flat = (i * self.dims[1] + j) * self.dims[2] + k;
            match positive.get_mut(flat) {
                Some(label) => *label = keep(n),
                None => {
                    return Err(PrimitivesError::invalid("shape grid", format!("voxel {c:?} outside {:?}", self.dims)));
                }
            }
        }
        VoxelLabels::new(self.dims, positive)
    }

    /// A world point (metres) in grid units.
    pub fn to_grid(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| (p[a] - self.origin[a]) / self.voxel)
    }

    /// A grid-unit point in the world (metres).
    pub fn to_world(&self, g: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + g[a] * self.voxel)
    }
}

/// Adds the voxels that the occupied ones enclose (module docs).
pub fn fill_enclosed(occupied: &mut [bool], dims: [usize; 3], radius: usize) {
    let dilated = dilate(occupied, dims, radius);
    let outside = reachable_from_border(&dilated, dims);
    let enclosed: Vec<bool> = dilated.iter().zip(&outside).map(|(&d, &o)| !d && !o).collect();
    if !enclosed.contains(&true) {
        return;
    }
    for (o, e) in occupied.iter_mut().zip(dilate(&enclosed, dims, radius)) {
        *o |= e;
    }
}

/// The voxels of a `dims` grid (flat index `(i·dims[1] + j)·dims[2] + k`)
/// that a 6-connected walk from the grid's border reaches without entering a
/// `blocked` voxel.
pub fn reachable_from_border(blocked: &[bool], dims: [usize; 3]) -> Vec<bool> {
    let idx = |i: usize, j: usize, k: usize| (i * dims[1] + j) * dims[2] + k;
    let mut reached = vec![false; blocked.len()];
    let mut stack = Vec::new();
    for i in 0..dims[0] {
        for j in 0..dims[1] {
            for k in 0..dims[2] {
                let border = i == 0 || j == 0 || k == 0 || i + 1 == dims[0] || j + 1 == dims[1] || k + 1 == dims[2];
                if border && !blocked[idx(i, j, k)] {
                    reached[idx(i, j, k)] = true;
                    stack.push([i, j, k]);
                }
            }
        }
    }
    while let Some([i, j, k]) = stack.pop() {
        let steps = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
        for d in steps {
            for forward in [true, false] {
                let n: [usize; 3] =
                    std::array::from_fn(
                        |a| if forward { [i, j, k][a] + d[a] } else { [i, j, k][a].wrapping_sub(d[a]) },
                    );
                if (0..3).any(|a| n[a] >= dims[a]) {
                    continue;
                }
                let c = idx(n[0], n[1], n[2]);
                if !blocked[c] && !reached[c] {
                    reached[c] = true;
                    stack.push(n);
                }
            }
        }
    }
    reached
}

/// `set` dilated by a cube of side `2·radius + 1` (three separable passes).
fn dilate(set: &[bool], dims: [usize; 3], radius: usize) -> Vec<bool> {
    let mut cur = set.to_vec();
    let strides = [dims[1] * dims[2], dims[2], 1];
    for axis in 0..3 {
        let src = cur.clone();
        for (c, out) in cur.iter_mut().enumerate() {
            if *out {
                continue;
            }
            let pos = c / strides[axis] % dims[axis];
            let lo = pos.saturating_sub(radius);
            let hi = (pos + radius).min(dims[axis] - 1);
            *out = (lo..=hi).any(|p| src[c - pos * strides[axis] + p * strides[axis]]);
        }
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bar_fills_its_voxels_and_the_margin_is_empty() {
        let pts: Vec<[f32; 3]> = (0..100).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        let g = ShapeGrid::new(&pts, 10, true).unwrap();
        assert_eq!(g.dims, [10 + 2 * MARGIN, 1 + 2 * MARGIN, 1 + 2 * MARGIN]);
        assert_eq!(g.positive.len(), 10);
        assert_eq!(g.positive.len() + g.negative.len(), g.dims.iter().product::<usize>());
        let w = g.to_world(g.to_grid([0.3, 0.0, 0.0]));
        assert!((w[0] - 0.3).abs() < 1e-12);
    }

    /// Points on the sphere of radius 1, the ones `keep` accepts.
    fn sphere(n: usize, keep: impl Fn([f32; 3]) -> bool) -> Vec<[f32; 3]> {
        parse3d_core::testdata::sphere_points(n, [0.0; 3], 1.0, 3).into_iter().filter(|p| keep(*p)).collect()
    }

    fn occupied_at(g: &ShapeGrid, world: [f64; 3]) -> bool {
        let q = g.to_grid(world);
        g.positive.iter().any(|p| (0..3).all(|a| (f64::from(p[a]) - q[a]).abs() <= 0.5))
    }

    #[test]
    fn a_closed_surface_is_filled_and_an_open_one_is_not() {
        for n in [2_000, 20_000] {
            let g = ShapeGrid::new(&sphere(n, |_| true), 30, true).unwrap();
            assert!(occupied_at(&g, [0.0; 3]) && occupied_at(&g, [0.5, 0.0, 0.0]), "{n} points");
            // About the ball's volume, not only its shell (and nothing outside it).
            let ball = 4.0 / 3.0 * std::f64::consts::PI * 15f64.powi(3);
            let v = g.positive.len() as f64;
            assert!(v > 0.85 * ball && v < 1.3 * ball, "{n} points: {v} voxels, ball {ball:.0}");
            assert!(!occupied_at(&g, [1.2, 0.0, 0.0]));
            let shell = ShapeGrid::new(&sphere(n, |_| true), 30, false).unwrap();
            assert!(!occupied_at(&shell, [0.0; 3]) && shell.positive.len() < g.positive.len() / 2);
        }
        let open = ShapeGrid::new(&sphere(20_000, |p| p[2] > 0.0), 30, true).unwrap();
        assert!(!occupied_at(&open, [0.0, 0.0, 0.5]));
    }

    #[test]
    fn a_solid_with_a_slot_keeps_its_slot() {
        // Two slabs 3 voxels apart, joined at one end: the slot opens to the outside.
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..20 {
                for k in 0..12 {
                    let slot = (5..8).contains(&k) && i > 3;
                    if !slot {
                        pts.push([i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5]);
                    }
                }
            }
        }
        let g = ShapeGrid::new(&pts, 40, true).unwrap();
        assert_eq!(g.positive.len(), pts.len());
    }

    #[test]
    fn bad_clouds_are_typed_errors() {
        assert!(matches!(ShapeGrid::new(&[], 28, true), Err(PrimitivesError::Cloud(_))));
        assert!(matches!(ShapeGrid::new(&[[1.0, 2.0, 3.0]], 28, true), Err(PrimitivesError::TooFewPoints { .. })));
        assert!(matches!(
            ShapeGrid::new(&[[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]], 28, true),
            Err(PrimitivesError::TooFewPoints { .. })
        ));
        assert!(matches!(
            ShapeGrid::new(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0]], 28, true),
            Err(PrimitivesError::Cloud(_))
        ));
        assert!(matches!(ShapeGrid::new(&[[0.0; 3], [1.0; 3]], 1, true), Err(PrimitivesError::Core(_))));
    }
}
