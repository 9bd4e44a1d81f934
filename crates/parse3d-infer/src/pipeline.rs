//! The network-driven layout pipeline: a panorama in, a metric room out.
//!
//! For each panorama: check that it is equirectangular (2:1), optionally
//! align it (`parse3d_pano::align`), resize it to the contract's input size
//! (area filter when shrinking, bilinear when growing, wrapping
//! horizontally; see [`crate::preprocess`]), add the Manhattan line map for
//! `layout-2d`, run the network (optionally also on the left-right mirrored
//! panorama, mirroring the outputs back and averaging), check the outputs
//! against the contract, and fit the room with `parse3d_layout::fit`.
//!
//! [`LayoutModel`] holds one ONNX Runtime session; [`run_batch`] processes
//! many files on several workers, one session each.
//!
//! ```no_run
//! use parse3d_infer::pipeline::{LayoutModel, PipelineOptions};
//! use parse3d_infer::{Overrides, SessionOptions};
//! let mut model = LayoutModel::load(std::path::Path::new("layout-1d.onnx"), &SessionOptions::default(),
//!                                   &Overrides::default())?;
//! let pano = parse3d_core::image::load_rgb8(std::path::Path::new("room.jpg"))?;
//! let result = model.process(&pano, &PipelineOptions::default())?;
//! println!("{} walls", result.fit.as_ref().map_or(0, |f| f.layout.wall_count()));
//! # Ok::<(), parse3d_infer::InferError>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::Rotation3;
use parse3d_core::Image;
use parse3d_layout::fit::{Fit1dParams, Fit2dParams, FitMode, LayoutFit, fit_1d, fit_2d};
use parse3d_pano::align::{AlignParams, Alignment, align};
use parse3d_pano::linemap::{LineMapParams, line_map};
use parse3d_pano::lines::detect_segments;

use crate::InferError;
use crate::contract::{self, Binding, ContractKind, Outputs, Overrides};
use crate::preprocess::{Wrap, check_equirect, flip_last_axis, resize, to_planar};
use crate::session::{Model, OutputTensor, SessionOptions};

/// The bundled model's path inside the repository or an installation.
pub const BUNDLED_MODEL: &str = "assets/models/layout-1d.onnx";

/// Options of the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineOptions {
    /// Align the panorama (vertical to +z, walls to ±x/±y) before inference.
    /// Without it the panorama must already be aligned.
    pub align: bool,
    /// Alignment parameters.
    pub align_params: AlignParams,
    /// Line-map parameters (layout-2d only).
    pub line_map: LineMapParams,
    /// Also run on the mirrored panorama and average (about twice the time).
    pub flip_tta: bool,
    /// The 1D fitter's parameters (layout-1d), including the camera height
    /// that fixes the metric scale.
    pub fit_1d: Fit1dParams,
    /// The 2D fitter's parameters (layout-2d).
    pub fit_2d: Fit2dParams,
}

impl PipelineOptions {
    /// Sets the camera height (metres) and room shape of both fitters, and
    /// checks their parameters.
    pub fn with_room(mut self, camera_height_m: f64, mode: FitMode) -> Result<Self, InferError> {
        self.fit_1d.camera_height_m = camera_height_m;
        self.fit_1d.mode = mode;
        self.fit_2d.camera_height_m = camera_height_m;
        self.fit_2d.mode = mode;
        self.fit_1d.validate()?;
        self.fit_2d.validate()?;
        Ok(self)
    }
}

impl Default for PipelineOptions {
    fn default() -> Self {
        Self {
            align: true,
            align_params: AlignParams::default(),
            line_map: LineMapParams::default(),
            flip_tta: false,
            fit_1d: Fit1dParams::default(),
            fit_2d: Fit2dParams::default(),
        }
    }
}

