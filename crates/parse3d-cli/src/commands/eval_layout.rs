//! `parse3d eval-layout PRED GT`: the field's layout metrics of predicted
//! corner files against ground truth (files or folders matched by stem, or the
//! output folders of `parse3d layout`; see `parse3d_layout::metrics::files`).

use std::path::{Path, PathBuf};

use anyhow::bail;
use indicatif::{ProgressBar, ProgressStyle};
use parse3d_layout::metrics::MetricsSummary;
use parse3d_layout::metrics::files::{ResultFrame, evaluate_files, pair_results};
use parse3d_layout::metrics::report::{MetricsReport, ReportScores, SummaryReport};
use rayon::prelude::*;
use serde_json::json;

use crate::exit::{input_error, pairs_outcome};

/// Arguments of `parse3d eval-layout`.
#[derive(clap::Args)]
pub struct Args {
    /// Predicted corners: a label_cor .txt or layout .json file (HorizonNet `uv`, PanoAnnotator, parse3d), a folder
    /// of them, or the output of `parse3d layout`: its folder DIR (DIR/<stem>/ per image) or one DIR/<stem>.
    pub pred: PathBuf,
    /// Ground-truth corners, in the same forms; folders are matched by file name up to the first '.'
    /// (so pano_x.panoannotator.json matches pano_x.txt).
    pub gt: PathBuf,
    /// The frame the ground truth was labelled in, for `parse3d layout` output folders: level (the input
    /// panorama levelled, yaw kept: scores layout_level.json) or aligned (labels made on aligned.png: scores
    /// layout.json).
    #[arg(long, value_enum, default_value_t = GtFrame::Level)]
    pub gt_frame: GtFrame,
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

/// The frame of `--gt-frame`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum GtFrame {
    /// The input panorama levelled, its yaw kept (`layout_level.json`).
    Level,
    /// The frame of `aligned.png` (`layout.json`).
    Aligned,
}

impl From<GtFrame> for ResultFrame {
    fn from(f: GtFrame) -> Self {
        match f {
            GtFrame::Level => Self::Level,
            GtFrame::Aligned => Self::Aligned,
        }
    }
}

fn line(name: &str, s: &ReportScores) -> String {
    let ce = s.corner_error_pct.map_or_else(|| "    n/a".to_string(), |c| format!("{c:7.3}"));
    format!(
        "{name:<40} {:7.2} {:7.2} {ce} {:7.3} {:7.4} {:7.4}",
        s.iou3d_pct, s.iou2d_pct, s.pixel_error_pct, s.rmse_m, s.delta1
    )
}

/// Runs `parse3d eval-layout`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let pairing = pair_results(&args.pred, &args.gt, args.gt_frame.into())?;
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
            // One pair's error is the command's own, printed once by main.
            Err(e) if results.len() == 1 => bail!("{}", input_error(Path::new(name.as_str()), e)),
            Err(e) => {
                failures += 1;
                eprintln!("parse3d: error: {}", input_error(Path::new(name.as_str()), e));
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
                let mut v = serde_json::to_value(MetricsReport::from(m))?;
                v["name"] = json!(name);
                Ok(v)
            })
            .collect::<serde_json::Result<_>>()?;
        let out = json!({
            "mean": mean.as_ref().map(SummaryReport::from),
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
            println!("{}", line(name, &MetricsReport::from(m).scores));
        }
        if let Some(s) = &mean {
            let label = format!("mean ({} files)", s.count);
            println!("{}", line(&label, &SummaryReport::from(s).scores));
        }
    }
    pairs_outcome(results.len(), failures)
}
