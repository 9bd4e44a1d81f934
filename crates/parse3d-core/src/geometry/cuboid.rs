//! Oriented cuboids: the parts of procedural furniture, the primitives of
//! shape abstraction, and boxes in scenes.
//!
//! A cuboid is its centre, its full edge lengths along its own axes, and the
//! rotation `world_from_box` whose columns are those axes in the world
//! (`CONVENTIONS.md`, "Transforms"). JSON writes the rotation row-major.
//!
//! ```
//! use parse3d_core::geometry::Cuboid;
//! let c = Cuboid::axis_aligned([0.0, 0.0, 0.0], [2.0, 1.0, 0.5]).unwrap();
//! assert_eq!(c.centre, [1.0, 0.5, 0.25]);
//! assert_eq!(c.volume(), 1.0);
//! assert!(c.contains([1.9, 0.1, 0.4], 0.0));
//! let turned = c.rotated_about_z(std::f64::consts::FRAC_PI_2);
//! assert!((turned.aabb().1[0] - turned.aabb().0[0] - 1.0).abs() < 1e-12);
//! ```

use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use super::vec3::{self, Vec3};
use crate::{CoreError, TriMesh};

/// An oriented box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cuboid {
    /// The centre, in the frame the cuboid lives in (metres).
    pub centre: Vec3,
    /// Full edge lengths along the cuboid's own x, y and z axes (metres).
    pub size: Vec3,
    /// `world_from_box`, row-major: column `k` is the cuboid's axis `k`.
    pub rotation: [[f64; 3]; 3],
}

