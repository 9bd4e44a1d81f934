//! The two 3D-PRNN contracts (MODELS.md, "`prnn-encoder`" and
//! "`prnn-step`"): a depth encoder and the one-step model of the
//! autoregressive cuboid generator. Unlike the layout contracts they bind
//! tensors by their exact names (several inputs, state tensors); the LSTM's
//! hidden size comes from the `parse3d.hidden` metadata or the declared
//! state shape (400 when neither says). [`check_encoder`] and
//! [`check_step`] run at load time, [`finish_step`] on every step's outputs.

use std::path::Path;

use super::meta;
use crate::InferError;
use crate::session::{Dim, ModelInfo, OutputTensor, TensorInfo};

/// The encoder's depth input side (pixels).
pub const DEPTH_SIZE: usize = 64;
/// The encoder's feature length.
pub const FEATURE: usize = 32;
/// The step model's previous-step input: 6 values then the one-hot axis.
pub const PREV: usize = 9;
/// The mixture components of the step model's density head.
pub const COMPONENTS: usize = 20;
/// The LSTM layers.
pub const LAYERS: usize = 3;
/// The hidden size when neither metadata nor shapes say.
pub const DEFAULT_HIDDEN: usize = 400;
/// The metadata key of the LSTM hidden size.
pub const HIDDEN_KEY: &str = "parse3d.hidden";
/// The encoder contract's name.
pub const ENCODER: &str = "prnn-encoder";
/// The step contract's name.
pub const STEP: &str = "prnn-step";

/// One dimension of a 3D-PRNN tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum D {
    /// 1, or symbolic.
    One,
    /// Exactly this many.
    N(usize),
    /// The LSTM hidden size.
    Hidden,
}

/// What an output's values must hold at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Range {
    /// Any finite value.
    Any,
    /// In [0, 1].
    Probability,
    /// In [0, 1], summing to 1 over the last axis.
    Distribution,
    /// Strictly positive.
    Positive,
    /// In (-1, 1).
    Correlation,
}

const ENCODER_INPUTS: &[(&str, &[D])] = &[("depth", &[D::One, D::One, D::N(DEPTH_SIZE), D::N(DEPTH_SIZE)])];
const ENCODER_OUTPUTS: &[(&str, &[D], Range)] = &[("feature", &[D::One, D::N(FEATURE)], Range::Any)];
const STATE: &[D] = &[D::N(LAYERS), D::One, D::Hidden];
const STEP_INPUTS: &[(&str, &[D])] =
    &[("prev", &[D::One, D::N(PREV)]), ("feature", &[D::One, D::N(FEATURE)]), ("h", STATE), ("c", STATE)];
const STEP_OUTPUTS: &[(&str, &[D], Range)] = &[
    ("pi", &[D::One, D::N(COMPONENTS)], Range::Distribution),
    ("mu", &[D::One, D::N(COMPONENTS), D::N(2)], Range::Any),
    ("sigma", &[D::One, D::N(COMPONENTS), D::N(2)], Range::Positive),
    ("rho", &[D::One, D::N(COMPONENTS)], Range::Correlation),
    ("stop", &[D::One, D::One], Range::Probability),
    ("rotation_axis", &[D::One, D::One], Range::Probability),
    ("rotation", &[D::One, D::One], Range::Any),
    ("symmetry", &[D::One, D::One], Range::Probability),
    ("h_out", STATE, Range::Any),
    ("c_out", STATE, Range::Any),
];

/// A model checked against `prnn-encoder` or `prnn-step`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrnnBinding {
    /// `prnn-encoder` or `prnn-step`.
    pub contract: &'static str,
    /// The LSTM hidden size (the encoder's is 0).
    pub hidden: usize,
}

impl PrnnBinding {
    /// The concrete state shape `[3, 1, hidden]`.
    pub fn state_shape(&self) -> [usize; 3] {
        [LAYERS, 1, self.hidden]
    }
}

