//! Contract `region-class`: a region classifier for Eq. 4.4 of the scene
//! parser (MODELS.md, "`region-class`").
//!
//! Input `[1, 6, 64, 64]` float32: the crop of one region that
//! `parse3d_scene::classify::region_crop` builds (RGB in [0, 1], depth / 10 m,
//! height above the floor / 3 m, the region mask; the bounding box grown by
//! 10 % per side, square). Output `[1, C + 1]` float32 logits: the `C`
//! classes named by the metadata key [`CLASSES_KEY`] (comma-separated), then
//! "non-object". The batch may be symbolic, and so may the crop's height and
//! width (parse3d feeds 64 x 64); the channel and class counts may not.
//!
//! Binding, first source wins: the metadata's `parse3d.input` and
//! `parse3d.outputs` (`logits=NAME`), then an input named `crop` and an
//! output named `logits`, then the only input and the only output. A model
//! whose metadata declares another contract is refused.

use crate::InferError;
use crate::contract::meta;
use crate::contract::outputs::softmax_rows;
use crate::contract::overrides::parse_output_map;
use crate::session::{Dim, Model, ModelInfo, SessionOptions, TensorInfo};

/// The contract's name, as in `parse3d.contract`.
pub const NAME: &str = "region-class";
/// The metadata key of the class names (comma-separated, non-object excluded).
pub const CLASSES_KEY: &str = "parse3d.classes";
/// Input channels: R, G, B, depth, height, mask.
pub const CHANNELS: usize = 6;
/// The crop side, pixels.
pub const CROP_SIZE: usize = 64;
/// The output role.
pub const OUTPUT_ROLE: &str = "logits";

/// How a model is bound to the contract.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RegionClassBinding {
    /// The crop input's name.
    pub input: String,
    /// The logits output's name.
    pub output: String,
    /// The object classes, in output order (the non-object class follows).
    pub classes: Vec<String>,
}

fn mismatch(info: &ModelInfo, detail: impl Into<String>) -> InferError {
    InferError::mismatch(&info.path, NAME, detail)
}

/// The class names of the metadata: trimmed, non-empty, distinct.
///
/// # Errors
/// [`InferError::ContractMismatch`] when [`CLASSES_KEY`] is absent;
/// [`InferError::BadOption`] when a name is empty or repeated.
pub fn classes(info: &ModelInfo) -> Result<Vec<String>, InferError> {
    let raw = info.metadata.get(CLASSES_KEY).ok_or_else(|| {
        mismatch(info, format!("metadata {CLASSES_KEY} is missing: it must list the class names, comma-separated"))
    })?;
    let names: Vec<String> = raw.split(',').map(|s| s.trim().to_string()).collect();
    let bad = |why: &str| InferError::BadOption {
        key: format!("{}: metadata {CLASSES_KEY}", info.path.display()),
        value: raw.clone(),
        expected: format!("comma-separated class names, {why}"),
    };
    if names.iter().any(String::is_empty) {
        return Err(bad("none empty"));
    }
    if names.iter().enumerate().any(|(i, n)| names[..i].contains(n)) {
        return Err(bad("each once"));
    }
    Ok(names)
}

/// Picks the tensor named by metadata `key`'s value, else the one named
/// `default`, else the only one.
fn pick<'a>(
    info: &ModelInfo,
    tensors: &'a [TensorInfo],
    declared: Option<&str>,
    default: &str,
    what: &str,
) -> Result<&'a TensorInfo, InferError> {
    let names = || tensors.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ");
    if let Some(n) = declared {
        return tensors
            .iter()
            .find(|t| t.name == n)
            .ok_or_else(|| mismatch(info, format!("the metadata names {what} {n:?}, the model has [{}]", names())));
    }
    if let Some(t) = tensors.iter().find(|t| t.name == default) {
        return Ok(t);
    }
    match tensors {
        [t] => Ok(t),
        _ => Err(mismatch(info, format!("expected one {what} or one named {default:?}, found [{}]", names()))),
    }
}

/// Whether a declared dimension accepts `n`: fixed at `n`, or symbolic when `symbolic_ok`.
fn dim_fits(d: &Dim, n: usize, symbolic_ok: bool) -> bool {
    match d {
        Dim::Fixed(k) => *k == n,
        Dim::Symbolic(_) => symbolic_ok,
    }
}

