//! A reader of Torch7's ASCII serialisation (`torch.save(f, x, 'ascii')`),
//! for the 3D-PRNN ground-truth cuboid sequences (`../shared/data/
//! primitives/3dprnn_prim_rnn_batch_nz_all_val.t7`, format notes in
//! `SOURCES-3d.md`).
//!
//! The format is a stream of newline-terminated tokens: a type id (0 nil,
//! 1 number, 2 string, 3 table, 5 boolean), then for a number its value, for
//! a string its byte length and the bytes, for a boolean 0 or 1, for a table
//! its reference index (a repeated index refers to the table read before),
//! its pair count and the key/value pairs. Torch class objects (type 4, e.g.
//! tensors) and binary t7 files are refused with a [`PrimitivesError::Torch7`]
//! that says so, as is a file that ends early.
//!
//! [`read_sequences`] turns the top-level table of sequences into
//! [`T7Sequence`]s: per step the normalised size and translation of one axis
//! (`x_vals`, `y_vals`, 3 steps per primitive), the rotation value and
//! axis flag (`r_vals`, `rs_vals`), the symmetry flag (`s_vals`) and the end
//! token (`e_vals`).

use std::collections::HashMap;
use std::path::Path;

use crate::PrimitivesError;

/// Nesting deeper than this is refused (a crafted file cannot overflow the stack).
const MAX_DEPTH: usize = 64;

/// A Torch7 value.
#[derive(Debug, Clone, PartialEq)]
pub enum T7Value {
    /// `nil`.
    Nil,
    /// A Lua number.
    Number(f64),
    /// A Lua string (bytes read as UTF-8, invalid sequences replaced).
    Str(String),
    /// A boolean.
    Bool(bool),
    /// A table: its key/value pairs in file order.
    Table(Vec<(T7Value, T7Value)>),
}

impl T7Value {
    /// The value at number key `k` (Lua's `t[k]`) or string key, for a table.
    pub fn get(&self, key: &T7Value) -> Option<&T7Value> {
        match self {
            T7Value::Table(pairs) => pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// The array part `t[1], t[2], ...` of a table of numbers, in index order;
    /// `None` when the value is not such a table.
    pub fn numbers(&self) -> Option<Vec<f64>> {
        let T7Value::Table(pairs) = self else { return None };
        let mut out = vec![f64::NAN; pairs.len()];
        for (k, v) in pairs {
            let (T7Value::Number(i), T7Value::Number(x)) = (k, v) else { return None };
            let idx = *i as usize;
            if idx as f64 != *i || idx == 0 || idx > out.len() {
                return None;
            }
            out[idx - 1] = *x;
        }
        Some(out)
    }
}

/// Parses Torch7 ASCII `bytes` (`what` names them in errors).
///
/// # Errors
/// [`PrimitivesError::Torch7`] for bytes that are not Torch7 ASCII (binary
/// t7, another format), hold a Torch class object, end early or nest deeper
/// than 64 tables.
pub fn parse_t7(bytes: &[u8], what: &str) -> Result<T7Value, PrimitivesError> {
    let mut r = Reader { bytes, pos: 0, what, memo: HashMap::new() };
    let v = r.value(0)?;
    Ok(v)
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    what: &'a str,
    memo: HashMap<i64, T7Value>,
}

impl Reader<'_> {
    fn err(&self, detail: impl Into<String>) -> PrimitivesError {
        PrimitivesError::Torch7 { what: self.what.to_string(), offset: self.pos, detail: detail.into() }
    }

    fn line(&mut self) -> Result<&str, PrimitivesError> {
        if self.pos >= self.bytes.len() {
            return Err(self.err("truncated: the file ends in the middle of a value"));
        }
        let rest = &self.bytes[self.pos..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let start = self.pos;
        self.pos += end + 1;
        std::str::from_utf8(&self.bytes[start..start + end])
            .map_err(|_| PrimitivesError::Torch7 {
                what: self.what.to_string(),
                offset: start,
                detail: "not Torch7 ASCII: a token is not text (a binary t7 file? save it with 'ascii')".into(),
            })
            .map(str::trim)
    }

    fn int(&mut self, of: &str) -> Result<i64, PrimitivesError> {
        let start = self.pos;
        let t = self.line()?.to_string();
        t.parse::<i64>().map_err(|_| PrimitivesError::Torch7 {
            what: self.what.to_string(),
            offset: start,
            detail: format!("not Torch7 ASCII: expected an integer {of}, found {t:?}"),
        })
    }

    fn value(&mut self, depth: usize) -> Result<T7Value, PrimitivesError> {
        if depth > MAX_DEPTH {
            return Err(self.err(format!("tables nested deeper than {MAX_DEPTH}")));
        }
        match self.int("type id")? {
            0 => Ok(T7Value::Nil),
            1 => {
                let t = self.line()?.to_string();
                let x = match t.as_str() {
                    "inf" => f64::INFINITY,
                    "-inf" => f64::NEG_INFINITY,
                    "nan" | "-nan" => f64::NAN,
                    _ => t.parse::<f64>().map_err(|_| self.err(format!("expected a number, found {t:?}")))?,
                };
                Ok(T7Value::Number(x))
            }
            2 => {
                let n = usize::try_from(self.int("string length")?).map_err(|_| self.err("negative string length"))?;
                if self.bytes.len() < self.pos + n {
                    return Err(self.err("truncated: the file ends inside a string"));
                }
                let s = String::from_utf8_lossy(&self.bytes[self.pos..self.pos + n]).into_owned();
                self.pos += n + 1;
                Ok(T7Value::Str(s))
            }
            3 => self.table(depth),
            5 => Ok(T7Value::Bool(self.int("boolean")? != 0)),
            4 | 6..=8 => Err(self.err(
                "holds a Torch class object or function (type 4, 6, 7 or 8); only nil, numbers, strings, \
                 booleans and tables are read",
            )),
            t => Err(self.err(format!("not Torch7 ASCII: unknown type id {t}"))),
        }
    }

    fn table(&mut self, depth: usize) -> Result<T7Value, PrimitivesError> {
        let index = self.int("table index")?;
        if let Some(v) = self.memo.get(&index) {
            return Ok(v.clone());
        }
        let n = usize::try_from(self.int("table size")?).map_err(|_| self.err("negative table size"))?;
        let mut pairs = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            let k = self.value(depth + 1)?;
            let v = self.value(depth + 1)?;
            pairs.push((k, v));
        }
        let t = T7Value::Table(pairs);
        self.memo.insert(index, t.clone());
        Ok(t)
    }
}

/// One 3D-PRNN ground-truth sequence (see the module docs); every field
/// has one entry per step, 3 steps per primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct T7Sequence {
    /// Normalised size along the step's axis (`x_vals`).
    pub size: Vec<f32>,
    /// Normalised translation along the step's axis (`y_vals`).
    pub translation: Vec<f32>,
    /// Normalised rotation value (`r_vals`).
    pub rotation: Vec<f32>,
    /// Rotation-axis flag (`rs_vals`).
    pub rotation_axis: Vec<f32>,
    /// Symmetry flag (`s_vals`).
    pub symmetry: Vec<f32>,
    /// End token (`e_vals`), 1 on the last step.
    pub end: Vec<f32>,
    /// The sequence's `str` label, when present.
    pub label: Option<String>,
}

