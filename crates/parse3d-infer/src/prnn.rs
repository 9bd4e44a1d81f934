//! 3D-PRNN through ONNX Runtime: the `prnn-encoder` and `prnn-step` models
//! (checked against their contracts at load, every output at run time)
//! behind `parse3d-primitives`' [`DepthEncoder`] and [`StepModel`], and the
//! whole depth-map-to-cuboids path ([`PrnnGenerator::from_depth`]).
//!
//! ```no_run
//! use parse3d_infer::prnn::{PrnnGenerator, PrnnPaths};
//! use parse3d_infer::session::SessionOptions;
//! let mut g = PrnnGenerator::load(&PrnnPaths::bundled()?, &SessionOptions::default())?;
//! let raw = parse3d_core::image::load_gray16(std::path::Path::new("depth.png"))?;
//! let values = raw.data().iter().map(|&v| f32::from(v)).collect();
//! let depth = parse3d_core::Image::from_vec(raw.width(), raw.height(), 1, values)?;
//! let shape = g.from_depth(&depth, &Default::default())?;
//! shape.write(std::path::Path::new("out"))?;
//! # Ok::<(), parse3d_infer::InferError>(())
//! ```

use std::path::{Path, PathBuf};

use parse3d_core::Image;
use parse3d_primitives::prnn::{
    DepthEncoder, FeatureBank, GenerateParams, Generated, STEP_INPUT, StepModel, StepPrediction, depth, generate,
};

use crate::InferError;
use crate::contract::prnn::{self as c, PrnnBinding};
use crate::pipeline::find_model_file;
use crate::session::{Model, SessionOptions};

/// The encoder, step model and feature bank files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrnnPaths {
    /// The `prnn-encoder` model.
    pub encoder: PathBuf,
    /// The `prnn-step` model.
    pub step: PathBuf,
    /// The feature bank (`prnn-bank.json`).
    pub bank: PathBuf,
}

impl PrnnPaths {
    /// The shipped models: `assets/models/prnn-encoder.onnx`,
    /// `prnn-step.onnx` and `prnn-bank.json`, found as
    /// [`find_model_file`] says (`PARSE3D_MODELS`, else the current folder
    /// and the program's, and the folders above them).
    ///
    /// # Errors
    /// [`InferError::Unavailable`] naming where it looked for a missing file.
    pub fn bundled() -> Result<Self, InferError> {
        let find = |f: &str| {
            find_model_file(f).map_err(|tried| InferError::Unavailable {
                what: format!("the 3D-PRNN model file {f}"),
                detail: format!(
                    "not found (looked at {}); run from a parse3d checkout, set PARSE3D_MODELS to the folder \
                     holding it, or pass --encoder, --step and --bank",
                    tried.join(", ")
                ),
            })
        };
        Ok(Self { encoder: find("prnn-encoder.onnx")?, step: find("prnn-step.onnx")?, bank: find("prnn-bank.json")? })
    }

    /// The shipped file names beside `encoder` and `step` (the bank from the
    /// step model's folder).
    pub fn with_models(encoder: PathBuf, step: PathBuf) -> Self {
        let bank = step.parent().unwrap_or(Path::new(".")).join("prnn-bank.json");
        Self { encoder, step, bank }
    }
}

/// A `prnn-encoder` model.
#[derive(Debug)]
pub struct OrtEncoder {
    model: Model,
    binding: PrnnBinding,
}

impl OrtEncoder {
    /// Wraps a loaded model after checking it against `prnn-encoder`.
    ///
    /// # Errors
    /// [`InferError::ContractMismatch`] when it does not fit.
    pub fn new(model: Model) -> Result<Self, InferError> {
        let binding = c::check_encoder(model.info())?;
        Ok(Self { model, binding })
    }
}

impl DepthEncoder for OrtEncoder {
    type Error = InferError;
    fn encode(&mut self, input: &[f32]) -> Result<Vec<f32>, InferError> {
        let raw = self.model.run(&[("depth", &[1, 1, c::DEPTH_SIZE, c::DEPTH_SIZE][..], input)])?;
        c::finish_encoder(&self.model.info().path, &self.binding, raw)
    }
}

