//! `parse3d eval-scene PRED GT`: the seed's scene measures of a predicted
//! `scene.json` against a ground-truth scene folder, or of a folder of
//! predictions against a folder of ground-truth scenes (see
//! `parse3d_scene::eval`), optionally with the bbox baseline's row.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use parse3d_core::image::load_gray16;
use parse3d_scene::eval::{BboxParams, EvalParams, Evaluator, SceneDescription, SceneMetrics, bbox_baseline};
use parse3d_scene::render::PinholeView;
use parse3d_scene::rgbd::{DepthEncoding, read_depth};
use serde_json::{Value, json};

use crate::exit::{PartialFailure, input_error, one_line};

/// Arguments of `parse3d eval-scene`.
#[derive(clap::Args)]
pub struct Args {
    /// The prediction: a scene.json or a folder holding one; with a GT folder of scenes, a folder of
    /// <name>/scene.json (or <name>.json) named as the GT scenes.
    pub pred: PathBuf,
    /// The ground truth: a scene folder (scene.json, camera.json, depth.png, instances.png, as
    /// `parse3d synth-scene` writes) or a folder of them (GT_DIR/<name>/).
    pub gt: PathBuf,
    /// Print one JSON object {"scenes": [...], "mean": {...}} instead of a table (NaN as null).
    #[arg(long)]
    pub json: bool,
    /// Also score the seed's baseline: `bbox`, boxes fitted to the GT regions (instances.png).
    #[arg(long, value_parser = ["bbox"])]
    pub baseline: Option<String>,
    /// Voxel side, metres.
    #[arg(long, default_value_t = 0.03)]
    pub voxel: f64,
}

/// The scores of one scene: the prediction's and the baseline's.
struct Scored {
    name: String,
    pred: SceneMetrics,
    bbox: Option<SceneMetrics>,
}

/// A GT scene folder's camera, observed depth (when present) and scene.
fn read_gt(dir: &Path) -> anyhow::Result<(SceneDescription, PinholeView, Option<parse3d_core::Image<f32>>)> {
    let scene = SceneDescription::read(dir)?;
    let view = PinholeView::read_json(&dir.join("camera.json"))?;
    let depth_path = dir.join("depth.png");
    let depth = if depth_path.is_file() { Some(read_depth(&depth_path, DepthEncoding::Millimetres)?) } else { None };
    Ok((scene, view, depth))
}

fn score(pred: &Path, gt_dir: &Path, args: &Args, params: &EvalParams) -> anyhow::Result<Scored> {
    let (gt, view, depth) = read_gt(gt_dir)?;
    let pred_scene = SceneDescription::read(pred)?;
    let eval = Evaluator::new(&gt, &view, depth.as_ref(), params)?;
    let pred = eval.evaluate(&pred_scene).with_context(|| format!("prediction {}", pred.display()))?;
    let bbox = match args.baseline.as_deref() {
        Some(_) => {
            let instances = load_gray16(&gt_dir.join("instances.png"))?;
            let Some(depth) = &depth else {
                bail!("{}: the bbox baseline needs the observed depth.png", gt_dir.display());
            };
            let boxes = bbox_baseline(&gt, &instances, depth, &view, &BboxParams::default())?;
            Some(eval.evaluate(&boxes)?)
        }
        None => None,
    };
    let name = gt_dir.file_name().map_or_else(|| gt_dir.display().to_string(), |n| n.to_string_lossy().into_owned());
    Ok(Scored { name, pred, bbox })
}

/// The (name, prediction, GT folder) pairs of a folder of GT scenes.
fn pairs(pred: &Path, gt: &Path) -> anyhow::Result<Vec<(PathBuf, PathBuf)>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(gt)
        .with_context(|| format!("reading {}", gt.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("scene.json").is_file())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        bail!("{}: expected a scene folder (scene.json) or a folder of scene folders, found neither", gt.display());
    }
    let mut out = Vec::new();
    for d in dirs {
        let name = d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let candidates = [pred.join(&name).join("scene.json"), pred.join(format!("{name}.json"))];
        match candidates.into_iter().find(|c| c.is_file()) {
            Some(p) => out.push((p, d)),
            None => eprintln!("parse3d: {name}: no prediction in {}; left out", pred.display()),
        }
    }
    Ok(out)
}

