use super::*;
use crate::clean::is_closed;
use crate::smooth::mean_edge_length;
use crate::testutil::{jitter, sphere_error, sphere_grid};
use proptest::prelude::*;

fn edge_lengths(m: &TriMesh) -> Vec<f64> {
    m.triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| {
            parse3d_core::geometry::vec3::dist(
                m.positions[a as usize].map(f64::from),
                m.positions[b as usize].map(f64::from),
            )
        })
        .collect()
}

fn euler_characteristic(m: &TriMesh) -> i64 {
    let mut used: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let mut edges: Vec<(u32, u32)> = m
        .triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    used.len() as i64 - edges.len() as i64 + m.triangles.len() as i64
}

fn positions64(m: &TriMesh) -> Vec<[f64; 3]> {
    m.positions.iter().map(|p| p.map(f64::from)).collect()
}

#[test]
fn a_contoured_sphere_loses_its_short_edges_and_stays_a_closed_sphere() {
    let mut m = sphere_grid(24, 1.0).contour(0.0);
    let mean = mean_edge_length(&positions64(&m), &m.triangles);
    let min = 0.2 * mean;
    let short_before = edge_lengths(&m).iter().filter(|&&l| l < min).count();
    assert!(short_before > 50, "the contour has slivers to collapse: {short_before}");
    let (tris_before, (err_before, _)) = (m.triangles.len(), sphere_error(&m.positions, [0.0; 3], 1.0));
    let n = collapse_short_edges(&mut m, min as f32);
    assert!(n > 0);
    assert_eq!(m.triangles.len() + 2 * n, tris_before, "every inner collapse removes two triangles");
    assert!(is_closed(&m));
    assert_eq!(euler_characteristic(&m), 2, "still a sphere");
    let short_after = edge_lengths(&m).iter().filter(|&&l| l < min).count();
    assert!(short_after * 10 < short_before, "short edges {short_before} -> {short_after}");
    // Only used vertices count: the collapsed ones stay in `positions`, unreferenced.
    let mut used: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let kept: Vec<[f32; 3]> = used.iter().map(|&i| m.positions[i as usize]).collect();
    let (err_after, max_after) = sphere_error(&kept, [0.0; 3], 1.0);
    assert!(
        err_after < err_before + 0.1 * mean as f32 && max_after < 0.2 * mean as f32,
        "{err_before} -> {err_after}, max {max_after}"
    );
}

#[test]
fn an_open_sheet_keeps_its_boundary_and_nothing_is_collapsed_below_the_threshold() {
    // A 3 x 3 grid of unit squares with one very short edge inside and one on the boundary.
    let mut pos: Vec<[f32; 3]> = (0..16).map(|i| [(i % 4) as f32, (i / 4) as f32, 0.0]).collect();
    pos[5] = [1.0, 1.0, 0.0];
    pos[6] = [1.02, 1.0, 0.0];
    pos[1] = [0.99, 0.0, 0.0];
    pos[2] = [1.0, 0.0, 0.0];
    let mut tris = Vec::new();
    for y in 0..3u32 {
        for x in 0..3u32 {
            let a = y * 4 + x;
            tris.push([a, a + 1, a + 5]);
            tris.push([a, a + 5, a + 4]);
        }
    }
    let sheet = TriMesh::new(pos, tris).unwrap();
    let mut same = sheet.clone();
    assert_eq!(collapse_short_edges(&mut same, 0.005), 0);
    assert_eq!(same, sheet);
    let mut m = sheet.clone();
    let n = collapse_short_edges(&mut m, 0.1);
    assert_eq!(n, 2);
    let boundary_before = boundary_vertices(16, &sheet.triangles).iter().filter(|&&b| b).count();
    let boundary_after = boundary_vertices(16, &m.triangles).iter().filter(|&&b| b).count();
    assert_eq!(boundary_after, boundary_before - 1, "one boundary vertex merged into its neighbour");
    assert_eq!(euler_characteristic(&m), 1, "still a disc");
    // The boundary collapse keeps a point on the boundary line y = 0.
    assert!(m.triangles.iter().flatten().all(|&v| m.positions[v as usize][1] >= 0.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]
    #[test]
    fn collapse_keeps_a_jittered_sphere_closed_and_of_genus_zero(seed in 0u64..1000, ratio in 0.05f64..0.45) {
        let m = sphere_grid(12, 1.0).contour(0.0);
        let mean = mean_edge_length(&positions64(&m), &m.triangles);
        let mut m = TriMesh { positions: jitter(&m.positions, 0.1 * mean as f32, seed), ..m };
        let before = m.triangles.len();
        let n = collapse_short_edges(&mut m, (ratio * mean) as f32);
        prop_assert_eq!(m.triangles.len() + 2 * n, before);
        prop_assert!(is_closed(&m));
        prop_assert_eq!(euler_characteristic(&m), 2);
        prop_assert!(m.validate().is_ok());
    }
}
