use parse3d_core::geometry::transform::{invert_rigid, transform_point};
use parse3d_core::geometry::vec3::Vec3;
use parse3d_core::{CoreError, Image};

use super::output::{overlay, render_scene, write_scene};
use super::*;
use crate::classify::RegionClassifier;
use crate::library::Library;
use crate::synth::{SynthScene, SynthSceneParams, synth_scene};

fn scene(seed: u64) -> SynthScene {
    let params = SynthSceneParams { width: 320, height: 240, focal_px: [262.5, 262.5], ..Default::default() };
    synth_scene(seed, &params, None).unwrap()
}

/// The scene's own models and two procedural models of every class.
fn library(scene: &SynthScene) -> Library {
    let mut lib = Library::procedural(2, 77).unwrap();
    lib.models.extend(scene.models.iter().cloned());
    lib
}

fn camera(scene: &SynthScene, posed: bool) -> CameraJson {
    CameraJson { view: scene.view, world_from_camera: posed.then_some(scene.view.world_from_camera) }
}

fn explained(observed: &Image<f32>, rendered: &Image<f32>) -> f64 {
    output::explained_fraction(observed, rendered, 0.1)
}

/// The parse of `scene` with its GT regions, the camera pose given or not.
fn parse_gt(scene: &SynthScene, index: &LibraryIndex<'_>, posed: bool) -> ParsedScene {
    let regions = regions_from_labels(&scene.instances);
    parse_scene(&scene.color, &scene.depth_m, &camera(scene, posed), Some(regions), index, &SceneParams::default())
        .unwrap()
}

#[test]
fn gt_regions_give_a_scene_that_explains_the_depth() {
    for seed in [5u64, 12] {
        let scene = scene(seed);
        let lib = library(&scene);
        let index = LibraryIndex::new(&lib).unwrap();
        let regions = regions_from_labels(&scene.instances);
        let n_regions = regions.len();
        // The true pose: frame estimation has its tests (a mostly hidden floor misleads it, see below).
        let parsed = parse_gt(&scene, &index, true);
        assert_eq!(parsed.regions.len() + parsed.skipped_regions.len(), n_regions);
        assert!(parsed.candidates.len() <= 2 * parsed.regions.len());
        let chosen: Vec<&SceneCandidate> = parsed.chosen().collect();
        assert!(!chosen.is_empty(), "seed {seed}: nothing chosen of {} candidates", parsed.candidates.len());
        // Each chosen object lies near the object whose region it explains.
        let mut near = 0;
        for c in &chosen {
            let id = parsed.regions[c.region].id as u16;
            let truth = scene.objects.iter().find(|o| o.id == id).unwrap();
            let entry = &index.entries[c.alignment.entry];
            // Compared in the camera frame: the estimated world may be turned and moved against the true one.
            let est = invert_rigid(&parsed.view.world_from_camera) * c.alignment.world_from_model;
            let at = transform_point(&est, entry.anchor);
            let gt_entry = &index.entries[lib.models.len() - scene.models.len() + truth.model];
            let gt = transform_point(
                &(invert_rigid(&scene.view.world_from_camera) * truth.world_from_model),
                gt_entry.anchor,
            );
            let d = ((at[0] - gt[0]).powi(2) + (at[1] - gt[1]).powi(2) + (at[2] - gt[2]).powi(2)).sqrt();
            near += usize::from(d < 0.15);
        }
        // Alignment finds about 80 % of poses (BENCHMARKS.md); composition keeps what explains the depth.
        assert!(near * 2 >= chosen.len(), "seed {seed}: {near} of {} chosen objects near their truth", chosen.len());
        let (depth, instances) = render_scene(&parsed, &index).unwrap();
        let f = explained(&scene.depth_m, &depth);
        assert!(f >= 0.6, "seed {seed}: {f:.3} of the valid depth explained within 10 %");
        assert_eq!(instances.data().iter().copied().max().unwrap_or(0) as usize, chosen.len().min(u16::MAX as usize));
    }
}

