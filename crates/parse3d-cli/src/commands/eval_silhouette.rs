//! `parse3d eval-silhouette PRED GT --visible VISIBLE`: silhouette IoU on the full, visible and occluded parts
//! (`parse3d_cloud::eval::silhouette`) of one mask, or of folders of masks paired by file stem.

use std::path::{Path, PathBuf};

use anyhow::bail;
use parse3d_cloud::eval::files::{file_key, keyed_files, pair_by_key};
use parse3d_cloud::eval::silhouette::{MASK_THRESHOLD, SilhouetteIou, read_mask, silhouette_iou};
use serde_json::json;

use crate::exit::{input_error, one_line, pairs_outcome};

/// Arguments of `parse3d eval-silhouette`.
#[derive(clap::Args)]
pub struct Args {
    /// The predicted silhouette: a grayscale PNG (binary or probabilities; inside at >= 0.5), or a folder of them.
    pub pred: PathBuf,
    /// The ground-truth (complete) silhouette, in the same forms; folders are matched by name up to the first '.'.
    pub gt: PathBuf,
    /// The visible mask the prediction was made from (a PNG, or a folder matched by name as GT).
    #[arg(long)]
    pub visible: PathBuf,
    /// Print one JSON object {"files": [...], "mean": {...}} instead of a table (IoUs as fractions; null where
    /// undefined).
    #[arg(long)]
    pub json: bool,
}

fn score(pred: &Path, gt: &Path, visible: &Path) -> anyhow::Result<SilhouetteIou> {
    Ok(silhouette_iou(&read_mask(pred)?, &read_mask(gt)?, &read_mask(visible)?)?)
}

/// The mean of each column over the files where it is defined.
fn mean(scores: &[(String, SilhouetteIou)]) -> [Option<f64>; 3] {
    let avg = |vals: Vec<f64>| (!vals.is_empty()).then(|| vals.iter().sum::<f64>() / vals.len() as f64);
    [
        avg(scores.iter().map(|(_, s)| s.full).collect()),
        avg(scores.iter().filter_map(|(_, s)| s.visible).collect()),
        avg(scores.iter().filter_map(|(_, s)| s.occluded).collect()),
    ]
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| format!("{:>9}", "n/a"), |v| format!("{:9.2}", 100.0 * v))
}

/// Runs `parse3d eval-silhouette`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let pairing = pair_by_key(&args.pred, &args.gt, &["png"])?;
    let visible = if args.visible.is_dir() { Some(keyed_files(&args.visible, &["png"])?) } else { None };
    let single = pairing.pairs.len() == 1;
    let mut scored = Vec::with_capacity(pairing.pairs.len());
    for (name, p, g) in &pairing.pairs {
        let v = match &visible {
            Some(map) => match map.get(name) {
                Some(v) => v.clone(),
                None if single => bail!("{}: no visible mask named {name} in it", args.visible.display()),
                None => {
                    eprintln!("parse3d: error: {name}: no visible mask in {}", args.visible.display());
                    continue;
                }
            },
            None => args.visible.clone(),
        };
        match score(p, g, &v) {
            Ok(s) => scored.push((file_key(g), s)),
            Err(e) if single => bail!("{}", input_error(p, &one_line(&e))),
            Err(e) => eprintln!("parse3d: error: {}", input_error(p, &one_line(&e))),
        }
    }
    for k in &pairing.missing_predictions {
        eprintln!("parse3d: {k}: no prediction for this ground-truth mask");
    }
    if pairing.pairs.is_empty() {
        bail!("{} and {}: no prediction matches a ground-truth mask by name", args.pred.display(), args.gt.display());
    }
    let m = mean(&scored);
    if args.json {
        let files: Vec<_> = scored
            .iter()
            .map(|(name, s)| json!({"name": name, "full": s.full, "visible": s.visible, "occluded": s.occluded}))
            .collect();
        let out = json!({
            "threshold": MASK_THRESHOLD,
            "files": files,
            "mean": {"full": m[0], "visible": m[1], "occluded": m[2]},
            "failed": pairing.pairs.len() - scored.len(),
            "missing_predictions": pairing.missing_predictions,
        });
        println!("{out}");
    } else {
        println!("{:<40} {:>9} {:>9} {:>9}", "file (IoU %)", "full", "visible", "occluded");
        for (name, s) in &scored {
            println!("{name:<40} {} {} {}", pct(Some(s.full)), pct(s.visible), pct(s.occluded));
        }
        if !single && !scored.is_empty() {
            println!("{:<40} {} {} {}", format!("mean ({} files)", scored.len()), pct(m[0]), pct(m[1]), pct(m[2]));
        }
    }
    pairs_outcome(pairing.pairs.len(), pairing.pairs.len() - scored.len())
}
