//! `parse3d layout`: room layouts from panoramas with a layout network, one
//! output folder per image, each written whole or not at all. A killed run
//! leaves only complete folders (and hidden leftovers, cleared by the next
//! run); `--skip-existing` finishes the rest. Ctrl-C stops after the images in
//! hand, with a summary.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use parse3d_core::DEFAULT_CAMERA_HEIGHT_M;
use parse3d_infer::pipeline::{self, PipelineOptions};
use parse3d_infer::{Overrides, SessionOptions, result_files};
use parse3d_layout::fit_overrides::FitOverrides;

use crate::batch::{Batch, FileOutcome, run_batch};
use crate::exit::{Interrupted, PartialFailure, input_error};
use crate::inputs::{collect_inputs, output_names, renamed_notes};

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
        let logits = if self.logits { Some(true) } else { self.probabilities.then_some(false) };
        let (contract, input, outputs) =
            (self.contract.as_deref(), self.input_name.as_deref(), self.outputs.as_deref());
        Ok(Overrides::from_options(contract, input, outputs, logits, "--outputs")?)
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
    #[arg(long = "camera-height", visible_alias = "camera-height-m", value_name = "CAMERA_HEIGHT")]
    #[arg(default_value_t = DEFAULT_CAMERA_HEIGHT_M)]
    pub camera_height_m: f64,
    /// Room shape: auto, cuboid or general.
    #[arg(long, default_value = "auto")]
    pub mode: String,
    /// Skip the Manhattan alignment (the panoramas are already aligned).
    #[arg(long)]
    pub no_align: bool,
    /// Also write the network outputs as .npy: DIR/<stem>/boundary.npy and corner.npy (checked, probabilities;
    /// `parse3d layout-fit --bon --cor` takes them as they are) and raw/<output>.npy (as the model returned them:
    /// logits, for `layout-fit --cor-logits`).
    #[arg(long)]
    pub save_raw: bool,
    /// Also run on the mirrored panorama and average (about twice the inference time).
    #[arg(long)]
    pub flip_tta: bool,
    /// Parallel workers, each with its own session (default: min(images, cores)).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Skip the images whose output folder exists already (folders are written whole, so one that exists is
    /// complete): reruns an interrupted batch without redoing what it finished.
    #[arg(long)]
    pub skip_existing: bool,
    /// Print one JSON object on stdout: per image its input, output folder, the level-frame room (walls, floor
    /// area, heights), the tilt and the stage times, or its error.
    #[arg(long)]
    pub json: bool,
}

/// The `--json` record of one image.
fn image_json(o: &FileOutcome, output: &std::path::Path) -> serde_json::Value {
    let mut v = serde_json::json!({"input": o.input.display().to_string(), "output": output.join(&o.name).display().to_string()});
    match &o.result {
        Ok(done) => {
            let t = &done.times;
            v["times_s"] = serde_json::json!({"align": t.align_s, "preprocess": t.preprocess_s, "inference": t.inference_s, "fit": t.fit_s});
            v["tilt_deg"] = serde_json::json!(done.tilt_deg);
            if let Some(l) = &done.level_layout {
                v["walls"] = l.wall_count().into();
                v["floor_area_m2"] = l.floor_area_m2().into();
                v["camera_height_m"] = l.camera_height_m.into();
                v["room_height_m"] = l.room_height_m().into();
            }
        }
        Err(e) => v["error"] = input_error(&o.input, e).into(),
    }
    v
}

