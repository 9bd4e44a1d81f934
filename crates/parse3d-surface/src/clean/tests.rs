use super::*;

#[test]
fn a_cuboid_is_closed_and_an_open_one_is_not() {
    let shared = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    assert!(is_closed(&shared));
    let mut open = shared.clone();
    open.triangles.pop();
    assert!(!is_closed(&open));
    let mut flipped = shared.clone();
    flipped.triangles[0] = [0, 1, 2];
    assert!(!is_closed(&flipped), "an inconsistent winding is not a closed oriented surface");
    assert!(!is_closed(&TriMesh::default()));
}

#[test]
fn cleaning_drops_degenerate_duplicate_and_small_pieces() {
    let mut pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut tris = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [3, 2, 1], [0, 0, 1]];
    // A far, tiny single triangle.
    pos.extend([[9.0, 9.0, 9.0], [9.1, 9.0, 9.0], [9.0, 9.1, 9.0]]);
    tris.push([4, 5, 6]);
    let m = TriMesh::new(pos, tris).unwrap();
    let (c, r) = clean_mesh(&m, &CleanParams { min_component_fraction: 0.5, ..Default::default() }).unwrap();
    assert_eq!(
        r,
        CleanReport { degenerate_triangles: 1, duplicate_triangles: 1, edges_collapsed: 0, components_removed: 1 }
    );
    assert_eq!((c.triangles.len(), c.positions.len()), (4, 4));
    assert!(is_closed(&c));
    assert!(clean_mesh(&m, &CleanParams { min_component_fraction: 1.5, ..Default::default() }).is_err());
}