#[test]
fn the_estimated_frame_gives_a_scene_too() {
    let scene = scene(5);
    let lib = library(&scene);
    let index = LibraryIndex::new(&lib).unwrap();
    let parsed = parse_gt(&scene, &index, false);
    assert_eq!(parsed.frame.source, crate::frame::FrameSource::Estimated);
    let (h, truth) = (parsed.frame.camera_height_m, scene.view.world_from_camera[(2, 3)]);
    assert!((h - truth).abs() < 0.03, "camera height {h} vs {truth}");
    let (depth, _) = render_scene(&parsed, &index).unwrap();
    let f = explained(&scene.depth_m, &depth);
    assert!(f >= 0.6, "{f:.3} of the valid depth explained within 10 %");
}

#[test]
fn the_scene_folder_is_complete_and_its_poses_place_the_files() {
    let scene = scene(5);
    let lib = library(&scene);
    let index = LibraryIndex::new(&lib).unwrap();
    let parsed = parse_gt(&scene, &index, true);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene");
    write_scene(&out, &parsed, &index, &scene.color).unwrap();
    for f in ["scene.json", "scene.glb", "depth.png", "instances.png", "overlay.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scene.json")).unwrap()).unwrap();
    let objects = json["objects"].as_array().unwrap();
    assert_eq!(objects.len(), parsed.composition.objects.len());
    assert_eq!(json["layout"].as_array().unwrap().len(), 6);
    // world_from_model applied to the written model file's vertices gives the rendered scene.
    let (depth, _) = render_scene(&parsed, &index).unwrap();
    let mut placed = Vec::new();
    for o in objects {
        let rows: Vec<Vec<f64>> = serde_json::from_value(o["world_from_model"].clone()).unwrap();
        let m = nalgebra::Matrix4::from_fn(|r, c| rows[r][c]);
        let file = out.join(o["model"].as_str().unwrap());
        let mesh = parse3d_core::mesh::load_mesh(&file).unwrap();
        placed.push(parse3d_core::mesh::transform::transformed(&mesh, &m).unwrap());
    }
    let room = output::chosen_room(&parsed).plane_meshes();
    let all: Vec<&parse3d_core::TriMesh> = room.iter().chain(&placed).collect();
    let again = crate::render::render(&all, &crate::render::Camera::Pinhole(parsed.view), Default::default()).unwrap();
    let same = depth.data().iter().zip(again.depth_m.data()).filter(|(a, b)| (*a - *b).abs() < 1e-3).count();
    assert!(same as f64 >= 0.995 * depth.data().len() as f64, "{same} of {} pixels agree", depth.data().len());
    let written = parse3d_core::image::load_gray16(&out.join("instances.png")).unwrap();
    assert_eq!(written.width(), 320);
    // A second write replaces the scene folder; a folder of other files is refused.
    write_scene(&out, &parsed, &index, &scene.color).unwrap();
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("keep.txt"), "x").unwrap();
    assert!(write_scene(&other, &parsed, &index, &scene.color).is_err());
    assert!(other.join("keep.txt").is_file());
}

