//! Model contracts: what a network must take and give for parse3d to use it,
//! and the check of a model against one before it runs.
//!
//! A contract fixes the input (channels, size, value range), every output
//! (role, channels, shape) and whether heat-map outputs are logits or
//! probabilities. MODELS.md documents each contract and the metadata keys.
//! A model's binding to its contract comes, per item, from (first wins):
//! explicit [`Overrides`] (CLI flags, Python arguments), the model's ONNX
//! metadata (`parse3d.*` keys, see [`meta`]), then names and shapes: an
//! output named like its role (or a known alias such as HorizonNet's `bon`
//! and `cor`), else the one remaining output whose shape fits.
//!
//! ```
//! use parse3d_infer::contract::ContractKind;
//! let c = ContractKind::parse("layout-1d")?.spec();
//! assert_eq!(c.input.channels, 3);
//! assert_eq!((c.height, c.width), (512, 1024));
//! # Ok::<(), parse3d_infer::InferError>(())
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::InferError;
use crate::session::{Dim, ModelInfo, OutputTensor, TensorInfo};

/// The ONNX metadata keys parse3d reads (`metadata_props` of the model).
pub mod meta {
    /// The contract name, e.g. `layout-1d`.
    pub const CONTRACT: &str = "parse3d.contract";
    /// The name of the image input.
    pub const INPUT: &str = "parse3d.input";
    /// Output names by role, `role=name` pairs separated by commas, e.g.
    /// `boundary=bon,corner=cor`.
    pub const OUTPUTS: &str = "parse3d.outputs";
    /// `logits` or `probabilities`: what the heat-map outputs hold.
    pub const CORNER_OUTPUT: &str = "parse3d.corner_output";
}

/// The contracts parse3d knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ContractKind {
    /// HorizonNet-style 1-D layout network on a 512 x 1024 panorama.
    Layout1d,
    /// LayoutNet-style 2-D boundary/corner maps from RGB plus a Manhattan line map.
    Layout2d,
    /// LayoutNet's perspective head: edge maps, 8 keypoint maps, 11 room-type scores.
    LayoutPerspective,
}

impl ContractKind {
    /// Every contract, in the order they are tried.
    pub const ALL: [ContractKind; 3] = [Self::Layout1d, Self::Layout2d, Self::LayoutPerspective];

    /// The contract's name as written in metadata and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Layout1d => "layout-1d",
            Self::Layout2d => "layout-2d",
            Self::LayoutPerspective => "layout-perspective",
        }
    }

    /// Parses a contract name (case-insensitive; `_` accepted for `-`).
    pub fn parse(name: &str) -> Result<Self, InferError> {
        let n = name.trim().to_ascii_lowercase().replace('_', "-");
        Self::ALL
            .into_iter()
            .find(|k| k.name() == n)
            .ok_or_else(|| InferError::UnknownContract { name: name.to_string() })
    }

    /// Whether the contract takes an equirectangular panorama.
    pub fn is_panorama(self) -> bool {
        !matches!(self, Self::LayoutPerspective)
    }

    /// The contract's specification.
    pub fn spec(self) -> ContractSpec {
        use DimSpec::*;
        let out = |role, aliases, shape: Vec<DimSpec>, activated| OutputSpec { role, aliases, shape, activated };
        match self {
            Self::Layout1d => ContractSpec {
                kind: self,
                input: InputSpec { channels: 3, description: "RGB in [0, 1]" },
                height: 512,
                width: 1024,
                free_size: false,
                outputs: vec![
                    out("boundary", &["bon", "y_bon"], vec![Batch, Exact(2), Width], false),
                    out("corner", &["cor", "y_cor"], vec![Batch, Exact(1), Width], true),
                ],
                default_activation: Activation::Logits,
            },
            Self::Layout2d => ContractSpec {
                kind: self,
                input: InputSpec { channels: 6, description: "RGB in [0, 1] then a 3-channel Manhattan line map" },
                height: 512,
                width: 1024,
                free_size: false,
                outputs: vec![
                    out("edges", &["edge", "edg", "boundary"], vec![Batch, Exact(3), Height, Width], true),
                    out("corners", &["corner", "cor"], vec![Batch, Exact(1), Height, Width], true),
                ],
                default_activation: Activation::Probabilities,
            },
            Self::LayoutPerspective => ContractSpec {
                kind: self,
                input: InputSpec { channels: 3, description: "RGB in [0, 1]" },
                height: 512,
                width: 512,
                free_size: true,
                outputs: vec![
                    out("edges", &["edge", "edg"], vec![Batch, Exact(3), Height, Width], true),
                    out("keypoints", &["corners", "kp", "keypoint"], vec![Batch, Exact(8), Height, Width], true),
                    out("room_type", &["type", "roomtype", "room"], vec![Batch, Exact(11)], true),
                ],
                default_activation: Activation::Probabilities,
            },
        }
    }
}

