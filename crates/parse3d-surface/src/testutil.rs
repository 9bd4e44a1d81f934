//! Test clouds.

use rand::{Rng, SeedableRng};

/// `n` points uniformly on the sphere of radius `r` about `c`.
pub fn sphere(n: usize, c: [f32; 3], r: f32, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let z: f32 = rng.random_range(-1.0..1.0);
            let t: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            [c[0] + r * s * t.cos(), c[1] + r * s * t.sin(), c[2] + r * z]
        })
        .collect()
}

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