#[test]
fn region_masks_are_read_from_png_and_npy() {
    let dir = tempfile::tempdir().unwrap();
    let mut labels = Image::<u16>::new(8, 4, 1);
    labels.data_mut()[3] = 2;
    labels.data_mut()[9] = 2;
    labels.data_mut()[30] = 7;
    let p16 = dir.path().join("r16.png");
    parse3d_core::image::save_png16(&labels, &p16).unwrap();
    assert_eq!(read_regions(&p16, (8, 4)).unwrap(), labels);
    let p8 = dir.path().join("r8.png");
    let bytes = Image::from_vec(8, 4, 1, labels.data().iter().map(|&v| v as u8).collect()).unwrap();
    parse3d_core::image::save_png(&bytes, &p8).unwrap();
    assert_eq!(read_regions(&p8, (8, 4)).unwrap(), labels);
    let regions = regions_from_labels(&labels);
    assert_eq!(regions, vec![SceneRegion { id: 2, pixels: vec![3, 9] }, SceneRegion { id: 7, pixels: vec![30] }]);
    assert_eq!(regions[0].mask(8, 4).data().iter().filter(|&&m| m).count(), 2);
    let npy = dir.path().join("r.npy");
    let data: Vec<f32> = labels.data().iter().map(|&v| f32::from(v)).collect();
    parse3d_core::npy::write_npy(&npy, &[4, 8], &data).unwrap();
    assert_eq!(read_regions(&npy, (8, 4)).unwrap(), labels);
    // Bad masks: another size, an id beyond 16 bits, a fraction, a colour PNG, a missing file.
    assert!(matches!(read_regions(&p16, (9, 4)), Err(SceneError::ImageSize { .. })));
    let mut big = data.clone();
    big[0] = 70000.0;
    parse3d_core::npy::write_npy(&npy, &[4, 8], &big).unwrap();
    let e = read_regions(&npy, (8, 4)).unwrap_err();
    assert!(e.to_string().contains("65535"), "{e}");
    big[0] = 1.5;
    parse3d_core::npy::write_npy(&npy, &[4, 8], &big).unwrap();
    assert!(read_regions(&npy, (8, 4)).is_err());
    let rgb = dir.path().join("rgb.png");
    parse3d_core::image::save_png(&Image::from_vec(8, 4, 3, vec![0u8; 96]).unwrap(), &rgb).unwrap();
    assert!(matches!(read_regions(&rgb, (8, 4)), Err(SceneError::Core(CoreError::Format { .. }))));
    assert!(matches!(read_regions(&dir.path().join("none.png"), (8, 4)), Err(SceneError::Core(CoreError::Io { .. }))));
}

#[test]
fn bad_input_is_a_typed_error() {
    let scene = scene(5);
    let lib = library(&scene);
    let index = LibraryIndex::new(&lib).unwrap();
    let p = SceneParams::default();
    let regions = regions_from_labels(&scene.instances);
    let small = Image::<f32>::new(100, 100, 1);
    assert!(matches!(
        parse_scene(&scene.color, &small, &camera(&scene, false), Some(regions.clone()), &index, &p),
        Err(SceneError::ImageSize { .. })
    ));
    let zero = Image::<f32>::new(320, 240, 1);
    assert!(parse_scene(&scene.color, &zero, &camera(&scene, false), Some(regions.clone()), &index, &p).is_err());
    // A region without valid depth is skipped, not an error.
    let mut holes = scene.depth_m.clone();
    let r0 = &regions[0];
    for &q in &r0.pixels {
        holes.data_mut()[q as usize] = 0.0;
    }
    let parsed = parse_scene(&scene.color, &holes, &camera(&scene, true), Some(regions.clone()), &index, &p).unwrap();
    assert!(parsed.skipped_regions.iter().any(|(id, _)| *id == r0.id));
    let parsed = parse_scene(&scene.color, &scene.depth_m, &camera(&scene, true), Some(regions), &index, &p).unwrap();
    let wrong = Image::from_vec(10, 10, 3, vec![0u8; 300]).unwrap();
    let (_, instances) = render_scene(&parsed, &index).unwrap();
    assert!(matches!(overlay(&wrong, &instances), Err(SceneError::ImageSize { .. })));
}

/// A classifier that gives every region the same probabilities.
struct Fixed(Vec<String>, Vec<f64>);

impl RegionClassifier for Fixed {
    fn classes(&self) -> &[String] {
        &self.0
    }
    fn crop_size(&self) -> usize {
        crate::classify::CROP_SIZE
    }
    fn classify(&mut self, _crop: &[f32]) -> Result<Vec<f64>, SceneError> {
        Ok(self.1.clone())
    }
}