impl std::fmt::Display for ContractKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the heat-map outputs of a model hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// Raw scores: parse3d applies a sigmoid (a softmax for room-type scores).
    Logits,
    /// Probabilities in [0, 1], used as they are.
    Probabilities,
}

impl Activation {
    /// Parses `logits` or `probabilities` (also `probs`, `sigmoid`).
    pub fn parse(key: &str, value: &str) -> Result<Self, InferError> {
        match value.trim().to_ascii_lowercase().as_str() {
            "logits" | "logit" => Ok(Self::Logits),
            "probabilities" | "probability" | "probs" | "sigmoid" => Ok(Self::Probabilities),
            _ => Err(InferError::BadOption {
                key: key.to_string(),
                value: value.to_string(),
                expected: "`logits` or `probabilities`".into(),
            }),
        }
    }

    /// `logits` or `probabilities`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Logits => "logits",
            Self::Probabilities => "probabilities",
        }
    }
}

/// One dimension of a contract's tensor shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DimSpec {
    /// The batch: 1, or symbolic (parse3d feeds 1).
    Batch,
    /// Exactly this many (channels, classes); symbolic is refused.
    Exact(usize),
    /// The image height: the contract's, or symbolic.
    Height,
    /// The image width: the contract's, or symbolic.
    Width,
}

/// The image input of a contract.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputSpec {
    /// Channels (`[1, channels, H, W]`).
    pub channels: usize,
    /// What the channels hold.
    pub description: &'static str,
}

/// One output of a contract.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSpec {
    /// The role, also the default output name (`boundary`, `corner`, ...).
    pub role: &'static str,
    /// Other names recognised for this role (e.g. HorizonNet's `bon`).
    pub aliases: &'static [&'static str],
    /// The shape.
    pub shape: Vec<DimSpec>,
    /// Whether the output is a heat map / score that is logits or
    /// probabilities (as opposed to a value such as HorizonNet's boundary
    /// angles in radians).
    pub activated: bool,
}

/// A contract's full specification.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ContractSpec {
    /// Which contract.
    pub kind: ContractKind,
    /// The image input (`[1, C, H, W]`, float32).
    pub input: InputSpec,
    /// The input height the contract uses (and feeds a symbolic height).
    pub height: usize,
    /// The input width the contract uses (and feeds a symbolic width).
    pub width: usize,
    /// Whether a model may fix another size (perspective models); otherwise
    /// a fixed size must equal `height x width`.
    pub free_size: bool,
    /// The outputs.
    pub outputs: Vec<OutputSpec>,
    /// What heat maps hold when neither metadata nor overrides say.
    pub default_activation: Activation,
}

impl ContractSpec {
    /// The expected shape as text for a given image size, e.g. `[1, 2, 1024]`.
    pub fn shape_text(shape: &[DimSpec], h: usize, w: usize) -> String {
        let dims: Vec<String> = shape
            .iter()
            .map(|d| match d {
                DimSpec::Batch => "1".to_string(),
                DimSpec::Exact(n) => n.to_string(),
                DimSpec::Height => h.to_string(),
                DimSpec::Width => w.to_string(),
            })
            .collect();
        format!("[{}]", dims.join(", "))
    }
}