/// Wall-clock time of each stage, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Alignment (0 without it).
    pub align_s: f64,
    /// Resizing, line map and tensor layout.
    pub preprocess_s: f64,
    /// Network runs (both with flip TTA).
    pub inference_s: f64,
    /// Layout fitting.
    pub fit_s: f64,
}

/// The network's outputs for one panorama.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The outputs exactly as the model returned them for the unmirrored
    /// input, by output name.
    pub raw: Vec<OutputTensor>,
    /// The checked outputs by contract role, heat maps as probabilities,
    /// averaged with the mirrored run under flip TTA.
    pub outputs: Outputs,
}

/// Everything the pipeline produced for one panorama.
#[derive(Debug, Clone)]
pub struct PanoResult {
    /// The alignment, when it ran.
    pub alignment: Option<Alignment>,
    /// The panorama the network saw, at its original size (aligned when
    /// alignment ran); the layout's `uv` refer to it.
    pub aligned: Image<u8>,
    /// The network's outputs.
    pub prediction: Prediction,
    /// The fitted room.
    pub fit: Option<LayoutFit>,
    /// Time per stage.
    pub times: StageTimes,
}

/// A layout network with its session and its checked contract.
#[derive(Debug)]
pub struct LayoutModel {
    model: Model,
    binding: Binding,
    input: Vec<f32>,
}

impl LayoutModel {
    /// Loads `path` and checks it against its contract (see
    /// [`contract::resolve`]).
    pub fn load(path: &Path, session: &SessionOptions, overrides: &Overrides) -> Result<Self, InferError> {
        let model = Model::load(path, session)?;
        let binding = contract::resolve(model.info(), overrides)?;
        Ok(Self { model, binding, input: Vec::new() })
    }

    /// The binding of the model to its contract.
    pub fn binding(&self) -> &Binding {
        &self.binding
    }

    /// The underlying session.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The input tensor for `rgb` (and `line_map` for layout-2d), resized to
    /// the contract's size, in `self.input`.
    fn prepare(&mut self, rgb: &Image<f32>, line_map: Option<&Image<f32>>) -> Result<(), InferError> {
        let (h, w) = (self.binding.height(), self.binding.width());
        let wrap = if self.binding.kind.is_panorama() { Wrap::Horizontal } else { Wrap::None };
        if rgb.channels() != 3 {
            return Err(
                parse3d_core::CoreError::shape("image", "3 channels (RGB)", format!("{}", rgb.channels())).into()
            );
        }
        rgb.check_finite("image")?;
        let img = resize(rgb, w, h, wrap)?;
        let want_map = self.binding.kind == ContractKind::Layout2d;
        match (want_map, line_map) {
            (true, Some(m)) => {
                let m = resize(m, w, h, wrap)?;
                to_planar(&[&img, &m], &mut self.input)?;
            }
            (true, None) => {
                return Err(InferError::Unavailable {
                    what: "layout-2d input".into(),
                    detail: "the contract needs the Manhattan line map next to the RGB image".into(),
                });
            }
            (false, _) => {
                to_planar(&[&img], &mut self.input)?;
            }
        }
        let expect = self.binding.input_shape.iter().product::<usize>();
        if self.input.len() != expect {
            return Err(parse3d_core::CoreError::shape(
                "network input",
                format!("{:?}", self.binding.input_shape),
                format!("{} values", self.input.len()),
            )
            .into());
        }
        Ok(())
    }

    fn run_prepared(&mut self) -> Result<Vec<OutputTensor>, InferError> {
        let shape = self.binding.input_shape;
        let name = self.binding.input.clone();
        self.model.run(&[(name.as_str(), &shape[..], &self.input[..])])
    }