/// Checks a depth encoder: input `depth [1, 1, 64, 64]`, output
/// `feature [1, 32]`, float32, and `parse3d.contract` (when present)
/// naming `prnn-encoder`.
///
/// # Errors
/// [`InferError::ContractMismatch`] naming what was expected and found.
pub fn check_encoder(info: &ModelInfo) -> Result<PrnnBinding, InferError> {
    declared(info, ENCODER)?;
    let b = PrnnBinding { contract: ENCODER, hidden: 0 };
    check_io(info, &b, ENCODER_INPUTS, ENCODER_OUTPUTS)?;
    Ok(b)
}

/// Checks a step model against `prnn-step` (MODELS.md), taking the hidden
/// size from `parse3d.hidden`, else a fixed size of `h`, else 400.
///
/// # Errors
/// [`InferError::ContractMismatch`] naming what was expected and found;
/// [`InferError::BadOption`] for a `parse3d.hidden` that is not a positive
/// integer.
pub fn check_step(info: &ModelInfo) -> Result<PrnnBinding, InferError> {
    declared(info, STEP)?;
    let hidden = match info.metadata.get(HIDDEN_KEY) {
        Some(v) => v.trim().parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| InferError::BadOption {
            key: format!("{}: metadata {HIDDEN_KEY}", info.path.display()),
            value: v.clone(),
            expected: "a positive integer (the LSTM hidden size)".into(),
        })?,
        None => match info.inputs.iter().find(|t| t.name == "h").and_then(|t| t.shape.get(2)) {
            Some(Dim::Fixed(n)) => *n,
            _ => DEFAULT_HIDDEN,
        },
    };
    let b = PrnnBinding { contract: STEP, hidden };
    check_io(info, &b, STEP_INPUTS, STEP_OUTPUTS)?;
    Ok(b)
}

fn declared(info: &ModelInfo, want: &str) -> Result<(), InferError> {
    match info.metadata.get(meta::CONTRACT) {
        Some(name) if name.trim() != want => {
            Err(InferError::mismatch(&info.path, want, format!("the model declares {} = {name:?}", meta::CONTRACT)))
        }
        _ => Ok(()),
    }
}

fn concrete(b: &PrnnBinding, spec: &[D]) -> Vec<usize> {
    spec.iter()
        .map(|d| match d {
            D::One => 1,
            D::N(n) => *n,
            D::Hidden => b.hidden,
        })
        .collect()
}

fn fits(t: &TensorInfo, want: &[usize]) -> bool {
    t.dtype == "float32"
        && t.shape.len() == want.len()
        && t.shape.iter().zip(want).all(|(d, &w)| match d {
            Dim::Fixed(n) => *n == w,
            Dim::Symbolic(_) => true,
        })
}

fn check_io(
    info: &ModelInfo,
    b: &PrnnBinding,
    inputs: &[(&str, &[D])],
    outputs: &[(&str, &[D], Range)],
) -> Result<(), InferError> {
    let wanted =
        inputs.iter().map(|(n, s)| ("input", *n, *s)).chain(outputs.iter().map(|(n, s, _)| ("output", *n, *s)));
    for (side, name, spec) in wanted {
        let list = if side == "input" { &info.inputs } else { &info.outputs };
        let want = concrete(b, spec);
        let found = list.iter().find(|t| t.name == name).ok_or_else(|| {
            InferError::mismatch(
                &info.path,
                b.contract,
                format!("expected an {side} named {name:?} of shape {want:?}, found {}", names(list)),
            )
        })?;
        if !fits(found, &want) {
            return Err(InferError::mismatch(
                &info.path,
                b.contract,
                format!(
                    "{side} {name:?}: expected float32 of shape {want:?}, found {} {}",
                    found.dtype,
                    found.shape_string()
                ),
            ));
        }
    }
    if info.inputs.len() != inputs.len() {
        return Err(InferError::mismatch(
            &info.path,
            b.contract,
            format!("expected exactly {} inputs, found {}", inputs.len(), names(&info.inputs)),
        ));
    }
    Ok(())
}

fn names(list: &[TensorInfo]) -> String {
    let v: Vec<String> = list.iter().map(|t| format!("{} {}", t.name, t.shape_string())).collect();
    if v.is_empty() { "none".into() } else { v.join(", ") }
}

