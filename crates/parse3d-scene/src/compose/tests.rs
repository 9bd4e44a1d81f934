use nalgebra::{Matrix4, Vector3};
use parse3d_core::{CoreError, Image};

use super::energy::{State, TermParams};
use super::*;
use crate::align::region_mask;
use crate::frame::FrameParams;
use crate::layout_planes::{LayoutParams, frame_and_layout};
use crate::synth::{SynthScene, SynthSceneParams, synth_scene};

/// A small xorshift generator for move sequences.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

fn scene(seed: u64, width: usize, height: usize) -> SynthScene {
    let f = 525.0 * width as f64 / 640.0;
    let params = SynthSceneParams { width, height, focal_px: [f, f], ..Default::default() };
    synth_scene(seed, &params, None).unwrap()
}

fn layout(scene: &SynthScene) -> LayoutProposals {
    let pose = scene.view.world_from_camera;
    let fp = FrameParams::default();
    frame_and_layout(&scene.depth_m, &scene.view.camera, Some(&pose), &fp, &LayoutParams::default()).unwrap().1
}

/// The regions of the visible objects (at least `min_pixels`), as pixel lists, with their object.
fn regions(scene: &SynthScene, min_pixels: usize) -> Vec<(usize, Vec<u32>)> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(k, o)| {
            let mask = region_mask(&scene.instances, o.id);
            let pixels: Vec<u32> = mask.data().iter().enumerate().filter(|&(_, &m)| m).map(|(p, _)| p as u32).collect();
            (pixels.len() >= min_pixels).then_some((k, pixels))
        })
        .collect()
}

/// Per region: the true model at its true pose, the same 0.4 m aside, and
/// the next model of the scene at the true pose. Returns the candidates and
/// which are true.
fn candidates<'s>(scene: &'s SynthScene, regions: &[(usize, Vec<u32>)]) -> (Vec<ObjectCandidate<'s>>, Vec<bool>) {
    let mut out = Vec::new();
    let mut truth = Vec::new();
    for (r, (k, _)) in regions.iter().enumerate() {
        let o = &scene.objects[*k];
        let mesh = &scene.models[o.model].mesh;
        let aside = Matrix4::new_translation(&Vector3::new(0.4, 0.0, 0.0)) * o.world_from_model;
        let other = &scene.models[(o.model + 1) % scene.models.len()].mesh;
        out.push(ObjectCandidate { region: r, mesh, world_from_model: o.world_from_model });
        out.push(ObjectCandidate { region: r, mesh, world_from_model: aside });
        out.push(ObjectCandidate { region: r, mesh: other, world_from_model: o.world_from_model });
        truth.extend([true, false, other == mesh]);
    }
    (out, truth)
}

/// The composition input of `scene`'s noisy depth and posed camera.
fn input<'a>(
    scene: &'a SynthScene,
    layout: &'a LayoutProposals,
    regions: &'a [Vec<u32>],
    objects: &'a [ObjectCandidate<'a>],
) -> ComposeInput<'a> {
    ComposeInput { depth_m: &scene.depth_m, view: &scene.view, layout, regions, objects, p_object: None }
}

#[test]
fn composition_picks_the_true_models_of_synthetic_scenes() {
    let (mut regions_seen, mut picked, mut wrong) = (0, 0, 0);
    for seed in [3, 11, 20] {
        let scene = scene(seed, 320, 240);
        let layout = layout(&scene);
        let regs = regions(&scene, 300);
        let pixels: Vec<Vec<u32>> = regs.iter().map(|(_, p)| p.clone()).collect();
        let (objects, truth) = candidates(&scene, &regs);
        let input = input(&scene, &layout, &pixels, &objects);
        let c = compose(&input, &ComposeParams::default()).unwrap();
        assert!(c.energy.total < c.start_energy.total, "seed {seed}: {:?} vs {:?}", c.energy, c.start_energy);
        assert_eq!(c.layout.len(), 6, "one plane per direction");
        regions_seen += regs.len();
        picked += c.objects.iter().filter(|&&i| truth[i]).count();
        wrong += c.objects.iter().filter(|&&i| !truth[i]).count();
        // The true selection costs no more than the chosen one would with a true candidate dropped.
        let true_set: Vec<usize> = (0..objects.len()).filter(|&i| truth[i] && i % 3 == 0).collect();
        let e_true = scene_energy(&input, &ComposeParams::default(), &true_set, &c.layout).unwrap();
        let e_none = scene_energy(&input, &ComposeParams::default(), &[], &c.layout).unwrap();
        assert!(e_true.total < e_none.total, "seed {seed}: {e_true:?} {e_none:?}");
        assert!(c.energy.total <= e_true.total + 1e-9, "the search is no worse than the truth: {c:?} {e_true:?}");
    }
    assert!(regions_seen >= 8, "only {regions_seen} regions");
    assert!(picked * 10 >= regions_seen * 9, "{picked} of {regions_seen} true candidates chosen");
    assert!(wrong * 10 <= regions_seen, "{wrong} wrong candidates chosen of {regions_seen} regions");
}