    /// Runs the network on an RGB image in `[0, 1]` (any size; resized to the
    /// contract's) and, for layout-2d, its line map (3 channels in `[0, 1]`).
    /// With `flip_tta` the mirrored input runs too and the outputs are
    /// averaged (panorama contracts only).
    pub fn predict(
        &mut self,
        rgb: &Image<f32>,
        line_map: Option<&Image<f32>>,
        flip_tta: bool,
    ) -> Result<Prediction, InferError> {
        if flip_tta && !self.binding.kind.is_panorama() {
            return Err(InferError::Unavailable {
                what: "flip test-time augmentation".into(),
                detail: format!(
                    "defined for panorama contracts only ({} outputs are not mirror-symmetric); run without it",
                    self.binding.kind
                ),
            });
        }
        self.prepare(rgb, line_map)?;
        let raw = self.run_prepared()?;
        let path = self.model.info().path.clone();
        let mut outputs = contract::finish_outputs(&path, &self.binding, raw.clone())?;
        if flip_tta {
            let w = self.binding.width();
            flip_last_axis(&mut self.input, w);
            let flipped_raw = self.run_prepared()?;
            let mut flipped = contract::finish_outputs(&path, &self.binding, flipped_raw)?;
            for ((_, shape, a), (_, _, b)) in outputs.tensors.iter_mut().zip(flipped.tensors.iter_mut()) {
                let last = shape.last().copied().unwrap_or(1);
                flip_last_axis(b, last);
                for (x, y) in a.iter_mut().zip(b.iter()) {
                    *x = 0.5 * (*x + *y);
                }
            }
        }
        Ok(Prediction { raw, outputs })
    }

    /// Runs the whole pipeline on one panorama (see the module docs).
    pub fn process(&mut self, pano: &Image<u8>, options: &PipelineOptions) -> Result<PanoResult, InferError> {
        if !self.binding.kind.is_panorama() {
            return Err(InferError::Unavailable {
                what: format!("the layout pipeline with a {} model", self.binding.kind),
                detail: "it takes panoramas: use a layout-1d or layout-2d model".into(),
            });
        }
        check_equirect("panorama", pano.width(), pano.height())?;
        let mut times = StageTimes::default();
        let t0 = Instant::now();
        let alignment = if options.align { Some(align(pano, &options.align_params)?) } else { None };
        times.align_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let aligned = alignment.as_ref().map_or_else(|| pano.clone(), |a| a.image.clone());
        let map = if self.binding.kind == ContractKind::Layout2d {
            let (w, h) = (self.binding.width(), self.binding.height());
            let (segments, rot) = match &alignment {
                Some(a) => (a.segments.clone(), a.aligned_from_input),
                None => (detect_segments(pano, &options.align_params.lines)?, Rotation3::identity()),
            };
            Some(line_map(&segments, &rot, w, h, &options.line_map)?.to_f32())
        } else {
            None
        };
        let rgb = aligned.to_f32();
        times.preprocess_s = t1.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let prediction = self.predict(&rgb, map.as_ref(), options.flip_tta)?;
        times.inference_s = t2.elapsed().as_secs_f64();
        let t3 = Instant::now();
        let fit = match self.binding.kind {
            ContractKind::Layout1d => {
                let bon = prediction.outputs.get("boundary").unwrap_or_default();
                let cor = prediction.outputs.get("corner").unwrap_or_default();
                Some(fit_1d(bon, cor, &options.fit_1d)?)
            }
            ContractKind::Layout2d => {
                let edges = prediction.outputs.get("edges").unwrap_or_default();
                let corners = prediction.outputs.get("corners").unwrap_or_default();
                let (w, h) = (self.binding.width(), self.binding.height());
                Some(fit_2d(edges, corners, w, h, &options.fit_2d)?)
            }
            ContractKind::LayoutPerspective => None,
        };
        times.fit_s = t3.elapsed().as_secs_f64();
        Ok(PanoResult { alignment, aligned, prediction, fit, times })
    }
}

