use std::f64::consts::TAU;
use std::time::Instant;

use nalgebra::Matrix4;
use parse3d_core::geometry::transform::transform_point;
use parse3d_core::{CoreError, Pinhole};
use proptest::prelude::*;

use super::*;
use crate::library::index::{ANY_YAW, ModelEntry};
use crate::library::{Library, LibraryOptions};
use crate::render::{PinholeView, render_depth};
use crate::synth::{SceneObject, SynthScene, SynthSceneParams, synth_scene};

/// A camera 1.4 m above the floor at (0, 0), looking along +y, pitched `pitch_deg` down.
fn camera(pitch_deg: f64) -> PinholeView {
    let (s, c) = pitch_deg.to_radians().sin_cos();
    // Columns: camera x (right) = +x; camera y (down) and z (forward) turned by the pitch.
    #[rustfmt::skip]
    let world_from_camera = Matrix4::new(
        1.0, 0.0, 0.0, 0.0,
        0.0, -s, c, 0.0,
        0.0, -c, -s, 1.4,
        0.0, 0.0, 0.0, 1.0,
    );
    PinholeView::new(Pinhole::new(262.5, 262.5, 159.5, 119.5, 320, 240).unwrap()).with_pose(world_from_camera)
}

/// The clean depth of entry `k` placed at `yaw` and `at`, and its mask.
fn observe(
    index: &LibraryIndex<'_>,
    k: usize,
    yaw: f64,
    at: [f64; 2],
    view: &PinholeView,
) -> (Image<f32>, Image<bool>) {
    let m = place(&index.entries[k], yaw, 1.0, at);
    let mesh = parse3d_core::mesh::transform::transformed(&index.model(k).mesh, &m).unwrap();
    let depth = render_depth(&mesh, view).unwrap();
    let mask =
        Image::from_vec(depth.width(), depth.height(), 1, depth.data().iter().map(|&d| d > 0.0).collect()).unwrap();
    (depth, mask)
}

/// The yaw and floor position `(x, y)` of the anchor of a synthetic object.
fn true_pose(object: &SceneObject, entry: &ModelEntry) -> (f64, [f64; 2]) {
    let m = &object.world_from_model;
    let at = transform_point(m, entry.anchor);
    (m[(1, 0)].atan2(m[(0, 0)]), [at[0], at[1]])
}

/// The world centre of `entry`'s bounding box placed by `world_from_model`.
fn centre(entry: &ModelEntry, world_from_model: &Matrix4<f64>) -> [f64; 3] {
    let (lo, hi) = entry.bounds;
    transform_point(world_from_model, std::array::from_fn(|a| 0.5 * (lo[a] + hi[a])))
}

/// The yaw difference modulo the symmetry `n` (0: any yaw), radians in `[0, π]`.
fn yaw_error(a: f64, b: f64, n: u32) -> f64 {
    if n == ANY_YAW {
        return 0.0;
    }
    let period = TAU / f64::from(n);
    let e = (a - b).rem_euclid(period);
    e.min(period - e)
}

/// The objects of `scene` worth aligning: at least `min_pixels` pixels of valid depth.
fn regions(scene: &SynthScene, min_pixels: usize) -> Vec<(&SceneObject, Image<bool>)> {
    scene
        .objects
        .iter()
        .filter_map(|o| {
            let mask = region_mask(&scene.instances, o.id);
            let valid = mask.data().iter().zip(scene.depth_m.data()).filter(|&(&m, &d)| m && d > 0.0).count();
            (valid >= min_pixels).then_some((o, mask))
        })
        .collect()
}

