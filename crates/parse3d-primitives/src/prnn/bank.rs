//! The feature bank shipped with the 3D-PRNN models (`prnn-bank.json`,
//! written by `python/parse3d_train/prnn/train.py`): the normalisation of
//! sizes and centres, and for every training depth map its encoded feature
//! and its shape's step sequence.
//!
//! `{"norm": {"size_mean": [3], "size_std": [3], "centre_mean": [3],
//! "centre_std": [3]}, "features": [[32], ...], "shape": [index per feature],
//! "sequences": [[[6 values] per step] per shape]}`.

use std::path::Path;

use serde_json::Value;

use super::{STEP_VALUES, Step};
use crate::PrimitivesError;

/// Per-axis mean and standard deviation of sizes and centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Norm {
    /// Mean size per axis.
    pub size_mean: [f32; 3],
    /// Size standard deviation per axis.
    pub size_std: [f32; 3],
    /// Mean centre per axis.
    pub centre_mean: [f32; 3],
    /// Centre standard deviation per axis.
    pub centre_std: [f32; 3],
}

impl Default for Norm {
    /// No standardisation (means 0, deviations 1), e.g. for raw sequences.
    fn default() -> Self {
        Self { size_mean: [0.0; 3], size_std: [1.0; 3], centre_mean: [0.0; 3], centre_std: [1.0; 3] }
    }
}

/// The training shapes' features and sequences (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureBank {
    /// The normalisation.
    pub norm: Norm,
    /// Feature length.
    pub dim: usize,
    /// Features, `dim` per entry, row-major.
    features: Vec<f32>,
    /// The shape of each feature.
    shape: Vec<usize>,
    /// Step sequences by shape.
    sequences: Vec<Vec<Step>>,
}

impl FeatureBank {
    /// Builds a bank, checking that every entry points at a shape with at least one primitive.
    ///
    /// # Errors
    /// [`PrimitivesError::BadInput`] for an empty bank, features of unequal
    /// length, a shape index out of range or a sequence that is empty or not
    /// a multiple of 3 steps.
    pub fn new(
        norm: Norm,
        features: Vec<Vec<f32>>,
        shape: Vec<usize>,
        sequences: Vec<Vec<Step>>,
    ) -> Result<Self, PrimitivesError> {
        let bad = |detail: String| PrimitivesError::BadInput { what: "feature bank".into(), detail };
        let dim = features.first().map_or(0, Vec::len);
        if dim == 0 || features.len() != shape.len() {
            return Err(bad(format!(
                "expected a non-empty feature per entry and one shape index each, found {} features and {} indices",
                features.len(),
                shape.len()
            )));
        }
        if let Some(f) = features.iter().find(|f| f.len() != dim || f.iter().any(|v| !v.is_finite())) {
            return Err(bad(format!("expected finite features of length {dim}, found one of length {}", f.len())));
        }
        if let Some(s) = shape.iter().find(|&&s| s >= sequences.len()) {
            return Err(bad(format!("shape index {s} out of range ({} sequences)", sequences.len())));
        }
        if let Some((i, s)) = sequences.iter().enumerate().find(|(_, s)| s.is_empty() || !s.len().is_multiple_of(3)) {
            return Err(bad(format!("sequence {i} has {} steps; expected a positive multiple of 3", s.len())));
        }
        Ok(Self { norm, dim, features: features.concat(), shape, sequences })
    }

    /// Reads `prnn-bank.json`.
    ///
    /// # Errors
    /// [`PrimitivesError::Core`] when the file cannot be read,
    /// [`PrimitivesError::Json`] when it is not of the documented shape, and
    /// those of [`FeatureBank::new`].
    pub fn load(path: &Path) -> Result<Self, PrimitivesError> {
        let text = std::fs::read_to_string(path).map_err(|e| parse3d_core::CoreError::io(path, e))?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Parses bank JSON text (`what` names it in errors).
    ///
    /// # Errors
    /// As [`FeatureBank::load`].
    pub fn from_json(text: &str, what: &str) -> Result<Self, PrimitivesError> {
        let bad = |detail: String| PrimitivesError::Json { what: what.into(), detail };
        let doc: Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let get = |k: &str| doc.get(k).cloned().ok_or_else(|| bad(format!("no {k:?}")));
        let n = get("norm")?;
        let axis3 = |k: &str| -> Result<[f32; 3], PrimitivesError> {
            serde_json::from_value(n.get(k).cloned().unwrap_or(Value::Null))
                .map_err(|e| bad(format!("norm.{k}: expected 3 numbers ({e})")))
        };
        let norm = Norm {
            size_mean: axis3("size_mean")?,
            size_std: axis3("size_std")?,
            centre_mean: axis3("centre_mean")?,
            centre_std: axis3("centre_std")?,
        };
        let features: Vec<Vec<f32>> =
            serde_json::from_value(get("features")?).map_err(|e| bad(format!("features: {e}")))?;
        let shape: Vec<usize> = serde_json::from_value(get("shape")?).map_err(|e| bad(format!("shape: {e}")))?;
        let sequences: Vec<Vec<Step>> = serde_json::from_value(get("sequences")?)
            .map_err(|e| bad(format!("sequences: expected steps of {STEP_VALUES} numbers ({e})")))?;
        Self::new(norm, features, shape, sequences)
    }

    /// Entries (training depth maps).
    pub fn len(&self) -> usize {
        self.shape.len()
    }

    /// Whether the bank has no entry (never, for a bank built by [`FeatureBank::new`]).
    pub fn is_empty(&self) -> bool {
        self.shape.is_empty()
    }

    /// The entry whose feature is nearest to `feature` (Euclidean).
    ///
    /// # Errors
    /// [`PrimitivesError::BadInput`] for a feature of another length or with
    /// a non-finite value.
    pub fn nearest(&self, feature: &[f32]) -> Result<usize, PrimitivesError> {
        if feature.len() != self.dim || feature.iter().any(|v| !v.is_finite()) {
            return Err(PrimitivesError::BadInput {
                what: "encoded feature".into(),
                detail: format!("expected {} finite values (the bank's), found {}", self.dim, feature.len()),
            });
        }
        let d2 = |row: &[f32]| row.iter().zip(feature).map(|(a, b)| (a - b) * (a - b)).sum::<f32>();
        let mut best = (0, f32::INFINITY);
        for (i, row) in self.features.chunks_exact(self.dim).enumerate() {
            let d = d2(row);
            if d < best.1 {
                best = (i, d);
            }
        }
        Ok(best.0)
    }

    /// The first step of entry `i`'s shape.
    pub fn first_step(&self, i: usize) -> Option<Step> {
        self.sequences.get(*self.shape.get(i)?)?.first().copied()
    }

    /// The whole sequence of entry `i`'s shape (empty for an index out of range).
    pub fn sequence(&self, i: usize) -> &[Step] {
        self.shape.get(i).and_then(|&s| self.sequences.get(s)).map_or(&[], Vec::as_slice)
    }
}
