//! glTF 2.0 reading (`.gltf` and `.glb`, through the `gltf` crate); the
//! `.glb` writer is [`super::glb`].
//!
//! glTF is y-up: the writer maps `(x, y, z)` to glTF `(x, z, −y)` and the
//! reader maps back (`CONVENTIONS.md`, "Meshes").
//!
//! ```
//! use parse3d_core::mesh::{self, TriMesh};
//! let dir = tempfile::tempdir().unwrap();
//! let tri = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], vec![[0, 1, 2]]).unwrap();
//! let path = dir.path().join("tri.glb");
//! mesh::write_glb(&tri, None, &path).unwrap();
//! let (back, _) = mesh::read_gltf(&path).unwrap();
//! assert_eq!(back.positions, tri.positions);
//! ```

use std::path::Path;

use nalgebra::{Matrix3, Matrix4};

use ::gltf::Semantic;
use ::gltf::accessor::{DataType, Dimensions};

use super::{LoadReport, TriMesh, finish_loaded, read_bytes};
use crate::CoreError;

const FORMAT: &str = "glTF";

/// parse3d `(x, y, z)` (z up) from glTF `(x, y, z)` (y up).
#[inline]
fn zup_from_gltf(p: [f32; 3]) -> [f32; 3] {
    [p[0], -p[2], p[1]]
}

/// Reads every triangle primitive of the default scene (or of the first scene,
/// or of every root node when the file has no scene), applying node transforms
/// and merging all primitives into one mesh. Triangle strips and fans are
/// converted; point and line primitives are skipped. Normals and UVs
/// (`TEXCOORD_0`) are kept when every primitive has them. Textures are not read.
///
/// # Errors
/// [`CoreError::Io`] when the file cannot be read (check the path), and [`CoreError::Format`] when its content
/// is not valid glTF 2.0 (re-export the file); also [`CoreError::Format`] for an accessor that reaches past its
/// buffer, external buffers that cannot be read, or a file without any triangle primitive.
pub fn read_gltf(path: &Path) -> Result<(TriMesh, LoadReport), CoreError> {
    let bytes = read_bytes(path, FORMAT)?;
    let bad = |d: String| CoreError::format(path, FORMAT, d);
    let gltf = parse_validated(&bytes).map_err(bad)?;
    let base = path.parent();
    let buffers = ::gltf::import_buffers(&gltf.document, base, gltf.blob.clone()).map_err(|e| bad(e.to_string()))?;
    let doc = &gltf.document;
    let roots: Vec<::gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    let mut acc = Accumulator { mesh: TriMesh::default(), normals: Some(Vec::new()), uvs: Some(Vec::new()) };
    let mut report = LoadReport::default();
    let mut stack: Vec<(::gltf::Node, Matrix4<f64>, usize)> =
        roots.into_iter().map(|n| (n, Matrix4::identity(), 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(bad("the node hierarchy is deeper than 256 levels (a cycle?)".into()));
        }
        let local = node.transform().matrix();
        let local = Matrix4::from_fn(|r, c| local[c][r] as f64);
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                read_primitive(&prim, &buffers, &world, &mut acc, &mut report)
                    .map_err(|d| bad(format!("mesh {} primitive {}: {d}", mesh.index(), prim.index())))?;
            }
        }
        for child in node.children() {
            stack.push((child, world, depth + 1));
        }
    }
    let Accumulator { mut mesh, normals, uvs } = acc;
    mesh.normals = normals.filter(|n| !n.is_empty());
    mesh.uvs = uvs.filter(|n| !n.is_empty());
    finish_loaded(mesh, path, FORMAT, report)
}