/// Where a binding's item came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// An explicit override (CLI flag, Python argument).
    Override,
    /// The model's `parse3d.*` metadata.
    Metadata,
    /// The contract's default or a name/shape match.
    Default,
}

impl Source {
    /// `override`, `metadata` or `default`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Override => "override",
            Self::Metadata => "metadata",
            Self::Default => "default",
        }
    }
}

/// Explicit choices that take precedence over a model's metadata.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Overrides {
    /// The contract.
    pub contract: Option<ContractKind>,
    /// The image input's name.
    pub input: Option<String>,
    /// Output names by role.
    pub outputs: BTreeMap<String, String>,
    /// What the heat-map outputs hold.
    pub activation: Option<Activation>,
}

/// Parses `role=name` pairs separated by commas (the `parse3d.outputs`
/// metadata value and the CLI's `--outputs`), naming `key` in errors.
pub fn parse_output_map(key: &str, text: &str) -> Result<BTreeMap<String, String>, InferError> {
    let mut map = BTreeMap::new();
    for pair in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match pair.split_once('=') {
            Some((r, n)) if !r.trim().is_empty() && !n.trim().is_empty() => {
                map.insert(r.trim().to_string(), n.trim().to_string());
            }
            _ => {
                return Err(InferError::BadOption {
                    key: key.to_string(),
                    value: text.to_string(),
                    expected: "comma-separated role=name pairs, e.g. boundary=bon,corner=cor".into(),
                });
            }
        }
    }
    Ok(map)
}

/// One output of a model bound to a contract role.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputBinding {
    /// The contract role.
    pub role: &'static str,
    /// The model's output name.
    pub name: String,
    /// The concrete shape the output will have.
    pub shape: Vec<usize>,
    /// Whether logits/probabilities applies to it.
    pub activated: bool,
    /// How the name was chosen.
    pub source: Source,
}

/// A model checked against a contract: the names and sizes to run it with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Binding {
    /// The contract.
    pub kind: ContractKind,
    /// How the contract was chosen.
    pub contract_source: Source,
    /// The model's image input name.
    pub input: String,
    /// The concrete input shape `[1, C, H, W]`.
    pub input_shape: [usize; 4],
    /// Outputs in the contract's order.
    pub outputs: Vec<OutputBinding>,
    /// What the heat-map outputs hold.
    pub activation: Activation,
    /// How the activation was chosen.
    pub activation_source: Source,
}

impl Binding {
    /// Input height.
    pub fn height(&self) -> usize {
        self.input_shape[2]
    }

    /// Input width.
    pub fn width(&self) -> usize {
        self.input_shape[3]
    }

    /// The binding of `role`.
    pub fn output(&self, role: &str) -> Option<&OutputBinding> {
        self.outputs.iter().find(|o| o.role == role)
    }
}

fn tensor_list(ts: &[TensorInfo]) -> String {
    let items: Vec<String> = ts.iter().map(|t| format!("{} ({} {})", t.name, t.dtype, t.shape_string())).collect();
    if items.is_empty() { "none".into() } else { items.join(", ") }
}

/// Checks one declared shape against a contract shape. `size` holds the
/// `(H, W)` fixed so far (the input's); symbolic H/W take the contract's.
fn shape_fits(found: &[Dim], spec: &[DimSpec], h: usize, w: usize) -> Option<Vec<usize>> {
    if found.len() != spec.len() {
        return None;
    }
    let mut out = Vec::with_capacity(spec.len());
    for (f, s) in found.iter().zip(spec) {
        let want = match s {
            DimSpec::Batch => 1,
            DimSpec::Exact(n) => *n,
            DimSpec::Height => h,
            DimSpec::Width => w,
        };
        match f {
            Dim::Fixed(n) if *n == want => out.push(want),
            Dim::Symbolic(_) if !matches!(s, DimSpec::Exact(_)) => out.push(want),
            _ => return None,
        }
    }
    Some(out)
}