#[test]
fn a_classifier_restricts_the_classes_and_scores_by_eq_4_4() {
    let scene = scene(5);
    let lib = library(&scene);
    let index = LibraryIndex::new(&lib).unwrap();
    let regions = regions_from_labels(&scene.instances);
    let names: Vec<String> = ["chair", "bed", "sofa", "table", "nonsense"].iter().map(|s| s.to_string()).collect();
    let mut c = Fixed(names, vec![0.05, 0.5, 0.2, 0.1, 0.1, 0.05]);
    let p = SceneParams::default();
    let cam = camera(&scene, true);
    let parsed =
        parse_scene_classified(&scene.color, &scene.depth_m, &cam, Some(regions.clone()), &index, &p, Some(&mut c))
            .unwrap();
    assert_eq!(parsed.posteriors.len(), parsed.regions.len());
    assert!(parsed.times.classify_s > 0.0 && parsed.times.classify_s <= parsed.times.align_s);
    assert!(!parsed.candidates.is_empty());
    for (k, cand) in parsed.candidates.iter().enumerate() {
        // The three likeliest classes the library holds: bed, sofa, table ("nonsense" is no library class).
        assert!(["bed", "sofa", "table"].contains(&cand.alignment.class.as_str()), "{}", cand.alignment.class);
        let pc = [("bed", 0.5), ("sofa", 0.2), ("table", 0.1)]
            .iter()
            .find(|(n, _)| *n == cand.alignment.class)
            .map(|x| x.1)
            .unwrap();
        assert_eq!(cand.p_class, Some(pc));
        let n = parsed.regions[cand.region].pixels.len();
        let e = crate::classify::candidate_score(cand.alignment.cost.total, n, pc, 0.05, &p.selection);
        assert!((cand.score - e).abs() < 1e-9);
        if let Some(next) = parsed.candidates.get(k + 1).filter(|n| n.region == cand.region) {
            assert!(cand.score <= next.score);
        }
    }
    // Without a classifier nothing is restricted and E = E_fit.
    let plain = parse_scene(&scene.color, &scene.depth_m, &cam, Some(regions.clone()), &index, &p).unwrap();
    assert!(plain.posteriors.is_empty());
    assert!(plain.candidates.iter().all(|c| c.p_class.is_none() && c.score == c.alignment.cost.total));
    // A classifier that knows none of the library's classes is an error.
    let mut alien = Fixed(vec!["lamp".into()], vec![0.9, 0.1]);
    assert!(matches!(
        parse_scene_classified(&scene.color, &scene.depth_m, &cam, Some(regions), &index, &p, Some(&mut alien)),
        Err(SceneError::Classifier { .. })
    ));
}

/// The seeds `A..B` of the environment variable `var`, or `default` when it is unset or not a range.
fn seeds_from_env(var: &str, default: std::ops::Range<u64>) -> std::ops::Range<u64> {
    let parsed = std::env::var(var).ok().and_then(|s| {
        let (a, b) = s.split_once("..")?;
        Some(a.parse::<u64>().ok()?..b.parse::<u64>().ok()?)
    });
    parsed.unwrap_or(default)
}