/// The grid of every pixel of a 160x120 synthetic scene, its layout plane count and the parameters: at least
/// 6 object candidates (the true ones and others moved and turned).
fn full_resolution_grid(seed: u64) -> (grid::Grid, usize, ComposeParams) {
    let scene = scene(seed, 160, 120);
    let layout = layout(&scene);
    let regs = regions(&scene, 50);
    let pixels: Vec<Vec<u32>> = regs.iter().map(|(_, p)| p.clone()).collect();
    let (objects, _) = candidates(&scene, &regs);
    assert!(objects.len() >= 6, "{} candidates", objects.len());
    let input = input(&scene, &layout, &pixels, &objects);
    let params = ComposeParams { step: 1, ..Default::default() };
    let (grid, planes, _) = prepare(&input, &params).unwrap();
    (grid, planes.len(), params)
}

#[test]
fn incremental_costs_equal_a_full_recomputation_after_random_moves() {
    let (grid, planes, params) = full_resolution_grid(7);
    let items = grid.n_objects + planes;
    let w = [1.0, 0.7, 0.3, 2.0];
    let mut state = State::new(&grid, vec![false; items], TermParams::new(&params));
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for step in 0..300 {
        let a = rng.below(items) as u32;
        let b = rng.below(items) as u32;
        let flips: Vec<u32> = if step % 3 == 0 && a != b { vec![a, b] } else { vec![a] };
        let before = state.energy(&w).total;
        let predicted = state.delta(&flips, &w) / grid.len() as f64;
        state.apply(&flips);
        let after = state.energy(&w).total;
        assert!((after - before - predicted).abs() < 1e-9, "step {step}: {predicted} vs {}", after - before);
        if step % 25 == 0 {
            let (kept, full) = (state.sums(), state.full_sums());
            for t in 0..4 {
                assert!(
                    (kept[t] - full[t]).abs() < 1e-6 * full[t].abs().max(1.0),
                    "step {step} term {t}: {kept:?} {full:?}"
                );
            }
        }
    }
    let (kept, full) = (state.sums(), state.full_sums());
    assert!(kept.iter().zip(&full).all(|(a, b)| (a - b).abs() < 1e-6 * b.abs().max(1.0)));
    assert!(full[0] > 0.0 && state.selected.iter().any(|&s| s), "the moves did something");
}

#[test]
fn corrected_prices_equal_fresh_ones_after_random_moves() {
    let (grid, planes, params) = full_resolution_grid(11);
    let n = grid.n_objects;
    let w = [1.0, 0.7, 0.3, 2.0];
    let mut selected = vec![false; n + planes];
    selected[n..].iter_mut().step_by(2).for_each(|s| *s = true);
    let mut state = State::new(&grid, selected, TermParams::new(&params));
    let mut prices = search::Prices::new(n);
    assert_eq!(prices.refresh(&state), n);
    let mut rng = Rng(0x51_7cc1_b727_220a);
    let (mut shared_moves, mut corrected) = (0, 0);
    for step in 0..60 {
        // Mostly objects, now and then a layout plane.
        let item = if step % 10 == 9 { n + rng.below(planes) } else { rng.below(n) };
        if item < n {
            let touched = (0..n).filter(|&i| i != item && state.delta_on_shared(i as u32, item as u32) != [0.0; 4]);
            shared_moves += usize::from(touched.count() > 0);
        }
        prices.apply(&mut state, item);
        let recomputed = prices.refresh(&state);
        corrected += n - recomputed;
        for i in 0..n {
            let (got, want) = (prices.price(i, &w), state.delta(&[i as u32], &w));
            assert!((got - want).abs() < 1e-6 * want.abs().max(1.0), "step {step}, candidate {i}: {got} vs {want}");
        }
    }
    assert!(shared_moves > 30, "only {shared_moves} moves shared pixels with another candidate");
    assert!(corrected > 40 * (n - 1), "only {corrected} prices were corrected rather than recomputed");
}

