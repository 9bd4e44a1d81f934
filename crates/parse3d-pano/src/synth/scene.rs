//! The synthetic room's geometry in its room frame (camera at the origin,
//! walls along ±x/±y, z up; see `CONVENTIONS.md`, "Room layout frame") and
//! the ray caster that finds the first surface a ray meets.
//!
//! ```
//! use parse3d_pano::synth::{SynthOptions, generate};
//! let room = generate(3, &SynthOptions { width: 64, ..Default::default() }).unwrap();
//! // Straight down, the camera sees the floor at its own height.
//! let hit = room.cast([0.0, 0.0, -1.0]).unwrap();
//! assert!((hit.distance_m - room.camera_height_m).abs() < 1e-9);
//! ```

use parse3d_core::geometry::Cuboid;
use parse3d_core::geometry::cuboid::ray_box_entry;
use parse3d_furniture::PartKind;
use serde::Serialize;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Surface {
    /// The floor plane `z = −camera_height_m`.
    Floor,
    /// The ceiling plane `z = ceiling_z_m`.
    Ceiling,
    /// Wall `k`, which runs from floor corner `k` to corner `k + 1` of
    /// [`SynthRoom::floor_xy_m`](super::SynthRoom::floor_xy_m) (as returned by
    /// [`SynthRoom::cast`](super::SynthRoom::cast)).
    Wall(usize),
    /// Face of furniture box `i` ([`SynthRoom::furniture`](super::SynthRoom::furniture)), or of one of its
    /// parts ([`Hit::part`]) when it is procedural furniture.
    Furniture(usize),
    /// A surface of the room behind open doorway `i`, seen through it: not part of the room's layout, whose
    /// wall runs across the doorway.
    Beyond(usize),
}

/// The kind of a furniture box, which sets its size range and look.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FurnitureKind {
    /// A bed against a wall (low, large footprint).
    Bed,
    /// A low cabinet or chest of drawers.
    Cabinet,
    /// A tall wardrobe or bookcase.
    Wardrobe,
    /// A table near a wall.
    Table,
    /// A sofa against a wall.
    Sofa,
    /// A chair (procedural furniture only).
    Chair,
    /// A desk against a wall (procedural furniture only).
    Desk,
    /// A bookshelf against a wall (procedural furniture only).
    Shelf,
    /// A nightstand against a wall (procedural furniture only).
    Nightstand,
}

/// An axis-aligned furniture box standing on the floor, in the room frame
/// (metres, camera at the origin, z up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthBox {
    /// What the box stands for.
    pub kind: FurnitureKind,
    /// Minimum corner `(x, y, z)`; `z` is the floor height.
    pub min: [f64; 3],
    /// Maximum corner `(x, y, z)`.
    pub max: [f64; 3],
}

/// A wall segment in the room frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wall {
    /// Floor-plan start corner.
    pub start: [f64; 2],
    /// Unit direction from start to end.
    pub dir: [f64; 2],
    /// Unit normal pointing into the room.
    pub normal: [f64; 2],
    /// Length in metres.
    pub len: f64,
    /// 0 when the wall runs along x (`y` constant), 1 when along y.
    pub axis: usize,
    /// The constant coordinate (`y` for axis 0, `x` for axis 1).
    pub c: f64,
    /// Range of the other coordinate.
    pub lo: f64,
    /// Range of the other coordinate.
    pub hi: f64,
    /// Whether the corner at `start` is convex seen from inside (a room
    /// corner, darkened by ambient occlusion).
    pub convex_start: bool,
    /// Same for the corner at the end.
    pub convex_end: bool,
}

/// The first surface along a ray, in the frame the ray was cast in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance from the camera to the hit point, metres (the ray is unit).
    pub distance_m: f64,
    /// The hit point, metres.
    pub point: [f64; 3],
    /// The unit surface normal, facing the camera.
    pub normal: [f64; 3],
    /// The surface hit.
    pub surface: Surface,
    /// For procedural furniture, the index of the part hit in its model.
    pub part: Option<usize>,
}

/// A part of a piece of procedural furniture, placed in the room frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlacedPart {
    pub cuboid: Cuboid,
    pub kind: PartKind,
}