impl T7Sequence {
    /// Steps in the sequence.
    pub fn len(&self) -> usize {
        self.size.len()
    }

    /// Whether it holds no step.
    pub fn is_empty(&self) -> bool {
        self.size.is_empty()
    }

    /// Primitives in the sequence (3 steps each).
    pub fn primitives(&self) -> usize {
        self.len() / 3
    }
}

/// Reads a file of 3D-PRNN sequences: a table `1..n` of tables with the
/// fields of [`T7Sequence`].
///
/// # Errors
/// [`PrimitivesError::Core`] when the file cannot be read; those of
/// [`parse_t7`]; [`PrimitivesError::Torch7`] when the content is Torch7 but
/// not a table of sequences (a field missing, fields of unequal lengths or
/// not a multiple of 3 steps).
pub fn read_sequences(path: &Path) -> Result<Vec<T7Sequence>, PrimitivesError> {
    let bytes = std::fs::read(path).map_err(|e| parse3d_core::CoreError::io(path, e))?;
    let what = path.display().to_string();
    sequences(&parse_t7(&bytes, &what)?, &what)
}

/// The sequences of a parsed top-level table (see [`read_sequences`]).
///
/// # Errors
/// [`PrimitivesError::Torch7`] as [`read_sequences`] says.
pub fn sequences(top: &T7Value, what: &str) -> Result<Vec<T7Sequence>, PrimitivesError> {
    let bad = |detail: String| PrimitivesError::Torch7 { what: what.to_string(), offset: 0, detail };
    let T7Value::Table(entries) = top else {
        return Err(bad("not a table of 3D-PRNN sequences: the top-level value is not a table".into()));
    };
    let mut out = Vec::with_capacity(entries.len());
    for i in 1..=entries.len() {
        let e = top
            .get(&T7Value::Number(i as f64))
            .ok_or_else(|| bad(format!("not a table of 3D-PRNN sequences: no entry {i}")))?;
        let field = |name: &str| -> Result<Vec<f32>, PrimitivesError> {
            let v = e.get(&T7Value::Str(name.into())).ok_or_else(|| bad(format!("entry {i}: no field {name:?}")))?;
            let nums = v.numbers().ok_or_else(|| bad(format!("entry {i}: {name:?} is not an array of numbers")))?;
            Ok(nums.into_iter().map(|x| x as f32).collect())
        };
        let s = T7Sequence {
            size: field("x_vals")?,
            translation: field("y_vals")?,
            rotation: field("r_vals")?,
            rotation_axis: field("rs_vals")?,
            symmetry: field("s_vals")?,
            end: field("e_vals")?,
            label: match e.get(&T7Value::Str("str".into())) {
                Some(T7Value::Str(s)) => Some(s.clone()),
                _ => None,
            },
        };
        let n = s.len();
        let lens = [s.translation.len(), s.rotation.len(), s.rotation_axis.len(), s.symmetry.len(), s.end.len()];
        if !n.is_multiple_of(3) || lens.iter().any(|&l| l != n) {
            return Err(bad(format!("entry {i}: field lengths {n} and {lens:?}; expected equal multiples of 3")));
        }
        out.push(s);
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