#[test]
fn terms_by_hand() {
    // One pixel: a plane at 4 m, object A at 2..2.5 m, object B at 2.2..3 m.
    let plane = grid::Entry { item: 2, front: 4.0, back: f32::INFINITY, flags: grid::RENDERED | grid::PLANE };
    let a = grid::Entry { item: 0, front: 2.0, back: 2.5, flags: grid::RENDERED | grid::IN_REGION };
    let b = grid::Entry { item: 1, front: 2.2, back: 4.5, flags: grid::RENDERED | grid::IN_REGION };
    let entries = [a, b, plane];
    let k = TermParams::new(&ComposeParams::default());
    let terms = |sel: &[bool], observed: f32, p_object: f32| {
        let chosen = entries.iter().filter(|e| sel[e.item as usize]);
        let objects: Vec<grid::Entry> = chosen.clone().filter(|e| e.flags & grid::PLANE == 0).copied().collect();
        let layout = chosen.filter(|e| e.flags & grid::PLANE != 0).fold(f32::INFINITY, |m, e| m.min(e.front));
        energy::pixel_terms(&objects, layout, observed, p_object, &k)
    };
    // The plane alone, observed at 4 m: no depth error; the pixel is not an object.
    assert_eq!(terms(&[false, false, true], 4.0, 0.25), [0.0, 0.25, 0.0, 0.0]);
    // Observed 2 m with the plane at 4: log2 error 1 - log2(1.03), clipped at 1.
    let t = terms(&[false, false, true], 2.0, 1.0);
    assert!((t[0] - (1.0 - 1.03f32.log2())).abs() < 1e-6 && t[1] == 1.0, "{t:?}");
    // A and B: 0.3 m shared, B 0.5 m beyond the plane; two regions.
    let t = terms(&[true, true, true], 2.0, 1.0);
    assert!(t[0] == 0.0 && t[1] == 0.0 && t[2] == 1.0, "{t:?}");
    assert_eq!(t[3], 1.0, "0.8 m of overlap, clipped at 0.5 m: {t:?}");
    let k1 = TermParams::new(&ComposeParams { overlap_clip_m: 1.0, ..Default::default() });
    let t = energy::pixel_terms(&[a, b], 4.0, 2.0, 1.0, &k1);
    assert!((t[3] - 0.8).abs() < 1e-6, "{t:?}");
    // Nothing selected but depth observed: the full depth cost.
    assert_eq!(terms(&[false, false, false], 3.0, 0.0)[0], 1.0);
    // No depth: no depth or object cost.
    assert_eq!(terms(&[true, false, true], 0.0, 0.9), [0.0, 0.0, 0.0, 0.0]);
    // A within 3 %: free.
    assert_eq!(terms(&[true, false, true], 2.05, 1.0)[0], 0.0);
    // A alone, no layout.
    assert_eq!(terms(&[true, false, false], 2.0, 1.0), [0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn bad_input_is_a_typed_error() {
    let scene = scene(3, 160, 120);
    let layout = layout(&scene);
    let regs = regions(&scene, 50);
    let pixels: Vec<Vec<u32>> = regs.iter().map(|(_, p)| p.clone()).collect();
    let (objects, _) = candidates(&scene, &regs);
    let ok = input(&scene, &layout, &pixels, &objects);
    let p = ComposeParams::default();
    assert!(compose(&ok, &p).is_ok());
    let small = Image::<f32>::new(80, 60, 1);
    assert!(matches!(compose(&ComposeInput { depth_m: &small, ..ok }, &p), Err(SceneError::ImageSize { .. })));
    assert!(matches!(compose(&ComposeInput { p_object: Some(&small), ..ok }, &p), Err(SceneError::ImageSize { .. })));
    let mut nan = scene.depth_m.clone();
    nan.data_mut()[5] = f32::NAN;
    assert!(matches!(compose(&ComposeInput { depth_m: &nan, ..ok }, &p), Err(SceneError::Core(_))));
    let far = vec![vec![160 * 120]];
    let one = [ObjectCandidate { region: 0, ..objects[0] }];
    assert!(matches!(
        compose(&ComposeInput { regions: &far, objects: &one, ..ok }, &p),
        Err(SceneError::Core(CoreError::InvalidParameter { .. }))
    ));
    let lost = [ObjectCandidate { region: pixels.len(), ..objects[0] }];
    assert!(compose(&ComposeInput { objects: &lost, ..ok }, &p).is_err());
    let singular = [ObjectCandidate { world_from_model: Matrix4::zeros(), ..objects[0] }];
    assert!(compose(&ComposeInput { objects: &singular, ..ok }, &p).is_err());
    for bad in [
        ComposeParams { step: 0, ..p },
        ComposeParams { depth_clip_log2: 0.0, ..p },
        ComposeParams { weights: EnergyWeights { depth: f64::NAN, ..p.weights }, ..p },
        ComposeParams { weights: EnergyWeights { region: -1.0, ..p.weights }, ..p },
    ] {
        assert!(matches!(compose(&ok, &bad), Err(SceneError::Core(CoreError::InvalidParameter { .. }))), "{bad:?}");
    }
    assert!(scene_energy(&ok, &p, &[objects.len()], &[]).is_err());
    assert!(scene_energy(&ok, &p, &[], &[99]).is_err());
    // No candidates at all is a valid (empty) scene.
    let c = compose(&ComposeInput { objects: &[], ..ok }, &p).unwrap();
    assert!(c.objects.is_empty() && c.layout.len() == 6);
}

/// Composition time by candidate count, 640x480, for BENCHMARKS.md: the
/// regions of a synthetic scene with the true candidate and others moved
/// and turned at random, `cargo test --release -p parse3d-scene --lib
/// compose_time -- --ignored --nocapture`.
#[test]
#[ignore = "timing figure for BENCHMARKS.md; run in release"]
fn compose_time_by_candidate_count() {
    let scene = scene(7, 640, 480);
    let layout = layout(&scene);
    let regs = regions(&scene, 300);
    let pixels: Vec<Vec<u32>> = regs.iter().map(|(_, p)| p.clone()).collect();
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for n in [50usize, 200, 800] {
        let objects: Vec<ObjectCandidate<'_>> = (0..n)
            .map(|i| {
                let r = i % regs.len();
                let o = &scene.objects[regs[r].0];
                let (dx, dy) = ((rng.below(41) as f64 - 20.0) / 100.0, (rng.below(41) as f64 - 20.0) / 100.0);
                let yaw = if i < regs.len() { 0.0 } else { rng.below(16) as f64 * std::f64::consts::TAU / 16.0 };
                let at = parse3d_core::geometry::transform::transform_point(&o.world_from_model, [0.0; 3]);
                let turn = Matrix4::new_translation(&Vector3::new(at[0] + dx, at[1] + dy, 0.0))
                    * nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).to_homogeneous()
                    * Matrix4::new_translation(&Vector3::new(-at[0], -at[1], 0.0));
                ObjectCandidate {
                    region: r,
                    mesh: &scene.models[o.model].mesh,
                    world_from_model: turn * o.world_from_model,
                }
            })
            .collect();
        let input = input(&scene, &layout, &pixels, &objects);
        let start = std::time::Instant::now();
        let c = compose(&input, &ComposeParams::default()).unwrap();
        let s = start.elapsed().as_secs_f64();
        println!(
            "{n} candidates, {} regions, {} layout planes: {s:.3} s, {} chosen, {:?}",
            regs.len(),
            c.planes.len(),
            c.objects.len(),
            c.stats
        );
    }
}
