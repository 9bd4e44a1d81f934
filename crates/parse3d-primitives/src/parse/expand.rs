//! Face expansion: the parse's last step on the working grid, before the
//! faces are tightened to the input points.
//!
//! The field energy and the trimming judge one box at a time, against the
//! voxels no earlier box explains, and the trimming takes a face in while its
//! outer slab is less than half full. The shape's voxels just beyond a face
//! can then stay unexplained: the edge of a seat past its box, the ends of
//! legs that a later box stopped short of. The expansion judges the union
//! instead: each face moves out while that raises the union's IoU with the
//! shape on the grid, `|U ∩ Q| / (|Q| + |U ∩ O|)`. `U` is the voxels the
//! boxes reach into (centres strictly within half a voxel of a box), and `O`
//! the empty space outside the shape: the voxels of `Q⁻` reachable from the
//! grid's border without crossing `Q`. Empty space that the shape encloses
//! (the inside of a closed surface scan) costs nothing.
//!
//! Each box keeps its frame. In turn, each face takes steps of half a voxel
//! out (or of a whole voxel where half changes no voxel), while the IoU rises
//! and at most [`REACH`] voxels beyond where the parse left it; sweeps repeat
//! until no face moves (at most [`MAX_SWEEPS`]). Faces never move in: an IoU
//! on a grid as coarse as the parser's cannot tell a thin board's true
//! thickness, and taking faces in on it shaves boards that the finer input
//! points support (the tightening that follows decides that). A box and its
//! mirror image across the symmetry plane move together, face for face. The
//! result is deterministic: the order of the moves is fixed, and every count
//! is exact.

use nalgebra::{Matrix3, Vector3};

use super::CONTAIN_TOL;
use super::symmetry::SymmetryPlane;
use crate::field::BoxParams;
use crate::grid::{ShapeGrid, reachable_from_border};

/// How far a face may move out beyond where the parse left it (voxels).
pub const REACH: f64 = 2.0;

/// The step of a face (voxels).
pub const STEP: f64 = 0.5;

/// The most face sweeps.
pub const MAX_SWEEPS: usize = 8;

/// How far beyond a face a voxel centre is reached: half a voxel, less a
/// rounding margin so that a face exactly on a voxel's edge does not reach it.
const TOUCH: f64 = CONTAIN_TOL - 1e-9;

/// What a voxel counts for in the IoU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Label {
    /// Empty space reachable from the border: a cost when covered.
    Outside,
    /// A voxel of the shape `Q`.
    Shape,
    /// Empty space the shape encloses: free.
    Enclosed,
}

/// One box in its own frame: `x = centre + R·l` for local `l`, spanning
/// `lo ..= hi` along each local axis.
struct Frame {
    centre: Vector3<f64>,
    rotation: Matrix3<f64>,
    angles: [f64; 3],
    lo: [f64; 3],
    hi: [f64; 3],
    /// The farthest each face may go: `lo − REACH` and `hi + REACH` of the start.
    limit_lo: [f64; 3],
    limit_hi: [f64; 3],
}

impl Frame {
    fn new(p: &BoxParams) -> Self {
        let h = p.half_sizes();
        let lo = h.map(|v| -v);
        Self {
            centre: Vector3::from(p.centre()),
            rotation: p.rotation(),
            angles: p.angles(),
            lo,
            hi: h,
            limit_lo: lo.map(|v| v - REACH),
            limit_hi: h.map(|v| v + REACH),
        }
    }