/// An open doorway through wall `wall` and the room-frame box of the space
/// behind it (floor to its own ceiling), which the doorway shows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Opening {
    pub wall: usize,
    /// The opening along the wall, metres from its start corner.
    pub u0: f64,
    pub u1: f64,
    /// The opening's top above the floor, metres.
    pub top_m: f64,
    /// The space behind, axis-aligned in the room frame.
    pub beyond_lo: [f64; 3],
    pub beyond_hi: [f64; 3],
}

/// The room geometry in its room frame.
#[derive(Debug, Clone)]
pub(crate) struct Scene {
    /// Floor polygon, counter-clockwise, camera at the origin.
    pub poly: Vec<[f64; 2]>,
    pub walls: Vec<Wall>,
    pub boxes: Vec<SynthBox>,
    /// The parts of each box that is procedural furniture (parallel to
    /// `boxes`; empty for a solid box).
    pub pieces: Vec<Vec<PlacedPart>>,
    /// Open doorways.
    pub openings: Vec<Opening>,
    /// Floor height `−camera_height_m`.
    pub floor_z: f64,
    /// Ceiling height `ceiling_z_m`.
    pub ceil_z: f64,
}

impl Scene {
    /// A scene from a counter-clockwise Manhattan polygon around the origin.
    pub fn new(poly: Vec<[f64; 2]>, boxes: Vec<SynthBox>, camera_height_m: f64, ceiling_z_m: f64) -> Self {
        let n = poly.len();
        let convex = |i: usize| {
            let p = poly[(i + n - 1) % n];
            let v = poly[i];
            let q = poly[(i + 1) % n];
            (v[0] - p[0]) * (q[1] - v[1]) - (v[1] - p[1]) * (q[0] - v[0]) > 0.0
        };
        let walls = (0..n)
            .map(|i| {
                let a = poly[i];
                let b = poly[(i + 1) % n];
                let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                let dir = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
                let axis = usize::from(dir[0].abs() < dir[1].abs());
                let (c, lo, hi) = if axis == 0 {
                    (a[1], a[0].min(b[0]), a[0].max(b[0]))
                } else {
                    (a[0], a[1].min(b[1]), a[1].max(b[1]))
                };
                Wall {
                    start: a,
                    dir,
                    normal: [-dir[1], dir[0]],
                    len,
                    axis,
                    c,
                    lo,
                    hi,
                    convex_start: convex(i),
                    convex_end: convex((i + 1) % n),
                }
            })
            .collect();
        Self {
            poly,
            walls,
            boxes,
            pieces: Vec::new(),
            openings: Vec::new(),
            floor_z: -camera_height_m,
            ceil_z: ceiling_z_m,
        }
    }

    /// When the ray `d`, which first meets wall `wall` at distance `t_wall`,
    /// passes through one of its open doorways: the doorway's index and where
    /// the ray leaves the space behind it (distance, normal facing the camera).
    fn through_opening(&self, wall: usize, d: [f64; 3], t_wall: f64) -> Option<(usize, f64, [f64; 3])> {
        let w = self.walls.get(wall)?;
        let u = (t_wall * d[w.axis] - w.start[w.axis]) * w.dir[w.axis];
        let v = t_wall * d[2] - self.floor_z;
        let k = self.openings.iter().position(|o| o.wall == wall && u > o.u0 && u < o.u1 && v < o.top_m)?;
        let o = &self.openings[k];
        let mut t_out = f64::INFINITY;
        let mut normal = [0.0; 3];
        for a in 0..3 {
            if d[a].abs() < 1e-15 {
                continue;
            }
            let far = if d[a] > 0.0 { o.beyond_hi[a] } else { o.beyond_lo[a] };
            let t = far / d[a];
            if t < t_out {
                t_out = t;
                normal = [0.0; 3];
                normal[a] = -d[a].signum();
            }
        }
        (t_out.is_finite() && t_out > t_wall).then_some((k, t_out, normal))
    }