/// Resolves which contract `info` is to be run under and checks it:
/// the override, else `parse3d.contract` metadata, else the only contract
/// the model's inputs and outputs fit.
pub fn resolve(info: &ModelInfo, overrides: &Overrides) -> Result<Binding, InferError> {
    if let Some(kind) = overrides.contract {
        return check(info, kind, Source::Override, overrides);
    }
    if let Some(name) = info.metadata.get(meta::CONTRACT) {
        let kind = ContractKind::parse(name).map_err(|_| InferError::BadOption {
            key: format!("{}: metadata {}", info.path.display(), meta::CONTRACT),
            value: name.clone(),
            expected: "one of layout-1d, layout-2d, layout-perspective".into(),
        })?;
        return check(info, kind, Source::Metadata, overrides);
    }
    let mut fits = Vec::new();
    let mut why = String::new();
    for kind in ContractKind::ALL {
        match check(info, kind, Source::Default, overrides) {
            Ok(b) => fits.push(b),
            Err(e) => {
                let _ = write!(why, "{}{kind}: {}", if why.is_empty() { "" } else { "; " }, reason(&e));
            }
        }
    }
    match fits.len() {
        1 => Ok(fits.remove(0)),
        0 => Err(InferError::NoContract {
            model: info.path.clone(),
            detail: format!("no {} metadata and it fits no contract ({why})", meta::CONTRACT),
        }),
        _ => Err(InferError::NoContract {
            model: info.path.clone(),
            detail: format!(
                "no {} metadata and it fits {}; pass the contract explicitly",
                meta::CONTRACT,
                fits.iter().map(|b| b.kind.name()).collect::<Vec<_>>().join(" and ")
            ),
        }),
    }
}

/// Why a check failed, without the model path prefix.
pub fn reason(e: &InferError) -> String {
    match e {
        InferError::ContractMismatch { detail, .. } => detail.clone(),
        other => other.to_string(),
    }
}

