//! ONNX Runtime sessions: options, a model's declared inputs/outputs and
//! metadata, and running a model on f32 tensors.
//!
//! ```no_run
//! use parse3d_infer::session::{Model, SessionOptions};
//! let mut model = Model::load(std::path::Path::new("model.onnx"), &SessionOptions::default())?;
//! for t in &model.info().inputs {
//!     println!("{} {} {}", t.name, t.dtype, t.shape_string());
//! }
//! let x = vec![0.5f32; 3 * 512 * 1024];
//! let outputs = model.run(&[("image", &[1, 3, 512, 1024][..], &x[..])])?;
//! # Ok::<(), parse3d_infer::InferError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::{Tensor, ValueType};

use crate::{InferError, runtime};

/// Where a session runs its operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExecutionProvider {
    /// ONNX Runtime's CPU kernels (always available).
    #[default]
    Cpu,
}

impl ExecutionProvider {
    /// Parses a provider name (`cpu`, case-insensitive). Names of providers
    /// that exist in ONNX Runtime but are not compiled into parse3d give an
    /// [`InferError::Unavailable`] saying so.
    ///
    /// # Errors
    /// [`InferError::Unavailable`] for every name but `cpu`.
    pub fn parse(name: &str) -> Result<Self, InferError> {
        match name.to_ascii_lowercase().as_str() {
            "cpu" => Ok(Self::Cpu),
            other => Err(InferError::Unavailable {
                what: format!("execution provider {other:?}"),
                detail: format!(
                    "this parse3d build runs on the CPU only (use `cpu`); providers present in the loaded ONNX \
                     Runtime: {}",
                    available_providers().map(|v| v.join(", ")).unwrap_or_else(|e| e.to_string())
                ),
            }),
        }
    }
}

/// Options for creating a session.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SessionOptions {
    /// Threads for the operators of one run (intra-op); `None` lets ONNX
    /// Runtime choose (one per core).
    pub threads: Option<usize>,
    /// The execution provider.
    pub provider: ExecutionProvider,
}

/// The execution providers the loaded ONNX Runtime library was built with
/// (as ONNX Runtime names them, e.g. `CPUExecutionProvider`). parse3d itself
/// registers only the CPU provider; this tells what a build with more
/// providers could use.
///
/// # Errors
/// Those of [`runtime::environment`] (no loadable runtime), and
/// [`InferError::Runtime`] when the runtime cannot list its providers.
pub fn available_providers() -> Result<Vec<&'static str>, InferError> {
    use ort::ep::ExecutionProvider as _;
    runtime::environment()?;
    macro_rules! probe {
        ($($ty:ident = $name:literal),* $(,)?) => {{
            let mut found = Vec::new();
            $(
                struct $ty;
                impl ort::ep::ExecutionProvider for $ty {
                    const NAME: &'static str = $name;
                    fn register(&self, _: &mut ort::session::builder::SessionBuilder) -> ort::Result<()> {
                        Err(ort::Error::new("probe only"))
                    }
                }
                if $ty::is_available().map_err(|e| InferError::runtime("listing execution providers", e))? {
                    found.push($name);
                }
            )*
            found
        }};
    }
    Ok(probe!(
        Cpu = "CPUExecutionProvider",
        Cuda = "CUDAExecutionProvider",
        TensorRt = "TensorrtExecutionProvider",
        Rocm = "ROCMExecutionProvider",
        OpenVino = "OpenVINOExecutionProvider",
        Dnnl = "DnnlExecutionProvider",
        Xnnpack = "XnnpackExecutionProvider",
        CoreMl = "CoreMLExecutionProvider",
        DirectMl = "DmlExecutionProvider",
    ))
}

/// One dimension of a declared tensor shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dim {
    /// A fixed size.
    Fixed(usize),
    /// A symbolic (dynamic) dimension, with its name when the model gives one.
    Symbolic(String),
}

impl std::fmt::Display for Dim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dim::Fixed(n) => write!(f, "{n}"),
            Dim::Symbolic(s) if s.is_empty() => write!(f, "?"),
            Dim::Symbolic(s) => write!(f, "{s}"),
        }
    }
}

/// A model input or output as the model declares it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TensorInfo {
    /// Its name.
    pub name: String,
    /// Element type as ONNX names it in lower case (`float32`, `int64`, ...),
    /// or the kind of a non-tensor value (`sequence`, `map`, `optional`).
    pub dtype: String,
    /// The declared shape, outermost first (empty for non-tensors).
    pub shape: Vec<Dim>,
}