#[test]
fn the_true_pose_costs_least_on_a_synthetic_scene() {
    let params = SynthSceneParams { width: 320, height: 240, focal_px: [261.0, 264.0], ..Default::default() };
    let mut checked = 0;
    for seed in [3, 11] {
        let scene = synth_scene(seed, &params, None).unwrap();
        let lib = Library { models: scene.models.clone(), ..Library::procedural(1, 0).unwrap() };
        let index = LibraryIndex::new(&lib).unwrap();
        for (object, mask) in regions(&scene, 300) {
            // The clean depth: the true pose explains it exactly.
            let region = Region::new(&scene.depth_clean_m, &scene.view, &mask, &CropParams::default()).unwrap();
            let entry = &index.entries[object.model];
            let mesh = &index.model(object.model).mesh;
            let (yaw, at) = true_pose(object, entry);
            let truth = region.fitting_cost(mesh, &object.world_from_model, &CostParams::RUN_TIME).unwrap();
            let placed = region.fitting_cost(mesh, &place(entry, yaw, 1.0, at), &CostParams::RUN_TIME).unwrap();
            assert!((truth.total - placed.total).abs() < 1e-6, "scene.json's pose is `place`'s: {truth:?} {placed:?}");
            assert!(truth.total < 0.02, "seed {seed} object {}: {truth:?}", object.id);
            let mut others = Vec::new();
            for k in 1..16 {
                let y = yaw + TAU * f64::from(k) / 16.0;
                if yaw_error(y, yaw, entry.yaw_symmetry) > 1e-6 {
                    others.push(place(entry, y, 1.0, at));
                }
            }
            for (dx, dy) in [(0.1, 0.0), (-0.1, 0.0), (0.0, 0.1), (0.0, -0.1)] {
                others.push(place(entry, yaw, 1.0, [at[0] + dx, at[1] + dy]));
            }
            others.push(place(entry, yaw, 0.9, at));
            for m in &others {
                let c = region.fitting_cost(mesh, m, &CostParams::RUN_TIME).unwrap();
                assert!(c.total >= truth.total, "seed {seed} object {}: {c:?} < {truth:?}", object.id);
            }
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} objects checked");
}

#[test]
fn objects_of_twenty_synthetic_scenes_are_aligned() {
    let (good, total, seconds) = twenty_scenes(&AlignParams::default(), &CropParams::default(), true);
    let fraction = good as f64 / total as f64;
    println!(
        "aligned within 10 cm / 15°: {good} of {total} objects ({:.1} %), {:.1} ms per object",
        100.0 * fraction,
        1e3 * seconds / total as f64
    );
    assert!(total >= 60, "only {total} objects");
    // Measured 81.7 % (89 of 109) with ICP turning about the vertical (78.9 % with translation-only ICP, 76.1 %
    // before the local search); the issue aims at 85 %.
    assert!(fraction >= 0.79, "{good} of {total}");
}

/// Seeds 500–519 aligned with `params`: objects within 10 cm / 15°, objects, seconds aligning.
fn twenty_scenes(params: &AlignParams, crop: &CropParams, verbose: bool) -> (usize, usize, f64) {
    let (mut good, mut total, mut seconds) = (0usize, 0usize, 0.0f64);
    for seed in 500..520 {
        let scene = synth_scene(seed, &SynthSceneParams::default(), None).unwrap();
        // The scene's own models among five others of every class.
        let mut lib = Library::procedural(5, seed).unwrap();
        let others = std::mem::take(&mut lib.models);
        lib.models = scene.models.iter().cloned().chain(others).collect();
        let index = LibraryIndex::new(&lib).unwrap();
        for (object, mask) in regions(&scene, 1500) {
            let region = Region::new(&scene.depth_m, &scene.view, &mask, crop).unwrap();
            let candidates = index.of_class(&object.class);
            let start = Instant::now();
            let best = &align_region(&region, &index, &candidates, params).unwrap()[0];
            seconds += start.elapsed().as_secs_f64();
            let entry = &index.entries[object.model];
            let (yaw, _) = true_pose(object, entry);
            let dist = parse3d_core::geometry::vec3::dist(
                centre(entry, &object.world_from_model),
                centre(&index.entries[best.entry], &best.world_from_model),
            );
            let yaw_err = yaw_error(best.yaw_rad, yaw, entry.yaw_symmetry).to_degrees();
            let ok = dist <= 0.10 && yaw_err <= 15.0;
            if !ok && verbose {
                let truth = region
                    .fitting_cost(&index.model(object.model).mesh, &object.world_from_model, &CostParams::RUN_TIME)
                    .unwrap();
                eprintln!(
                    "seed {seed} object {} ({}): {dist:.3} m, {yaw_err:.1}°, model {} for {}, cost {:.3} {:?} truth {:.3} {:?}",
                    object.id,
                    object.class,
                    best.name,
                    scene.models[object.model].name,
                    best.cost.total,
                    best.cost,
                    truth.total,
                    truth
                );
            }
            good += usize::from(ok);
            total += 1;
        }
    }
    (good, total, seconds)
}

#[test]
fn one_region_and_ten_models_in_time() {
    let scene = synth_scene(7, &SynthSceneParams::default(), None).unwrap();
    let lib = Library::procedural(10, 1).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let (object, mask) =
        regions(&scene, 1500).into_iter().max_by_key(|(_, m)| m.data().iter().filter(|&&v| v).count()).unwrap();
    let region = Region::new(&scene.depth_m, &scene.view, &mask, &CropParams::default()).unwrap();
    let candidates = index.of_class(&object.class);
    assert_eq!(candidates.len(), 10);
    align_region(&region, &index, &candidates, &AlignParams::default()).unwrap();
    let runs = 5;
    let start = Instant::now();
    for _ in 0..runs {
        align_region(&region, &index, &candidates, &AlignParams::default()).unwrap();
    }
    let ms = 1e3 * start.elapsed().as_secs_f64() / f64::from(runs);
    println!("one region x 10 models ({}): {ms:.1} ms (target 50 ms)", object.class);
    // Loose: debug builds and a shared machine.
    assert!(ms < 1000.0, "{ms} ms");
}

#[test]
fn search_finds_model_yaw_and_position_of_a_clean_render() {
    let lib = Library::procedural(3, 7).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let view = camera(20.0);
    let all: Vec<usize> = (0..index.entries.len()).collect();
    for k in index.of_class("chair").into_iter().chain(index.of_class("sofa")) {
        let (yaw, at) = (3.0 * TAU / 16.0, [0.2, 2.5]);
        let (depth, mask) = observe(&index, k, yaw, at, &view);
        let region = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
        let best = &align_region(&region, &index, &all, &AlignParams::default()).unwrap()[0];
        assert_eq!(best.entry, k, "{best:?}");
        // The grid holds the true yaw; ICP turning about the vertical may leave it by a fraction of a degree.
        assert!((best.yaw_rad - yaw).abs() < 1f64.to_radians(), "{best:?}");
        let truth = place(&index.entries[k], yaw, 1.0, at);
        let (dx, dy) = (best.world_from_model[(0, 3)] - truth[(0, 3)], best.world_from_model[(1, 3)] - truth[(1, 3)]);
        assert!(dx.hypot(dy) < 0.03, "{dx} {dy}");
        assert!(best.cost.total < 0.1 && best.cost.total <= best.cost_before_icp.total, "{best:?}");
        assert_eq!(best.world_from_file, best.world_from_model, "z-up models: model_from_file is the identity");
    }
}

#[test]
fn the_cascade_keeps_the_true_model_and_yaw_on_clean_renders() {
    let lib = Library::procedural(3, 7).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let view = camera(20.0);
    let all: Vec<usize> = (0..index.entries.len()).collect();
    let params = AlignParams::default();
    let n_scales = params.scales.len();
    for (k, y) in [(0usize, 5usize), (4, 0), (8, 11), (13, 3), (17, 9), (22, 14)] {
        let yaw = TAU * y as f64 / 16.0;
        let (depth, mask) = observe(&index, k, yaw, [0.1, 2.6], &view);
        let region = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
        let (sw, sh) = region.screen_size();
        assert!(sw.max(sh) <= 24 && sw.max(sh) < region.crop_size().0.max(region.crop_size().1));
        let jobs = search::screen(&region, &index, &all, &params).unwrap();
        let mut models: Vec<usize> = jobs.iter().map(|j| j.0).collect();
        models.dedup();
        assert_eq!(models.len(), params.screen_models, "{models:?}");
        assert!(models.contains(&k), "model {k} ({}) screened out: {models:?}", index.model(k).class);
        // Of each kept model its best yaws and the one opposite the best, each at every scale.
        for &m in &models {
            let n = jobs.iter().filter(|j| j.0 == m).count();
            assert!(n == params.screen_yaws * n_scales || n == (params.screen_yaws + 1) * n_scales, "{n}");
        }
        let symmetry = index.entries[k].yaw_symmetry;
        let kept_yaw =
            jobs.iter().filter(|j| j.0 == k).any(|j| yaw_error(TAU * j.1 as f64 / 16.0, yaw, symmetry) < 1e-6);
        assert!(kept_yaw, "model {k}: the true yaw {y} screened out");
    }
    // With every model and yaw kept, every pose of the grid goes on.
    let few = &all[..4];
    let every = AlignParams { screen_models: 4, screen_yaws: 16, ..params };
    let (depth, mask) = observe(&index, 0, 0.0, [0.1, 2.6], &view);
    let region = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
    assert_eq!(search::screen(&region, &index, few, &every).unwrap().len(), 4 * 16 * n_scales);
}

#[test]
fn metric_and_unknown_units_scales() {
    let lib = Library::procedural(1, 3).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let view = camera(15.0);
    let k = index.of_class("cabinet")[0];
    let (depth, mask) = observe(&index, k, 0.5, [-0.1, 2.8], &view);
    let region = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
    let params = AlignParams { keep_models: 1, ..Default::default() };
    let metric = &align_region(&region, &index, &[k], &params).unwrap()[0];
    assert!(metric.scale == 1.0 || metric.scale == 0.9);
    // The same model in unknown units: the scale comes from the region's height.
    let unknown = Library { options: LibraryOptions::default(), ..lib.clone() };
    let index = LibraryIndex::new(&unknown).unwrap();
    let a = &align_region(&region, &index, &[k], &params).unwrap()[0];
    let height = index.entries[k].height();
    assert!((region.top_z - height).abs() < 0.03, "{} vs {height}", region.top_z);
    assert!((a.scale * height - region.top_z).abs() < 0.02 || (a.scale * height - 0.9 * region.top_z).abs() < 0.02);
}

#[test]
fn bad_input_is_a_typed_error() {
    let lib = Library::procedural(1, 0).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let view = camera(20.0);
    let (depth, mask) = observe(&index, 0, 0.0, [0.0, 2.5], &view);
    let crop = CropParams::default();
    let small = Image::new(10, 10, 1);
    let err = Region::new(&depth, &view, &small, &crop).unwrap_err();
    assert!(matches!(err, SceneError::ImageSize { .. }) && err.to_string().contains("region mask"), "{err}");
    let empty = Image::new(depth.width(), depth.height(), 1);
    let err = Region::new(&depth, &view, &empty, &crop).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::InvalidParameter { .. })), "{err}");
    assert!(err.to_string().contains("region mask") && err.to_string().contains("valid depth"), "{err}");
    let wrong_depth: Image<f32> = Image::new(32, 24, 1);
    let err = Region::new(&wrong_depth, &view, &mask, &crop).unwrap_err();
    assert!(matches!(err, SceneError::ImageSize { .. }) && err.to_string().contains("depth"), "{err}");
    let mut nan = depth.clone();
    nan.data_mut()[7] = f32::NAN;
    let err = Region::new(&nan, &view, &mask, &crop).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::NonFinite { .. })), "{err}");
    let empty_lib = Library { models: Vec::new(), ..lib.clone() };
    assert!(matches!(LibraryIndex::new(&empty_lib), Err(SceneError::Library { .. })));
    let region = Region::new(&depth, &view, &mask, &crop).unwrap();
    let err = align_region(&region, &index, &[], &AlignParams::default()).unwrap_err();
    assert!(err.to_string().contains("candidate"), "{err}");
    assert!(align_region(&region, &index, &[999], &AlignParams::default()).is_err());
    let bad = AlignParams { yaws: 0, ..Default::default() };
    assert!(align_region(&region, &index, &[0], &bad).unwrap_err().to_string().contains("yaws"));
    let bad = AlignParams { screen_models: 0, ..Default::default() };
    assert!(align_region(&region, &index, &[0], &bad).unwrap_err().to_string().contains("screen_models"));
    let bad = AlignParams { polish_step_m: 1.0, polish_min_step_m: 1e-7, ..Default::default() };
    assert!(align_region(&region, &index, &[0], &bad).unwrap_err().to_string().contains("polish"));
    let bad = CropParams { screen_side_px: 0, ..crop };
    assert!(Region::new(&depth, &view, &mask, &bad).unwrap_err().to_string().contains("screen_side_px"));
    let flat = Matrix4::new_nonuniform_scaling(&nalgebra::Vector3::new(1.0, 0.0, 1.0));
    let err = region.fitting_cost(&index.model(0).mesh, &flat, &CostParams::RUN_TIME).unwrap_err();
    assert!(err.to_string().contains("world_from_model"), "{err}");
}