/// Where the bundled layout-1d model is, looking in `PARSE3D_MODELS` (a
/// folder holding `layout-1d.onnx`; the Python package sets it to the copy
/// inside the wheel), then for [`BUNDLED_MODEL`] in the current folder and
/// the folders above it, then beside and above the running program.
///
/// The error, when none is found, lists where it looked and how to pass a
/// model instead.
pub fn bundled_model() -> Result<PathBuf, InferError> {
    let mut tried = Vec::new();
    if let Some(dir) = std::env::var_os("PARSE3D_MODELS") {
        let p = PathBuf::from(dir).join("layout-1d.onnx");
        if p.is_file() {
            return Ok(p);
        }
        tried.push(p.display().to_string());
    }
    let cwd = std::env::current_dir().ok();
    let exe = std::env::current_exe().ok();
    for start in [cwd.as_deref(), exe.as_deref().and_then(Path::parent)].into_iter().flatten() {
        for dir in start.ancestors() {
            let p = dir.join(BUNDLED_MODEL);
            if p.is_file() {
                return Ok(p);
            }
        }
        tried.push(format!("{}/**/{BUNDLED_MODEL}", start.display()));
    }
    Err(InferError::Unavailable {
        what: "the bundled layout model".into(),
        detail: format!(
            "{BUNDLED_MODEL} was not found (looked at {}); run from a parse3d checkout or installation, set \
             PARSE3D_MODELS to the folder holding layout-1d.onnx, or pass --model PATH (Python: \
             LayoutModel(path=...)) with a layout-1d or layout-2d ONNX model (see MODELS.md)",
            tried.join(", ")
        ),
    })
}

/// The image files named by `args`: files as they are, folders by their
/// `.png`/`.jpg`/`.jpeg` files (sorted, not recursive), and names holding
/// `*` or `?` in their last component matched in their folder. A pattern or
/// folder that matches nothing is an error naming it.
pub fn collect_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>, InferError> {
    let mut out = Vec::new();
    for a in args {
        let name = a.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if a.is_dir() {
            let before = out.len();
            out.extend(list_dir(a, &|n| is_image_name(n)));
            if out.len() == before {
                return Err(parse3d_core::CoreError::invalid(
                    a.display().to_string(),
                    "folder holds no .png, .jpg or .jpeg file",
                )
                .into());
            }
        } else if name.contains('*') || name.contains('?') {
            let dir = match a.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let before = out.len();
            out.extend(list_dir(&dir, &|n| glob_match(&name, n)));
            if out.len() == before {
                return Err(parse3d_core::CoreError::invalid(a.display().to_string(), "pattern matches no file").into());
            }
        } else {
            out.push(a.clone());
        }
    }
    Ok(out)
}

fn is_image_name(n: &str) -> bool {
    let l = n.to_ascii_lowercase();
    l.ends_with(".png") || l.ends_with(".jpg") || l.ends_with(".jpeg")
}

fn list_dir(dir: &Path, keep: &dyn Fn(&str) -> bool) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.file_name().and_then(|n| n.to_str()).is_some_and(keep))
        .collect();
    v.sort();
    v
}

/// Shell-style matching of `*` (any run) and `?` (one character).
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut pi, mut ni, mut star, mut mark) = (0, 0, None, 0);
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ni;
            pi += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ni = mark;
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == '*')
}

/// Output folder names for `inputs`: each file's stem, made unique with
/// `-2`, `-3`, ... when two inputs share a stem.
pub fn output_names(inputs: &[PathBuf]) -> Vec<String> {
    let mut seen = std::collections::HashMap::<String, usize>::new();
    inputs
        .iter()
        .map(|p| {
            let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "image".into());
            let k = seen.entry(stem.clone()).or_insert(0);
            *k += 1;
            if *k == 1 { stem } else { format!("{stem}-{k}") }
        })
        .collect()
}

/// The outcome for one input of [`run_batch`].
#[derive(Debug)]
pub struct FileOutcome {
    /// The input file.
    pub input: PathBuf,
    /// Its output folder name (under the batch's output folder).
    pub name: String,
    /// What happened.
    pub result: Result<StageTimes, InferError>,
}