/// Checks `info` against contract `kind`, binding names as the module docs say.
pub fn check(
    info: &ModelInfo,
    kind: ContractKind,
    contract_source: Source,
    overrides: &Overrides,
) -> Result<Binding, InferError> {
    let spec = kind.spec();
    let path = &info.path;
    let mis = |d: String| InferError::mismatch(path, kind.name(), d);
    // The metadata's names and flags describe the contract it declares; they
    // do not apply when checking against another one.
    let declared = info.metadata.get(meta::CONTRACT).and_then(|n| ContractKind::parse(n).ok());
    let meta_get = |key: &str| if declared.is_none_or(|d| d == kind) { info.metadata.get(key) } else { None };
    // Output roles named by overrides or metadata must exist in the contract.
    let meta_map = match meta_get(meta::OUTPUTS) {
        Some(t) => parse_output_map(&format!("{}: metadata {}", path.display(), meta::OUTPUTS), t)?,
        None => BTreeMap::new(),
    };
    for map in [&overrides.outputs, &meta_map] {
        if let Some(r) = map.keys().find(|r| !spec.outputs.iter().any(|o| o.role == r.as_str())) {
            let roles: Vec<&str> = spec.outputs.iter().map(|o| o.role).collect();
            return Err(InferError::BadOption {
                key: "output role".into(),
                value: r.clone(),
                expected: format!("a role of {kind}: {}", roles.join(", ")),
            });
        }
    }
    // Input.
    let (input, src) = match (&overrides.input, meta_get(meta::INPUT)) {
        (Some(n), _) => (Some(n.clone()), "the input override"),
        (None, Some(n)) => (Some(n.clone()), "metadata parse3d.input"),
        (None, None) => (None, ""),
    };
    let input_t = match input {
        Some(name) => info.inputs.iter().find(|t| t.name == name).ok_or_else(|| {
            mis(format!("expected an input named {name:?} ({src}), found inputs {}", tensor_list(&info.inputs)))
        })?,
        None => match info.inputs.as_slice() {
            [one] => one,
            _ => {
                return Err(mis(format!(
                    "expected exactly one input (or its name given), found {} inputs: {}",
                    info.inputs.len(),
                    tensor_list(&info.inputs)
                )));
            }
        },
    };
    if info.inputs.len() != 1 {
        return Err(mis(format!("expected exactly one input, found {}", tensor_list(&info.inputs))));
    }
    let expected_in = format!("[1, {}, {}, {}]", spec.input.channels, spec.height, spec.width);
    if input_t.dtype != "float32" {
        return Err(mis(format!("input {:?}: expected dtype float32, found {}", input_t.name, input_t.dtype)));
    }
    let in_dims = &input_t.shape;
    let bad_in = || {
        mis(format!(
            "input {:?}: expected shape {expected_in} ({}{}), found {}",
            input_t.name,
            spec.input.description,
            if spec.free_size { "; any fixed H x W" } else { "" },
            input_t.shape_string()
        ))
    };
    if in_dims.len() != 4 {
        return Err(bad_in());
    }
    let dim_or = |d: &Dim, default: usize| match d {
        Dim::Fixed(n) => *n,
        Dim::Symbolic(_) => default,
    };
    let (h, w) = if spec.free_size {
        (dim_or(&in_dims[2], spec.height), dim_or(&in_dims[3], spec.width))
    } else {
        (spec.height, spec.width)
    };
    if h == 0 || w == 0 {
        return Err(bad_in());
    }
    let in_spec = [DimSpec::Batch, DimSpec::Exact(spec.input.channels), DimSpec::Height, DimSpec::Width];
    let in_shape = shape_fits(in_dims, &in_spec, h, w).ok_or_else(bad_in)?;
    let mut taken: Vec<&str> = Vec::new();
    let mut outputs = Vec::with_capacity(spec.outputs.len());
    // First the outputs named explicitly or by role/alias, then shape matches.
    let mut pending = Vec::new();
    for o in &spec.outputs {
        let named = match (overrides.outputs.get(o.role), meta_map.get(o.role)) {
            (Some(n), _) => Some((n.clone(), Source::Override, "the output override")),
            (None, Some(n)) => Some((n.clone(), Source::Metadata, "metadata parse3d.outputs")),
            _ => None,
        };
        let found = match named {
            Some((name, source, why)) => {
                let t = info.outputs.iter().find(|t| t.name == name).ok_or_else(|| {
                    mis(format!(
                        "expected an output named {name:?} for {} ({why}), found outputs {}",
                        o.role,
                        tensor_list(&info.outputs)
                    ))
                })?;
                Some((t, source))
            }
            None => info
                .outputs
                .iter()
                .find(|t| t.name == o.role || o.aliases.iter().any(|a| t.name.eq_ignore_ascii_case(a)))
                .map(|t| (t, Source::Default)),
        };
        match found {
            Some((t, source)) => {
                taken.push(&t.name);
                outputs.push(Some((o, t, source)));
            }
            None => {
                pending.push(outputs.len());
                outputs.push(None);
            }
        }
    }
    for idx in pending {
        let o = &spec.outputs[idx];
        let candidates: Vec<&TensorInfo> = info
            .outputs
            .iter()
            .filter(|t| !taken.contains(&t.name.as_str()) && t.dtype == "float32")
            .filter(|t| shape_fits(&t.shape, &o.shape, h, w).is_some())
            .collect();
        match candidates.as_slice() {
            [one] => {
                taken.push(&one.name);
                outputs[idx] = Some((o, one, Source::Default));
            }
            _ => {
                return Err(mis(format!(
                    "no output for {}: expected one named {:?} (or {}) or a single float32 output of shape {}, \
                     found outputs {}",
                    o.role,
                    o.role,
                    o.aliases.join("/"),
                    ContractSpec::shape_text(&o.shape, h, w),
                    tensor_list(&info.outputs)
                )));
            }
        }
    }
    let mut bound = Vec::with_capacity(outputs.len());
    for (o, t, source) in outputs.into_iter().flatten() {
        if t.dtype != "float32" {
            return Err(mis(format!("output {:?} ({}): expected dtype float32, found {}", t.name, o.role, t.dtype)));
        }
        let shape = shape_fits(&t.shape, &o.shape, h, w).ok_or_else(|| {
            mis(format!(
                "output {:?} ({}): expected shape {}, found {}",
                t.name,
                o.role,
                ContractSpec::shape_text(&o.shape, h, w),
                t.shape_string()
            ))
        })?;
        bound.push(OutputBinding { role: o.role, name: t.name.clone(), shape, activated: o.activated, source });
    }
    let (activation, activation_source) = match (overrides.activation, meta_get(meta::CORNER_OUTPUT)) {
        (Some(a), _) => (a, Source::Override),
        (None, Some(v)) => {
            (Activation::parse(&format!("{}: metadata {}", path.display(), meta::CORNER_OUTPUT), v)?, Source::Metadata)
        }
        (None, None) => (spec.default_activation, Source::Default),
    };
    Ok(Binding {
        kind,
        contract_source,
        input: input_t.name.clone(),
        input_shape: [in_shape[0], in_shape[1], in_shape[2], in_shape[3]],
        outputs: bound,
        activation,
        activation_source,
    })
}

