//! `parse3d eval-layout PRED GT`: the field's layout metrics of predicted
//! corner files against ground truth (files or folders matched by stem; see
//! `parse3d_layout::metrics::files`).

use std::path::PathBuf;

use anyhow::bail;
use indicatif::{ProgressBar, ProgressStyle};
use parse3d_layout::LayoutMetrics;
use parse3d_layout::metrics::MetricsSummary;
use parse3d_layout::metrics::files::{evaluate_files, pair_files};
use rayon::prelude::*;
use serde_json::json;

/// Arguments of `parse3d eval-layout`.
#[derive(clap::Args)]
pub struct Args {
    /// Predicted corners: a label_cor .txt or layout .json file (HorizonNet `uv`, PanoAnnotator, parse3d), or a folder of them.
    pub pred: PathBuf,
    /// Ground-truth corners, in the same forms; folders are matched by file name up to the first '.'
    /// (so pano_x.panoannotator.json matches pano_x.txt).
    pub gt: PathBuf,
    /// Print one JSON object {"mean": {...}, "files": [...]} instead of text (IoUs and errors in percent).
    #[arg(long)]
    pub json: bool,
    /// Panorama width the corners refer to, pixels.
    #[arg(long, default_value_t = 1024)]
    pub width: usize,
    /// Panorama height the corners refer to, pixels.
    #[arg(long, default_value_t = 512)]
    pub height: usize,
}

/// Percent of a fraction, rounded for printing.
fn pct(v: f64) -> f64 {
    100.0 * v
}

fn metrics_json(m: &LayoutMetrics) -> serde_json::Value {
    json!({
        "iou3d": pct(m.iou3d),
        "iou2d": pct(m.iou2d),
        "corner_error": m.corner_error.map(pct),
        "pixel_error": pct(m.pixel_error),
        "rmse": m.rmse_m,
        "delta1": m.delta1,
        "gt_self_intersecting": m.gt_self_intersecting,
        "pred_self_intersecting": m.pred_self_intersecting,
    })
}

fn summary_json(s: &MetricsSummary) -> serde_json::Value {
    json!({
        "iou3d": pct(s.iou3d),
        "iou2d": pct(s.iou2d),
        "corner_error": s.corner_error.map(pct),
        "pixel_error": pct(s.pixel_error),
        "rmse": s.rmse_m,
        "delta1": s.delta1,
        "count": s.count,
        "skipped_invalid_gt": s.skipped_invalid_gt,
    })
}

fn line(name: &str, iou3d: f64, iou2d: f64, ce: Option<f64>, pe: f64, rmse: f64, d1: f64) -> String {
    let ce = ce.map_or_else(|| "    n/a".to_string(), |c| format!("{:7.3}", pct(c)));
    format!("{name:<40} {:7.2} {:7.2} {ce} {:7.3} {:7.4} {:7.4}", pct(iou3d), pct(iou2d), pct(pe), rmse, d1)
}

/// Runs `parse3d eval-layout`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let pairing = pair_files(&args.pred, &args.gt)?;
    if pairing.pairs.is_empty() {
        bail!("{} and {}: no prediction matches a ground-truth file by name", args.pred.display(), args.gt.display());
    }
    let bar = if args.pred.is_dir() { ProgressBar::new(pairing.pairs.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results: Vec<_> = pairing
        .pairs
        .par_iter()
        .map(|(name, p, g)| {
            let r = evaluate_files(p, g, args.width, args.height);
            bar.inc(1);
            (name, r)
        })
        .collect();
    bar.finish_and_clear();

    let mut ok = Vec::with_capacity(results.len());
    let mut files = Vec::with_capacity(results.len());
    let mut failures = 0usize;
    for (name, r) in &results {
        match r {
            Ok(m) => {
                ok.push(*m);
                files.push((name.as_str(), *m));
            }
            Err(e) => {
                failures += 1;
                eprintln!("parse3d: {name}: {e}");
            }
        }
    }
    for k in &pairing.missing_predictions {
        eprintln!("parse3d: {k}: no prediction for this ground-truth file");
    }
    for m in files.iter().filter(|(_, m)| m.gt_self_intersecting) {
        eprintln!("parse3d: {}: the ground-truth floor polygon crosses itself; left out of the mean", m.0);
    }
    let mean = MetricsSummary::mean(&ok);
    if args.json {
        let files_json: Vec<_> = files
            .iter()
            .map(|(name, m)| {
                let mut v = metrics_json(m);
                v["name"] = json!(name);
                v
            })
            .collect();
        let out = json!({
            "mean": mean.as_ref().map(summary_json),
            "files": files_json,
            "failed": failures,
            "missing_predictions": pairing.missing_predictions,
        });
        println!("{out}");
    } else {
        println!(
            "{:<40} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
            "file", "3DIoU%", "2DIoU%", "CE%", "PE%", "RMSE", "delta1"
        );
        for (name, m) in &files {
            println!("{}", line(name, m.iou3d, m.iou2d, m.corner_error, m.pixel_error, m.rmse_m, m.delta1));
        }
        if let Some(s) = &mean {
            let label = format!("mean ({} files)", s.count);
            println!("{}", line(&label, s.iou3d, s.iou2d, s.corner_error, s.pixel_error, s.rmse_m, s.delta1));
        }
    }
    if failures > 0 {
        bail!("{failures} of {} pairs could not be evaluated", results.len());
    }
    Ok(())
}
