//! Triangle meshes: the [`TriMesh`] type, file I/O (OBJ, glTF/glb, PLY, OFF),
//! rigid transforms, surface sampling and connected components.
//!
//! Frames, the glTF y-up mapping, triangle winding and the UV origin are those
//! of `CONVENTIONS.md` ("Meshes").
//!
//! ```
//! use parse3d_core::mesh::{self, TriMesh};
//! let dir = tempfile::tempdir().unwrap();
//! let tri = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
//! let path = dir.path().join("tri.obj");
//! mesh::write_obj(&tri, &path).unwrap();
//! let back = mesh::load_mesh(&path).unwrap();
//! assert_eq!(back.positions, tri.positions);
//! assert_eq!(back.triangles, tri.triangles);
//! ```

pub mod components;
pub mod glb;
pub mod gltf;
pub mod obj;
pub mod off;
pub mod ply;
pub mod sampling;
pub mod topology;
pub mod transform;

use std::path::Path;

use crate::CoreError;

pub use self::gltf::read_gltf;
pub use glb::{GlbNode, encode_glb, encode_glb_nodes, write_glb, write_glb_nodes};
pub use obj::{read_obj, write_obj};
pub use off::read_off;
pub use ply::{read_ply, write_ply, write_ply_points};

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

/// What a loader dropped or rewrote while reading a mesh file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Triangles removed because two of their corners coincide or their area is zero.
    pub degenerate_triangles: usize,
    /// Faces with more than three corners that were split into a triangle fan.
    pub polygons_triangulated: usize,
}

/// The mesh file formats parse3d reads (all) and writes (OBJ, PLY, glb).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// glTF 2.0, JSON (`.gltf`) or binary (`.glb`).
    Gltf,
    /// Stanford PLY (`.ply`), ASCII or binary.
    Ply,
    /// Object File Format (`.off`).
    Off,
}

impl MeshFormat {
    /// The format named by `path`'s extension (case-insensitive).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for a missing or unknown extension; the message lists the known ones.
    pub fn from_path(path: &Path) -> Result<Self, CoreError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        match ext.as_str() {
            "obj" => Ok(Self::Obj),
            "gltf" | "glb" => Ok(Self::Gltf),
            "ply" => Ok(Self::Ply),
            "off" => Ok(Self::Off),
            _ => Err(CoreError::invalid(
                "mesh file extension",
                format!("{}: expected .obj, .gltf, .glb, .ply or .off", path.display()),
            )),
        }
    }
}

/// Reads a mesh, choosing the reader by the file extension (see [`MeshFormat`]).
/// Degenerate triangles are dropped; [`load_mesh_with_report`] says how many.
///
/// # Errors
/// Those of [`MeshFormat::from_path`] and of the format's reader: [`CoreError::Io`] for an unreadable file,
/// [`CoreError::Format`] for malformed content.
pub fn load_mesh(path: &Path) -> Result<TriMesh, CoreError> {
    load_mesh_with_report(path).map(|(mesh, _)| mesh)
}

/// Like [`load_mesh`], also returning what the reader dropped or triangulated.
///
/// # Errors
/// Those of [`load_mesh`].
pub fn load_mesh_with_report(path: &Path) -> Result<(TriMesh, LoadReport), CoreError> {
    match MeshFormat::from_path(path)? {
        MeshFormat::Obj => read_obj(path),
        MeshFormat::Gltf => read_gltf(path),
        MeshFormat::Ply => read_ply(path),
        MeshFormat::Off => read_off(path),
    }
}

/// Writes a mesh in the format named by the extension: `.obj`, `.ply` (binary)
/// or `.glb` (untextured; use [`write_glb`] for a texture).
///
/// # Errors
/// [`CoreError::InvalidParameter`] for an extension other than `.obj`, `.ply` or `.glb`, the errors of
/// [`TriMesh::validate`], and [`CoreError::Io`] when the folder is missing or not writable.
pub fn save_mesh(mesh: &TriMesh, path: &Path) -> Result<(), CoreError> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("obj") => write_obj(mesh, path),
        Some("ply") => write_ply(mesh, path),
        Some("glb") => write_glb(mesh, None, path),
        _ => {
            Err(CoreError::invalid("mesh output extension", format!("{}: expected .obj, .ply or .glb", path.display())))
        }
    }
}