impl Cuboid {
    /// A cuboid, checked: finite values, sizes > 0 and a rotation matrix
    /// (orthonormal to 1e-6, determinant +1).
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] for NaN or infinite values and
    /// [`CoreError::InvalidParameter`] for a size ≤ 0 or a matrix that is not
    /// a rotation.
    pub fn new(centre: Vec3, size: Vec3, rotation: [[f64; 3]; 3]) -> Result<Self, CoreError> {
        let all: Vec<f64> = centre.iter().chain(&size).chain(rotation.iter().flatten()).copied().collect();
        crate::error::check_finite_f64("cuboid", &all)?;
        if size.iter().any(|&s| s <= 0.0) {
            return Err(CoreError::invalid("cuboid size", format!("expected three edge lengths > 0, found {size:?}")));
        }
        let r = Matrix3::from_fn(|i, j| rotation[i][j]);
        let err = (r.transpose() * r - Matrix3::identity()).abs().max();
        if err > 1e-6 || r.determinant() < 0.0 {
            return Err(CoreError::invalid(
                "cuboid rotation",
                format!("expected a rotation matrix (orthonormal, det +1); R^T R deviates by {err:e}"),
            ));
        }
        Ok(Self { centre, size, rotation })
    }

    /// The axis-aligned cuboid spanning `lo` to `hi`.
    ///
    /// # Errors
    /// Those of [`Cuboid::new`]: `hi` must exceed `lo` on every axis.
    pub fn axis_aligned(lo: Vec3, hi: Vec3) -> Result<Self, CoreError> {
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        Self::new(vec3::scale(vec3::add(lo, hi), 0.5), vec3::sub(hi, lo), identity)
    }

    /// The rotation `world_from_box` as a matrix.
    pub fn rotation_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rotation[i][j])
    }

    /// The cuboid's axis `k` (0, 1 or 2) in the world: column `k` of the rotation.
    #[inline]
    pub fn axis(&self, k: usize) -> Vec3 {
        [self.rotation[0][k], self.rotation[1][k], self.rotation[2][k]]
    }

    /// `world_from_box`: maps the box frame (origin at the centre, axes along
    /// the edges) to the world.
    pub fn world_from_box(&self) -> Matrix4<f64> {
        super::transform::rigid(&self.rotation_matrix(), &Vector3::from(self.centre))
    }

    /// Half the edge lengths.
    #[inline]
    pub fn half_extents(&self) -> Vec3 {
        vec3::scale(self.size, 0.5)
    }

    /// The volume (cubic metres).
    pub fn volume(&self) -> f64 {
        self.size[0] * self.size[1] * self.size[2]
    }

    /// The eight corners; bit `k` of the index picks the + side of axis `k`.
    pub fn corners(&self) -> [Vec3; 8] {
        let h = self.half_extents();
        std::array::from_fn(|i| {
            (0..3).fold(self.centre, |p, k| {
                let s = if i >> k & 1 == 1 { h[k] } else { -h[k] };
                vec3::add(p, vec3::scale(self.axis(k), s))
            })
        })
    }

    /// `p` in the box frame (relative to the centre, along the box axes).
    #[inline]
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        let d = vec3::sub(p, self.centre);
        [vec3::dot(d, self.axis(0)), vec3::dot(d, self.axis(1)), vec3::dot(d, self.axis(2))]
    }

    /// Whether `p` lies inside the cuboid grown by `tolerance` on every side.
    pub fn contains(&self, p: Vec3, tolerance: f64) -> bool {
        let l = self.to_local(p);
        let h = self.half_extents();
        (0..3).all(|k| l[k].abs() <= h[k] + tolerance)
    }

    /// The axis-aligned bounds `(min, max)`.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        let h = self.half_extents();
        let r = |i: usize| (0..3).map(|k| self.rotation[i][k].abs() * h[k]).sum::<f64>();
        let e = [r(0), r(1), r(2)];
        (vec3::sub(self.centre, e), vec3::add(self.centre, e))
    }

    /// The cuboid turned by `angle` radians about the world z axis through the
    /// world origin (counter-clockwise seen from above).
    pub fn rotated_about_z(&self, angle: f64) -> Self {
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), angle);
        self.transformed_rigid(&super::transform::rigid(rz.matrix(), &Vector3::zeros()))
    }

    /// The cuboid moved by `offset`.
    pub fn translated(&self, offset: Vec3) -> Self {
        Self { centre: vec3::add(self.centre, offset), ..*self }
    }

    /// The cuboid mapped by a rigid transform `target_from_world` (its
    /// rotation part is assumed orthonormal; see
    /// [`check_rigid`](super::transform::check_rigid)).
    pub fn transformed_rigid(&self, target_from_world: &Matrix4<f64>) -> Self {
        let r: Matrix3<f64> = target_from_world.fixed_view::<3, 3>(0, 0).into_owned() * self.rotation_matrix();
        Self {
            centre: super::transform::transform_point(target_from_world, self.centre),
            size: self.size,
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
        }
    }

    /// Whether two cuboids overlap by more than `margin` along every
    /// separating axis (the 15 axes of the separating-axis test). A negative
    /// margin also reports boxes closer than `|margin|` as intersecting.
    pub fn intersects(&self, other: &Cuboid, margin: f64) -> bool {
        let (ha, hb) = (self.half_extents(), other.half_extents());
        let d = vec3::sub(other.centre, self.centre);
        let (a, b): ([Vec3; 3], [Vec3; 3]) =
            (std::array::from_fn(|k| self.axis(k)), std::array::from_fn(|k| other.axis(k)));
        let separated = |axis: Vec3| {
            let len = vec3::norm(axis);
            if len < 1e-9 {
                return false;
            }
            let ra: f64 = (0..3).map(|k| ha[k] * vec3::dot(a[k], axis).abs()).sum();
            let rb: f64 = (0..3).map(|k| hb[k] * vec3::dot(b[k], axis).abs()).sum();
            vec3::dot(d, axis).abs() >= ra + rb - margin * len
        };
        let faces = a.iter().chain(&b).any(|&ax| separated(ax));
        let edges = || (0..3).any(|i| (0..3).any(|j| separated(vec3::cross(a[i], b[j]))));
        !(faces || edges())
    }

    /// Where the ray `origin + t·dir` (`dir` of any length > 0) enters the
    /// cuboid, for `0 < t < t_max`: `(t, outward normal of the entered face)`.
    /// `None` when it misses, when the entry is at or beyond `t_max`, or when
    /// `origin` is inside (a ray from inside enters no face).
    ///
    /// ```
    /// use parse3d_core::geometry::Cuboid;
    /// let c = Cuboid::axis_aligned([1.0, -0.5, -0.5], [2.0, 0.5, 0.5]).unwrap();
    /// let (t, n) = c.ray_entry([0.0; 3], [1.0, 0.0, 0.0], f64::INFINITY).unwrap();
    /// assert!((t - 1.0).abs() < 1e-12 && n == [-1.0, 0.0, 0.0]);
    /// assert!(c.ray_entry([0.0; 3], [1.0, 0.0, 0.0], 0.5).is_none());
    /// ```
    #[inline]
    pub fn ray_entry(&self, origin: Vec3, dir: Vec3, t_max: f64) -> Option<(f64, Vec3)> {
        let h = self.half_extents();
        let o = self.to_local(origin);
        let d = [vec3::dot(dir, self.axis(0)), vec3::dot(dir, self.axis(1)), vec3::dot(dir, self.axis(2))];
        let (t, k, sign) = ray_box_entry(o, d, vec3::scale(h, -1.0), h, t_max)?;
        Some((t, vec3::scale(self.axis(k), sign)))
    }

    /// A closed triangle mesh of the cuboid (8 vertices, 12 outward-wound
    /// triangles), in the frame the cuboid lives in.
    pub fn to_mesh(&self) -> TriMesh {
        let h = self.half_extents();
        let mut m =
            TriMesh::cuboid([-h[0] as f32, -h[1] as f32, -h[2] as f32], [h[0] as f32, h[1] as f32, h[2] as f32]);
        let world_from_box = self.world_from_box();
        for p in &mut m.positions {
            *p = super::transform::transform_point_f32(&world_from_box, p);
        }
        m
    }
}