/// The whole-frame time with automatic regions (BENCHMARKS.md, "The whole scene parse"): 640x480 synthetic
/// frames with the Kinect noise, the bundled default library (`Library::procedural(3, 0)`, 24 models), the camera
/// pose given. Seeds from `PARSE3D_FRAME_SEEDS=A..B` (default 9700..9702); run in release:
/// `cargo test --release -p parse3d-scene --lib whole_frame -- --ignored --nocapture`.
#[test]
#[ignore = "timing figure for BENCHMARKS.md; run in release"]
fn whole_frame_time_with_automatic_regions() {
    let lib = Library::procedural(3, 0).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    let params = SceneParams::default();
    for seed in seeds_from_env("PARSE3D_FRAME_SEEDS", 9700..9702) {
        let scene = synth_scene(seed, &SynthSceneParams::default(), None).unwrap();
        let start = std::time::Instant::now();
        let parsed = parse_scene(&scene.color, &scene.depth_m, &camera(&scene, true), None, &index, &params).unwrap();
        let total = start.elapsed().as_secs_f64();
        let t = parsed.times;
        let (depth, _) = render_scene(&parsed, &index).unwrap();
        println!(
            "seed {seed}: {total:.2} s (frame {:.2}, proposals {:.2}, align {:.2}, compose {:.2}); {} regions, {} \
             candidates, {} chosen, {:.3} of the valid depth explained within 10 %; search {:?}",
            t.frame_layout_s,
            t.proposals_s,
            t.align_s,
            t.compose_s,
            parsed.regions.len(),
            parsed.candidates.len(),
            parsed.composition.objects.len(),
            explained(&scene.depth_m, &depth),
            parsed.composition.stats
        );
        assert!(total.is_finite() && !parsed.regions.is_empty());
    }
}

/// The search without the coarse-to-fine cascade: every pose of the grid on the full crop, every refined pose
/// polished (the search before the cascade; front-face rendering of closed models gives the same depth).
fn without_cascade() -> SceneParams {
    let mut p = SceneParams::default();
    p.align.screen_models = usize::MAX;
    p.align.screen_yaws = p.align.yaws;
    p.align.screen_scales = p.align.scales.len();
    p.align.polish_poses = usize::MAX;
    p
}

