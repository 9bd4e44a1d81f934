//! The `parse3d._native.geometry` submodule: meshes, rendering, point clouds and metrics.

use pyo3::prelude::*;

/// Creates the `geometry` submodule and adds it to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "geometry")?;
    crate::geometry_mesh::add(&m)?;
    crate::geometry_cloud::add(&m)?;
    crate::surface::add(&m)?;
    parent.add_submodule(&m)
}