    /// Calls `f` with the flat index and the local position of every voxel of
    /// a `dims` grid whose centre may lie within [`TOUCH`] of the local box
    /// `lo ..= hi` (a superset: the caller tests the position).
    fn visit(&self, dims: [usize; 3], lo: [f64; 3], hi: [f64; 3], mut f: impl FnMut(u32, &[f64; 3])) {
        let mid = Vector3::new(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]));
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]) + TOUCH);
        let at = self.centre + self.rotation * mid;
        let range: [(usize, usize); 3] = std::array::from_fn(|a| {
            let extent: f64 = (0..3).map(|k| self.rotation[(a, k)].abs() * half[k]).sum();
            let first = (at[a] - extent - 0.5).floor().max(0.0) as usize;
            let last = ((at[a] + extent - 0.5).ceil().max(0.0) as usize).min(dims[a] - 1);
            (first, last)
        });
        let rt = self.rotation.transpose();
        for i in range[0].0..=range[0].1 {
            for j in range[1].0..=range[1].1 {
                for k in range[2].0..=range[2].1 {
                    let x = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) - self.centre;
                    let l = rt * x;
                    f(((i * dims[1] + j) * dims[2] + k) as u32, &[l[0], l[1], l[2]]);
                }
            }
        }
    }

    fn covers(&self, l: &[f64; 3]) -> bool {
        (0..3).all(|k| l[k] > self.lo[k] - TOUCH && l[k] < self.hi[k] + TOUCH)
    }

    fn to_params(&self) -> BoxParams {
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (self.hi[k] - self.lo[k]));
        let mid = Vector3::new(
            0.5 * (self.hi[0] + self.lo[0]),
            0.5 * (self.hi[1] + self.lo[1]),
            0.5 * (self.hi[2] + self.lo[2]),
        );
        let c = self.centre + self.rotation * mid;
        BoxParams::from_half_sizes(half, [c[0], c[1], c[2]], self.angles)
    }
}

/// The union's coverage counts and its IoU terms.
struct Union {
    labels: Vec<Label>,
    cover: Vec<u16>,
    shape: usize,
    hits: usize,
    outside: usize,
}

impl Union {
    fn iou(&self) -> f64 {
        self.hits as f64 / (self.shape + self.outside) as f64
    }

    fn add(&mut self, idx: u32) {
        let c = &mut self.cover[idx as usize];
        *c += 1;
        if *c == 1 {
            match self.labels[idx as usize] {
                Label::Shape => self.hits += 1,
                Label::Outside => self.outside += 1,
                Label::Enclosed => {}
            }
        }
    }

    fn remove(&mut self, idx: u32) {
        let c = &mut self.cover[idx as usize];
        *c -= 1;
        if *c == 0 {
            match self.labels[idx as usize] {
                Label::Shape => self.hits -= 1,
                Label::Outside => self.outside -= 1,
                Label::Enclosed => {}
            }
        }
    }
}

/// A face: a local axis and a side (`+1` for `hi`, `−1` for `lo`).
#[derive(Debug, Clone, Copy)]
struct Face {
    axis: usize,
    side: f64,
}

/// The expansion's working state: the frames and their union.
struct Expander<'a> {
    dims: [usize; 3],
    frames: Vec<Frame>,
    /// For each box, its mirror images (boxes whose `mirror_of` is it).
    mirrors: Vec<Vec<usize>>,
    sources: Vec<usize>,
    plane: Option<&'a SymmetryPlane>,
    union: Union,
}

