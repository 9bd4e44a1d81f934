//! Triangle meshes.

use crate::CoreError;

/// A triangle mesh in metres, with optional per-vertex normals and UVs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex unit normals, when known (same length as `positions`).
    pub normals: Option<Vec<[f32; 3]>>,
    /// Per-vertex texture coordinates, when known (same length as `positions`).
    /// `(0, 0)` is the top-left of the texture, v grows downward (glTF's convention).
    pub uvs: Option<Vec<[f32; 2]>>,
}

impl TriMesh {
    /// A mesh without normals or UVs, validated by [`TriMesh::validate`].
    pub fn new(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, CoreError> {
        let m = Self { positions, triangles, normals: None, uvs: None };
        m.validate()?;
        Ok(m)
    }

    /// Checks that indices are in range, attributes have matching lengths and
    /// coordinates are finite.
    pub fn validate(&self) -> Result<(), CoreError> {
        let n = self.positions.len();
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(CoreError::invalid(
                    "mesh triangle index",
                    format!("triangle {t} refers to vertex {bad}, but the mesh has {n} vertices"),
                ));
            }
        }
        if let Some(nr) = &self.normals
            && nr.len() != n
        {
            return Err(CoreError::shape("mesh normals", format!("{n} normals"), format!("{}", nr.len())));
        }
        if let Some(uv) = &self.uvs
            && uv.len() != n
        {
            return Err(CoreError::shape("mesh uvs", format!("{n} uvs"), format!("{}", uv.len())));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(CoreError::NonFinite { what: "mesh vertex positions".into(), index: i });
        }
        Ok(())
    }

    /// Axis-aligned bounds `(min, max)`, or `None` for a mesh without vertices.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(mut lo, mut hi), p| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            (lo, hi)
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_out_of_range_is_rejected() {
        let err = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]]).unwrap_err();
        assert!(err.to_string().contains("vertex 3"), "{err}");
    }

    #[test]
    fn bounds_of_a_triangle() {
        let m = TriMesh::new(vec![[0.0, 1.0, 2.0], [3.0, -1.0, 0.0], [1.0, 0.0, 5.0]], vec![[0, 1, 2]]).unwrap();
        assert_eq!(m.bounds(), Some(([0.0, -1.0, 0.0], [3.0, 1.0, 5.0])));
        assert_eq!(TriMesh::default().bounds(), None);
    }
}
