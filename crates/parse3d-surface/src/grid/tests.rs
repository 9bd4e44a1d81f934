use super::*;
use crate::clean::is_closed;
use crate::testutil::sphere_grid;

#[test]
fn pack_round_trips() {
    for c in [[0, 0, 0], [1, 2, 3], [MAX_COORD, 5, MAX_COORD]] {
        assert_eq!(unpack(pack(c)), c);
    }
}

#[test]
fn a_sphere_contours_to_a_closed_outward_mesh_near_the_sphere() {
    let g = sphere_grid(24, 1.0);
    let m = g.contour(0.0);
    assert!(m.triangles.len() > 1000, "{}", m.triangles.len());
    assert!(is_closed(&m), "the contour of a complete grid is closed");
    for p in &m.positions {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - 1.0).abs() < 0.03, "{r}");
    }
    let vol = parse3d_core::mesh::transform::signed_volume(&m);
    let exact = 4.0 / 3.0 * std::f64::consts::PI;
    assert!((vol - exact).abs() < 0.03 * exact, "volume {vol} (outward orientation is positive)");
}

#[test]
fn untrusted_vertices_open_the_surface() {
    let mut g = sphere_grid(16, 1.0);
    for (k, ok) in g.keys.iter().zip(g.ok.iter_mut()) {
        *ok = unpack(*k)[2] < 12;
    }
    let m = g.contour(0.0);
    assert!(!m.triangles.is_empty() && !is_closed(&m));
    assert!(m.positions.iter().all(|p| p[2] < 0.7));
}