impl Expander<'_> {
    /// Moves face `f` of box `b` to `v`, updating the union.
    fn set_face(&mut self, b: usize, f: Face, v: f64) {
        let frame = &self.frames[b];
        let k = f.axis;
        let old = if f.side > 0.0 { frame.hi[k] } else { frame.lo[k] };
        let (a, z) = (old.min(v), old.max(v));
        let grow = f.side * (v - old) > 0.0;
        let in_band = |l: f64| {
            if f.side > 0.0 { l >= a + TOUCH && l < z + TOUCH } else { l > a - TOUCH && l <= z - TOUCH }
        };
        let across =
            |l: &[f64; 3]| (0..3).all(|j| j == k || (l[j] > frame.lo[j] - TOUCH && l[j] < frame.hi[j] + TOUCH));
        let (mut lo, mut hi) = (frame.lo, frame.hi);
        lo[k] = a;
        hi[k] = z;
        let union = &mut self.union;
        frame.visit(self.dims, lo, hi, |idx, l| {
            if in_band(l[k]) && across(l) {
                if grow {
                    union.add(idx);
                } else {
                    union.remove(idx);
                }
            }
        });
        let frame = &mut self.frames[b];
        if f.side > 0.0 {
            frame.hi[k] = v;
        } else {
            frame.lo[k] = v;
        }
    }

    /// The face of mirror image `m` that mirrors face `f` of its source, and
    /// the value that mirrors `v`: the mirror's frame is its source's with the
    /// local axis of the plane's normal reversed (`M·R·M`, symmetry.rs).
    fn mirrored(&self, f: Face, v: f64) -> (Face, f64) {
        match self.plane {
            Some(p) if p.axis == f.axis => (Face { axis: f.axis, side: -f.side }, -v),
            _ => (f, v),
        }
    }

    /// Moves face `f` of box `b` and of its mirrors to `v`.
    fn move_unit(&mut self, b: usize, f: Face, v: f64) {
        self.set_face(b, f, v);
        let (mf, mv) = self.mirrored(f, v);
        for i in 0..self.mirrors[b].len() {
            self.set_face(self.mirrors[b][i], mf, mv);
        }
    }

    /// Tries one step of face `f` of box `b` out, of half a voxel or, when
    /// that reaches no new voxel, of a whole one (an axis-aligned face
    /// reaches the next voxel centres every other half step). A step that
    /// raises the IoU is kept, and the face then goes on by half steps as far
    /// as the IoU stays the same: to the edge of the voxels it reached, as far
    /// as the grid can tell, so that the tightening decides the rest.
    fn try_step(&mut self, b: usize, f: Face) -> bool {
        let (old, limit) = self.face(b, f);
        let before = self.union.iou();
        for steps in [1.0, 2.0] {
            let v = old + f.side * STEP * steps;
            if f.side * (v - limit) > 1e-9 {
                break;
            }
            self.move_unit(b, f, v);
            let after = self.union.iou();
            if after > before + 1e-12 {
                self.run_on(b, f, limit);
                return true;
            }
            self.move_unit(b, f, old);
            if after < before - 1e-12 {
                break;
            }
        }
        false
    }

    /// Moves face `f` of box `b` out by half steps, up to `limit`, while the IoU stays as it is.
    fn run_on(&mut self, b: usize, f: Face, limit: f64) {
        loop {
            let (at, _) = self.face(b, f);
            let v = at + f.side * STEP;
            if f.side * (v - limit) > 1e-9 {
                return;
            }
            let before = self.union.iou();
            self.move_unit(b, f, v);
            if (self.union.iou() - before).abs() > 1e-12 {
                self.move_unit(b, f, at);
                return;
            }
        }
    }

    /// Where face `f` of box `b` is, and the farthest it may go.
    fn face(&self, b: usize, f: Face) -> (f64, f64) {
        let frame = &self.frames[b];
        if f.side > 0.0 {
            (frame.hi[f.axis], frame.limit_hi[f.axis])
        } else {
            (frame.lo[f.axis], frame.limit_lo[f.axis])
        }
    }

    /// One sweep over every face of every source box; whether any moved.
    fn sweep(&mut self) -> bool {
        let mut moved = false;
        for s in 0..self.sources.len() {
            let b = self.sources[s];
            for axis in 0..3 {
                for side in [1.0, -1.0] {
                    let f = Face { axis, side };
                    while self.try_step(b, f) {
                        moved = true;
                    }
                }
            }
        }
        moved
    }
}

