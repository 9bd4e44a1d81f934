//! Sampling one step from the step model's mixture density: a component
//! drawn by its weight (among the two most probable, renormalised, by
//! default; or among all), then (size, centre) from that bivariate
//! Gaussian. The flags are the model's: its rotation angle, and its
//! rotation-axis, symmetry and stop probabilities.

use rand::Rng;

use super::{Step, StepPrediction};

/// Which mixture components a step is sampled from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Components {
    /// The two most probable (the seed's test-time choice).
    #[default]
    TopTwo,
    /// All of them, by weight.
    All,
}

/// The component drawn from `pi` (see the module docs).
pub fn pick_component(pi: &[f32], components: Components, rng: &mut impl Rng) -> usize {
    let mut best = [(0usize, f32::NEG_INFINITY); 2];
    for (i, &p) in pi.iter().enumerate() {
        if p > best[0].1 {
            best = [(i, p), best[0]];
        } else if p > best[1].1 {
            best[1] = (i, p);
        }
    }
    match components {
        Components::TopTwo => {
            let total = best[0].1 + best[1].1.max(0.0);
            if total <= 0.0 || best[1].1 == f32::NEG_INFINITY {
                return best[0].0;
            }
            if rng.random::<f32>() * total < best[0].1 { best[0].0 } else { best[1].0 }
        }
        Components::All => {
            let total: f32 = pi.iter().sum();
            let mut u = rng.random::<f32>() * total;
            for (i, &p) in pi.iter().enumerate() {
                if u < p {
                    return i;
                }
                u -= p;
            }
            best[0].0
        }
    }
}

/// A standard normal pair (Box–Muller).
fn normal_pair(rng: &mut impl Rng) -> (f32, f32) {
    let u1 = rng.random::<f64>().max(1e-12);
    let u2 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let a = std::f64::consts::TAU * u2;
    ((r * a.cos()) as f32, (r * a.sin()) as f32)
}

/// One step sampled from `pred` (module docs).
pub fn sample_step(pred: &StepPrediction, components: Components, rng: &mut impl Rng) -> Step {
    let k = pick_component(&pred.pi, components, rng);
    let (z1, z2) = normal_pair(rng);
    let (m1, m2) = (pred.mu[2 * k], pred.mu[2 * k + 1]);
    let (s1, s2) = (pred.sigma[2 * k], pred.sigma[2 * k + 1]);
    let rho = pred.rho[k];
    let x = m1 + s1 * z1;
    let y = m2 + s2 * (rho * z1 + (1.0 - rho * rho).max(0.0).sqrt() * z2);
    [x, y, pred.rotation, pred.rotation_axis, pred.symmetry, pred.stop]
}
