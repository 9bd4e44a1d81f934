//! Test clouds.

use rand::{Rng, SeedableRng};

use crate::grid::{SparseGrid, pack, unpack};

pub use parse3d_core::testdata::sphere_points as sphere;

/// Adds Gaussian noise of standard deviation `sigma` (Box–Muller) to every coordinate.
pub fn jitter(points: &[[f32; 3]], sigma: f32, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    points
        .iter()
        .map(|p| {
            p.map(|v| {
                let (u1, u2): (f32, f32) = (rng.random_range(1e-7..1.0), rng.random());
                v + sigma * (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
            })
        })
        .collect()
}

/// Mean and maximum distance of `points` to the sphere of radius `r` about `c`.
pub fn sphere_error(points: &[[f32; 3]], c: [f32; 3], r: f32) -> (f32, f32) {
    let d: Vec<f32> = points
        .iter()
        .map(|p| {
            let q = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - r).abs()
        })
        .collect();
    (d.iter().sum::<f32>() / d.len() as f32, d.iter().copied().fold(0.0, f32::max))
}

/// The signed distance to the sphere of radius `r` about the origin on a complete `n³`-cell grid.
pub fn sphere_grid(n: i64, r: f64) -> SparseGrid {
    let h = 2.0 * (r + 0.3) / n as f64;
    let origin = [-(r + 0.3); 3];
    let mut keys = Vec::new();
    for z in 0..=n {
        for y in 0..=n {
            for x in 0..=n {
                keys.push(pack([x, y, z]));
            }
        }
    }
    keys.sort_unstable();
    let values = keys
        .iter()
        .map(|&k| {
            let c = unpack(k);
            let p = [0, 1, 2].map(|d| origin[d] + h * c[d] as f64);
            ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - r) as f32
        })
        .collect();
    let ok = vec![true; keys.len()];
    SparseGrid { origin, h, keys, values, ok }
}