impl TensorInfo {
    /// The shape as `[1, 3, 512, 1024]`, symbolic dimensions by name.
    pub fn shape_string(&self) -> String {
        let dims: Vec<String> = self.shape.iter().map(Dim::to_string).collect();
        format!("[{}]", dims.join(", "))
    }

    fn from_ort(name: &str, ty: &ValueType) -> Self {
        let (dtype, shape) = match ty {
            ValueType::Tensor { ty, shape, dimension_symbols } => {
                let dims = shape
                    .iter()
                    .enumerate()
                    .map(|(i, &d)| {
                        if d >= 0 {
                            Dim::Fixed(d as usize)
                        } else {
                            Dim::Symbolic(dimension_symbols.get(i).cloned().unwrap_or_default())
                        }
                    })
                    .collect();
                (dtype_name(*ty), dims)
            }
            ValueType::Sequence(_) => ("sequence".to_string(), Vec::new()),
            ValueType::Map { .. } => ("map".to_string(), Vec::new()),
            ValueType::Optional(_) => ("optional".to_string(), Vec::new()),
        };
        Self { name: name.to_string(), dtype, shape }
    }
}

/// ONNX's lower-case name of an element type (`float32`, `int64`, ...).
fn dtype_name(ty: ort::value::TensorElementType) -> String {
    use ort::value::TensorElementType as T;
    match ty {
        T::Float32 => "float32".into(),
        T::Float64 => "float64".into(),
        T::Float16 => "float16".into(),
        T::Bfloat16 => "bfloat16".into(),
        T::Int8 => "int8".into(),
        T::Int16 => "int16".into(),
        T::Int32 => "int32".into(),
        T::Int64 => "int64".into(),
        T::Uint8 => "uint8".into(),
        T::Uint16 => "uint16".into(),
        T::Uint32 => "uint32".into(),
        T::Uint64 => "uint64".into(),
        T::Bool => "bool".into(),
        T::String => "string".into(),
        other => other.to_string(),
    }
}

/// What a model file declares: inputs, outputs and metadata.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelInfo {
    /// The model file.
    pub path: PathBuf,
    /// Declared inputs, in order.
    pub inputs: Vec<TensorInfo>,
    /// Declared outputs, in order.
    pub outputs: Vec<TensorInfo>,
    /// Custom metadata (`metadata_props`), sorted by key.
    pub metadata: BTreeMap<String, String>,
    /// The producer (e.g. `pytorch`), when declared.
    pub producer: Option<String>,
    /// The graph name, when declared.
    pub graph_name: Option<String>,
}

/// A named f32 tensor returned by [`Model::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutputTensor {
    /// The output's name.
    pub name: String,
    /// Its concrete shape.
    pub shape: Vec<usize>,
    /// Its values in C order.
    pub data: Vec<f32>,
}

/// A loaded ONNX model with one ONNX Runtime session.
///
/// Running takes `&mut self` (ONNX Runtime's sessions are used by one thread
/// at a time): use one `Model` per worker thread.
pub struct Model {
    session: Session,
    info: ModelInfo,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model").field("info", &self.info).finish_non_exhaustive()
    }
}

impl Model {
    /// Loads `path` with `options`, loading ONNX Runtime first if needed.
    ///
    /// # Errors
    /// [`InferError::Core`] when the file cannot be read; those of
    /// [`runtime::environment`] when no runtime loads;
    /// [`InferError::ModelLoad`] when the file is empty or ONNX Runtime
    /// refuses it (not ONNX, truncated, unsupported operators);
    /// [`InferError::Runtime`] when its metadata cannot be read.
    pub fn load(path: &Path, options: &SessionOptions) -> Result<Self, InferError> {
        let bytes = std::fs::read(path).map_err(|e| parse3d_core::CoreError::io(path, e))?;
        Self::from_bytes(&bytes, path, options)
    }

    /// Loads a model from its ONNX bytes (named `path` in errors and in
    /// [`ModelInfo::path`]), loading ONNX Runtime first if needed.
    ///
    /// # Errors
    /// Those of [`runtime::environment`] when no runtime loads;
    /// [`InferError::ModelLoad`] when the bytes are empty or ONNX Runtime
    /// refuses them; [`InferError::Runtime`] when the metadata cannot be read.
    pub fn from_bytes(bytes: &[u8], path: &Path, options: &SessionOptions) -> Result<Self, InferError> {
        if bytes.is_empty() {
            return Err(InferError::ModelLoad { path: path.to_path_buf(), detail: "the file is empty".into() });
        }
        let env = runtime::environment()?;
        let session = build_session(&env, bytes, options)
            .map_err(|e| InferError::ModelLoad { path: path.to_path_buf(), detail: e.to_string() })?;
        let info = describe(path, &session)?;
        Ok(Self { session, info })
    }

