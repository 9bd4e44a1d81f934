//! Region proposals against the synthetic scenes' instance masks, an empty
//! room, determinism, bad input and the real frames of `../shared/data/rgbd`.

use std::path::Path;
use std::time::Instant;

use parse3d_core::testdata::shared_data;
use parse3d_core::{Image, Pinhole};

use super::*;
use crate::frame::FrameParams;
use crate::layout_planes::{LayoutParams, frame_and_layout};
use crate::rgbd::{DepthEncoding, intrinsics, read_color, read_depth};
use crate::synth::{SynthScene, SynthSceneParams, synth_scene};

/// A frame ready for proposals: depth, colour, the estimated pose's view and its layout.
struct Frame {
    depth: Image<f32>,
    color: Image<u8>,
    view: PinholeView,
    layout: LayoutProposals,
}

/// The frame and layout estimated from the depth, as `parse3d scene` does without a pose.
fn prepare(depth: Image<f32>, color: Image<u8>, camera: Pinhole) -> Result<Frame, SceneError> {
    prepare_posed(depth, color, camera, None)
}

/// [`prepare`] with an optional given pose.
fn prepare_posed(
    depth: Image<f32>,
    color: Image<u8>,
    camera: Pinhole,
    pose: Option<&nalgebra::Matrix4<f64>>,
) -> Result<Frame, SceneError> {
    let (frame, layout) = frame_and_layout(&depth, &camera, pose, &FrameParams::default(), &LayoutParams::default())?;
    let view = PinholeView::new(camera).with_pose(frame.world_from_camera);
    Ok(Frame { depth, color, view, layout })
}

fn synthetic(seed: u64, params: &SynthSceneParams) -> (SynthScene, Frame) {
    let scene = synth_scene(seed, params, None).unwrap();
    // Small test frames hold too few normals for the frame estimate; they take the true pose.
    let pose = (params.width < 640).then_some(&scene.view.world_from_camera);
    let frame = prepare_posed(scene.depth_m.clone(), scene.color.clone(), scene.view.camera, pose).unwrap();
    (scene, frame)
}

/// For each true object with at least `min_px` visible pixels: its id, pixel
/// count and best proposal IoU.
pub(crate) fn best_ious(instances: &Image<u16>, proposals: &[RegionProposal], min_px: usize) -> Vec<(u16, usize, f64)> {
    let ids = instances.data();
    let max_id = ids.iter().copied().max().unwrap_or(0) as usize;
    let mut size = vec![0usize; max_id + 1];
    for &i in ids {
        size[i as usize] += 1;
    }
    let mut best = vec![0.0f64; max_id + 1];
    let mut inter = vec![0usize; max_id + 1];
    for p in proposals {
        inter.fill(0);
        for &k in &p.pixels {
            inter[ids[k as usize] as usize] += 1;
        }
        for id in 1..=max_id {
            if inter[id] > 0 {
                let iou = inter[id] as f64 / (p.pixel_count() + size[id] - inter[id]) as f64;
                best[id] = best[id].max(iou);
            }
        }
    }
    (1..=max_id).filter(|&id| size[id] >= min_px).map(|id| (id as u16, size[id], best[id])).collect()
}

/// Proposals of synthetic seeds: per frame (count, ms), and the best IoU of every object with 300+ pixels.
fn run_seeds(seeds: std::ops::Range<u64>) -> (Vec<(usize, f64)>, Vec<f64>) {
    let (mut frames, mut ious) = (Vec::new(), Vec::new());
    for seed in seeds {
        let (scene, f) = synthetic(seed, &SynthSceneParams::default());
        let t0 = Instant::now();
        let props = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams::default()).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let best = best_ious(&scene.instances, &props, 300);
        if let Some(out) = std::env::var_os("PARSE3D_PROPOSAL_PICTURES") {
            let best_of: Vec<RegionProposal> = best
                .iter()
                .filter_map(|(id, _, _)| {
                    props.iter().max_by(|a, b| {
                        let i = |p: &RegionProposal| {
                            p.pixels.iter().filter(|&&k| scene.instances.data()[k as usize] == *id).count() as f64
                                / (p.pixel_count() + scene.instances.data().iter().filter(|&&v| v == *id).count())
                                    as f64
                        };
                        i(a).total_cmp(&i(b))
                    })
                })
                .cloned()
                .collect();
            let pic = overlay::overlay(&f.color, &best_of, 100);
            parse3d_core::image::save_png(&pic, &Path::new(&out).join(format!("best_{seed}.png"))).unwrap();
        }
        eprintln!(
            "seed {seed}: {} proposals in {ms:.0} ms; objects (id, px, best IoU): {:?}",
            props.len(),
            best.iter()
                .map(|(id, n, b)| format!("{id} {} {n} {b:.2}", scene.objects[*id as usize - 1].class))
                .collect::<Vec<_>>()
        );
        let prim = props.iter().filter(|p| matches!(p.source, ProposalSource::Prim { .. })).count();
        eprintln!("  {prim} of {} from randomised Prim's", props.len());
        frames.push((props.len(), ms));
        ious.extend(best.iter().map(|b| b.2));
    }
    (frames, ious)
}