/// Where the ray `origin + t·dir` enters the axis-aligned box `[lo, hi]`,
/// for `0 < t < t_max` (slab method): `(t, axis of the entered face, sign of
/// its outward normal along that axis)`. `None` when the ray misses, enters
/// at or beyond `t_max`, or starts inside the box.
///
/// ```
/// use parse3d_core::geometry::cuboid::ray_box_entry;
/// let hit = ray_box_entry([0.0; 3], [0.0, 0.0, -2.0], [-1.0, -1.0, -3.0], [1.0, 1.0, -1.0], 10.0);
/// assert_eq!(hit, Some((0.5, 2, 1.0)));
/// ```
#[inline]
pub fn ray_box_entry(origin: Vec3, dir: Vec3, lo: Vec3, hi: Vec3, t_max: f64) -> Option<(f64, usize, f64)> {
    let mut t_in = 0.0f64;
    let mut t_out = t_max;
    let mut axis = 3;
    let mut sign = 0.0;
    for k in 0..3 {
        if dir[k].abs() < 1e-15 {
            if origin[k] < lo[k] || origin[k] > hi[k] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / dir[k];
        let (t0, t1, s) = if inv > 0.0 {
            ((lo[k] - origin[k]) * inv, (hi[k] - origin[k]) * inv, -1.0)
        } else {
            ((hi[k] - origin[k]) * inv, (lo[k] - origin[k]) * inv, 1.0)
        };
        if t0 > t_in {
            t_in = t0;
            axis = k;
            sign = s;
        }
        t_out = t_out.min(t1);
        if t_in > t_out {
            return None;
        }
    }
    (axis < 3 && t_in < t_max).then_some((t_in, axis, sign))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::transform::signed_volume;
    use proptest::prelude::*;

    #[test]
    fn bad_cuboids_are_rejected() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Cuboid::new([0.0; 3], [1.0, 0.0, 1.0], id).is_err());
        assert!(Cuboid::new([f64::NAN, 0.0, 0.0], [1.0; 3], id).is_err());
        assert!(Cuboid::new([0.0; 3], [1.0; 3], [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(Cuboid::new([0.0; 3], [1.0; 3], [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(Cuboid::axis_aligned([0.0; 3], [1.0, -1.0, 1.0]).is_err());
    }

    #[test]
    fn separating_axes_known_answers() {
        let a = Cuboid::axis_aligned([0.0; 3], [1.0; 3]).unwrap();
        assert!(a.intersects(&a.translated([0.9, 0.0, 0.0]), 0.0));
        assert!(!a.intersects(&a.translated([1.1, 0.0, 0.0]), 0.0));
        assert!(!a.intersects(&a.translated([1.0, 0.0, 0.0]), 0.0), "touching faces do not overlap");
        assert!(a.intersects(&a.translated([1.05, 0.0, 0.0]), -0.1), "a negative margin keeps a gap");
        // A diamond beside the cube: its AABB overlaps, the boxes do not.
        let d = Cuboid::axis_aligned([-0.5; 3], [0.5; 3]).unwrap().rotated_about_z(std::f64::consts::FRAC_PI_4);
        let d = d.translated([1.0 + 0.5 * 2f64.sqrt() + 0.01, 0.5, 0.5]);
        assert!(d.aabb().0[0] < 1.0 + 0.72);
        assert!(!a.intersects(&d, 0.0));
        assert!(a.intersects(&d.translated([-0.05, 0.0, 0.0]), 0.0));
    }

    proptest! {
        #[test]
        fn mesh_corners_and_containment_agree(c in prop::array::uniform3(-3.0f64..3.0),
                                              s in prop::array::uniform3(0.1f64..2.0),
                                              yaw in -3.2f64..3.2, tilt in -1.0f64..1.0) {
            let r = Rotation3::from_euler_angles(tilt, 0.3 * tilt, yaw);
            let m = r.matrix();
            let rows = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
            let b = Cuboid::new(c, s, rows).unwrap();
            let mesh = b.to_mesh();
            prop_assert!((signed_volume(&mesh) - b.volume()).abs() < 1e-4 * (1.0 + b.volume()));
            for p in b.corners() {
                prop_assert!(b.contains(p, 1e-9));
                prop_assert!(!b.contains(vec3::add(p, vec3::scale(vec3::sub(p, b.centre), 0.01)), 0.0));
                let (lo, hi) = b.aabb();
                prop_assert!((0..3).all(|k| p[k] >= lo[k] - 1e-9 && p[k] <= hi[k] + 1e-9));
            }
            prop_assert!(b.intersects(&b, 0.0));
            // A ray from outside toward the centre enters on the surface, with a normal facing the ray.
            let origin = vec3::add(b.centre, vec3::scale([m[(0, 0)] + 0.3, m[(1, 0)], m[(2, 0)] - 0.2], 10.0));
            let dir = vec3::sub(b.centre, origin);
            let (t, n) = b.ray_entry(origin, dir, f64::INFINITY).unwrap();
            let p = vec3::add(origin, vec3::scale(dir, t));
            prop_assert!(b.contains(p, 1e-7) && !b.contains(p, -1e-7));
            prop_assert!(vec3::dot(n, dir) < 0.0);
            prop_assert!(b.ray_entry(b.centre, dir, f64::INFINITY).is_none(), "from inside");
            let far = b.translated([0.0, 0.0, vec3::norm(s) + 0.01]);
            prop_assert!(!b.intersects(&far, 0.0));
        }
    }
}