/// A model's outputs for one image, by role, in probabilities where the
/// contract's heat maps are concerned (logits already passed through a
/// sigmoid, room-type logits through a softmax).
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The contract.
    pub kind: ContractKind,
    /// `(role, shape, values)` in the contract's order.
    pub tensors: Vec<(&'static str, Vec<usize>, Vec<f32>)>,
}

impl Outputs {
    /// The values of `role`, if the contract has it.
    pub fn get(&self, role: &str) -> Option<&[f32]> {
        self.tensors.iter().find(|t| t.0 == role).map(|t| t.2.as_slice())
    }

    /// The shape of `role`, if the contract has it.
    pub fn shape(&self, role: &str) -> Option<&[usize]> {
        self.tensors.iter().find(|t| t.0 == role).map(|t| t.1.as_slice())
    }
}

/// Checks raw model outputs against `binding` (shapes, finiteness, the range
/// of declared probabilities) and converts heat maps to probabilities.
pub fn finish_outputs(
    model: &std::path::Path,
    binding: &Binding,
    raw: Vec<OutputTensor>,
) -> Result<Outputs, InferError> {
    let mut raw = raw;
    let mut tensors = Vec::with_capacity(binding.outputs.len());
    for ob in &binding.outputs {
        let pos = raw.iter().position(|t| t.name == ob.name).ok_or_else(|| InferError::BadOutput {
            model: model.to_path_buf(),
            output: ob.name.clone(),
            detail: "missing from the run's outputs".into(),
        })?;
        let t = raw.swap_remove(pos);
        let bad =
            |detail: String| InferError::BadOutput { model: model.to_path_buf(), output: ob.name.clone(), detail };
        if t.shape != ob.shape {
            return Err(bad(format!("expected shape {:?} for {}, found {:?}", ob.shape, ob.role, t.shape)));
        }
        if let Some(i) = t.data.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("non-finite value (NaN or inf) at flat index {i}")));
        }
        let mut data = t.data;
        if ob.activated {
            match binding.activation {
                Activation::Probabilities => {
                    if let Some(v) = data.iter().find(|v| !(-1e-4..=1.0 + 1e-4).contains(*v)) {
                        return Err(bad(format!(
                            "declared as probabilities ({}) but holds {v}, outside [0, 1]; the model emits logits: \
                             declare `{}=logits` or pass the logits flag",
                            binding.activation_source.name(),
                            meta::CORNER_OUTPUT
                        )));
                    }
                    data.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0));
                }
                Activation::Logits if ob.shape.len() == 2 => softmax_rows(&mut data, ob.shape[1]),
                Activation::Logits => data.iter_mut().for_each(|v| *v = sigmoid(*v)),
            }
        }
        tensors.push((ob.role, t.shape, data));
    }
    Ok(Outputs { kind: binding.kind, tensors })
}

/// The logistic function.
#[inline]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

