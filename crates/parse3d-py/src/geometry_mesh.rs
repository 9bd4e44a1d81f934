//! Functions of `parse3d._native.geometry` (see the module docs of each function).

use pyo3::prelude::*;

/// Adds this file's functions to the `geometry` submodule.
pub fn add(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