impl TriMesh {
    /// The closed axis-aligned box `[lo, hi]` (metres): 8 vertices and 12
    /// triangles wound counter-clockwise seen from outside.
    ///
    /// ```
    /// let b = parse3d_core::TriMesh::cuboid([0.0; 3], [1.0, 2.0, 3.0]);
    /// assert_eq!((b.positions.len(), b.triangles.len()), (8, 12));
    /// assert_eq!(b.bounds(), Some(([0.0; 3], [1.0, 2.0, 3.0])));
    /// ```
    pub fn cuboid(lo: [f32; 3], hi: [f32; 3]) -> Self {
        let positions = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { lo[0] } else { hi[0] },
                    if i & 2 == 0 { lo[1] } else { hi[1] },
                    if i & 4 == 0 { lo[2] } else { hi[2] },
                ]
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Self { positions, triangles, normals: None, uvs: None }
    }

    /// A mesh without normals or UVs, validated by [`TriMesh::validate`].
    ///
    /// # Errors
    /// Those of [`TriMesh::validate`].
    pub fn new(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, CoreError> {
        let m = Self { positions, triangles, normals: None, uvs: None };
        m.validate()?;
        Ok(m)
    }

    /// Checks that indices are in range, attributes have matching lengths and
    /// coordinates are finite.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for a triangle index past the vertex count, [`CoreError::Shape`] for
    /// normals or UVs whose count differs from the vertices', and [`CoreError::NonFinite`] for a NaN or
    /// infinite coordinate.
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
        if let Some(i) = self.normals.iter().flatten().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(CoreError::NonFinite { what: "mesh vertex normals".into(), index: i });
        }
        if let Some(i) = self.uvs.iter().flatten().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(CoreError::NonFinite { what: "mesh uvs".into(), index: i });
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

    /// True when the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The corners of triangle `t` (indices must be valid, see [`TriMesh::validate`]).
    #[inline]
    pub fn triangle_corners(&self, t: usize) -> [[f32; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Total surface area (square metres).
    pub fn area(&self) -> f64 {
        use rayon::prelude::*;
        self.triangles.par_iter().map(|t| 0.5 * norm(cross_of(&self.positions, *t))).sum()
    }

    /// Removes triangles with a repeated corner index or (numerically) zero area
    /// and returns how many were removed. Vertices are kept.
    pub fn remove_degenerate_triangles(&mut self) -> usize {
        let before = self.triangles.len();
        let positions = &self.positions;
        self.triangles.retain(|&t| !is_degenerate(positions, t));
        before - self.triangles.len()
    }

    /// Sets [`TriMesh::normals`] to area-weighted per-vertex normals (the sum of
    /// the incident triangles' cross products, normalised). Vertices on no
    /// triangle or whose incident triangles cancel get `[0, 0, 0]`.
    pub fn compute_vertex_normals(&mut self) {
        let mut acc = vec![[0.0f64; 3]; self.positions.len()];
        for &t in &self.triangles {
            let c = cross_of(&self.positions, t);
            for &i in &t {
                let a = &mut acc[i as usize];
                a[0] += c[0];
                a[1] += c[1];
                a[2] += c[2];
            }
        }
        let normals = acc
            .iter()
            .map(|a| {
                let n = norm(*a);
                if n > 0.0 { [(a[0] / n) as f32, (a[1] / n) as f32, (a[2] / n) as f32] } else { [0.0; 3] }
            })
            .collect();
        self.normals = Some(normals);
    }

    /// Appends `other`, offsetting its indices. Normals and UVs are kept only
    /// when both meshes have them.
    pub fn append(&mut self, other: &TriMesh) {
        let offset = self.positions.len() as u32;
        let had_vertices = !self.positions.is_empty();
        self.normals = match (self.normals.take(), &other.normals) {
            (Some(mut a), Some(b)) => {
                a.extend_from_slice(b);
                Some(a)
            }
            (None, Some(b)) if !had_vertices => Some(b.clone()),
            _ => None,
        };
        self.uvs = match (self.uvs.take(), &other.uvs) {
            (Some(mut a), Some(b)) => {
                a.extend_from_slice(b);
                Some(a)
            }
            (None, Some(b)) if !had_vertices => Some(b.clone()),
            _ => None,
        };
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]));
    }
}