fn softmax_rows(data: &mut [f32], n: usize) {
    for row in data.chunks_mut(n.max(1)) {
        let m = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut s = 0.0;
        for v in row.iter_mut() {
            *v = (*v - m).exp();
            s += *v;
        }
        row.iter_mut().for_each(|v| *v /= s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn t(name: &str, shape: &[i64]) -> TensorInfo {
        TensorInfo {
            name: name.into(),
            dtype: "float32".into(),
            shape: shape
                .iter()
                .map(|&d| if d < 0 { Dim::Symbolic("batch".into()) } else { Dim::Fixed(d as usize) })
                .collect(),
        }
    }

    fn info(inputs: Vec<TensorInfo>, outputs: Vec<TensorInfo>, meta: &[(&str, &str)]) -> ModelInfo {
        ModelInfo {
            path: PathBuf::from("m.onnx"),
            inputs,
            outputs,
            metadata: meta.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect(),
            producer: None,
            graph_name: None,
        }
    }

    #[test]
    fn horizonnet_names_bind_without_metadata() {
        let m =
            info(vec![t("input", &[-1, 3, 512, 1024])], vec![t("bon", &[-1, 2, 1024]), t("cor", &[-1, 1, 1024])], &[]);
        let b = resolve(&m, &Overrides::default()).unwrap();
        assert_eq!(b.kind, ContractKind::Layout1d);
        assert_eq!(b.contract_source, Source::Default);
        assert_eq!(b.output("boundary").unwrap().name, "bon");
        assert_eq!(b.output("corner").unwrap().shape, vec![1, 1, 1024]);
        assert_eq!((b.activation, b.activation_source), (Activation::Logits, Source::Default));
    }

    #[test]
    fn numeric_output_names_bind_by_shape() {
        let m = info(vec![t("x", &[1, 3, 512, 1024])], vec![t("1087", &[1, 1, 1024]), t("1090", &[1, 2, 1024])], &[]);
        let b = check(&m, ContractKind::Layout1d, Source::Override, &Overrides::default()).unwrap();
        assert_eq!(b.output("boundary").unwrap().name, "1090");
        assert_eq!(b.output("corner").unwrap().name, "1087");
    }

    #[test]
    fn wrong_shape_names_expected_and_found() {
        let m = info(vec![t("image", &[1, 3, 256, 512])], vec![t("bon", &[1, 2, 512]), t("cor", &[1, 1, 512])], &[]);
        let e = check(&m, ContractKind::Layout1d, Source::Override, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("expected shape [1, 3, 512, 1024]") && e.contains("found [1, 3, 256, 512]"), "{e}");
    }

    #[test]
    fn wrong_output_shape_is_named() {
        let m = info(vec![t("image", &[1, 3, 512, 1024])], vec![t("bon", &[1, 3, 1024]), t("cor", &[1, 1, 1024])], &[]);
        let e = check(&m, ContractKind::Layout1d, Source::Override, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("output \"bon\" (boundary): expected shape [1, 2, 1024], found [1, 3, 1024]"), "{e}");
    }

    #[test]
    fn declared_names_must_exist() {
        let m = info(
            vec![t("pixels", &[1, 3, 512, 1024])],
            vec![t("boundary", &[1, 2, 1024]), t("corner", &[1, 1, 1024])],
            &[(meta::INPUT, "image"), (meta::CONTRACT, "layout-1d")],
        );
        let e = resolve(&m, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("expected an input named \"image\"") && e.contains("pixels"), "{e}");
        let ov = Overrides { input: Some("pixels".into()), ..Default::default() };
        assert!(resolve(&m, &ov).is_ok());
        let ov = Overrides {
            input: Some("pixels".into()),
            outputs: [("corner".into(), "nope".into())].into(),
            ..Default::default()
        };
        let e = check(&m, ContractKind::Layout1d, Source::Override, &ov).unwrap_err().to_string();
        assert!(e.contains("\"nope\""), "{e}");
        let ov = Overrides { outputs: [("walls".into(), "x".into())].into(), ..Default::default() };
        assert!(matches!(check(&m, ContractKind::Layout1d, Source::Override, &ov), Err(InferError::BadOption { .. })));
    }

    #[test]
    fn symbolic_channels_are_refused_and_dtype_checked() {
        let mut m =
            info(vec![t("image", &[1, -1, 512, 1024])], vec![t("bon", &[1, 2, 1024]), t("cor", &[1, 1, 1024])], &[]);
        assert!(check(&m, ContractKind::Layout1d, Source::Override, &Overrides::default()).is_err());
        m.inputs[0] = t("image", &[1, 3, 512, 1024]);
        m.inputs[0].dtype = "uint8".into();
        let e = check(&m, ContractKind::Layout1d, Source::Override, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("float32") && e.contains("uint8"), "{e}");
    }

    #[test]
    fn perspective_takes_any_fixed_size() {
        let m = info(
            vec![t("image", &[1, 3, 320, 240])],
            vec![t("edges", &[1, 3, 320, 240]), t("keypoints", &[1, 8, 320, 240]), t("room_type", &[1, 11])],
            &[],
        );
        let b = resolve(&m, &Overrides::default()).unwrap();
        assert_eq!(b.kind, ContractKind::LayoutPerspective);
        assert_eq!(b.input_shape, [1, 3, 320, 240]);
    }

    #[test]
    fn nothing_fits_explains_each_contract() {
        let m = info(vec![t("image", &[1, 4, 10, 10])], vec![t("y", &[1, 5])], &[]);
        let e = resolve(&m, &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("layout-1d:") && e.contains("layout-2d:") && e.contains("layout-perspective:"), "{e}");
    }

    #[test]
    fn bad_metadata_values_are_errors() {
        let m = info(
            vec![t("image", &[1, 3, 512, 1024])],
            vec![t("bon", &[1, 2, 1024]), t("cor", &[1, 1, 1024])],
            &[(meta::CONTRACT, "layout-1d"), (meta::CORNER_OUTPUT, "maybe")],
        );
        assert!(matches!(resolve(&m, &Overrides::default()), Err(InferError::BadOption { .. })));
        assert!(parse_output_map("k", "boundary=bon,corner").is_err());
        assert_eq!(parse_output_map("k", " a = b ,").unwrap().get("a").map(String::as_str), Some("b"));
        assert!(ContractKind::parse("layout_2D").is_ok());
        assert!(ContractKind::parse("layout-3d").is_err());
    }

    #[test]
    fn outputs_are_checked_and_activated() {
        let m = info(vec![t("image", &[1, 3, 512, 1024])], vec![t("bon", &[1, 2, 1024]), t("cor", &[1, 1, 1024])], &[]);
        let mut b = resolve(&m, &Overrides::default()).unwrap();
        let raw = || {
            vec![
                OutputTensor { name: "cor".into(), shape: vec![1, 1, 1024], data: vec![0.0; 1024] },
                OutputTensor { name: "bon".into(), shape: vec![1, 2, 1024], data: vec![-0.5; 2048] },
            ]
        };
        let o = finish_outputs(&m.path, &b, raw()).unwrap();
        assert_eq!(o.get("corner").unwrap()[0], 0.5);
        assert_eq!(o.get("boundary").unwrap()[0], -0.5);
        b.activation = Activation::Probabilities;
        let o = finish_outputs(&m.path, &b, raw()).unwrap();
        assert_eq!(o.get("corner").unwrap()[0], 0.0);
        let mut bad = raw();
        bad[0].data[3] = 2.0;
        let e = finish_outputs(&m.path, &b, bad).unwrap_err().to_string();
        assert!(e.contains("outside [0, 1]"), "{e}");
        let mut bad = raw();
        bad[1].data[3] = f32::NAN;
        assert!(finish_outputs(&m.path, &b, bad).is_err());
        let mut bad = raw();
        bad[1].shape = vec![1, 2, 512];
        assert!(finish_outputs(&m.path, &b, bad).is_err());
    }

    #[test]
    fn softmax_rows_sum_to_one() {
        let mut v = vec![1.0, 2.0, 3.0, 0.0, 0.0, 1000.0];
        softmax_rows(&mut v, 3);
        assert!((v[..3].iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!((v[5] - 1.0).abs() < 1e-6);
    }
}