/// A region along an image border, one or two pixels thin and wider than the crop's samples (scene seed 9703
/// proposed one): every sample stays inside the frame and the region aligns.
#[test]
fn thin_regions_along_the_borders_stay_inside_the_frame() {
    let lib = Library::procedural(1, 0).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let view = camera(20.0);
    let (w, h) = (view.camera.width, view.camera.height);
    let depth = img(w, h, vec![2.0; w * h]);
    let strips: [(usize, usize, usize, usize); 4] =
        [(0, h - 2, w - 1, h - 1), (0, 0, w - 1, 0), (w - 1, 0, w - 1, h - 1), (0, 0, 1, h - 1)];
    for (x0, y0, x1, y1) in strips {
        let data = (0..w * h).map(|k| (x0..=x1).contains(&(k % w)) && (y0..=y1).contains(&(k / w))).collect();
        let mask = Image::from_vec(w, h, 1, data).unwrap();
        let region = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
        let (cw, ch) = (region.view.camera.width, region.view.camera.height);
        let last = [region.origin[0] + region.step * (cw - 1), region.origin[1] + region.step * (ch - 1)];
        assert!(last[0] < w && last[1] < h, "{last:?}");
        assert!(align_region(&region, &index, &[0], &AlignParams::default()).is_ok());
    }
}

