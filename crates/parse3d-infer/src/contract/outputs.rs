//! A model's outputs for one image after the run-time checks of its contract
//! (shapes, finiteness, the range of declared probabilities), with heat maps
//! turned into probabilities.

use super::binding::Binding;
use super::kind::ContractKind;
use super::meta;
use super::spec::Activation;
use crate::InferError;
use crate::session::OutputTensor;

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
///
/// # Errors
/// [`InferError::BadOutput`] when an output of the binding is missing from
/// `raw`, has another shape, holds NaN or infinity, or is declared as
/// probabilities but holds values outside `[0, 1]` (declare it as logits).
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

pub(crate) fn softmax_rows(data: &mut [f32], n: usize) {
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
    use super::super::test_models::{info, t};
    use super::super::{Overrides, resolve};
    use super::*;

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
