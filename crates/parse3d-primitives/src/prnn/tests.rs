use parse3d_core::Image;
use rand::SeedableRng;
use rand_pcg::Pcg64;

use super::bank::Norm;
use super::depth::{SIZE, encoder_input};
use super::sample::pick_component;
use super::*;

/// A step model that predicts a fixed mixture and stops after `primitives` primitives.
struct Fake {
    primitives: usize,
    steps: usize,
    seen: Vec<[f32; STEP_INPUT]>,
    symmetry: f32,
}

impl Fake {
    fn new(primitives: usize) -> Self {
        Self { primitives, steps: 0, seen: Vec::new(), symmetry: 0.0 }
    }
}

impl StepModel for Fake {
    type Error = PrimitivesError;
    fn reset(&mut self) {
        self.steps = 0;
        self.seen.clear();
    }
    fn step(&mut self, prev: &[f32; STEP_INPUT], _feature: &[f32]) -> Result<StepPrediction, PrimitivesError> {
        self.seen.push(*prev);
        self.steps += 1;
        let mut pi = vec![0.0; 20];
        pi[3] = 0.7;
        pi[11] = 0.3;
        let mut mu = vec![0.0; 40];
        mu[6] = 1.0;
        mu[22] = -1.0;
        Ok(StepPrediction {
            pi,
            mu,
            sigma: vec![0.1; 40],
            rho: vec![0.5; 20],
            stop: if self.steps >= 3 * self.primitives { 0.9 } else { 0.1 },
            rotation_axis: 0.0,
            rotation: 0.0,
            symmetry: self.symmetry,
        })
    }
}

