//! ONNX model contract checking (`parse3d_infer::contract`): `resolve` and `check` against every contract, then
//! `finish_outputs` on run outputs of the bound shapes.
//!
//! Reading the declared inputs, outputs and metadata out of an `.onnx` file is done by ONNX Runtime (`ort`,
//! loaded at run time) in `parse3d_infer::Model::from_bytes`; that C++ parser is not fuzzed here. The target
//! fuzzes the pure-Rust part that judges what the file declares: the input decodes a `ModelInfo` (tensor names,
//! dtypes and shapes, `parse3d.*` metadata) and `Overrides`, drawing names and sizes from the contracts' own
//! vocabulary so that most inputs get past the first checks.
#![no_main]
use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use parse3d_infer::contract::{Activation, ContractKind, Overrides, Source, check, finish_outputs, meta, resolve};
use parse3d_infer::session::{Dim, ModelInfo, OutputTensor, TensorInfo};

/// The names and sizes the contracts use, so that fuzzed models often fit one.
struct Vocabulary {
    names: Vec<String>,
    sizes: Vec<usize>,
}

impl Vocabulary {
    fn new() -> Self {
        let mut names = vec!["input".to_string(), "image".to_string(), "x".to_string()];
        let mut sizes = vec![0, 1, 2, 3, 4, 8, 11, 256, 512, 1024];
        for kind in ContractKind::ALL {
            let spec = kind.spec();
            sizes.extend([spec.height, spec.width, spec.input.channels]);
            for o in &spec.outputs {
                names.push(o.role.to_string());
                names.extend(o.aliases.iter().map(|a| a.to_string()));
            }
        }
        Self { names, sizes }
    }

    fn name(&self, u: &mut Unstructured) -> Result<String> {
        if u.ratio(1, 8)? { u.arbitrary() } else { Ok(u.choose(&self.names)?.clone()) }
    }

    fn dim(&self, u: &mut Unstructured) -> Result<Dim> {
        Ok(match u.int_in_range(0..=7)? {
            0 => Dim::Symbolic(u.arbitrary()?),
            1 => Dim::Fixed(u.arbitrary()?),
            _ => Dim::Fixed(*u.choose(&self.sizes)?),
        })
    }

    fn tensor(&self, u: &mut Unstructured) -> Result<TensorInfo> {
        let dtype = match u.int_in_range(0..=5)? {
            0 => u.arbitrary()?,
            1 => "int64".to_string(),
            _ => "float32".to_string(),
        };
        let rank = u.int_in_range(0..=5)?;
        let shape = (0..rank).map(|_| self.dim(u)).collect::<Result<_>>()?;
        Ok(TensorInfo { name: self.name(u)?, dtype, shape })
    }

    /// A `role=name,...` list, or arbitrary text.
    fn output_map(&self, u: &mut Unstructured) -> Result<String> {
        if u.ratio(1, 6)? {
            return u.arbitrary();
        }
        let n = u.int_in_range(0..=4)?;
        let pairs: Vec<String> =
            (0..n).map(|_| Ok(format!("{}={}", self.name(u)?, self.name(u)?))).collect::<Result<_>>()?;
        Ok(pairs.join(","))
    }

    fn contract_name(&self, u: &mut Unstructured) -> Result<String> {
        if u.ratio(1, 6)? { u.arbitrary() } else { Ok(u.choose(&ContractKind::ALL)?.name().to_string()) }
    }

    fn model(&self, u: &mut Unstructured) -> Result<ModelInfo> {
        let inputs = (0..u.int_in_range(0..=2)?).map(|_| self.tensor(u)).collect::<Result<_>>()?;
        let outputs = (0..u.int_in_range(0..=5)?).map(|_| self.tensor(u)).collect::<Result<_>>()?;
        let mut metadata = std::collections::BTreeMap::new();
        for _ in 0..u.int_in_range(0..=5)? {
            let (key, value) = match u.int_in_range(0..=4)? {
                0 => (meta::CONTRACT.to_string(), self.contract_name(u)?),
                1 => (meta::INPUT.to_string(), self.name(u)?),
                2 => (meta::OUTPUTS.to_string(), self.output_map(u)?),
                3 => {
                    let v = *u.choose(&["logits", "probabilities", "Logits", ""])?;
                    (meta::CORNER_OUTPUT.to_string(), if u.ratio(1, 4)? { u.arbitrary()? } else { v.to_string() })
                }
                _ => (u.arbitrary()?, u.arbitrary()?),
            };
            metadata.insert(key, value);
        }
        Ok(ModelInfo {
            path: "fuzz.onnx".into(),
            inputs,
            outputs,
            metadata,
            producer: u.arbitrary()?,
            graph_name: u.arbitrary()?,
        })
    }

    fn overrides(&self, u: &mut Unstructured) -> Result<Overrides> {
        let outputs = if u.ratio(1, 4)? { self.output_map(u)? } else { String::new() };
        let contract = if u.ratio(1, 4)? { Some(self.contract_name(u)?) } else { None };
        let input = if u.ratio(1, 4)? { Some(self.name(u)?) } else { None };
        let logits: Option<bool> = u.arbitrary()?;
        Ok(Overrides::from_options(contract.as_deref(), input.as_deref(), Some(&outputs), logits, "--outputs")
            .unwrap_or_default())
    }
}

/// Run outputs of the bound shapes (the values drawn from the input), for the run-time output checks.
fn run_outputs(binding: &parse3d_infer::Binding, u: &mut Unstructured) -> Result<Vec<OutputTensor>> {
    let mut raw = Vec::new();
    for ob in &binding.outputs {
        let len = ob.shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).filter(|&n| n <= 1 << 16);
        let Some(len) = len else { continue };
        let shape = if u.ratio(1, 8)? { vec![len] } else { ob.shape.clone() };
        let seed: Vec<f32> = (0..u.int_in_range(1..=8)?).map(|_| u.arbitrary()).collect::<Result<_>>()?;
        let data = (0..len).map(|i| seed[i % seed.len()]).collect();
        raw.push(OutputTensor { name: ob.name.clone(), shape, data });
    }
    Ok(raw)
}

fn fuzz(data: &[u8], vocabulary: &Vocabulary) -> Result<()> {
    let mut u = Unstructured::new(data);
    let info = vocabulary.model(&mut u)?;
    let overrides = vocabulary.overrides(&mut u)?;
    let mut bindings = Vec::new();
    match resolve(&info, &overrides) {
        Ok(b) => bindings.push(b),
        Err(e) => drop(e.to_string()),
    }
    for kind in ContractKind::ALL {
        match check(&info, kind, Source::Override, &overrides) {
            Ok(b) => bindings.push(b),
            Err(e) => drop(parse3d_infer::contract::reason(&e)),
        }
    }
    for b in &bindings {
        let _ = (b.height(), b.width(), Activation::parse("fuzz", b.activation.name()));
        let raw = run_outputs(b, &mut u)?;
        let _ = finish_outputs(&info.path, b, raw);
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    static VOCABULARY: std::sync::OnceLock<Vocabulary> = std::sync::OnceLock::new();
    let _ = fuzz(data, VOCABULARY.get_or_init(Vocabulary::new));
});
