//! `parse3d layout` over many images: several workers, each with its own
//! ONNX Runtime session, writing one output folder per image
//! (`parse3d_infer::result_files`).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use parse3d_infer::pipeline::{LayoutModel, ModelSource, PipelineOptions, StageTimes};
use parse3d_infer::{InferError, Overrides, SessionOptions, result_files};
use parse3d_layout::Layout;
use parse3d_pano::level;

/// What a batch runs and where it writes.
pub struct Batch<'a> {
    /// The ONNX model (a file or the embedded bundled model).
    pub model: &'a ModelSource,
    /// How to bind the model to its contract.
    pub overrides: &'a Overrides,
    /// The pipeline's options.
    pub options: &'a PipelineOptions,
    /// Parallel workers (clamped to 1..=inputs).
    pub workers: usize,
    /// Intra-op threads of each worker's session (`None`: ONNX Runtime's choice).
    pub threads_per_worker: Option<usize>,
    /// The output folder; each image gets `output/<name>/`.
    pub output: &'a Path,
    /// Also write the network outputs as `.npy`.
    pub save_raw: bool,
    /// Once set (by Ctrl-C), workers finish the image in hand and take no other.
    pub stop: &'a AtomicBool,
}

/// What one input of [`run_batch`] gave.
#[derive(Debug)]
pub struct Done {
    /// Time per stage.
    pub times: StageTimes,
    /// The fitted room in the level frame (`layout_level.json`), when one was fitted.
    pub level_layout: Option<Layout>,
    /// The input's tilt in degrees, when alignment ran.
    pub tilt_deg: Option<f64>,
}

/// The outcome for one input of [`run_batch`].
#[derive(Debug)]
pub struct FileOutcome {
    /// The input file.
    pub input: PathBuf,
    /// Its output folder name (under the batch's output folder).
    pub name: String,
    /// What happened.
    pub result: Result<Done, InferError>,
}

/// The inputs and the outcomes shared by a batch's workers.
struct Queue<'a> {
    inputs: &'a [PathBuf],
    names: &'a [String],
    next: AtomicUsize,
    results: Mutex<Vec<FileOutcome>>,
    load_error: Mutex<Option<InferError>>,
}

/// Processes `inputs` on the batch's workers: loads each image, runs
/// [`LayoutModel::process`] and writes its folder, `names[i]` for `inputs[i]`
/// (whole or not at all). `progress` is called after each file. A failing file
/// is reported in its [`FileOutcome`] and the others go on; the outcomes come
/// back in input order, fewer than the inputs when [`Batch::stop`] was set.
///
/// # Errors
/// Those of [`LayoutModel::load`], once for the whole batch, when the model
/// cannot be loaded or fits no contract.
pub fn run_batch(
    batch: &Batch<'_>,
    inputs: &[PathBuf],
    names: &[String],
    progress: &(dyn Fn(&FileOutcome) + Sync),
) -> Result<Vec<FileOutcome>, InferError> {
    let workers = batch.workers.clamp(1, inputs.len().max(1));
    let session = SessionOptions { threads: batch.threads_per_worker, ..SessionOptions::default() };
    // Load (and check) the model once up front so a bad model fails the
    // whole batch with one error instead of once per file.
    let mut first = Some(LayoutModel::load_source(batch.model, &session, batch.overrides)?);
    let queue = Queue {
        inputs,
        names,
        next: AtomicUsize::new(0),
        results: Mutex::new(Vec::with_capacity(inputs.len())),
        load_error: Mutex::new(None),
    };
    std::thread::scope(|s| {
        for _ in 0..workers {
            let model = first.take();
            let (queue, session) = (&queue, &session);
            s.spawn(move || {
                let model = match model {
                    Some(m) => Ok(m),
                    None => LayoutModel::load_source(batch.model, session, batch.overrides),
                };
                match model {
                    Ok(mut m) => work(batch, &mut m, queue, progress),
                    Err(e) => *queue.load_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e),
                }
            });
        }
    });
    let mut results = queue.results.into_inner().unwrap_or_else(|p| p.into_inner());
    if results.len() < inputs.len()
        && !batch.stop.load(Ordering::Relaxed)
        && let Some(e) = queue.load_error.into_inner().unwrap_or_else(|p| p.into_inner())
    {
        return Err(e);
    }
    let order: std::collections::HashMap<&Path, usize> =
        inputs.iter().enumerate().map(|(i, p)| (p.as_path(), i)).collect();
    results.sort_by_key(|o| order.get(o.input.as_path()).copied().unwrap_or(usize::MAX));
    Ok(results)
}

/// One worker: takes the next input until none is left.
fn work(batch: &Batch<'_>, model: &mut LayoutModel, queue: &Queue<'_>, progress: &(dyn Fn(&FileOutcome) + Sync)) {
    while !batch.stop.load(Ordering::Relaxed) {
        let i = queue.next.fetch_add(1, Ordering::Relaxed);
        let (Some(input), Some(name)) = (queue.inputs.get(i), queue.names.get(i)) else { break };
        let result = parse3d_core::image::load_rgb8(input)
            .map_err(InferError::from)
            .and_then(|img| model.process(&img, batch.options))
            .and_then(|r| {
                result_files::write_result(&batch.output.join(name), input, &r, batch.save_raw).map(|()| Done {
                    times: r.times,
                    level_layout: result_files::level_layout(&r),
                    tilt_deg: r.alignment.as_ref().map(|a| level::tilt_rad(&a.aligned_from_input).to_degrees()),
                })
            });
        let outcome = FileOutcome { input: input.clone(), name: name.clone(), result };
        progress(&outcome);
        queue.results.lock().unwrap_or_else(|p| p.into_inner()).push(outcome);
    }
}