/// The labels of the grid's voxels: the shape, and the empty space split into
/// what the border reaches (6-connected) and what the shape encloses.
fn labels(grid: &ShapeGrid) -> Vec<Label> {
    let [_, ny, nz] = grid.dims;
    let mut shape = vec![false; grid.dims.iter().product()];
    for c in &grid.positive {
        let [i, j, k] = c.map(|v| v as usize);
        shape[(i * ny + j) * nz + k] = true;
    }
    let outside = reachable_from_border(&shape, grid.dims);
    shape
        .iter()
        .zip(&outside)
        .map(|(&s, &o)| {
            if s {
                Label::Shape
            } else if o {
                Label::Outside
            } else {
                Label::Enclosed
            }
        })
        .collect()
}

/// The expanded boxes (grid units), in the order of `boxes`; see the module
/// docs. `mirror_of[i]` names the box that box `i` mirrors across `plane`.
pub fn expand(
    grid: &ShapeGrid,
    boxes: &[BoxParams],
    mirror_of: &[Option<usize>],
    plane: Option<&SymmetryPlane>,
) -> Vec<BoxParams> {
    let labels = labels(grid);
    let shape = labels.iter().filter(|&&l| l == Label::Shape).count();
    let union = Union { cover: vec![0; labels.len()], labels, shape, hits: 0, outside: 0 };
    let mut mirrors = vec![Vec::new(); boxes.len()];
    let mut sources = Vec::new();
    for (i, m) in mirror_of.iter().enumerate() {
        match m {
            Some(src) if plane.is_some() && *src < boxes.len() => mirrors[*src].push(i),
            _ => sources.push(i),
        }
    }
    let frames: Vec<Frame> = boxes.iter().map(Frame::new).collect();
    let mut expander = Expander { dims: grid.dims, frames, mirrors, sources, plane, union };
    for frame in &expander.frames {
        let union = &mut expander.union;
        frame.visit(grid.dims, frame.lo, frame.hi, |idx, l| {
            if frame.covers(l) {
                union.add(idx);
            }
        });
    }
    for _ in 0..MAX_SWEEPS {
        if !expander.sweep() {
            break;
        }
    }
    expander.frames.iter().map(Frame::to_params).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of `dims` voxels (unit voxels at the origin) whose shape is the union of the blocks `[lo, hi)`.
    fn grid(dims: [usize; 3], blocks: &[([usize; 3], [usize; 3])]) -> ShapeGrid {
        let (mut positive, mut negative) = (Vec::new(), Vec::new());
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    let inside =
                        blocks.iter().any(|(lo, hi)| (0..3).all(|a| [i, j, k][a] >= lo[a] && [i, j, k][a] < hi[a]));
                    let c = [i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5];
                    if inside { positive.push(c) } else { negative.push(c) }
                }
            }
        }
        ShapeGrid { origin: [0.0; 3], voxel: 1.0, dims, positive, negative }
    }

    #[test]
    fn a_face_short_of_the_shape_moves_out_to_it_and_no_farther() {
        let g = grid([18, 6, 6], &[([2, 2, 2], [12, 4, 4])]);
        // The bar spans x 2..12 and y 2..4; the box stops 3 voxels short of its end in x, one in y. It
        // goes REACH voxels out in x, and to the bar's edge in y.
        let short = BoxParams::from_half_sizes([3.5, 0.5, 1.0], [5.5, 2.5, 3.0], [0.0; 3]);
        let out = expand(&g, &[short], &[None], None);
        let (h, c) = (out[0].half_sizes(), out[0].centre());
        assert!((c[0] + h[0] - (9.0 + REACH)).abs() < 1e-9 && (c[0] - h[0] - 2.0).abs() < 1e-9, "{c:?} {h:?}");
        assert!((c[1] + h[1] - 4.0).abs() < 1e-9 && (c[1] - h[1] - 2.0).abs() < 1e-9, "{c:?} {h:?}");
        assert!((h[2] - 1.0).abs() < 1e-9 && (c[2] - 3.0).abs() < 1e-9, "{c:?} {h:?}");
        // Faces on the shape's edge, or past it, stay: the expansion never takes a face in.
        for b in [
            BoxParams::from_half_sizes([5.0, 1.0, 1.0], [7.0, 3.0, 3.0], [0.0; 3]),
            BoxParams::from_half_sizes([6.5, 1.0, 1.0], [8.5, 3.0, 3.0], [0.0; 3]),
        ] {
            assert_eq!(expand(&g, &[b], &[None], None), vec![b]);
        }
        // Within reach, a face stops at the shape's edge.
        let near = BoxParams::from_half_sizes([4.5, 1.0, 1.0], [6.5, 3.0, 3.0], [0.0; 3]);
        let out = expand(&g, &[near], &[None], None);
        assert!((out[0].centre()[0] + out[0].half_sizes()[0] - 12.0).abs() < 1e-9, "{:?}", out[0]);
    }

    #[test]
    fn a_mirror_image_moves_with_its_source_in_any_frame() {
        // Two bars mirrored across x = 10, and boxes stopping 2 voxels short of their outer ends.
        let g = grid([20, 8, 6], &[([2, 2, 2], [6, 5, 4]), ([14, 2, 2], [18, 5, 4])]);
        let plane = SymmetryPlane { axis: 0, offset: 10.0, score: 1.0 };
        for angles in [[0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]] {
            // Rotated a quarter turn, the box's own y axis runs along the world's x.
            let half = if angles[2] == 0.0 { [1.0, 1.5, 1.0] } else { [1.5, 1.0, 1.0] };
            let source = BoxParams::from_half_sizes(half, [5.0, 3.5, 3.0], angles);
            let boxes = [source, plane.mirror(&source)];
            let out = expand(&g, &boxes, &[None, Some(0)], Some(&plane));
            let m = plane.mirror(&out[0]);
            let same = (0..3).all(|k| {
                (m.half_sizes()[k] - out[1].half_sizes()[k]).abs() < 1e-9
                    && (m.centre()[k] - out[1].centre()[k]).abs() < 1e-9
            });
            assert!(same, "{angles:?}: {:?} against {:?}", out[1], m);
            let r = out[0].rotation();
            let reach_x: f64 = (0..3).map(|k| r[(0, k)].abs() * out[0].half_sizes()[k]).sum();
            assert!((out[0].centre()[0] - reach_x - 2.0).abs() < 1e-9, "{angles:?}: {:?}", out[0]);
        }
    }

    #[test]
    fn enclosed_space_is_free_and_outside_space_costs() {
        // A hollow shell 2..10 with walls one voxel thick: its inside is enclosed.
        let mut blocks = Vec::new();
        for a in 0..3 {
            let (mut lo, mut hi) = ([2; 3], [10; 3]);
            hi[a] = 3;
            blocks.push((lo, hi));
            lo[a] = 9;
            hi[a] = 10;
            blocks.push((lo, hi));
        }
        let g = grid([12, 12, 12], &blocks);
        let labels = labels(&g);
        let at = |i: usize, j: usize, k: usize| labels[(i * 12 + j) * 12 + k];
        assert_eq!(at(5, 5, 5), Label::Enclosed);
        assert_eq!(at(0, 5, 5), Label::Outside);
        assert_eq!(at(2, 5, 5), Label::Shape);
        // A box across the shell, short of its far wall, goes through the free inside to the wall.
        let part = BoxParams::from_half_sizes([3.25, 4.0, 4.0], [5.25, 6.0, 6.0], [0.0; 3]);
        let out = expand(&g, &[part], &[None], None);
        assert!((out[0].centre()[0] + out[0].half_sizes()[0] - 10.0).abs() < 1e-9, "{:?}", out[0]);
        // Nor does a box filling the shell move out into the outside.
        let full = BoxParams::from_half_sizes([4.0; 3], [6.0; 3], [0.0; 3]);
        assert_eq!(expand(&g, &[full], &[None], None), vec![full]);
    }
}
