//! `parse3d eval-cloud PRED GT --protocol pixel2mesh|pix3d`: the point metrics of single-view object
//! reconstruction (`parse3d_cloud::eval`) of one prediction, or of two folders paired by file stem.

use std::path::{Path, PathBuf};

use anyhow::bail;
use parse3d_cloud::eval::files::{CLOUD_EXTENSIONS, load_eval_cloud, pair_by_key};
use parse3d_cloud::eval::{CloudScores, Protocol, evaluate};
use serde_json::json;

use crate::exit::{input_error, one_line, pairs_outcome};

/// Arguments of `parse3d eval-cloud`.
#[derive(clap::Args)]
pub struct Args {
    /// The predicted cloud or mesh (.ply, .obj, .off, .glb, .xyz, .txt, .pts; a mesh is Poisson-disk sampled), or a
    /// folder of them.
    pub pred: PathBuf,
    /// The ground truth, in the same forms; folders are matched by file name up to the first '.'.
    pub gt: PathBuf,
    /// pixel2mesh: viewer-centred, 2466 points, squared Chamfer; pix3d (3D-LMNet's): 1024 points, unit box,
    /// translation-only ICP, Euclidean Chamfer. Both: exact EMD, the mean matched distance.
    #[arg(long, value_parser = str::parse::<Protocol>)]
    pub protocol: Protocol,
    /// Seed of the mesh sampling and the resampling to the protocol's point count.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object {"protocol", "files": [...], "mean": {...}} instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn score(pred: &Path, gt: &Path, args: &Args) -> anyhow::Result<CloudScores> {
    let n = args.protocol.points();
    let p = load_eval_cloud(pred, n, args.seed)?;
    let g = load_eval_cloud(gt, n, args.seed)?;
    Ok(evaluate(&p, &g, args.protocol, args.seed)?)
}

/// The mean of the scores' four distances, `[chamfer, pred_to_gt, gt_to_pred, emd]`.
fn mean(scores: &[(String, CloudScores)]) -> Option<[f64; 4]> {
    if scores.is_empty() {
        return None;
    }
    let n = scores.len() as f64;
    let mut m = [0.0; 4];
    for (_, s) in scores {
        for (acc, v) in m.iter_mut().zip([s.chamfer, s.pred_to_gt, s.gt_to_pred, s.emd]) {
            *acc += v / n;
        }
    }
    Some(m)
}

fn row(v: [f64; 4]) -> serde_json::Value {
    json!({"chamfer": v[0], "pred_to_gt": v[1], "gt_to_pred": v[2], "emd": v[3]})
}

/// Runs `parse3d eval-cloud`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let pairing = pair_by_key(&args.pred, &args.gt, &CLOUD_EXTENSIONS)?;
    if pairing.pairs.is_empty() {
        bail!("{} and {}: no prediction matches a ground-truth file by name", args.pred.display(), args.gt.display());
    }
    let single = pairing.pairs.len() == 1;
    let mut scored = Vec::with_capacity(pairing.pairs.len());
    for (name, p, g) in &pairing.pairs {
        match score(p, g, &args) {
            Ok(s) => scored.push((name.clone(), s)),
            Err(e) if single => bail!("{}", input_error(p, &one_line(&e))),
            Err(e) => eprintln!("parse3d: error: {}", input_error(p, &one_line(&e))),
        }
    }
    for k in &pairing.missing_predictions {
        eprintln!("parse3d: {k}: no prediction for this ground-truth file");
    }
    let protocol = args.protocol;
    let convention = if protocol.squared_chamfer() {
        "squared: mean squared nearest distance pred->gt plus gt->pred"
    } else {
        "euclidean: mean nearest distance pred->gt plus gt->pred"
    };
    let mean = mean(&scored);
    if args.json {
        let files: Vec<_> = scored
            .iter()
            .map(|(name, s)| {
                let mut v = row([s.chamfer, s.pred_to_gt, s.gt_to_pred, s.emd]);
                v["name"] = json!(name);
                v["icp_translation"] = json!(s.icp_translation);
                v
            })
            .collect();
        let out = json!({
            "protocol": protocol.name(),
            "points": protocol.points(),
            "chamfer_convention": convention,
            "emd_convention": "mean Euclidean distance of the optimal one-to-one matching",
            "files": files,
            "mean": mean.map(row),
            "failed": pairing.pairs.len() - scored.len(),
            "missing_predictions": pairing.missing_predictions,
        });
        println!("{out}");
    } else {
        println!(
            "protocol {} ({} points); chamfer {convention}; emd mean matched distance",
            protocol.name(),
            protocol.points()
        );
        println!("{:<40} {:>12} {:>12} {:>12} {:>12}", "file", "chamfer", "pred->gt", "gt->pred", "emd");
        let line = |name: &str, v: [f64; 4]| {
            println!("{name:<40} {:12.6e} {:12.6e} {:12.6e} {:12.6e}", v[0], v[1], v[2], v[3]);
        };
        for (name, s) in &scored {
            line(name, [s.chamfer, s.pred_to_gt, s.gt_to_pred, s.emd]);
        }
        if let (Some(m), false) = (mean, single) {
            line(&format!("mean ({} files)", scored.len()), m);
        }
    }
    pairs_outcome(pairing.pairs.len(), pairing.pairs.len() - scored.len())
}