/// A `prnn-step` model with its LSTM state.
#[derive(Debug)]
pub struct OrtStep {
    model: Model,
    binding: PrnnBinding,
    h: Vec<f32>,
    c: Vec<f32>,
}

impl OrtStep {
    /// Wraps a loaded model after checking it against `prnn-step`.
    ///
    /// # Errors
    /// [`InferError::ContractMismatch`] or [`InferError::BadOption`] as
    /// [`c::check_step`] says.
    pub fn new(model: Model) -> Result<Self, InferError> {
        let binding = c::check_step(model.info())?;
        let n = binding.state_shape().iter().product();
        Ok(Self { model, binding, h: vec![0.0; n], c: vec![0.0; n] })
    }

    /// The binding (hidden size).
    pub fn binding(&self) -> &PrnnBinding {
        &self.binding
    }
}

impl StepModel for OrtStep {
    type Error = InferError;

    fn reset(&mut self) {
        self.h.iter_mut().for_each(|v| *v = 0.0);
        self.c.iter_mut().for_each(|v| *v = 0.0);
    }

    fn step(&mut self, prev: &[f32; STEP_INPUT], feature: &[f32]) -> Result<StepPrediction, InferError> {
        let s = self.binding.state_shape();
        let raw = self.model.run(&[
            ("prev", &[1, c::PREV][..], &prev[..]),
            ("feature", &[1, c::FEATURE][..], feature),
            ("h", &s[..], &self.h[..]),
            ("c", &s[..], &self.c[..]),
        ])?;
        let t = c::finish_step(&self.model.info().path, &self.binding, raw)?;
        self.h = t.h;
        self.c = t.c;
        let [stop, rotation_axis, rotation, symmetry] = t.flags;
        Ok(StepPrediction { pi: t.pi, mu: t.mu, sigma: t.sigma, rho: t.rho, stop, rotation_axis, rotation, symmetry })
    }
}

/// The encoder, the step model and the bank, ready to generate.
#[derive(Debug)]
pub struct PrnnGenerator {
    /// The encoder.
    pub encoder: OrtEncoder,
    /// The step model.
    pub step: OrtStep,
    /// The feature bank.
    pub bank: FeatureBank,
}

impl PrnnGenerator {
    /// Loads and checks the three files.
    ///
    /// # Errors
    /// Those of [`Model::load`], of the contract checks, and
    /// [`InferError::Primitives`] for a bank that cannot be read or whose
    /// feature length is not the encoder's 32.
    pub fn load(paths: &PrnnPaths, options: &SessionOptions) -> Result<Self, InferError> {
        let encoder = OrtEncoder::new(Model::load(&paths.encoder, options)?)?;
        let step = OrtStep::new(Model::load(&paths.step, options)?)?;
        let bank = FeatureBank::load(&paths.bank)?;
        if bank.dim != c::FEATURE {
            return Err(parse3d_primitives::PrimitivesError::BadInput {
                what: paths.bank.display().to_string(),
                detail: format!("features of length {}, expected {} (the encoder's)", bank.dim, c::FEATURE),
            }
            .into());
        }
        Ok(Self { encoder, step, bank })
    }

    /// The encoded feature of a depth map (0 = background).
    ///
    /// # Errors
    /// [`InferError::Primitives`] for a map with no foreground or more than
    /// one channel; the encoder's run and output errors.
    pub fn feature(&mut self, depth_map: &Image<f32>) -> Result<Vec<f32>, InferError> {
        let input = depth::encoder_input(depth_map, "depth map")?;
        self.encoder.encode(&input)
    }

    /// The cuboids 3D-PRNN generates from a depth map.
    ///
    /// # Errors
    /// Those of [`PrnnGenerator::feature`] and of the step model's runs
    /// (outputs that do not fit `prnn-step` included).
    pub fn from_depth(&mut self, depth_map: &Image<f32>, params: &GenerateParams) -> Result<Generated, InferError> {
        let feature = self.feature(depth_map)?;
        generate(&mut self.step, &feature, &self.bank, params)
    }
}
