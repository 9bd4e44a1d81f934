//! `parse3d layout`: room layouts from panoramas with a layout network, one
//! output folder per image.

use std::path::PathBuf;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use parse3d_infer::contract::{Activation, ContractKind, Overrides, parse_output_map};
use parse3d_infer::pipeline::{self, PipelineOptions};
use parse3d_infer::{SessionOptions, output};
use parse3d_layout::fit::FitMode;

/// How to load a model and bind it to a contract (shared with `inspect`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ModelArgs {
    /// The model's contract (layout-1d, layout-2d, layout-perspective);
    /// default: the model's `parse3d.contract` metadata, else the only
    /// contract its inputs and outputs fit.
    #[arg(long)]
    pub contract: Option<String>,
    /// The name of the model's image input (default: metadata, else its only input).
    #[arg(long, value_name = "NAME")]
    pub input_name: Option<String>,
    /// Output names by role, e.g. `boundary=bon,corner=cor` (default:
    /// metadata, else names like the roles, else by shape).
    #[arg(long, value_name = "ROLE=NAME,...")]
    pub outputs: Option<String>,
    /// The model's heat-map outputs are logits (parse3d applies a sigmoid).
    #[arg(long, conflicts_with = "probabilities")]
    pub logits: bool,
    /// The model's heat-map outputs are probabilities in [0, 1].
    #[arg(long)]
    pub probabilities: bool,
    /// Intra-op threads per ONNX Runtime session (default: cores / workers).
    #[arg(long)]
    pub threads: Option<usize>,
}

impl ModelArgs {
    /// The contract overrides these flags give.
    pub fn overrides(&self) -> anyhow::Result<Overrides> {
        Ok(Overrides {
            contract: self.contract.as_deref().map(ContractKind::parse).transpose()?,
            input: self.input_name.clone(),
            outputs: match &self.outputs {
                Some(t) => parse_output_map("--outputs", t)?,
                None => Default::default(),
            },
            activation: if self.logits {
                Some(Activation::Logits)
            } else if self.probabilities {
                Some(Activation::Probabilities)
            } else {
                None
            },
        })
    }

    /// The session options these flags give.
    pub fn session(&self) -> SessionOptions {
        SessionOptions { threads: self.threads, ..SessionOptions::default() }
    }
}

/// Arguments of `parse3d layout`.
#[derive(clap::Args)]
pub struct Args {
    /// Panoramas (PNG or JPEG, width = 2 x height), folders of them, or patterns like `dir/*.jpg`.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Output folder; each image gets DIR/<stem>/.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The ONNX model (default: the bundled assets/models/layout-1d.onnx, when shipped).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// How to bind the model to its contract.
    #[command(flatten)]
    pub model_args: ModelArgs,
    /// Camera height above the floor in metres (sets the metric scale).
    #[arg(long, default_value_t = 1.6)]
    pub camera_height: f64,
    /// Room shape: auto, cuboid or general.
    #[arg(long, default_value = "auto")]
    pub mode: String,
    /// Skip the Manhattan alignment (the panoramas are already aligned).
    #[arg(long)]
    pub no_align: bool,
    /// Also write the network outputs as .npy files.
    #[arg(long)]
    pub save_raw: bool,
    /// Also run on the mirrored panorama and average (about twice the inference time).
    #[arg(long)]
    pub flip_tta: bool,
    /// Parallel workers, each with its own session (default: min(images, cores)).
    #[arg(long)]
    pub workers: Option<usize>,
}

/// Runs `parse3d layout`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let overrides = args.model_args.overrides()?;
    let model = match &args.model {
        Some(p) => p.clone(),
        None => pipeline::bundled_model()?,
    };
    let inputs = pipeline::collect_inputs(&args.images)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create the output folder", args.output.display()))?;
    output::check_writable(&args.output)?;
    let options = PipelineOptions { align: !args.no_align, flip_tta: args.flip_tta, ..PipelineOptions::default() }
        .with_room(args.camera_height, args.mode.parse::<FitMode>()?)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = args.workers.unwrap_or(cores).clamp(1, inputs.len().max(1));
    let threads = args.model_args.threads.or(Some((cores / workers).max(1)));

    let bar = ProgressBar::new(inputs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let out_dir = args.output.clone();
    let save_raw = args.save_raw;
    let write = |name: &str, input: &std::path::Path, r: &pipeline::PanoResult| {
        output::write_result(&out_dir.join(name), input, r, save_raw)
    };
    let progress = |o: &pipeline::FileOutcome| {
        if let Err(e) = &o.result {
            bar.suspend(|| eprintln!("parse3d: {}: {e}", o.input.display()));
        }
        bar.set_message(o.name.clone());
        bar.inc(1);
    };
    let outcomes = pipeline::run_batch(&model, &overrides, &inputs, &options, workers, threads, &write, &progress)?;
    bar.finish_and_clear();
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    eprintln!(
        "parse3d: {} of {} images done, written to {}",
        outcomes.len() - failed,
        outcomes.len(),
        out_dir.display()
    );
    if failed > 0 {
        bail!("{failed} of {} images failed (see the messages above)", outcomes.len());
    }
    Ok(())
}