    /// What the model declares.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// Runs the model on f32 inputs given as `(name, shape, values)` and
    /// returns every output, converted to f32, in the model's output order.
    ///
    /// # Errors
    /// [`InferError::Core`] when an input's values do not match its shape;
    /// [`InferError::Runtime`] when ONNX Runtime fails (unknown input name,
    /// wrong shape for the model); [`InferError::BadOutput`] for an output
    /// that is not a float32 tensor.
    pub fn run(&mut self, inputs: &[(&str, &[usize], &[f32])]) -> Result<Vec<OutputTensor>, InferError> {
        let path = self.info.path.display().to_string();
        let mut values = Vec::with_capacity(inputs.len());
        for (name, shape, data) in inputs {
            let n: usize = shape.iter().product();
            if n != data.len() {
                return Err(parse3d_core::CoreError::shape(
                    format!("input {name:?} of {path}"),
                    format!("{n} values for shape {shape:?}"),
                    format!("{} values", data.len()),
                )
                .into());
            }
            let t = Tensor::from_array((shape.to_vec(), data.to_vec()))
                .map_err(|e| InferError::runtime(format!("{path}: creating input {name:?}"), e))?;
            values.push((std::borrow::Cow::<str>::Owned(name.to_string()), ort::session::SessionInputValue::from(t)));
        }
        let outputs =
            self.session.run(values).map_err(|e| InferError::runtime(format!("{path}: running the model"), e))?;
        let mut result = Vec::with_capacity(outputs.len());
        for (name, value) in outputs.iter() {
            let (shape, data) = value.try_extract_tensor::<f32>().map_err(|e| InferError::BadOutput {
                model: self.info.path.clone(),
                output: name.to_string(),
                detail: format!("expected a float32 tensor: {e}"),
            })?;
            let shape = shape.iter().map(|&d| d.max(0) as usize).collect();
            result.push(OutputTensor { name: name.to_string(), shape, data: data.to_vec() });
        }
        Ok(result)
    }
}

fn build_session(env: &ort::environment::Environment, bytes: &[u8], options: &SessionOptions) -> ort::Result<Session> {
    let mut builder = Session::builder(env)?.with_optimization_level(GraphOptimizationLevel::Level3)?;
    if let Some(t) = options.threads {
        builder = builder.with_intra_threads(t.max(1))?.with_inter_threads(1)?;
    }
    match options.provider {
        ExecutionProvider::Cpu => {
            builder = builder.with_execution_providers([ort::ep::CPU::default().build()])?;
        }
    }
    builder.commit_from_memory(bytes)
}

fn describe(path: &Path, session: &Session) -> Result<ModelInfo, InferError> {
    let ctx = format!("{}: reading the model's metadata", path.display());
    let meta = session.metadata().map_err(|e| InferError::runtime(&ctx, e))?;
    let mut metadata = BTreeMap::new();
    for key in meta.custom_keys().map_err(|e| InferError::runtime(&ctx, e))? {
        if let Some(v) = meta.custom(&key) {
            metadata.insert(key, v);
        }
    }
    Ok(ModelInfo {
        path: path.to_path_buf(),
        inputs: session.inputs().iter().map(|o| TensorInfo::from_ort(o.name(), o.dtype())).collect(),
        outputs: session.outputs().iter().map(|o| TensorInfo::from_ort(o.name(), o.dtype())).collect(),
        metadata,
        producer: meta.producer().filter(|s| !s.is_empty()),
        graph_name: meta.name().filter(|s| !s.is_empty()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dims_display() {
        let t = TensorInfo {
            name: "x".into(),
            dtype: "float32".into(),
            shape: vec![Dim::Symbolic("batch".into()), Dim::Fixed(3), Dim::Symbolic(String::new())],
        };
        assert_eq!(t.shape_string(), "[batch, 3, ?]");
    }

    #[test]
    fn unknown_provider_is_an_error() {
        assert_eq!(ExecutionProvider::parse("CPU").unwrap(), ExecutionProvider::Cpu);
        assert!(ExecutionProvider::parse("cuda").is_err());
    }
}
