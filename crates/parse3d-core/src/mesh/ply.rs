//! Stanford PLY reading (ASCII, binary little- and big-endian) and binary
//! little-endian writing of meshes and point clouds.
//!
//! The reader takes the `vertex` element's `x, y, z` (and `nx, ny, nz`, and
//! `u, v` / `s, t` / `texture_u, texture_v` when present) and the `face`
//! element's index list (`vertex_indices` or `vertex_index`); polygons are
//! fanned into triangles; other elements and properties are skipped.
//!
//! ```
//! use parse3d_core::mesh::{ply, TriMesh};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("tri.ply");
//! let tri = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
//! ply::write_ply(&tri, &path).unwrap();
//! let (back, _) = ply::read_ply(&path).unwrap();
//! assert_eq!(back.triangles, tri.triangles);
//! ```

use std::path::Path;

use super::{LoadReport, TriMesh, check_writable, finish_loaded, read_bytes};
use crate::CoreError;

const FORMAT: &str = "PLY";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { name: String, count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

/// Reads the values of one file's body, ASCII or binary, in order.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
}

impl Body<'_> {
    fn scalar(&mut self, ty: Scalar) -> Option<f64> {
        if self.encoding == Encoding::Ascii {
            let rest = self.bytes.get(self.pos..)?;
            let start = rest.iter().position(|b| !b.is_ascii_whitespace())?;
            let len = rest[start..].iter().position(|b| b.is_ascii_whitespace()).unwrap_or(rest.len() - start);
            self.pos += start + len;
            let tok = std::str::from_utf8(&rest[start..start + len]).ok()?;
            return tok.parse::<f64>().ok();
        }
        let n = ty.size();
        let b = self.bytes.get(self.pos..self.pos + n)?;
        self.pos += n;
        let le = self.encoding == Encoding::BinaryLe;
        macro_rules! get {
            ($t:ty, $n:literal) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(b);
                (if le { <$t>::from_le_bytes(a) } else { <$t>::from_be_bytes(a) }) as f64
            }};
        }
        Some(match ty {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        })
    }
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<(Encoding, Vec<Element>, usize), CoreError> {
    let bad = |d: String| CoreError::format(path, FORMAT, d);
    if !bytes.starts_with(b"ply") {
        return Err(bad("missing the 'ply' magic line".into()));
    }
    let end = bytes.windows(10).position(|w| w == b"end_header").ok_or_else(|| bad("no 'end_header' line".into()))?;
    let mut body = end + 10;
    while body < bytes.len() && bytes[body] != b'\n' {
        body += 1;
    }
    body += 1;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("the header is not text".into()))?;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (ln, line) in header.lines().enumerate().skip(1) {
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    other => return Err(bad(format!("unknown format '{other}'"))),
                })
            }
            ["element", name, count] => {
                let count = count.parse().map_err(|_| bad(format!("header line {}: bad count '{count}'", ln + 1)))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            ["property", "list", c, i, name] => {
                let (Some(count), Some(item)) = (Scalar::parse(c), Scalar::parse(i)) else {
                    return Err(bad(format!("header line {}: unknown list types '{c} {i}'", ln + 1)));
                };
                let el = elements.last_mut().ok_or_else(|| bad("a property before any element".into()))?;
                el.props.push(Property::List { name: name.to_string(), count, item });
            }
            ["property", t, name] => {
                let ty = Scalar::parse(t).ok_or_else(|| bad(format!("header line {}: unknown type '{t}'", ln + 1)))?;
                let el = elements.last_mut().ok_or_else(|| bad("a property before any element".into()))?;
                el.props.push(Property::Scalar { name: name.to_string(), ty });
            }
            _ => return Err(bad(format!("header line {}: cannot parse '{line}'", ln + 1))),
        }
    }
    let encoding = encoding.ok_or_else(|| bad("no 'format' line".into()))?;
    Ok((encoding, elements, body.min(bytes.len())))
}

