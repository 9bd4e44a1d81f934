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
//! [`LayoutModel`] holds one ONNX Runtime session (one per worker thread);
//! [`crate::result_files`] writes a result's files.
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
use std::time::Instant;

use nalgebra::Rotation3;
use parse3d_core::Image;
use parse3d_layout::fit::{Fit1dParams, Fit2dParams, LayoutFit, fit_1d, fit_2d};
use parse3d_layout::fit_overrides::FitOverrides;
use parse3d_pano::align::{AlignParams, Alignment, align};
use parse3d_pano::linemap::{LineMapParams, line_map};
use parse3d_pano::lines::detect_segments;

use crate::InferError;
use crate::contract::{self, Binding, ContractKind, Outputs, Overrides};
use crate::preprocess::{Wrap, check_equirect, flip_last_axis, resize, to_planar};
use crate::session::{Model, OutputTensor, SessionOptions};

/// The bundled model's path inside the repository or an installation.
pub const BUNDLED_MODEL: &str = "assets/models/layout-1d.onnx";

/// The bundled model's bytes, embedded in the program by the `bundled-model`
/// feature (on by default), so an installed `parse3d` needs no model file.
#[cfg(feature = "bundled-model")]
const EMBEDDED_MODEL: Option<&[u8]> = Some(include_bytes!("../../../assets/models/layout-1d.onnx"));
#[cfg(not(feature = "bundled-model"))]
const EMBEDDED_MODEL: Option<&[u8]> = None;

/// The name the embedded bundled model goes by in messages and in `ModelInfo::path`.
pub const EMBEDDED_MODEL_NAME: &str = "<bundled layout-1d.onnx>";

/// Where a layout model comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelSource {
    /// An ONNX file.
    File(PathBuf),
    /// The bundled model embedded in the program (the `bundled-model` feature).
    Embedded,
}

impl std::fmt::Display for ModelSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(p) => write!(f, "{}", p.display()),
            Self::Embedded => f.write_str(EMBEDDED_MODEL_NAME),
        }
    }
}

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
    /// Sets the room shape and camera height of both fitters, and checks
    /// their parameters.
    ///
    /// # Errors
    /// [`InferError::Layout`] when a fitter parameter is out of range (a
    /// camera height that is not finite and positive).
    pub fn with_room(mut self, room: &FitOverrides) -> Result<Self, InferError> {
        room.apply_1d(&mut self.fit_1d);
        room.apply_2d(&mut self.fit_2d);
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
    ///
    /// # Errors
    /// Those of [`Model::load`] (no runtime, unreadable or invalid model file)
    /// and of [`contract::resolve`] (the model fits no contract, or not the one
    /// given or declared).
    pub fn load(path: &Path, session: &SessionOptions, overrides: &Overrides) -> Result<Self, InferError> {
        Self::bind(Model::load(path, session)?, overrides)
    }

    /// Loads the model of `source` (a file, or the embedded bundled model)
    /// and checks it against its contract.
    ///
    /// # Errors
    /// Those of [`LayoutModel::load`]; [`InferError::Unavailable`] for
    /// [`ModelSource::Embedded`] in a build without the `bundled-model` feature.
    pub fn load_source(
        source: &ModelSource,
        session: &SessionOptions,
        overrides: &Overrides,
    ) -> Result<Self, InferError> {
        match source {
            ModelSource::File(path) => Self::load(path, session, overrides),
            ModelSource::Embedded => {
                let bytes = EMBEDDED_MODEL.ok_or_else(|| InferError::Unavailable {
                    what: "the embedded bundled model".into(),
                    detail: "this build has no `bundled-model` feature; pass a model file".into(),
                })?;
                Self::bind(Model::from_bytes(bytes, Path::new(EMBEDDED_MODEL_NAME), session)?, overrides)
            }
        }
    }

    fn bind(model: Model, overrides: &Overrides) -> Result<Self, InferError> {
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
    ///
    /// # Errors
    /// [`InferError::Unavailable`] for flip TTA with a perspective contract or
    /// a layout-2d model without `line_map`; [`InferError::Core`] when `rgb` is
    /// not 3 channels, holds NaN or infinity, or is empty; those of
    /// [`Model::run`] and [`contract::finish_outputs`] when the run fails or
    /// its outputs break the contract.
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
    ///
    /// # Errors
    /// [`InferError::Unavailable`] for a model of a perspective contract;
    /// [`InferError::Core`] when `pano` is not 2:1; [`InferError::Pano`] when
    /// alignment or the line map fails (no vanishing directions, a flat
    /// image); those of [`LayoutModel::predict`]; [`InferError::Layout`] when
    /// the fitter finds no room in the outputs.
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

/// Where the bundled layout-1d model is: `layout-1d.onnx` in the folder
/// `PARSE3D_MODELS` names when it is set (another model under that name; a
/// folder without it is an error), else the model embedded in the program
/// (the `bundled-model` feature, on by default), else [`BUNDLED_MODEL`] in
/// the current folder and the folders above it, then beside and above the
/// running program.
///
/// # Errors
/// [`InferError::Unavailable`] when `PARSE3D_MODELS` holds no
/// `layout-1d.onnx`, or when no model is embedded and none is found, listing
/// where it looked and how to pass a model instead.
pub fn bundled_model() -> Result<ModelSource, InferError> {
    if std::env::var_os("PARSE3D_MODELS").is_none() && EMBEDDED_MODEL.is_some() {
        return Ok(ModelSource::Embedded);
    }
    find_model_file("layout-1d.onnx").map(ModelSource::File).map_err(|tried| bundled_model_not_found(&tried))
}

/// `assets/models/<file>`: in the folder `PARSE3D_MODELS` names when it is
/// set (and nowhere else), else in the current folder and the folders above
/// it, then beside and above the running program.
///
/// # Errors
/// Where it looked, when the file is in none of those places.
pub fn find_model_file(file: &str) -> Result<PathBuf, Vec<String>> {
    if let Some(dir) = std::env::var_os("PARSE3D_MODELS") {
        let p = PathBuf::from(dir).join(file);
        return if p.is_file() { Ok(p) } else { Err(vec![format!("{} (from PARSE3D_MODELS)", p.display())]) };
    }
    let rel = Path::new("assets/models").join(file);
    let mut tried = Vec::new();
    let cwd = std::env::current_dir().ok();
    let exe = std::env::current_exe().ok();
    for start in [cwd.as_deref(), exe.as_deref().and_then(Path::parent)].into_iter().flatten() {
        for dir in start.ancestors() {
            let p = dir.join(&rel);
            if p.is_file() {
                return Ok(p);
            }
        }
        tried.push(format!("{}/**/{}", start.display(), rel.display()));
    }
    Err(tried)
}

/// The error of [`bundled_model`]: where it looked (`tried`) and how to pass a model instead.
fn bundled_model_not_found(tried: &[String]) -> InferError {
    InferError::Unavailable {
        what: "the bundled layout model".into(),
        detail: format!(
            "{BUNDLED_MODEL} was not found (looked at {}); run from a parse3d checkout or installation, set \
             PARSE3D_MODELS to the folder holding layout-1d.onnx, or pass --model PATH (Python: \
             LayoutModel(path=...)) with a layout-1d or layout-2d ONNX model (see MODELS.md)",
            tried.join(", ")
        ),
    }
}
