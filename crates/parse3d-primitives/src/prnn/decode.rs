//! Steps to cuboids, and the files of a generated shape.
//!
//! Each group of 3 steps is one primitive: sizes and centres are
//! un-standardised per axis ([`Norm`]); the primitive rotates about the
//! axis whose rotation-axis flag is highest when that flag exceeds 0.5, by
//! that step's angle; when the mean symmetry flag exceeds 0.5 a mirror copy
//! across x = 0 follows it. Sizes are floored at 1 % of the unit frame.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use parse3d_core::geometry::Cuboid;
use parse3d_core::mesh::write_glb;
use serde_json::json;

use super::Step;
use super::bank::Norm;
use crate::PrimitivesError;
use crate::output::coloured_mesh;

/// The smallest edge of a decoded cuboid (unit frame).
const MIN_SIZE: f64 = 0.01;

/// A generated shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// The cuboids in generation order, mirror copies right after their originals.
    pub cuboids: Vec<Cuboid>,
    /// For each cuboid, the index of the one it mirrors.
    pub mirror_of: Vec<Option<usize>>,
    /// The bank entry whose first step started the shape (or, for the
    /// nearest-neighbour baseline, whose whole shape it is).
    pub nearest: Option<usize>,
    /// The steps it was decoded from.
    pub steps: Vec<Step>,
}

/// The cuboids of `steps` (module docs); a trailing incomplete primitive is dropped.
///
/// # Errors
/// [`PrimitivesError::BadInput`] when `steps` holds no complete primitive or
/// a non-finite value.
pub fn decode(steps: &[Step], norm: &Norm) -> Result<Generated, PrimitivesError> {
    if steps.len() < 3 || steps.iter().flatten().any(|v| !v.is_finite()) {
        return Err(PrimitivesError::BadInput {
            what: "3D-PRNN steps".into(),
            detail: format!("expected at least one primitive (3 finite steps), found {} steps", steps.len()),
        });
    }
    let mut cuboids = Vec::with_capacity(2 * steps.len() / 3);
    let mut mirror_of = Vec::with_capacity(cuboids.capacity());
    for p in steps.chunks_exact(3) {
        let size: [f64; 3] =
            std::array::from_fn(|j| f64::from(p[j][0] * norm.size_std[j] + norm.size_mean[j]).max(MIN_SIZE));
        let centre: [f64; 3] = std::array::from_fn(|j| f64::from(p[j][1] * norm.centre_std[j] + norm.centre_mean[j]));
        let (axis, flag) =
            (0..3).map(|j| (j, p[j][3])).fold((0, f32::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        let r = if flag > 0.5 {
            let mut v = Vector3::zeros();
            v[axis] = f64::from(p[axis][2]);
            *Rotation3::new(v).matrix()
        } else {
            Matrix3::identity()
        };
        let cuboid = Cuboid::new(centre, size, rows(&r))?;
        let index = cuboids.len();
        cuboids.push(cuboid);
        mirror_of.push(None);
        if (p[0][4] + p[1][4] + p[2][4]) / 3.0 > 0.5 {
            let m = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
            let mirrored = Cuboid::new([-centre[0], centre[1], centre[2]], size, rows(&(m * r * m)))?;
            cuboids.push(mirrored);
            mirror_of.push(Some(index));
        }
    }
    Ok(Generated { cuboids, mirror_of, nearest: None, steps: steps.to_vec() })
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl Generated {
    /// The `primitives.json` document: the parser's per-cuboid fields
    /// (`size`, `centre`, `rotation`, `euler_zyx`, `mirror_of`), plus
    /// `source` (`3d-prnn`), `frame` (`unit`) and `nearest_training_entry`.
    pub fn to_json(&self) -> serde_json::Value {
        let prims: Vec<serde_json::Value> = self
            .cuboids
            .iter()
            .zip(&self.mirror_of)
            .map(|(c, m)| {
                let (x, y, z) = Rotation3::from_matrix_unchecked(c.rotation_matrix()).euler_angles();
                json!({"size": c.size, "centre": c.centre, "rotation": c.rotation, "euler_zyx": [z, y, x],
                       "mirror_of": m})
            })
            .collect();
        json!({"primitives": prims, "source": "3d-prnn", "frame": "unit", "nearest_training_entry": self.nearest,
               "steps": self.steps.len()})
    }

    /// Writes `primitives.json` and `primitives.glb` into `dir` (which must exist).
    ///
    /// # Errors
    /// [`PrimitivesError::Core`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), PrimitivesError> {
        let text = serde_json::to_string_pretty(&self.to_json())
            .map_err(|e| PrimitivesError::invalid("primitives.json", e.to_string()))?;
        parse3d_core::io::write_atomic(&dir.join("primitives.json"), text.as_bytes())?;
        if let Some((mesh, palette)) = coloured_mesh(&self.cuboids) {
            write_glb(&mesh, Some(&palette), &dir.join("primitives.glb"))?;
        }
        Ok(())
    }
}