/// Reads a PLY mesh (or a point cloud: a file without faces gives a mesh
/// without triangles).
///
/// # Errors
/// [`CoreError::Io`] when the file cannot be read (check the path), and [`CoreError::Format`] when its content
/// is not valid PLY (re-export the file) (an unknown property type, a header that claims more data than the
/// file holds, an index out of range).
pub fn read_ply(path: &Path) -> Result<(TriMesh, LoadReport), CoreError> {
    let bytes = read_bytes(path, FORMAT)?;
    let bad = |d: String| CoreError::format(path, FORMAT, d);
    let (encoding, elements, start) = parse_header(&bytes, path)?;
    let mut body = Body { bytes: &bytes, pos: start, encoding };
    let mut mesh = TriMesh::default();
    let mut report = LoadReport::default();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut has_normals = false;
    let mut has_uvs = false;
    let mut poly = Vec::new();
    for el in &elements {
        let slot = |names: &[&str]| {
            el.props.iter().position(|p| matches!(p, Property::Scalar { name, .. } if names.contains(&name.as_str())))
        };
        let is_vertex = el.name == "vertex";
        let is_face = el.name == "face";
        let xyz = [slot(&["x"]), slot(&["y"]), slot(&["z"])];
        let nxyz = [slot(&["nx"]), slot(&["ny"]), slot(&["nz"])];
        let uv = [slot(&["u", "s", "texture_u"]), slot(&["v", "t", "texture_v"])];
        if is_vertex {
            if xyz.iter().any(Option::is_none) {
                return Err(bad("the vertex element lacks x, y or z".into()));
            }
            has_normals = nxyz.iter().all(Option::is_some);
            has_uvs = uv.iter().all(Option::is_some);
            let cap = el.count.min(bytes.len());
            mesh.positions.reserve(cap);
        }
        let face_list = el.props.iter().position(
            |p| matches!(p, Property::List { name, .. } if name == "vertex_indices" || name == "vertex_index"),
        );
        if is_face && face_list.is_none() {
            return Err(bad("the face element has no vertex_indices list".into()));
        }
        if el.props.is_empty() {
            // No data to read, however many records the header claims (2^64 would take forever to count).
            continue;
        }
        let mut vals = [0.0f64; 8];
        for r in 0..el.count {
            let truncated = || bad(format!("truncated: {} record {r} of {} is cut off", el.name, el.count));
            for (k, prop) in el.props.iter().enumerate() {
                match prop {
                    Property::Scalar { ty, .. } => {
                        let v = body.scalar(*ty).ok_or_else(truncated)?;
                        if is_vertex {
                            for (slot_ix, s) in xyz.iter().chain(&nxyz).chain(&uv).enumerate() {
                                if *s == Some(k) {
                                    vals[slot_ix] = v;
                                }
                            }
                        }
                    }
                    Property::List { count, item, .. } => {
                        let n = body.scalar(*count).ok_or_else(truncated)?;
                        if !(n >= 0.0 && n.fract() == 0.0 && n <= 1e6) {
                            return Err(bad(format!("{} record {r}: bad list length {n}", el.name)));
                        }
                        let wanted = is_face && face_list == Some(k);
                        poly.clear();
                        for _ in 0..n as usize {
                            let v = body.scalar(*item).ok_or_else(truncated)?;
                            if wanted {
                                if !(v >= 0.0 && v <= u32::MAX as f64 && v.fract() == 0.0) {
                                    return Err(bad(format!("face {r}: bad vertex index {v}")));
                                }
                                poly.push(v as u32);
                            }
                        }
                        if wanted {
                            if poly.len() < 3 {
                                report.degenerate_triangles += 1;
                            } else {
                                report.polygons_triangulated += usize::from(poly.len() > 3);
                                for j in 1..poly.len() - 1 {
                                    mesh.triangles.push([poly[0], poly[j], poly[j + 1]]);
                                }
                            }
                        }
                    }
                }
            }
            if is_vertex {
                mesh.positions.push([vals[0] as f32, vals[1] as f32, vals[2] as f32]);
                if has_normals {
                    normals.push([vals[3] as f32, vals[4] as f32, vals[5] as f32]);
                }
                if has_uvs {
                    uvs.push([vals[6] as f32, vals[7] as f32]);
                }
            }
        }
    }
    if has_normals {
        mesh.normals = Some(normals);
    }
    if has_uvs {
        mesh.uvs = Some(uvs);
    }
    finish_loaded(mesh, path, FORMAT, report)
}

/// Writes `mesh` as binary little-endian PLY (float `x y z`, float
/// `nx ny nz` when the mesh has normals, `uint` index lists), atomically.
///
/// # Errors
/// Those of [`TriMesh::validate`], and [`CoreError::Io`] when the folder is missing or not writable.
pub fn write_ply(mesh: &TriMesh, path: &Path) -> Result<(), CoreError> {
    check_writable(mesh, "PLY writer")?;
    write_ply_raw(path, &mesh.positions, mesh.normals.as_deref(), None, &mesh.triangles)
}

/// Writes a point cloud as binary little-endian PLY, with optional unit
/// normals and 8-bit RGB colours (each the same length as `points`),
/// atomically. Non-finite points are written as they are (PLY has no invalid
/// marker); drop them first if the reader cannot cope.
///
/// # Errors
/// [`CoreError::Shape`] when normals or colours are given with another length than `points`, and
/// [`CoreError::Io`] when the folder is missing or not writable.
pub fn write_ply_points(
    path: &Path,
    points: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    colors: Option<&[[u8; 3]]>,
) -> Result<(), CoreError> {
    for (what, len) in [("point normals", normals.map(<[_]>::len)), ("point colours", colors.map(<[_]>::len))] {
        if let Some(len) = len
            && len != points.len()
        {
            return Err(CoreError::shape(what, format!("{} values (one per point)", points.len()), len.to_string()));
        }
    }
    write_ply_raw(path, points, normals, colors, &[])
}