fn recall(ious: &[f64], t: f64) -> f64 {
    ious.iter().filter(|&&b| b >= t).count() as f64 / ious.len().max(1) as f64
}

#[test]
fn synthetic_frames_give_every_large_object_a_proposal() {
    let (frames, ious) = run_seeds(9200..9204);
    let (r5, r7) = (recall(&ious, 0.5), recall(&ious, 0.7));
    eprintln!("{} objects: recall@0.5 {r5:.3}, recall@0.7 {r7:.3}", ious.len());
    assert!(frames.iter().all(|f| (10..=200).contains(&f.0)), "{frames:?}");
    assert!(r5 >= 0.8, "recall@0.5 {r5:.3} over {} objects", ious.len());
}

/// The figures of BENCHMARKS.md: seeds 9100–9119 (used nowhere else).
#[test]
#[ignore = "figures for BENCHMARKS.md: cargo test -p parse3d-scene --lib proposal_figures -- --ignored --nocapture"]
fn proposal_figures() {
    let seeds = std::env::var("PARSE3D_PROPOSAL_SEEDS").ok().and_then(|v| {
        let (a, b) = v.split_once("..")?;
        Some(a.parse().ok()?..b.parse().ok()?)
    });
    let (frames, ious) = run_seeds(seeds.unwrap_or(9100..9120));
    let n = frames.len() as f64;
    let mean_count = frames.iter().map(|f| f.0 as f64).sum::<f64>() / n;
    let mean_ms = frames.iter().map(|f| f.1).sum::<f64>() / n;
    let max_ms = frames.iter().map(|f| f.1).fold(0.0, f64::max);
    eprintln!(
        "{} frames, {} objects with 300+ px: recall@0.5 {:.3}, recall@0.7 {:.3}; proposals per frame mean {mean_count:.1} \
         (min {}, max {}); time mean {mean_ms:.0} ms, max {max_ms:.0} ms",
        frames.len(),
        ious.len(),
        recall(&ious, 0.5),
        recall(&ious, 0.7),
        frames.iter().map(|f| f.0).min().unwrap_or(0),
        frames.iter().map(|f| f.0).max().unwrap_or(0),
    );
}

#[test]
fn an_empty_room_gives_few_proposals() {
    let params = SynthSceneParams { objects: [0, 0], min_visible: 0, ..Default::default() };
    for seed in [9210, 9211] {
        let (_, f) = synthetic(seed, &params);
        let props = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams::default()).unwrap();
        eprintln!(
            "empty room {seed}: {} proposals {:?}",
            props.len(),
            props.iter().map(|p| p.pixel_count()).collect::<Vec<_>>()
        );
        assert!(props.len() <= 5, "seed {seed}: {} proposals in an empty room", props.len());
    }
}

