use std::path::Path;

use parse3d_core::geometry::transform::{check_rigid, transform_point};
use parse3d_core::testdata::shared_data;
use parse3d_core::{CoreError, TriMesh};

use super::index::{LibraryIndex, closed_outward, yaw_symmetry};
use super::*;

#[test]
fn degenerate_meshes_are_typed_errors() {
    let p = Path::new("lib/chair/flat.obj");
    let flat = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
    let err = LibraryModel::from_mesh("chair", "flat", p, flat, None).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::Degenerate { .. })), "{err}");
    assert!(err.to_string().contains("flat.obj"), "{err}");
    let empty = TriMesh { positions: vec![[0.0; 3]], ..TriMesh::default() };
    let err = LibraryModel::from_mesh("chair", "empty", p, empty, None).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::Degenerate { .. })), "{err}");
    let huge = TriMesh::cuboid([0.0; 3], [40.0, 30.0, 20.0]);
    let err = LibraryModel::from_mesh("chair", "huge", p, huge.clone(), None).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::InvalidParameter { .. })), "{err}");
    // In unknown units the same mesh is fine.
    let any = LibraryOptions { units: LibraryUnits::Any, ..LibraryOptions::default() };
    assert!(LibraryModel::from_mesh_with("chair", "huge", p, huge, None, &any).is_ok());
    let ok = LibraryModel::from_mesh("Chair", "box", p, TriMesh::cuboid([0.0; 3], [0.5, 0.4, 0.9]), None).unwrap();
    assert_eq!(ok.class, "chair");
    assert_eq!(ok.parts.len(), 1);
    assert_eq!(ok.parts[0].kind, BOUNDS_PART);
    assert!((ok.parts[0].cuboid.size[2] - 0.9).abs() < 1e-6);
    assert_eq!(ok.part_of_triangle, vec![0; 12]);
    assert!(vec3::dist(ok.anchor(), [0.25, 0.2, 0.0]) < 1e-6, "{:?}", ok.anchor());
}

#[test]
fn parsing_and_the_y_up_turn() {
    assert_eq!("Y".parse::<UpAxis>().unwrap(), UpAxis::Y);
    assert_eq!("metres".parse::<LibraryUnits>().unwrap(), LibraryUnits::Metres);
    assert!("x".parse::<UpAxis>().unwrap_err().to_string().contains("'x'"));
    assert!("feet".parse::<LibraryUnits>().is_err());
    let m = UpAxis::Y.model_from_file();
    check_rigid(&m, "y-up turn").unwrap();
    // The file's +y (up) becomes +z, its +z becomes −y.
    let up = transform_point(&m, [0.0, 1.0, 0.0]);
    assert!((up[2] - 1.0).abs() < 1e-12 && up[0].abs() < 1e-12 && up[1].abs() < 1e-12);
    let front = transform_point(&m, [0.0, 0.0, 1.0]);
    assert!((front[1] + 1.0).abs() < 1e-12);
    // A y-up box 0.9 tall along y stands 0.9 tall along z, and world_from_file puts the file's
    // vertices where the model's are.
    let y = LibraryOptions { up: UpAxis::Y, units: LibraryUnits::Metres };
    let mesh = TriMesh::cuboid([0.0; 3], [0.5, 0.9, 0.4]);
    let model = LibraryModel::from_mesh_with("c", "b", Path::new("b.obj"), mesh.clone(), None, &y).unwrap();
    assert!((model.size()[2] - 0.9).abs() < 1e-6 && (model.size()[1] - 0.4).abs() < 1e-6);
    for (f, p) in mesh.positions.iter().zip(&model.mesh.positions) {
        let q = transform_point(&model.model_from_file, vec3::from_f32(*f));
        assert!(vec3::dist(q, vec3::from_f32(*p)) < 1e-6);
    }
}

#[test]
fn stand_on_floor_puts_the_anchor_at_the_spot() {
    let anchor = [0.3, -0.2, 0.1];
    let (s, c) = 0.8f64.sin_cos();
    let m = stand_on_floor(anchor, [c, s], 1.5, [2.0, 3.0]);
    let a = transform_point(&m, anchor);
    assert!(vec3::dist(a, [2.0, 3.0, 0.0]) < 1e-12, "{a:?}");
    // 1 along the model's x is 1.5 along the yaw's direction.
    let x = vec3::sub(transform_point(&m, vec3::add(anchor, [1.0, 0.0, 0.0])), a);
    assert!(vec3::dist(x, [1.5 * c, 1.5 * s, 0.0]) < 1e-12);
}