fn write_ply_raw(
    path: &Path,
    points: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    colors: Option<&[[u8; 3]]>,
    triangles: &[[u32; 3]],
) -> Result<(), CoreError> {
    crate::io::write_atomic_with(path, |w| {
        writeln!(w, "ply\nformat binary_little_endian 1.0\ncomment written by parse3d")?;
        writeln!(w, "element vertex {}", points.len())?;
        writeln!(w, "property float x\nproperty float y\nproperty float z")?;
        if normals.is_some() {
            writeln!(w, "property float nx\nproperty float ny\nproperty float nz")?;
        }
        if colors.is_some() {
            writeln!(w, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
        }
        if !triangles.is_empty() {
            writeln!(w, "element face {}\nproperty list uchar uint vertex_indices", triangles.len())?;
        }
        writeln!(w, "end_header")?;
        let mut rec = Vec::with_capacity(27);
        for (i, p) in points.iter().enumerate() {
            rec.clear();
            rec.extend(p.iter().flat_map(|v| v.to_le_bytes()));
            if let Some(n) = normals {
                rec.extend(n[i].iter().flat_map(|v| v.to_le_bytes()));
            }
            if let Some(c) = colors {
                rec.extend_from_slice(&c[i]);
            }
            w.write_all(&rec)?;
        }
        for t in triangles {
            rec.clear();
            rec.push(3);
            rec.extend(t.iter().flat_map(|v| v.to_le_bytes()));
            w.write_all(&rec)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::shared_data;

    const ASCII_QUAD: &str = "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0 9\n1 0 0 9\n1 1 0 9\n0 1 0 9\n4 0 1 2 3\n";

    fn be_triangle() -> Vec<u8> {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
            property double z\nelement face 1\nproperty list uchar ushort vertex_index\nend_header\n"
            .to_vec();
        for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for v in p {
                b.extend_from_slice(&v.to_be_bytes());
            }
        }
        b.push(3);
        for i in [0u16, 1, 2] {
            b.extend_from_slice(&i.to_be_bytes());
        }
        b
    }

    #[test]
    fn ascii_quad_is_triangulated() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.ply");
        std::fs::write(&p, ASCII_QUAD).unwrap();
        let (m, r) = read_ply(&p).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(r.polygons_triangulated, 1);
        assert_eq!(m.positions[2], [1.0, 1.0, 0.0]);
    }

    #[test]
    fn big_endian_doubles_and_ushort_indices() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("be.ply");
        std::fs::write(&p, be_triangle()).unwrap();
        let (m, _) = read_ply(&p).unwrap();
        assert_eq!(m.positions, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn binary_round_trip_with_normals() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("rt.ply");
        let mut m = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.3, 1.0]],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        )
        .unwrap();
        m.compute_vertex_normals();
        write_ply(&m, &p).unwrap();
        let (back, _) = read_ply(&p).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn point_cloud_with_colours() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pc.ply");
        let pts = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        write_ply_points(&p, &pts, None, Some(&[[255, 0, 0], [0, 255, 0]])).unwrap();
        let (m, _) = read_ply(&p).unwrap();
        assert_eq!(m.positions, pts.to_vec());
        assert!(m.triangles.is_empty());
        assert!(write_ply_points(&p, &pts, None, Some(&[[0, 0, 0]])).is_err());
    }

    #[test]
    fn truncated_and_corrupt_files_are_format_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.ply");
        let b = be_triangle();
        for cut in [b.len() - 1, b.len() - 7, b.len() - 30, 20] {
            std::fs::write(&p, &b[..cut]).unwrap();
            let err = read_ply(&p).unwrap_err();
            assert!(matches!(err, CoreError::Format { .. }), "{err}");
        }
        std::fs::write(&p, ASCII_QUAD.replace("4 0 1 2 3", "3 0 1 9")).unwrap();
        assert!(matches!(read_ply(&p), Err(CoreError::Format { .. })));
        std::fs::write(&p, ASCII_QUAD.replace("1 1 0 9", "1 nan 0 9")).unwrap();
        assert!(matches!(read_ply(&p), Err(CoreError::Format { .. })));
        std::fs::write(&p, "OFF\n3 1 0\n").unwrap();
        assert!(matches!(read_ply(&p), Err(CoreError::Format { .. })));
    }

    #[test]
    fn real_bunny_and_bathtub_load() {
        let Some(dir) = shared_data("meshes") else { return };
        // Counts documented in SOURCES-3d.md.
        let (bunny, r_bunny) = read_ply(&dir.join("stanford_bunny_trimesh.ply")).unwrap();
        assert_eq!(bunny.positions.len(), 8171);
        assert_eq!(bunny.triangles.len() + r_bunny.degenerate_triangles, 16301);
        let (tub, r) = read_ply(&dir.join("modelnet_bathtub_0154.ply")).unwrap();
        assert_eq!(tub.positions.len(), 1494);
        assert!(tub.triangles.len() + r.degenerate_triangles >= 1194);
        let (lo, hi) = bunny.bounds().unwrap();
        // The bunny is about 15 cm across (metres).
        assert!((0.1..0.3).contains(&(hi[0] - lo[0])), "{lo:?} {hi:?}");
    }
}
