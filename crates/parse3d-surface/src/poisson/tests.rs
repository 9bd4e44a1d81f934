use super::*;
use crate::clean::is_closed;
use crate::testutil::{sphere, sphere_error};
use crate::{Method, ReconstructParams, orient_points, reconstruct};

#[test]
fn a_sampled_sphere_reconstructs_closed_and_close() {
    let c = [1.0, 2.0, -0.5];
    let pts = sphere(8000, c, 1.0, 7);
    for trim_cells in [0, 3] {
        let params = ReconstructParams {
            method: Method::Poisson,
            poisson: PoissonParams { depth: 6, trim_cells, ..Default::default() },
            ..Default::default()
        };
        let s = reconstruct(&pts, &params).unwrap();
        assert!(s.closed, "trim {trim_cells}");
        let (mean, max) = sphere_error(&s.mesh.positions, c, 1.0);
        // Cells are 2.4 / 64 ≈ 0.04.
        assert!(mean < 0.01 && max < 0.04, "trim {trim_cells}: mean {mean}, max {max}");
    }
}

#[test]
fn the_full_level_set_closes_a_hole_and_trimming_keeps_it_open() {
    let pts: Vec<[f32; 3]> = sphere(8000, [0.0; 3], 1.0, 8).into_iter().filter(|p| p[2] < 0.7).collect();
    let o = orient_points(&pts, 6).unwrap();
    let full = reconstruct_poisson(&o, &PoissonParams { depth: 6, trim_cells: 0, ..Default::default() }).unwrap();
    assert!(is_closed(&crate::clean::clean_mesh(&full, &Default::default()).unwrap().0));
    let trimmed = reconstruct_poisson(&o, &PoissonParams { depth: 6, ..Default::default() }).unwrap();
    assert!(!is_closed(&trimmed));
}

#[test]
fn bad_parameters_are_errors() {
    let o = orient_points(&sphere(500, [0.0; 3], 1.0, 9), 6).unwrap();
    for p in [
        PoissonParams { depth: 3, ..Default::default() },
        PoissonParams { depth: 9, ..Default::default() },
        PoissonParams { screening: -1.0, ..Default::default() },
        PoissonParams { tolerance: 0.0, ..Default::default() },
    ] {
        assert!(matches!(reconstruct_poisson(&o, &p), Err(SurfaceError::Core(_))), "{p:?}");
    }
}