/// `benches/scene_eval.sh`'s GT-region figures in process, with and without the cascade on the same scenes
/// (BENCHMARKS.md): held-out seeds `PARSE3D_EVAL_SEEDS=A..B` (default 9700..9710), 640x480, each scene's library
/// its true models among 5 procedural models per class (seed 4242, metric), the camera pose given; objects with
/// ≥ 300 visible pixels within 10 cm (bounding-box centre) and 15° (yaw, no symmetry), and the occupancy measures
/// of `eval`. Run in release: `cargo test --release -p parse3d-scene --lib held_out -- --ignored --nocapture`.
#[test]
#[ignore = "accuracy figure for BENCHMARKS.md; run in release"]
fn held_out_scenes_with_gt_regions_with_and_without_the_cascade() {
    use crate::eval::{EvalParams, Evaluator, SceneDescription, SceneMetrics};
    let lib5 = Library::procedural(5, 4242).unwrap();
    let variants = [("without the cascade", without_cascade()), ("with the cascade", SceneParams::default())];
    let (mut metrics, mut ok, mut total, mut align_s) = (vec![Vec::new(); 2], [0usize; 2], 0usize, [0.0f64; 2]);
    let dir = tempfile::tempdir().unwrap();
    for seed in seeds_from_env("PARSE3D_EVAL_SEEDS", 9700..9710) {
        let scene = synth_scene(seed, &SynthSceneParams::default(), None).unwrap();
        let mut lib = lib5.clone();
        lib.models.extend(scene.models.iter().cloned());
        let index = LibraryIndex::new(&lib).unwrap();
        let gt_dir = dir.path().join(format!("gt{seed}"));
        scene.write(&gt_dir).unwrap();
        let gt = SceneDescription::read(&gt_dir).unwrap();
        let eval = Evaluator::new(&gt, &scene.view, Some(&scene.depth_m), &EvalParams::default()).unwrap();
        let objects: Vec<_> = scene.objects.iter().filter(|o| o.visible_pixels >= 300).collect();
        total += objects.len();
        for (v, (_, params)) in variants.iter().enumerate() {
            let regions = regions_from_labels(&scene.instances);
            let parsed =
                parse_scene(&scene.color, &scene.depth_m, &camera(&scene, true), Some(regions), &index, params)
                    .unwrap();
            align_s[v] += parsed.times.align_s;
            for o in &objects {
                let Some(c) = parsed.chosen().find(|c| parsed.regions[c.region].id == u32::from(o.id)) else {
                    continue;
                };
                let centre = |bounds: &(Vec3, Vec3), m: &nalgebra::Matrix4<f64>| {
                    transform_point(m, std::array::from_fn(|a| 0.5 * (bounds.0[a] + bounds.1[a])))
                };
                let gt_c = centre(&scene.models[o.model].bounds, &o.world_from_model);
                let pred_c = centre(&index.entries[c.alignment.entry].bounds, &c.alignment.world_from_model);
                let yaw = |m: &nalgebra::Matrix4<f64>| m[(1, 0)].atan2(m[(0, 0)]);
                let e = (yaw(&c.alignment.world_from_model) - yaw(&o.world_from_model) + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                let d = parse3d_core::geometry::vec3::dist(gt_c, pred_c);
                ok[v] += usize::from(d <= 0.10 && e.abs() <= 15f64.to_radians());
            }
            let pred_dir = dir.path().join(format!("pred{seed}_{v}"));
            write_scene(&pred_dir, &parsed, &index, &scene.color).unwrap();
            metrics[v].push(eval.evaluate(&SceneDescription::read(&pred_dir).unwrap()).unwrap());
        }
    }
    for (v, (name, _)) in variants.iter().enumerate() {
        let m = SceneMetrics::mean(&metrics[v]).unwrap();
        let (e, o) = (&m.occupancy_eps, &m.occupancy);
        println!(
            "{name}: {} / {total} = {:.3} within 10 cm and 15°; occupancy-ε P {:.3} / {:.3}, R {:.3} / {:.3} \
             (visible / occluded); occupancy P {:.3} / {:.3}, R {:.3} / {:.3}; alignment {:.2} s a scene",
            ok[v],
            ok[v] as f64 / total.max(1) as f64,
            e.visible.precision,
            e.occluded.precision,
            e.visible.recall,
            e.occluded.recall,
            o.visible.precision,
            o.occluded.precision,
            o.visible.recall,
            o.occluded.recall,
            align_s[v] / metrics[v].len() as f64
        );
    }
    assert!(total > 0);
}

/// `benches/scene_real.sh` in process, with and without the cascade: the real frames of `../shared/data/rgbd`,
/// automatic regions, the default library (`Library::procedural(3, 0)`), the frame estimated; the fraction of the
/// valid depth the scene explains within 10 % and the time. Run in release:
/// `cargo test --release -p parse3d-scene --lib real_frames_with -- --ignored --nocapture`.
#[test]
#[ignore = "timing figure for BENCHMARKS.md; run in release"]
fn real_frames_with_and_without_the_cascade() {
    let Some(dir) = parse3d_core::testdata::shared_data("rgbd") else { return };
    let lib = Library::procedural(3, 0).unwrap();
    let index = LibraryIndex::new(&lib).unwrap();
    for (name, depth, color, cam) in crate::proposals::tests::real_frames(&dir) {
        let camera = CameraJson { view: PinholeView::new(cam), world_from_camera: None };
        for (variant, params) in [("without", without_cascade()), ("with", SceneParams::default())] {
            let start = std::time::Instant::now();
            let parsed = parse_scene(&color, &depth, &camera, None, &index, &params).unwrap();
            let total = start.elapsed().as_secs_f64();
            let (rendered, _) = render_scene(&parsed, &index).unwrap();
            println!(
                "{name}, {variant} the cascade: {total:.2} s (align {:.2}, compose {:.2}), {} objects, {:.3} of the \
                 valid depth explained within 10 %",
                parsed.times.align_s,
                parsed.times.compose_s,
                parsed.composition.objects.len(),
                explained(&depth, &rendered)
            );
        }
    }
}