/// Parses and validates a `.gltf`/`.glb` like `gltf::Gltf::from_slice`, first checking what gltf 1.4 uses
/// unchecked (a `.glb` total length under its 12-byte header, which it subtracts; a primitive's `POSITION`
/// accessor, which its validation indexes), so that a malformed file is an error instead of a panic.
fn parse_validated(bytes: &[u8]) -> Result<::gltf::Gltf, String> {
    if let Some(&[a, b, c, d]) = bytes.strip_prefix(b"glTF").and_then(|rest| rest.get(4..8)) {
        let length = u32::from_le_bytes([a, b, c, d]);
        if length < 12 {
            return Err(format!("the .glb header claims {length} bytes in all, less than the header's own 12"));
        }
    }
    let raw = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
    let root = raw.document.into_json();
    let positions = ::gltf::json::validation::Checked::Valid(::gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&positions).filter(|a| a.value() >= root.accessors.len()) {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION refers to accessor {}, but the file has {} accessors",
                    a.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    let document = ::gltf::Document::from_json(root).map_err(|e| e.to_string())?;
    Ok(::gltf::Gltf { document, blob: raw.blob })
}

struct Accumulator {
    mesh: TriMesh,
    normals: Option<Vec<[f32; 3]>>,
    uvs: Option<Vec<[f32; 2]>>,
}

/// Checks that an accessor's bytes lie inside its buffer, so that the `gltf`
/// reader never indexes out of range on a malformed file.
fn accessor_in_bounds(acc: &::gltf::Accessor, buffers: &[::gltf::buffer::Data]) -> Result<(), String> {
    let Some(view) = acc.view() else {
        return if acc.sparse().is_some() { Ok(()) } else { Err("accessor without a buffer view".into()) };
    };
    let data = buffers.get(view.buffer().index()).ok_or("buffer view refers to a missing buffer")?;
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    let count = acc.count();
    let needed = match count.checked_sub(1) {
        None => Some(0),
        Some(last) => last.checked_mul(stride).and_then(|b| b.checked_add(acc.offset() + elem)),
    };
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > data.len()) || needed.is_none_or(|n| n > view.length()) {
        return Err(format!(
            "accessor {} needs {} bytes of a {}-byte buffer view (offset {}) in a {}-byte buffer",
            acc.index(),
            needed.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
            view.length(),
            view.offset(),
            data.len()
        ));
    }
    Ok(())
}

/// Checks the element type of an accessor parse3d reads: gltf 1.4 reads it as the type the attribute must have
/// (glTF 2.0, "Meshes"), asserting the sizes match only in debug builds.
fn accessor_kind(acc: &::gltf::Accessor, what: &str, dims: Dimensions, types: &[DataType]) -> Result<(), String> {
    if acc.dimensions() != dims || !types.contains(&acc.data_type()) {
        return Err(format!(
            "{what} accessor {} holds {:?} {:?}, expected {dims:?} of {types:?}",
            acc.index(),
            acc.dimensions(),
            acc.data_type()
        ));
    }
    if acc.sparse().is_some_and(|sp| sp.count() == 0) {
        return Err(format!("{what} accessor {} is sparse with no values", acc.index()));
    }
    Ok(())
}