fn cell(v: f64) -> String {
    if v.is_nan() { format!("{:>9}", "n/a") } else { format!("{v:9.4}") }
}

fn table(title: &str, pred: &SceneMetrics, bbox: Option<&SceneMetrics>) {
    println!("{title}");
    println!(
        "{:<34} {:>9}{}",
        "measure",
        "pred",
        if bbox.is_some() { format!(" {:>9}", "bbox") } else { String::new() }
    );
    let b = bbox.map(SceneMetrics::columns);
    for (i, (name, v)) in pred.columns().into_iter().enumerate() {
        let extra = b.as_ref().map_or_else(String::new, |b| format!(" {}", cell(b[i].1)));
        println!("{name:<34} {}{extra}", cell(v));
    }
    println!(
        "{:<34} {:>9}",
        "voxels scored (visible/occluded)",
        format!("{}/{}", pred.voxels_scored[0], pred.voxels_scored[1])
    );
}

fn scene_json(s: &Scored) -> anyhow::Result<Value> {
    let mut v = json!({"name": s.name, "pred": serde_json::to_value(s.pred)?});
    if let Some(b) = &s.bbox {
        v["bbox"] = serde_json::to_value(b)?;
    }
    Ok(v)
}

/// Runs `parse3d eval-scene`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let params = EvalParams { voxel_m: args.voxel, ..EvalParams::default() };
    params.validate()?;
    let single = args.gt.is_file() || args.gt.join("scene.json").is_file();
    let jobs = if single {
        let gt_dir = if args.gt.is_file() {
            args.gt.parent().map(Path::to_path_buf).unwrap_or_default()
        } else {
            args.gt.clone()
        };
        vec![(args.pred.clone(), gt_dir)]
    } else {
        pairs(&args.pred, &args.gt)?
    };
    let start = Instant::now();
    let mut scored = Vec::new();
    for (pred, gt) in &jobs {
        match score(pred, gt, &args, &params) {
            Ok(s) => scored.push(s),
            Err(e) if !single => eprintln!("parse3d: error: {}", input_error(gt, &one_line(&e))),
            Err(e) => return Err(e),
        }
    }
    if scored.is_empty() {
        bail!("{}: no scene could be scored", args.gt.display());
    }
    let per_scene_s = start.elapsed().as_secs_f64() / scored.len() as f64;
    let preds: Vec<SceneMetrics> = scored.iter().map(|s| s.pred).collect();
    let bboxes: Vec<SceneMetrics> = scored.iter().filter_map(|s| s.bbox).collect();
    let (mean_pred, mean_bbox) = (SceneMetrics::mean(&preds), SceneMetrics::mean(&bboxes));
    if args.json {
        let scenes = scored.iter().map(scene_json).collect::<anyhow::Result<Vec<_>>>()?;
        let mut mean = json!({"pred": serde_json::to_value(mean_pred)?});
        if let Some(b) = mean_bbox {
            mean["bbox"] = serde_json::to_value(b)?;
        }
        println!("{}", json!({"scenes": scenes, "mean": mean, "seconds_per_scene": per_scene_s}));
        return partial(scored.len(), jobs.len());
    }
    let title = if single { scored[0].name.clone() } else { format!("mean over {} scenes", scored.len()) };
    if let Some(m) = &mean_pred {
        table(&title, m, mean_bbox.as_ref());
    }
    println!("eval time: {per_scene_s:.2} s per scene");
    partial(scored.len(), jobs.len())
}

/// [`PartialFailure`] when fewer than all `jobs` scenes were scored.
fn partial(scored: usize, jobs: usize) -> anyhow::Result<()> {
    if scored < jobs {
        return Err(
            PartialFailure(format!("{} of {jobs} scenes could not be scored (see above)", jobs - scored)).into()
        );
    }
    Ok(())
}