#[test]
fn symmetry_of_boxes_and_furniture() {
    let lib = Library::procedural(2, 0).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    assert_eq!(index.entries.len(), 16);
    for e in &index.entries {
        assert!((e.normalised_size[2] - 1.0).abs() < 1e-12);
        assert!(e.anchor[2].abs() < 1e-6, "furniture stands on z = 0");
    }
    // A 1 x 0.5 x 0.8 box turns onto itself by 180° only; a square one by 90°.
    let boxed = |size: [f32; 3]| {
        let mesh = TriMesh::cuboid([-0.5 * size[0], -0.5 * size[1], 0.0], [0.5 * size[0], 0.5 * size[1], size[2]]);
        LibraryModel::from_mesh("box", "b", Path::new("box.obj"), mesh, None).unwrap()
    };
    let long = boxed([1.0, 0.5, 0.8]);
    let square = boxed([0.6, 0.6, 0.8]);
    assert_eq!(yaw_symmetry(&long, [0.0, 0.0], 1.0), 2);
    assert_eq!(yaw_symmetry(&square, [0.0, 0.0], 1.0), 4);
    // Off-centre it is not symmetric at all.
    assert_eq!(yaw_symmetry(&long, [0.3, 0.0], 1.0), 1);
    let empty = Library { models: Vec::new(), ..lib };
    assert!(matches!(LibraryIndex::new(&empty), Err(SceneError::Library { .. })));
}

#[test]
fn folders_bad_meshes_and_empty_libraries() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    // Missing and empty folders are typed errors.
    let err = Library::read_with(&root.join("absent"), &LibraryOptions::default()).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::Io { .. })), "{err}");
    let err = Library::read_with(root, &LibraryOptions::default()).unwrap_err();
    assert!(matches!(err, SceneError::Library { .. }) && err.to_string().contains("class folders"), "{err}");
    // A class folder holding only a bad mesh fails, naming the folder and the file.
    std::fs::create_dir(root.join("Chair")).unwrap();
    std::fs::write(root.join("Chair/broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let err = Library::read_with(root, &LibraryOptions::default()).unwrap_err();
    assert!(matches!(err, SceneError::Library { .. }), "{err}");
    assert!(err.to_string().contains("Chair") && err.to_string().contains("broken.obj"), "{err}");
    // With one good mesh beside it, the bad one is skipped and named.
    let good = TriMesh::cuboid([0.0; 3], [0.5, 0.5, 0.9]);
    parse3d_core::mesh::save_mesh(&good, &root.join("Chair/good.obj")).unwrap();
    let lib = Library::read_with(root, &LibraryOptions::default()).unwrap();
    assert_eq!(lib.models.len(), 1);
    assert_eq!((lib.models[0].class.as_str(), lib.models[0].name.as_str()), ("chair", "good"));
    assert_eq!(lib.skipped.len(), 1);
    assert!(lib.skipped[0].path.ends_with("Chair/broken.obj"), "{:?}", lib.skipped);
    assert!(!lib.skipped[0].reason.is_empty());
    // The same files through an index file, classes from its lines.
    let index = root.join("models.txt");
    std::fs::write(&index, "# class path\nSeat Chair/good.obj\n\nseat Chair/broken.obj\nbox Chair/good.obj\n").unwrap();
    let lib = Library::read_index(&index, &LibraryOptions::default()).unwrap();
    assert_eq!(lib.classes(), vec!["box", "seat"]);
    assert_eq!(lib.models.len(), 2);
    assert_eq!(lib.skipped.len(), 1);
    std::fs::write(&index, "chair\n").unwrap();
    let err = Library::read_index(&index, &LibraryOptions::default()).unwrap_err();
    assert!(matches!(err, SceneError::Library { .. }) && err.to_string().contains("line 1"), "{err}");
    std::fs::write(&index, "# nothing\n").unwrap();
    assert!(matches!(Library::read_index(&index, &LibraryOptions::default()), Err(SceneError::Library { .. })));
    std::fs::write(&index, "chair Chair/broken.obj\n").unwrap();
    let err = Library::read_index(&index, &LibraryOptions::default()).unwrap_err();
    assert!(err.to_string().contains("broken.obj") && err.to_string().contains("models.txt"), "{err}");
    let err = Library::read_index(&root.join("absent.txt"), &LibraryOptions::default()).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::Io { .. })), "{err}");
}