/// Processes `inputs` on `workers` threads (each with its own session of
/// `threads_per_worker` intra-op threads): loads each image, runs
/// [`LayoutModel::process`] and hands the result to `write` (with the
/// output folder name). `progress` is called after each file. A failing file
/// is reported in its [`FileOutcome`] and the others go on.
pub fn run_batch(
    model_path: &Path,
    overrides: &Overrides,
    inputs: &[PathBuf],
    options: &PipelineOptions,
    workers: usize,
    threads_per_worker: Option<usize>,
    write: &(dyn Fn(&str, &Path, &PanoResult) -> Result<(), InferError> + Sync),
    progress: &(dyn Fn(&FileOutcome) + Sync),
) -> Result<Vec<FileOutcome>, InferError> {
    let names = output_names(inputs);
    let workers = workers.clamp(1, inputs.len().max(1));
    let session = SessionOptions { threads: threads_per_worker, ..SessionOptions::default() };
    // Load (and check) the model once up front so a bad model fails the
    // whole batch with one error instead of once per file.
    let mut first = Some(LayoutModel::load(model_path, &session, overrides)?);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<FileOutcome>> = Mutex::new(Vec::with_capacity(inputs.len()));
    let load_error: Mutex<Option<InferError>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..workers {
            let mut model = first.take();
            let (next, results, load_error, names, session) = (&next, &results, &load_error, &names, &session);
            s.spawn(move || {
                let mut model = match model.take() {
                    Some(m) => m,
                    None => match LayoutModel::load(model_path, session, overrides) {
                        Ok(m) => m,
                        Err(e) => {
                            *load_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                            return;
                        }
                    },
                };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(input) = inputs.get(i) else { break };
                    let result = parse3d_core::image::load_rgb8(input)
                        .map_err(InferError::from)
                        .and_then(|img| model.process(&img, options))
                        .and_then(|r| write(&names[i], input, &r).map(|_| r.times));
                    let outcome = FileOutcome { input: input.clone(), name: names[i].clone(), result };
                    progress(&outcome);
                    results.lock().unwrap_or_else(|p| p.into_inner()).push(outcome);
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    if results.len() < inputs.len()
        && let Some(e) = load_error.into_inner().unwrap_or_else(|p| p.into_inner())
    {
        return Err(e);
    }
    let order: std::collections::HashMap<&Path, usize> =
        inputs.iter().enumerate().map(|(i, p)| (p.as_path(), i)).collect();
    results.sort_by_key(|o| order.get(o.input.as_path()).copied().unwrap_or(usize::MAX));
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glob_known_answers() {
        assert!(glob_match("*.png", "a.png"));
        assert!(glob_match("pano_?b*.jpg", "pano_xbyz.jpg"));
        assert!(!glob_match("*.png", "a.jpg"));
        assert!(glob_match("*", ""));
        assert!(!glob_match("a?", "a"));
    }

    #[test]
    fn output_names_are_unique() {
        let n = output_names(&[PathBuf::from("a/x.png"), PathBuf::from("b/x.jpg"), PathBuf::from("y.png")]);
        assert_eq!(n, vec!["x", "x-2", "y"]);
    }

    #[test]
    fn inputs_from_folders_and_patterns() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["b.png", "a.JPG", "c.txt"] {
            std::fs::write(dir.path().join(n), b"x").unwrap();
        }
        let v = collect_inputs(&[dir.path().to_path_buf()]).unwrap();
        assert_eq!(v.len(), 2);
        assert!(v[0].ends_with("a.JPG"));
        let v = collect_inputs(&[dir.path().join("*.png")]).unwrap();
        assert_eq!(v, vec![dir.path().join("b.png")]);
        assert!(collect_inputs(&[dir.path().join("*.gif")]).is_err());
        let empty = tempfile::tempdir().unwrap();
        assert!(collect_inputs(&[empty.path().to_path_buf()]).is_err());
    }
}