/// One step's outputs, checked (shapes, finiteness, ranges).
#[derive(Debug, Clone, PartialEq)]
pub struct StepTensors {
    /// Mixture weights, `[20]`, summing to 1.
    pub pi: Vec<f32>,
    /// Means `[20 x 2]` (size, centre), row-major.
    pub mu: Vec<f32>,
    /// Standard deviations `[20 x 2]`, positive.
    pub sigma: Vec<f32>,
    /// Correlations `[20]`, in (-1, 1).
    pub rho: Vec<f32>,
    /// `[stop, rotation_axis, rotation, symmetry]`.
    pub flags: [f32; 4],
    /// The new LSTM state `h`, `[3 x 1 x hidden]`.
    pub h: Vec<f32>,
    /// The new LSTM state `c`.
    pub c: Vec<f32>,
}

/// The encoder's feature from its raw outputs.
///
/// # Errors
/// [`InferError::BadOutput`] when `feature` is missing, of another shape or
/// not finite.
pub fn finish_encoder(model: &Path, b: &PrnnBinding, raw: Vec<OutputTensor>) -> Result<Vec<f32>, InferError> {
    let mut got = take(model, b, raw, ENCODER_OUTPUTS)?;
    Ok(got.swap_remove(0))
}

/// Checks a step's raw outputs against the contract.
///
/// # Errors
/// [`InferError::BadOutput`] naming the output when one is missing, of
/// another shape, not finite or outside its range (`pi` a distribution,
/// `sigma` positive, `rho` in (-1, 1), flags in [0, 1]).
pub fn finish_step(model: &Path, b: &PrnnBinding, raw: Vec<OutputTensor>) -> Result<StepTensors, InferError> {
    let mut got = take(model, b, raw, STEP_OUTPUTS)?.into_iter();
    let mut next = || got.next().unwrap_or_default();
    let (pi, mu, sigma, rho) = (next(), next(), next(), next());
    let mut flags = [0.0; 4];
    for f in &mut flags {
        *f = next().first().copied().unwrap_or_default();
    }
    Ok(StepTensors { pi, mu, sigma, rho, flags, h: next(), c: next() })
}

fn take(
    model: &Path,
    b: &PrnnBinding,
    mut raw: Vec<OutputTensor>,
    spec: &[(&str, &[D], Range)],
) -> Result<Vec<Vec<f32>>, InferError> {
    let mut out = Vec::with_capacity(spec.len());
    for (name, shape, range) in spec {
        let bad = |detail: String| InferError::BadOutput { model: model.to_path_buf(), output: (*name).into(), detail };
        let pos =
            raw.iter().position(|t| t.name == *name).ok_or_else(|| bad("missing from the run's outputs".into()))?;
        let t = raw.swap_remove(pos);
        let want = concrete(b, shape);
        if t.shape != want {
            return Err(bad(format!("expected shape {want:?} ({}), found {:?}", b.contract, t.shape)));
        }
        if let Some(i) = t.data.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("non-finite value (NaN or inf) at flat index {i}")));
        }
        check_range(&t.data, *range).map_err(bad)?;
        out.push(t.data);
    }
    Ok(out)
}

fn check_range(v: &[f32], range: Range) -> Result<(), String> {
    let outside = |lo: f32, hi: f32| v.iter().find(|x| !(lo..=hi).contains(*x)).copied();
    let eps = 1e-4;
    match range {
        Range::Any => Ok(()),
        Range::Probability => outside(-eps, 1.0 + eps).map_or(Ok(()), |x| Err(format!("holds {x}, outside [0, 1]"))),
        Range::Distribution => {
            if let Some(x) = outside(-eps, 1.0 + eps) {
                return Err(format!("holds {x}, outside [0, 1] (mixture weights must be a softmax)"));
            }
            let s: f32 = v.iter().sum();
            if (s - 1.0).abs() > 1e-3 {
                return Err(format!("sums to {s}, expected 1 (mixture weights must be a softmax)"));
            }
            Ok(())
        }
        Range::Positive => v
            .iter()
            .find(|x| **x <= 0.0)
            .map_or(Ok(()), |x| Err(format!("holds {x}, expected > 0 (standard deviations)"))),
        Range::Correlation => v
            .iter()
            .find(|x| x.abs() >= 1.0)
            .map_or(Ok(()), |x| Err(format!("holds {x}, expected inside (-1, 1) (correlations)"))),
    }
}

#[cfg(test)]
mod tests;