#[test]
fn region_mask_picks_one_instance() {
    let ids = Image::from_vec(3, 1, 1, vec![0u16, 2, 7]).unwrap();
    assert_eq!(region_mask(&ids, 2).data(), &[false, true, false]);
}

fn img(w: usize, h: usize, v: Vec<f32>) -> Image<f32> {
    Image::from_vec(w, h, 1, v).unwrap()
}

#[test]
fn cost_terms_by_hand() {
    // Four region pixels, two outside, all of valid depth.
    let observed = img(3, 2, vec![2.0, 2.0, 2.0, 2.0, 3.0, 3.0]);
    let mask = Image::from_vec(3, 2, 1, vec![true, true, true, true, false, false]).unwrap();
    // Exact, 5 cm off, 1 m off (clipped), missing; outside: occluding by 1 m, behind.
    let rendered = img(3, 2, vec![2.0, 2.05, 3.0, 0.0, 2.0, 3.5]);
    let c = fitting_cost(&observed, &mask, &rendered, &CostParams::RUN_TIME).unwrap();
    assert!((c.depth - (0.0 + 0.5 + 1.0) / 3.0).abs() < 1e-6, "{c:?}");
    assert!((c.missing - 0.25).abs() < 1e-12);
    assert!((c.occlusion - 0.25).abs() < 1e-12);
    assert!((c.total - (c.depth + 0.6 * 0.25 + 0.9 * 0.25)).abs() < 1e-12);
    let a = fitting_cost(&observed, &mask, &rendered, &CostParams::ANNOTATION).unwrap();
    assert!((a.total - (a.depth + 0.9 * 0.25 + 0.5 * 0.25)).abs() < 1e-12);
    // A perfect render costs nothing.
    let perfect = img(3, 2, vec![2.0, 2.0, 2.0, 2.0, 0.0, 0.0]);
    assert_eq!(fitting_cost(&observed, &mask, &perfect, &CostParams::RUN_TIME).unwrap().total, 0.0);
}