fn bank() -> FeatureBank {
    let first = [[2.0, 0.5, 0.0, 0.0, 0.0, 0.0], [2.0, 0.5, 0.0, 0.0, 0.0, 0.0], [2.0, 0.5, 0.0, 0.0, 0.0, 1.0]];
    let other = [[-3.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 3];
    let norm = Norm { size_mean: [0.3; 3], size_std: [0.1; 3], centre_mean: [0.0; 3], centre_std: [0.2; 3] };
    FeatureBank::new(norm, vec![vec![0.0, 0.0], vec![1.0, 1.0]], vec![0, 1], vec![first.to_vec(), other.to_vec()])
        .unwrap()
}

#[test]
fn loop_starts_from_the_nearest_shape_and_stops_on_the_end_token() {
    let mut m = Fake::new(2);
    let p = GenerateParams::default();
    let (steps, nearest) = generate_steps(&mut m, &[0.1, -0.1], &bank(), &p).unwrap();
    assert_eq!(nearest, 0);
    assert_eq!(steps[0], bank().first_step(0).unwrap());
    assert_eq!(steps.len(), 6);
    // Each input carries the previous step and the axis of the step to predict.
    assert_eq!(m.seen[0][6..], [1.0, 0.0, 0.0]);
    assert_eq!(m.seen[1][..6], steps[0]);
    assert_eq!(m.seen[4][6..], [0.0, 1.0, 0.0]);
    // The stop flag is only honoured after the last axis of a primitive.
    let mut m = Fake::new(100);
    let (steps, _) = generate_steps(&mut m, &[1.0, 1.0], &bank(), &GenerateParams { max_steps: 7, ..p }).unwrap();
    assert_eq!(steps.len(), 7);
    let g = generate(&mut Fake::new(100), &[1.0, 1.0], &bank(), &GenerateParams { max_steps: 7, ..p }).unwrap();
    assert_eq!(g.cuboids.len(), 2);
    assert!(generate_steps(&mut m, &[1.0], &bank(), &p).is_err());
    assert!(generate_steps(&mut m, &[1.0, 1.0], &bank(), &GenerateParams { max_steps: 0, ..p }).is_err());
}

#[test]
fn sampling_is_deterministic_per_seed_and_follows_the_components() {
    let p = GenerateParams::default();
    let a = generate_steps(&mut Fake::new(4), &[0.0, 0.0], &bank(), &p).unwrap();
    let b = generate_steps(&mut Fake::new(4), &[0.0, 0.0], &bank(), &p).unwrap();
    let c = generate_steps(&mut Fake::new(4), &[0.0, 0.0], &bank(), &GenerateParams { seed: 9, ..p }).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
    let mut rng = Pcg64::seed_from_u64(1);
    let pi = [0.1, 0.5, 0.05, 0.35];
    let mut counts = [0usize; 4];
    for _ in 0..4000 {
        counts[pick_component(&pi, Components::TopTwo, &mut rng)] += 1;
    }
    assert_eq!(counts[0] + counts[2], 0);
    assert!((counts[1] as f64 / 4000.0 - 0.5 / 0.85).abs() < 0.03, "{counts:?}");
    let mut counts = [0usize; 4];
    for _ in 0..4000 {
        counts[pick_component(&pi, Components::All, &mut rng)] += 1;
    }
    assert!((counts[0] as f64 / 4000.0 - 0.1).abs() < 0.02, "{counts:?}");
    // Sampled sizes lie near one of the two components' means (1 and -1, sigma 0.1), centres near 0.
    for s in &a.0[1..] {
        assert!((s[0] - 1.0).abs() < 0.6 || (s[0] + 1.0).abs() < 0.6, "{s:?}");
        assert!(s[1].abs() < 0.6, "{s:?}");
    }
}

#[test]
fn decode_unstandardises_rotates_and_mirrors() {
    let norm = Norm { size_mean: [0.3; 3], size_std: [0.1; 3], centre_mean: [0.0; 3], centre_std: [0.2; 3] };
    let mut steps = vec![[1.0, 1.0, 0.0, 0.0, 1.0, 0.0]; 3];
    steps[2][3] = 0.9;
    steps[2][2] = std::f32::consts::FRAC_PI_2;
    let g = decode(&steps, &norm).unwrap();
    assert_eq!(g.cuboids.len(), 2);
    assert_eq!(g.mirror_of, vec![None, Some(0)]);
    let c = g.cuboids[0];
    assert!((c.size[0] - 0.4).abs() < 1e-6 && (c.centre[0] - 0.2).abs() < 1e-6);
    // A quarter turn about z maps the box's x axis onto world y.
    assert!((c.rotation[1][0] - 1.0).abs() < 1e-6, "{:?}", c.rotation);
    let m = g.cuboids[1];
    assert!((m.centre[0] + 0.2).abs() < 1e-6);
    // The mirror turns the other way.
    assert!((m.rotation[1][0] + 1.0).abs() < 1e-6, "{:?}", m.rotation);
    assert!(decode(&steps[..2], &norm).is_err());
    let dir = tempfile::tempdir().unwrap();
    g.write(dir.path()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("primitives.json")).unwrap();
    assert_eq!(crate::output::read_cuboids(&text, "t").unwrap(), g.cuboids);
    assert!(dir.path().join("primitives.glb").exists());
}

#[test]
fn nearest_neighbour_returns_the_whole_training_shape() {
    let g = nearest_neighbour(&[0.9, 1.2], &bank()).unwrap();
    assert_eq!(g.nearest, Some(1));
    // Its standardised size -3 is 0 in the unit frame: floored at 1 %.
    assert!((g.cuboids[0].size[0] - 0.01).abs() < 1e-9);
    assert_eq!(g.cuboids.len(), 1);
}

#[test]
fn depth_input_crops_and_normalises() {
    let mut d = Image::<f32>::new(10, 8, 1);
    // A 4 x 2 block: depth 2 on the left column pair, 3 on the right.
    for y in 3..5 {
        for x in 2..6 {
            d.data_mut()[y * 10 + x] = if x < 4 { 2.0 } else { 3.0 };
        }
    }
    let v = encoder_input(&d, "d").unwrap();
    assert_eq!(v.len(), SIZE * SIZE);
    let max = v.iter().copied().fold(0.0, f32::max);
    let min_fg = v.iter().copied().filter(|&x| x > 0.0).fold(1.0, f32::min);
    assert!((max - 1.0).abs() < 1e-6 && (min_fg - 0.2).abs() < 1e-6);
    // The block is 4 wide: the crop (4.4 px) puts its rows near the middle, the
    // background above and below.
    assert_eq!(v[0], 0.0);
    assert!(v[SIZE * SIZE / 2 + 5] > 0.9);
    let empty = Image::<f32>::new(10, 8, 1);
    let e = encoder_input(&empty, "d").unwrap_err().to_string();
    assert!(e.contains("no foreground"), "{e}");
    assert!(encoder_input(&Image::<f32>::new(4, 4, 3), "d").is_err());
}