/// Checks `info` against the contract (module docs).
///
/// # Errors
/// [`InferError::ContractMismatch`] naming what was expected and found: the
/// metadata declares another contract or lacks [`CLASSES_KEY`], the input or
/// the output cannot be found, is not float32, or has another shape;
/// [`InferError::BadOption`] for a malformed class list or `parse3d.outputs`.
pub fn check(info: &ModelInfo) -> Result<RegionClassBinding, InferError> {
    if let Some(c) = info.metadata.get(meta::CONTRACT).filter(|c| c.trim() != NAME) {
        return Err(mismatch(info, format!("its metadata declares contract {c:?}")));
    }
    let classes = classes(info)?;
    let declared_outputs = match info.metadata.get(meta::OUTPUTS) {
        Some(v) => parse_output_map(&format!("{}: metadata {}", info.path.display(), meta::OUTPUTS), v)?,
        None => Default::default(),
    };
    let input = pick(info, &info.inputs, info.metadata.get(meta::INPUT).map(String::as_str), "crop", "input")?;
    let output =
        pick(info, &info.outputs, declared_outputs.get(OUTPUT_ROLE).map(String::as_str), OUTPUT_ROLE, "output")?;
    for (t, role) in [(input, "input"), (output, "output")] {
        if t.dtype != "float32" {
            return Err(mismatch(info, format!("{role} {:?}: expected float32, found {}", t.name, t.dtype)));
        }
    }
    let s = &input.shape;
    let input_ok = s.len() == 4
        && dim_fits(&s[0], 1, true)
        && dim_fits(&s[1], CHANNELS, false)
        && dim_fits(&s[2], CROP_SIZE, true)
        && dim_fits(&s[3], CROP_SIZE, true);
    if !input_ok {
        return Err(mismatch(
            info,
            format!(
                "input {:?}: expected [1, {CHANNELS}, {CROP_SIZE}, {CROP_SIZE}] (RGB, depth, height, mask), found {}",
                input.name,
                input.shape_string()
            ),
        ));
    }
    let n = classes.len() + 1;
    let o = &output.shape;
    if !(o.len() == 2 && dim_fits(&o[0], 1, true) && dim_fits(&o[1], n, false)) {
        return Err(mismatch(
            info,
            format!(
                "output {:?}: expected [1, {n}] ({} classes of {CLASSES_KEY} and non-object), found {}",
                output.name,
                classes.len(),
                output.shape_string()
            ),
        ));
    }
    Ok(RegionClassBinding { input: input.name.clone(), output: output.name.clone(), classes })
}

/// A loaded region classifier, checked against the contract.
#[derive(Debug)]
pub struct RegionClassModel {
    model: Model,
    binding: RegionClassBinding,
}

impl RegionClassModel {
    /// Loads `path` and checks it against the contract.
    ///
    /// # Errors
    /// Those of [`Model::load`] and of [`check`].
    pub fn load(path: &std::path::Path, options: &SessionOptions) -> Result<Self, InferError> {
        let model = Model::load(path, options)?;
        let binding = check(model.info())?;
        Ok(Self { model, binding })
    }

    /// The binding: input and output names, the class names.
    pub fn binding(&self) -> &RegionClassBinding {
        &self.binding
    }

    /// The object classes, in output order.
    pub fn classes(&self) -> &[String] {
        &self.binding.classes
    }

    /// The logits of one planar `[6, 64, 64]` crop, checked: shape `[1, C + 1]`, finite.
    ///
    /// # Errors
    /// Those of [`Model::run`] (a crop of another length among them);
    /// [`InferError::BadOutput`] when the output is missing, of another
    /// shape, or not finite.
    pub fn logits(&mut self, crop: &[f32]) -> Result<Vec<f32>, InferError> {
        let shape = [1, CHANNELS, CROP_SIZE, CROP_SIZE];
        let out = self.model.run(&[(self.binding.input.as_str(), &shape[..], crop)])?;
        let name = &self.binding.output;
        let bad = |detail: String| InferError::BadOutput {
            model: self.model.info().path.clone(),
            output: name.clone(),
            detail,
        };
        let t =
            out.into_iter().find(|t| t.name == *name).ok_or_else(|| bad("missing from the run's outputs".into()))?;
        let n = self.binding.classes.len() + 1;
        if t.shape != [1, n] {
            return Err(bad(format!("expected shape [1, {n}] (classes and non-object), found {:?}", t.shape)));
        }
        if let Some(v) = t.data.iter().find(|v| !v.is_finite()) {
            return Err(bad(format!("expected finite logits, found {v}")));
        }
        Ok(t.data)
    }

    /// The class probabilities (softmax of [`logits`](Self::logits)): the
    /// classes, then non-object.
    ///
    /// # Errors
    /// Those of [`logits`](Self::logits).
    pub fn probabilities(&mut self, crop: &[f32]) -> Result<Vec<f32>, InferError> {
        let mut p = self.logits(crop)?;
        let n = p.len();
        softmax_rows(&mut p, n);
        Ok(p)
    }
}

// The crop parse3d-scene builds is the one the contract takes.
const _: () =
    assert!(CROP_SIZE == parse3d_scene::classify::CROP_SIZE && CHANNELS == parse3d_scene::classify::CROP_CHANNELS);

/// The model as the scene pipeline's region classifier (Eq. 4.4's `P(c|r)` and `P(b|r)`), for
/// `parse3d_scene::pipeline::parse_scene_classified` and `parse_frame_files_classified`.
impl parse3d_scene::classify::RegionClassifier for RegionClassModel {
    fn classes(&self) -> &[String] {
        RegionClassModel::classes(self)
    }

    fn crop_size(&self) -> usize {
        CROP_SIZE
    }

    fn classify(&mut self, crop: &[f32]) -> Result<Vec<f64>, parse3d_scene::SceneError> {
        let p =
            self.probabilities(crop).map_err(|e| parse3d_scene::SceneError::Classifier { detail: e.to_string() })?;
        Ok(p.into_iter().map(f64::from).collect())
    }
}

#[cfg(test)]
mod tests;