#[test]
fn cost_bad_input() {
    let observed = img(2, 2, vec![1.0; 4]);
    let mask = Image::from_vec(2, 2, 1, vec![true; 4]).unwrap();
    let small = Image::from_vec(2, 1, 1, vec![true; 2]).unwrap();
    let err = fitting_cost(&observed, &small, &observed, &CostParams::RUN_TIME).unwrap_err();
    assert!(matches!(err, SceneError::ImageSize { .. }) && err.to_string().contains("region mask"), "{err}");
    let none = Image::from_vec(2, 2, 1, vec![false; 4]).unwrap();
    let err = fitting_cost(&observed, &none, &observed, &CostParams::RUN_TIME).unwrap_err();
    assert!(err.to_string().contains("region mask"), "{err}");
    let nan = img(2, 2, vec![f32::NAN; 4]);
    let err = fitting_cost(&observed, &mask, &nan, &CostParams::RUN_TIME).unwrap_err();
    assert!(matches!(err, SceneError::Core(CoreError::NonFinite { .. })), "{err}");
    let bad = CostParams { depth_clip_m: 0.0, ..CostParams::RUN_TIME };
    assert!(fitting_cost(&observed, &mask, &observed, &bad).unwrap_err().to_string().contains("depth clip"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    /// Moving the camera and the model together (a horizontal translation and
    /// a turn about z) leaves the image, and so the cost, unchanged.
    #[test]
    fn cost_is_invariant_to_moving_camera_and_model_together(
        dx in -2.0..2.0f64, dy in -2.0..2.0f64, turn in 0.0..TAU, yaw_err in 0.1..1.0f64,
    ) {
        let lib = Library::procedural(1, 5).unwrap();
        let index = LibraryIndex::new(&lib).unwrap();
        let k = index.of_class("desk")[0];
        let entry = &index.entries[k];
        let mesh = &index.model(k).mesh;
        let view = camera(18.0);
        let (s, c) = turn.sin_cos();
        #[rustfmt::skip]
        let moved = Matrix4::new(c, -s, 0.0, dx, s, c, 0.0, dy, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let view2 = view.with_pose(moved * view.world_from_camera);
        let (yaw, at) = (0.7, [0.1, 2.6]);
        let (depth, mask) = observe(&index, k, yaw, at, &view);
        let r1 = Region::new(&depth, &view, &mask, &CropParams::default()).unwrap();
        let r2 = Region::new(&depth, &view2, &mask, &CropParams::default()).unwrap();
        let pose = place(entry, yaw + yaw_err, 0.9, [at[0] + 0.05, at[1] - 0.1]);
        let c1 = r1.fitting_cost(mesh, &pose, &CostParams::RUN_TIME).unwrap();
        let c2 = r2.fitting_cost(mesh, &(moved * pose), &CostParams::RUN_TIME).unwrap();
        prop_assert!((c1.total - c2.total).abs() < 2e-3, "{c1:?} vs {c2:?}");
        prop_assert!(c1.total > 0.01);
    }
}

/// How alignment time grows with the candidate count (BENCHMARKS.md): run in
/// release, `cargo test --release -p parse3d-scene --lib align:: -- --ignored --nocapture`.
#[test]
#[ignore = "timing figure for BENCHMARKS.md; run in release"]
fn alignment_time_by_candidate_count() {
    let scene = synth_scene(7, &SynthSceneParams::default(), None).unwrap();
    let lib = Library::procedural(25, 1).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let (object, mask) =
        regions(&scene, 1500).into_iter().max_by_key(|(_, m)| m.data().iter().filter(|&&v| v).count()).unwrap();
    let region = Region::new(&scene.depth_m, &scene.view, &mask, &CropParams::default()).unwrap();
    // The region's class first, then every other model of the library.
    let own = index.of_class(&object.class);
    let all: Vec<usize> = own.iter().copied().chain((0..index.entries.len()).filter(|k| !own.contains(k))).collect();
    for n in [10, 50, 200] {
        let candidates = &all[..n];
        align_region(&region, &index, candidates, &AlignParams::default()).unwrap();
        let runs = 3;
        let start = Instant::now();
        for _ in 0..runs {
            align_region(&region, &index, candidates, &AlignParams::default()).unwrap();
        }
        let ms = 1e3 * start.elapsed().as_secs_f64() / f64::from(runs);
        println!("one region ({}) x {n} models: {ms:.1} ms", object.class);
        assert!(ms.is_finite());
    }
}
