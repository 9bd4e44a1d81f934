//! Synthetic clouds shared by the unit tests.

use rand::{Rng, SeedableRng};

/// `n` points uniform in the cube `[-1, 1]³`.
pub(crate) fn random_cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n).map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect()
}

/// `n` random points on the surface of a 1 x 0.7 x 0.4 box (rich in all directions).
pub(crate) fn box_surface(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let size = [1.0f32, 0.7, 0.4];
    (0..n)
        .map(|_| {
            let face = rng.random_range(0..6);
            let axis = face / 2;
            let mut p = [0f32; 3];
            for a in 0..3 {
                p[a] = rng.random_range(0.0..size[a]);
            }
            p[axis] = if face % 2 == 0 { 0.0 } else { size[axis] };
            p
        })
        .collect()
}