/// The (unnormalised) cross product `(b − a) × (c − a)` of triangle `t`, in f64.
#[inline]
pub(crate) fn cross_of(positions: &[[f32; 3]], t: [u32; 3]) -> [f64; 3] {
    let p = |i: u32| {
        let v = positions[i as usize];
        [v[0] as f64, v[1] as f64, v[2] as f64]
    };
    let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
}

#[inline]
pub(crate) fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// True for a triangle with a repeated corner or an area that is zero relative
/// to its longest edge (at f32 resolution).
pub(crate) fn is_degenerate(positions: &[[f32; 3]], t: [u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let c = norm(cross_of(positions, t));
    let d2 = |i: u32, j: u32| {
        let (a, b) = (positions[i as usize], positions[j as usize]);
        (0..3).map(|k| (a[k] as f64 - b[k] as f64).powi(2)).sum::<f64>()
    };
    let longest2 = d2(t[0], t[1]).max(d2(t[1], t[2])).max(d2(t[2], t[0]));
    c <= 1e-12 * longest2 || longest2 == 0.0
}

/// Validates a freshly read mesh, turning index/NaN/length errors into
/// [`CoreError::Format`] errors that name the file, then drops degenerate
/// triangles into the report.
pub(crate) fn finish_loaded(
    mut mesh: TriMesh,
    path: &Path,
    format: &'static str,
    mut report: LoadReport,
) -> Result<(TriMesh, LoadReport), CoreError> {
    if mesh.positions.is_empty() {
        return Err(CoreError::format(path, format, "the file holds no vertices"));
    }
    mesh.validate().map_err(|e| CoreError::format(path, format, e.to_string()))?;
    report.degenerate_triangles += mesh.remove_degenerate_triangles();
    Ok((mesh, report))
}

/// Reads a whole file, turning an empty file into a format error.
pub(crate) fn read_bytes(path: &Path, format: &'static str) -> Result<Vec<u8>, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    if bytes.is_empty() {
        return Err(CoreError::format(path, format, "the file is empty"));
    }
    Ok(bytes)
}

/// Fails on a mesh that cannot be written: invalid (see [`TriMesh::validate`]).
pub(crate) fn check_writable(mesh: &TriMesh, what: &str) -> Result<(), CoreError> {
    mesh.validate().map_err(|e| CoreError::invalid(format!("{what} input mesh"), e.to_string()))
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

    #[test]
    fn nan_positions_are_rejected() {
        let err = TriMesh::new(vec![[0.0; 3], [f32::NAN, 0.0, 0.0], [0.0; 3]], vec![]).unwrap_err();
        assert!(matches!(err, CoreError::NonFinite { index: 1, .. }), "{err}");
    }

    #[test]
    fn degenerate_triangles_are_removed_and_counted() {
        let mut m = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]],
            vec![[0, 1, 2], [0, 0, 1], [0, 1, 3]],
        )
        .unwrap();
        assert_eq!(m.remove_degenerate_triangles(), 2);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn vertex_normals_of_a_square_point_up() {
        let mut m = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap();
        m.compute_vertex_normals();
        for n in m.normals.unwrap() {
            assert_eq!(n, [0.0, 0.0, 1.0]);
        }
        assert!(
            (TriMesh::new(vec![[0.0; 3], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]], vec![[0, 1, 2]]).unwrap().area() - 3.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn unknown_extension_is_rejected() {
        assert!(matches!(load_mesh(Path::new("x.stl")), Err(CoreError::InvalidParameter { .. })));
        assert!(save_mesh(&TriMesh::default(), Path::new("x.off")).is_err());
    }
}
