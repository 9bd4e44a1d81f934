//! Inputs found by the fuzz targets of `fuzz/` (cargo-fuzz), minimised, that once made a reader panic. Each
//! must now be a typed format error naming the file. The files are in `tests/fuzz/`, named by what they hold.

use std::path::PathBuf;

use parse3d_core::CoreError;

fn input(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz").join(name)
}

/// Target `npy`: a header whose `'shape':` value is `)...(),` sliced `shape[1..0]` and panicked.
#[test]
fn npy_shape_that_closes_before_it_opens_is_a_format_error() {
    let path = input("npy-shape-closes-before-it-opens.npy");
    let err = parse3d_core::npy::read_npy(&path).unwrap_err();
    assert!(matches!(err, CoreError::Format { .. }), "{err}");
    assert!(err.to_string().contains("malformed shape") && err.to_string().contains("npy-shape"), "{err}");
}

/// Target `gltf`: a primitive whose `POSITION` names a missing accessor panicked inside gltf-json 1.4's
/// validation (it indexes the accessor list without a bounds check).
#[test]
fn gltf_position_accessor_out_of_range_is_a_format_error() {
    let path = input("gltf-position-accessor-out-of-range.gltf");
    let err = parse3d_core::mesh::load_mesh(&path).unwrap_err();
    assert!(matches!(err, CoreError::Format { .. }), "{err}");
    assert!(err.to_string().contains("POSITION refers to accessor 5"), "{err}");
}

/// Target `gltf`: a `.glb` header claiming a total length under its own 12 bytes overflowed a subtraction in
/// gltf 1.4 (a panic wherever overflow checks are on, debug and test builds).
#[test]
fn glb_total_length_under_its_header_is_a_format_error() {
    let path = input("glb-total-length-under-its-header.glb");
    let err = parse3d_core::mesh::load_mesh(&path).unwrap_err();
    assert!(matches!(err, CoreError::Format { .. }), "{err}");
    assert!(err.to_string().contains("claims 0 bytes in all"), "{err}");
}

/// Target `gltf`: a `POSITION` accessor of `VEC4` floats tripped gltf 1.4's debug assertion that the item type
/// (`[f32; 3]`) has the accessor's element size.
#[test]
fn glb_position_accessor_of_another_type_is_a_format_error() {
    let path = input("glb-position-accessor-vec4.glb");
    let err = parse3d_core::mesh::load_mesh(&path).unwrap_err();
    assert!(matches!(err, CoreError::Format { .. }), "{err}");
    assert!(err.to_string().contains("POSITION accessor 0 holds Vec4 F32, expected Vec3"), "{err}");
}

/// Found while writing the `ply` target (the target's binary then hung on it for 60 s): an element without
/// properties that claims 2⁶⁴ − 1 records made the reader count through them.
#[test]
fn ply_element_without_properties_does_not_hang() {
    let path = input("ply-empty-element-of-2-64-records.ply");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(parse3d_core::mesh::load_mesh(&path).map(|m| m.positions.len())));
    let read = rx.recv_timeout(std::time::Duration::from_secs(20)).expect("read_ply still runs after 20 s");
    assert_eq!(read.unwrap(), 1);
}