#[test]
fn proposals_are_deterministic_for_a_seed_and_masks_match_pixels() {
    let (_, f) = synthetic(9205, &SynthSceneParams::default());
    let p = ProposalParams::default();
    let a = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &p).unwrap();
    let b = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &p).unwrap();
    assert!(a == b, "the same seed gives the same proposals");
    let c = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams { seed: 7, ..p }).unwrap();
    assert!(a != c, "another seed changes the randomised merging");
    let (w, h) = (f.depth.width(), f.depth.height());
    for (k, r) in a.iter().enumerate() {
        assert_eq!(r.id, k);
        assert!(r.pixel_count() >= p.min_pixels);
        let mask = r.mask(w, h);
        assert_eq!(mask.data().iter().filter(|&&m| m).count(), r.pixel_count());
        for &px in &r.pixels {
            let (x, y) = (px as usize % w, px as usize / w);
            assert!((r.bbox[0]..=r.bbox[2]).contains(&x) && (r.bbox[1]..=r.bbox[3]).contains(&y));
        }
        for q in &a[..k] {
            assert!(r.iou(q) < p.max_iou, "proposals {k} and {} overlap by {}", q.id, r.iou(q));
        }
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let (_, f) = synthetic(
        9205,
        &SynthSceneParams {
            width: 160,
            height: 120,
            focal_px: [131.0, 132.0],
            min_visible_pixels: 40,
            ..Default::default()
        },
    );
    let p = ProposalParams::default();
    let run = |d: &Image<f32>, c: &Image<u8>, p: &ProposalParams| propose_regions(d, c, &f.view, &f.layout, p);
    run(&f.depth, &f.color, &p).unwrap();
    let small = Image::<u8>::new(80, 60, 3);
    assert!(matches!(run(&f.depth, &small, &p), Err(SceneError::ImageSize { .. })));
    let grey = Image::<u8>::new(160, 120, 1);
    assert!(matches!(run(&f.depth, &grey, &p), Err(SceneError::ImageSize { .. })));
    assert!(matches!(run(&Image::new(80, 60, 1), &f.color, &p), Err(SceneError::ImageSize { .. })));
    assert!(matches!(run(&Image::new(160, 120, 1), &f.color, &p), Err(SceneError::NoDepth { .. })));
    let mut nan = f.depth.clone();
    nan.data_mut()[100] = f32::NAN;
    assert!(matches!(run(&nan, &f.color, &p), Err(SceneError::Core(_))));
    for bad in [
        ProposalParams { max_iou: 1.5, ..p },
        ProposalParams { band_sigmas: f64::NAN, ..p },
        ProposalParams { cue_weights: [[0.0; 3], [1.0; 3], [1.0; 3]], ..p },
        ProposalParams { max_proposals: 0, ..p },
    ] {
        assert!(matches!(run(&f.depth, &f.color, &bad), Err(SceneError::Core(_))), "{bad:?}");
    }
}

/// The real frames: name, depth, colour, intrinsics.
pub(crate) fn real_frames(dir: &Path) -> Vec<(String, Image<f32>, Image<u8>, Pinhole)> {
    let mut out = Vec::new();
    let mut add = |name: &str, depth: &str, color: &str, enc: DepthEncoding, cam: Pinhole| {
        let d = read_depth(&dir.join(depth), enc).unwrap();
        let c = read_color(&dir.join(color)).unwrap();
        out.push((name.to_string(), d, c, cam));
    };
    add("nyu", "nyu/NYU_depth.pgm", "nyu/NYU_color.ppm", DepthEncoding::NyuDisparity, intrinsics::NYU_DEPTH);
    add("sun", "sun/SUN_depth.png", "sun/SUN_color.jpg", DepthEncoding::SunRgbd, intrinsics::PRIMESENSE_640X480);
    add("tum", "tum/TUM_depth.png", "tum/TUM_color.png", DepthEncoding::Tum, intrinsics::PRIMESENSE_640X480);
    for k in 0..5 {
        let (d, c) = (format!("redwood_livingroom1/depth/{k:05}.png"), format!("redwood_livingroom1/color/{k:05}.jpg"));
        add(&format!("redwood {k}"), &d, &c, DepthEncoding::Millimetres, intrinsics::PRIMESENSE_640X480);
    }
    out
}

#[test]
fn real_frames_give_proposals() {
    let Some(dir) = shared_data("rgbd") else { return };
    let mut failures = Vec::new();
    for (name, depth, color, cam) in real_frames(&dir) {
        let f = prepare(depth, color, cam).unwrap();
        let t0 = Instant::now();
        let props = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams::default());
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        match props {
            Ok(p) => {
                eprintln!("{name}: {} proposals in {ms:.0} ms", p.len());
                if p.is_empty() {
                    failures.push(format!("{name}: no proposal"));
                }
            }
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Writes the overlay of one synthetic and one real frame to `$PARSE3D_PROPOSAL_PICTURES` (when set).
#[test]
fn overlay_pictures() {
    let Some(out) = std::env::var_os("PARSE3D_PROPOSAL_PICTURES") else { return };
    let out = Path::new(&out);
    let (_, f) = synthetic(9100, &SynthSceneParams::default());
    let props = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams::default()).unwrap();
    parse3d_core::image::save_png(&overlay::overlay(&f.color, &props, 30), &out.join("synthetic_9100.png")).unwrap();
    let Some(dir) = shared_data("rgbd") else { return };
    for (name, depth, color, cam) in real_frames(&dir).into_iter().take(3) {
        let f = prepare(depth, color, cam).unwrap();
        let props = propose_regions(&f.depth, &f.color, &f.view, &f.layout, &ProposalParams::default()).unwrap();
        parse3d_core::image::save_png(&overlay::overlay(&f.color, &props, 30), &out.join(format!("{name}.png")))
            .unwrap();
    }
}
