//! Surface functions of `parse3d._native.geometry` (`parse3d-surface`): reconstruction, curvature-flow
//! smoothing and the seed's refinement. Points are `N x 3` float arrays, faces `M x 3` integer arrays; the
//! GIL is released around the work.

use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use parse3d_core::TriMesh;
use parse3d_surface::{Method, ReconstructParams, RefineParams, SmoothParams, SurfaceError};

use crate::convert::{core_err, mesh_of, rows3};
use crate::geometry_cloud::points_of;

/// Maps a surface error to `OSError` (files) or `ValueError` (everything else).
fn surface_err(e: SurfaceError) -> PyErr {
    match e {
        SurfaceError::Core(c) => core_err(c),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn method_of(name: &str) -> PyResult<Method> {
    match name {
        "fssr" => Ok(Method::Fssr),
        "poisson" => Ok(Method::Poisson),
        _ => Err(PyValueError::new_err(format!("method: expected 'fssr' or 'poisson', found {name:?}"))),
    }
}

type Mesh<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<i64>>);

fn mesh_arrays<'py>(py: Python<'py>, mesh: &TriMesh) -> PyResult<Mesh<'py>> {
    let faces: Vec<[i64; 3]> = mesh.triangles.iter().map(|t| t.map(i64::from)).collect();
    Ok((rows3(py, &mesh.positions)?, rows3(py, &faces)?))
}

/// The surface through a point cloud: kNN-6 normals and scales, the FSSR-like implicit surface (or screened
/// Poisson at grid depth `poisson_depth`), cleaned. Returns `(vertices, faces, closed)`; `closed` is False
/// for an open surface (e.g. coplanar input, which cannot give a closed one). Raises ValueError for fewer
/// than 10 points, NaN, or collinear points.
#[pyfunction]
#[pyo3(signature = (points, method = "fssr", poisson_depth = 7))]
fn reconstruct_surface<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    method: &str,
    poisson_depth: u32,
) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<i64>>, bool)> {
    let pts = points_of(points, "points")?;
    let mut params = ReconstructParams { method: method_of(method)?, ..Default::default() };
    params.poisson.depth = poisson_depth;
    let s = py.detach(|| parse3d_surface::reconstruct(&pts, &params)).map_err(surface_err)?;
    let (v, f) = mesh_arrays(py, &s.mesh)?;
    Ok((v, f, s.closed))
}

/// The mesh's vertices after `iterations` implicit curvature-flow steps (Desbrun et al. 1999, cotangent
/// Laplacian, step `time_step` x the squared mean edge length, volume kept for closed meshes); faces are
/// unchanged.
#[pyfunction]
#[pyo3(signature = (vertices, faces, iterations = 5, time_step = 0.3))]
fn smooth_mesh<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    iterations: usize,
    time_step: f64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mesh = mesh_of(vertices, Some(faces))?;
    let params = SmoothParams { iterations, time_step, ..Default::default() };
    let out = py.detach(|| parse3d_surface::smooth_mesh(&mesh, &params)).map_err(surface_err)?;
    rows3(py, &out.positions)
}

/// The seed's refinement: outlier filter, normals, surface, cleaning, curvature flow, then `n` Poisson-disk
/// samples. Returns `(points, normals, vertices, faces)`: the refined cloud and the smoothed surface.
#[pyfunction]
#[pyo3(signature = (points, n = 2466, method = "fssr", seed = 0))]
fn refine_cloud<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    n: usize,
    method: &str,
    seed: u64,
) -> PyResult<(
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<i64>>,
)> {
    let pts = points_of(points, "points")?;
    let mut params = RefineParams { points: n, seed, ..Default::default() };
    params.reconstruct.method = method_of(method)?;
    let r = py.detach(|| parse3d_surface::refine_cloud(&pts, &params)).map_err(surface_err)?;
    let (v, f) = mesh_arrays(py, &r.surface.mesh)?;
    Ok((rows3(py, &r.points)?, rows3(py, &r.normals)?, v, f))
}

/// Adds this file's functions to the `geometry` submodule.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(reconstruct_surface, m)?)?;
    m.add_function(wrap_pyfunction!(smooth_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(refine_cloud, m)?)?;
    Ok(())
}