#[test]
fn real_cad_meshes_load() {
    let Some(meshes) = shared_data("meshes") else { return };
    let dir = tempfile::tempdir().unwrap();
    let files = [
        ("chair", "marching_primitives_chairs/chair1.obj"),
        ("chair", "marching_primitives_chairs/chair2.obj"),
        ("chair", "marching_primitives_chairs/chair6.obj"),
        ("chair", "marching_primitives_chairs/chair3.off"),
        ("bathtub", "modelnet_bathtub_0154.ply"),
    ];
    for (class, file) in files {
        let to = dir.path().join(class);
        std::fs::create_dir_all(&to).unwrap();
        std::fs::copy(meshes.join(file), to.join(Path::new(file).file_name().unwrap())).unwrap();
    }
    // ShapeNet files are y up, in no stated units.
    let options = LibraryOptions { up: UpAxis::Y, units: LibraryUnits::Any };
    let lib = Library::read_with(dir.path(), &options).unwrap();
    assert_eq!(lib.models.len(), files.len(), "skipped: {:?}", lib.skipped);
    assert_eq!(lib.classes(), vec!["bathtub", "chair"]);
    let index = LibraryIndex::new(&lib).unwrap();
    for (e, m) in index.entries.iter().zip(&lib.models) {
        assert!(e.size.iter().all(|&s| s > 0.0) && !m.mesh.triangles.is_empty(), "{}", m.name);
        assert_eq!(m.model_from_file, UpAxis::Y.model_from_file());
    }
    // An index file naming the shared files where they are gives the same models.
    let listing: String = files.iter().map(|(c, f)| format!("{c} {}\n", meshes.join(f).display())).collect();
    std::fs::write(dir.path().join("index.txt"), listing).unwrap();
    let listed = Library::read_index(&dir.path().join("index.txt"), &options).unwrap();
    assert_eq!(listed.models.len(), files.len());
    for a in &listed.models {
        let b = lib.models.iter().find(|b| b.name == a.name).unwrap();
        assert_eq!((&a.class, &a.bounds), (&b.class, &b.bounds));
    }
    // Turned z up: the file's y extent is the model's height, its z extent the depth.
    let chair1 = lib.models.iter().position(|m| m.name == "chair1").unwrap();
    let file = parse3d_core::mesh::load_mesh(&meshes.join(files[0].1)).unwrap();
    let (lo, hi) = file.bounds().unwrap();
    let s = index.entries[chair1].size;
    assert!((s[2] - f64::from(hi[1] - lo[1])).abs() < 1e-5 && (s[1] - f64::from(hi[2] - lo[2])).abs() < 1e-5, "{s:?}");
}

#[test]
fn closed_outward_meshes_are_told_apart() {
    // Procedural furniture: overlapping closed, outward-wound cuboid parts.
    let lib = Library::procedural(1, 3).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    assert!(index.entries.iter().all(|e| e.closed), "every procedural model is closed");
    let mut two = TriMesh::cuboid([0.0; 3], [1.0, 1.0, 1.0]);
    two.append(&TriMesh::cuboid([0.5, 0.5, 0.5], [2.0, 1.5, 1.2]));
    assert!(closed_outward(&two));
    // A box without its top face is open.
    let mut open = TriMesh::cuboid([0.0; 3], [1.0, 1.0, 1.0]);
    let top: Vec<usize> =
        (0..open.triangles.len()).filter(|&t| open.triangle_corners(t).iter().all(|p| p[2] == 1.0)).collect();
    assert_eq!(top.len(), 2);
    open.triangles = open.triangles.iter().enumerate().filter(|(t, _)| !top.contains(t)).map(|(_, t)| *t).collect();
    assert!(!closed_outward(&open));
    // One of the two pieces wound inward.
    let mut inward = TriMesh::cuboid([3.0; 3], [4.0, 4.0, 4.0]);
    inward.triangles = inward.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let mut mixed = TriMesh::cuboid([0.0; 3], [1.0, 1.0, 1.0]);
    mixed.append(&inward);
    assert!(!closed_outward(&mixed));
    assert!(!closed_outward(&TriMesh::default()));
}