/// Runs `parse3d layout`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let overrides = args.model_args.overrides()?;
    let model = match &args.model {
        Some(p) => pipeline::ModelSource::File(p.clone()),
        None => pipeline::bundled_model()?,
    };
    let inputs = collect_inputs(&args.images)?;
    let options = PipelineOptions { align: !args.no_align, flip_tta: args.flip_tta, ..PipelineOptions::default() }
        .with_room(&FitOverrides::parse(&args.mode, args.camera_height_m)?)?;
    let created = !args.output.exists();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create the output folder", args.output.display()))?;
    result_files::check_writable(&args.output)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = args.workers.unwrap_or(cores).clamp(1, inputs.len().max(1));
    let threads = args.model_args.threads.or(Some((cores / workers).max(1)));
    let names = output_names(&inputs);
    for note in renamed_notes(&inputs, &names, &args.output) {
        eprintln!("parse3d: {note}");
    }
    parse3d_core::io::remove_partial_dirs(&args.output);
    let total = inputs.len();
    let (inputs, names) = if args.skip_existing { not_done(inputs, names, &args.output) } else { (inputs, names) };
    let skipped = total - inputs.len();
    if inputs.is_empty() {
        eprintln!("parse3d: all {total} images were done already in {}", args.output.display());
        return Ok(());
    }
    // Ctrl-C asks the workers to stop after the images in hand; a second handler (none is set) cannot fail here.
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));

    let bar = ProgressBar::new(inputs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let single = inputs.len() == 1;
    let progress = |o: &FileOutcome| {
        // A single input's error is the command's own, printed once by main.
        if let (Err(e), false) = (&o.result, single) {
            bar.suspend(|| eprintln!("parse3d: error: {}", input_error(&o.input, e)));
        }
        bar.set_message(o.name.clone());
        bar.inc(1);
    };
    let batch = Batch {
        model: &model,
        overrides: &overrides,
        options: &options,
        workers,
        threads_per_worker: threads,
        output: &args.output,
        save_raw: args.save_raw,
        stop: &STOP,
    };
    let outcomes = run_batch(&batch, &inputs, &names, &progress);
    bar.finish_and_clear();
    let outcomes = match outcomes {
        Ok(o) => o,
        Err(e) => {
            remove_if_empty(&args.output, created);
            return Err(e.into());
        }
    };
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    let (n, out) = (outcomes.len(), args.output.display());
    // A Ctrl-C that came after the last image was in hand stopped nothing: the batch is complete.
    if STOP.load(Ordering::Relaxed) && n < inputs.len() {
        return Err(Interrupted(format!(
            "interrupted: {} of {total} images done ({skipped} were already there, {failed} failed), written to \
             {out}; rerun with --skip-existing to finish",
            skipped + n - failed
        ))
        .into());
    }
    if args.json {
        let images: Vec<_> = outcomes.iter().map(|o| image_json(o, &args.output)).collect();
        println!("{}", serde_json::json!({"images": images, "done": n - failed, "failed": failed}));
    }
    if failed == n {
        remove_if_empty(&args.output, created);
        if let [FileOutcome { input, result: Err(e), .. }] = outcomes.as_slice() {
            bail!("{}", input_error(input, e));
        }
        bail!("all {n} images failed (see above); nothing written");
    }
    if failed > 0 {
        let msg = format!("{failed} of {n} images failed (see above); the other {} written to {out}", n - failed);
        return Err(PartialFailure(msg).into());
    }
    if !args.json {
        let before = if skipped > 0 { format!(" ({skipped} more were already there)") } else { String::new() };
        eprintln!("parse3d: {n} of {n} images done{before}, written to {out}");
    }
    Ok(())
}

/// Set by Ctrl-C: the batch stops after the images in hand.
static STOP: AtomicBool = AtomicBool::new(false);

/// The inputs (with their output names) whose output folder under `output` does not exist yet.
fn not_done(inputs: Vec<PathBuf>, names: Vec<String>, output: &std::path::Path) -> (Vec<PathBuf>, Vec<String>) {
    inputs.into_iter().zip(names).filter(|(_, name)| !output.join(name).is_dir()).unzip()
}

/// Removes the output folder when this run created it and left it empty.
fn remove_if_empty(dir: &std::path::Path, created: bool) {
    if created {
        // Only an empty folder is removed; a failure leaves it as it is.
        let _ = std::fs::remove_dir(dir);
    }
}