fn read_primitive(
    prim: &::gltf::Primitive,
    buffers: &[::gltf::buffer::Data],
    world: &Matrix4<f64>,
    acc: &mut Accumulator,
    report: &mut LoadReport,
) -> Result<(), String> {
    use ::gltf::mesh::Mode;
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return Ok(());
    }
    for (_, a) in prim.attributes() {
        accessor_in_bounds(&a, buffers)?;
    }
    if let Some(a) = prim.indices() {
        accessor_in_bounds(&a, buffers)?;
        accessor_kind(&a, "indices", Dimensions::Scalar, &[DataType::U8, DataType::U16, DataType::U32])?;
    }
    for (semantic, a) in prim.attributes() {
        match semantic {
            Semantic::Positions => accessor_kind(&a, "POSITION", Dimensions::Vec3, &[DataType::F32])?,
            Semantic::Normals => accessor_kind(&a, "NORMAL", Dimensions::Vec3, &[DataType::F32])?,
            Semantic::TexCoords(0) => {
                accessor_kind(&a, "TEXCOORD_0", Dimensions::Vec2, &[DataType::F32, DataType::U8, DataType::U16])?
            }
            _ => {}
        }
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<[f32; 3]> = reader.read_positions().ok_or("no POSITION attribute")?.collect();
    let n = positions.len();
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is out of range for {n} vertices"));
    }
    let tris: Vec<[u32; 3]> = match mode {
        Mode::Triangles => indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        Mode::TriangleStrip => indices
            .windows(3)
            .enumerate()
            .map(|(k, w)| if k % 2 == 0 { [w[0], w[1], w[2]] } else { [w[1], w[0], w[2]] })
            .collect(),
        _ => {
            report.polygons_triangulated += usize::from(indices.len() > 3);
            indices.iter().skip(1).zip(indices.iter().skip(2)).map(|(&b, &c)| [indices[0], b, c]).collect()
        }
    };
    let linear = world.fixed_view::<3, 3>(0, 0).into_owned();
    let normal_m = linear.try_inverse().map(|m| m.transpose()).unwrap_or_else(Matrix3::zeros);
    let flip = linear.determinant() < 0.0;
    let offset = acc.mesh.positions.len() as u32;
    acc.mesh.positions.extend(positions.iter().map(|p| {
        let q = world.transform_point(&nalgebra::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
        zup_from_gltf([q.x as f32, q.y as f32, q.z as f32])
    }));
    acc.mesh.triangles.extend(tris.iter().map(|t| {
        let t = if flip { [t[0], t[2], t[1]] } else { *t };
        [t[0] + offset, t[1] + offset, t[2] + offset]
    }));
    match (reader.read_normals(), acc.normals.as_mut()) {
        (Some(nr), Some(out)) => {
            let before = out.len();
            out.extend(nr.map(|v| {
                let q = normal_m * nalgebra::Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64);
                let q = q.try_normalize(0.0).unwrap_or(q);
                zup_from_gltf([q.x as f32, q.y as f32, q.z as f32])
            }));
            if out.len() - before != n {
                acc.normals = None;
            }
        }
        _ => acc.normals = None,
    }
    match (reader.read_tex_coords(0), acc.uvs.as_mut()) {
        (Some(tc), Some(out)) => {
            let before = out.len();
            out.extend(tc.into_f32());
            if out.len() - before != n {
                acc.uvs = None;
            }
        }
        _ => acc.uvs = None,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::shared_data;

    #[test]
    fn real_box_textured_loads() {
        let Some(p) = shared_data("gltf/BoxTextured.glb") else { return };
        let (m, _) = read_gltf(&p).unwrap();
        // A unit cube with 4 vertices per face (24) and 12 triangles.
        assert_eq!((m.positions.len(), m.triangles.len()), (24, 12));
        let (lo, hi) = m.bounds().unwrap();
        for k in 0..3 {
            assert!((hi[k] - lo[k] - 1.0).abs() < 1e-5, "axis {k}: {lo:?}..{hi:?}");
        }
        assert!(m.uvs.is_some() && m.normals.is_some());
        // Outward winding: the signed volume of a closed outward mesh is positive.
        assert!(super::super::transform::signed_volume(&m) > 0.0);
    }

    #[test]
    fn real_milk_truck_merges_primitives_with_node_transforms() {
        let Some(p) = shared_data("gltf/CesiumMilkTruck.glb") else { return };
        let bytes = std::fs::read(&p).unwrap();
        let g = ::gltf::Gltf::from_slice(&bytes).unwrap();
        let prims: usize = g.document.meshes().map(|m| m.primitives().count()).sum();
        assert!(prims > 1);
        let (m, _) = read_gltf(&p).unwrap();
        let (lo, hi) = m.bounds().unwrap();
        // A truck is longer than it is wide, and stands on its wheels: z up after
        // the y-up mapping, so height (z) is less than length.
        let ext: Vec<f32> = (0..3).map(|k| hi[k] - lo[k]).collect();
        assert!(ext[2] < ext[0].max(ext[1]), "{ext:?}");
        assert!(m.triangles.len() > 1000);
        // The wheels are instanced by several nodes: more triangles than one copy of each mesh.
        let once: usize = g
            .document
            .meshes()
            .flat_map(|mm| mm.primitives())
            .map(|pr| pr.indices().map(|a| a.count()).unwrap_or(0) / 3)
            .sum();
        assert!(m.triangles.len() > once, "{} vs {once}", m.triangles.len());
    }
}