    /// The first surface along the unit ray `d` from the origin. Rays from a
    /// camera inside the closed room always hit something; `None` only for a
    /// zero or non-finite direction.
    #[inline]
    pub fn cast(&self, d: [f64; 3]) -> Option<Hit> {
        const EPS: f64 = 1e-12;
        if !(d[0].is_finite() && d[1].is_finite() && d[2].is_finite()) {
            return None;
        }
        let mut best = f64::INFINITY;
        let mut surface = Surface::Floor;
        let mut normal = [0.0, 0.0, 1.0];
        if d[2] < -EPS {
            best = self.floor_z / d[2];
        } else if d[2] > EPS {
            best = self.ceil_z / d[2];
            surface = Surface::Ceiling;
            normal = [0.0, 0.0, -1.0];
        }
        for (i, w) in self.walls.iter().enumerate() {
            let (dc, dr) = if w.axis == 0 { (d[1], d[0]) } else { (d[0], d[1]) };
            if dc.abs() <= EPS {
                continue;
            }
            let t = w.c / dc;
            if t > 0.0 && t < best {
                let r = t * dr;
                if r >= w.lo && r <= w.hi {
                    best = t;
                    surface = Surface::Wall(i);
                    normal = [w.normal[0], w.normal[1], 0.0];
                }
            }
        }
        if let Surface::Wall(i) = surface
            && let Some((k, t, n)) = self.through_opening(i, d, best)
        {
            best = t;
            surface = Surface::Beyond(k);
            normal = n;
        }
        let mut part = None;
        for (i, b) in self.boxes.iter().enumerate() {
            let Some((t, axis, sign)) = ray_box_entry([0.0; 3], d, b.min, b.max, best) else {
                continue;
            };
            match self.pieces.get(i).filter(|p| !p.is_empty()) {
                None => {
                    best = t;
                    surface = Surface::Furniture(i);
                    normal = [0.0; 3];
                    normal[axis] = sign;
                    part = None;
                }
                Some(parts) => {
                    for (k, p) in parts.iter().enumerate() {
                        if let Some((t, n)) = p.cuboid.ray_entry([0.0; 3], d, best) {
                            best = t;
                            surface = Surface::Furniture(i);
                            normal = n;
                            part = Some(k);
                        }
                    }
                }
            }
        }
        if !best.is_finite() {
            return None;
        }
        Some(Hit { distance_m: best, point: [best * d[0], best * d[1], best * d[2]], normal, surface, part })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_room() -> Scene {
        // A 4 m x 6 m room, camera 1 m from the -x wall and 2 m from the -y wall.
        let poly = vec![[-1.0, -2.0], [3.0, -2.0], [3.0, 4.0], [-1.0, 4.0]];
        let bed = SynthBox { kind: FurnitureKind::Bed, min: [1.0, 2.0, -1.5], max: [3.0, 4.0, -1.0] };
        Scene::new(poly, vec![bed], 1.5, 1.2)
    }

    #[test]
    fn known_answer_hits() {
        let s = square_room();
        let h = s.cast([0.0, 0.0, -1.0]).unwrap();
        assert_eq!(h.surface, Surface::Floor);
        assert!((h.distance_m - 1.5).abs() < 1e-12);
        let h = s.cast([0.0, 0.0, 1.0]).unwrap();
        assert_eq!(h.surface, Surface::Ceiling);
        assert!((h.distance_m - 1.2).abs() < 1e-12);
        // Horizontal rays meet the walls at their distances.
        for (d, dist) in [([-1.0, 0.0, 0.0], 1.0), ([1.0, 0.0, 0.0], 3.0), ([0.0, -1.0, 0.0], 2.0)] {
            let h = s.cast(d).unwrap();
            assert!(matches!(h.surface, Surface::Wall(_)), "{h:?}");
            assert!((h.distance_m - dist).abs() < 1e-12);
            // The normal faces the camera.
            assert!(h.normal[0] * d[0] + h.normal[1] * d[1] < 0.0);
        }
        // Toward +y and slightly down: the bed's front face at y = 2.
        let d = [0.6f64, 1.0, -0.6];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let d = [d[0] / n, d[1] / n, d[2] / n];
        let h = s.cast(d).unwrap();
        assert_eq!(h.surface, Surface::Furniture(0));
        assert!((h.point[1] - 2.0).abs() < 1e-9);
        assert_eq!(h.normal, [0.0, -1.0, 0.0]);
        assert!(s.cast([f64::NAN, 0.0, 1.0]).is_none());
    }

    #[test]
    fn wall_corners_are_convex_in_a_rectangle() {
        let s = square_room();
        assert!(s.walls.iter().all(|w| w.convex_start && w.convex_end));
        assert!(s.walls.iter().all(|w| (w.len - if w.axis == 0 { 4.0 } else { 6.0 }).abs() < 1e-12));
    }
}
