//! Mesh functions of `parse3d._native.geometry`: loading, surface sampling and
//! depth rendering. Vertices are `N x 3` float32/float64 arrays, faces `M x 3`
//! integer arrays; the GIL is released around the work. Frames and units:
//! CONVENTIONS.md ("Pinhole camera", "Meshes").

use numpy::ndarray::Array2;
use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use parse3d_core::Pinhole;
use parse3d_core::mesh::sampling::{SurfaceSamples, sample_poisson_disk_with, sample_surface as sample_impl};
use parse3d_scene::render::{PinholeView, render_depth as render_impl};

use crate::convert::{core_err, matrix4, mesh_of, rows3, scene_err};

/// Reads a mesh file (.obj, .gltf, .glb, .ply, .off; chosen by extension) and
/// returns `(vertices, faces)`: an N x 3 float32 array (metres, the file's
/// frame; glTF is mapped from y-up to z-up) and an M x 3 int64 array.
/// Degenerate triangles are dropped. Raises OSError for unreadable files and
/// ValueError for malformed ones.
#[pyfunction]
fn load_mesh<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<i64>>)> {
    let mesh = py.detach(|| parse3d_core::mesh::load_mesh(&path)).map_err(|e| match e {
        parse3d_core::CoreError::Format { .. } => PyValueError::new_err(e.to_string()),
        other => core_err(other),
    })?;
    let faces: Vec<[i64; 3]> = mesh.triangles.iter().map(|t| t.map(i64::from)).collect();
    Ok((rows3(py, &mesh.positions)?, rows3(py, &faces)?))
}

/// `n` points distributed uniformly over the mesh surface (area-weighted),
/// as an n x 3 float32 array; deterministic for a given `seed`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, n, seed = 0))]
fn sample_surface<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    n: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mesh = mesh_of(vertices, faces)?;
    let s: SurfaceSamples = py.detach(|| sample_impl(&mesh, n, seed)).map_err(core_err)?;
    rows3(py, &s.points)
}

/// `n` points spread evenly over the mesh surface (Poisson-disk by sample
/// elimination from `init_factor * n` uniform candidates, Yuksel 2015), as an
/// n x 3 float32 array; deterministic for a given `seed`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, n, seed = 0, init_factor = 5))]
fn sample_poisson_disk<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    n: usize,
    seed: u64,
    init_factor: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mesh = mesh_of(vertices, faces)?;
    let s = py.detach(|| sample_poisson_disk_with(&mesh, n, seed, init_factor)).map_err(core_err)?;
    rows3(py, &s.points)
}

/// Renders the depth of a mesh seen by a pinhole camera (OpenCV frame: x
/// right, y down, looking along +z). Returns an `out_hw` = (height, width)
/// float32 array of camera-frame z in metres, 0 where nothing is hit.
/// `world_from_camera` is an optional rigid 4 x 4 pose (identity when
/// omitted); the mesh is in world coordinates.
#[pyfunction]
#[pyo3(signature = (vertices, faces, fx, fy, cx, cy, out_hw, world_from_camera = None))]
fn render_depth<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    out_hw: (usize, usize),
    world_from_camera: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (height, width) = out_hw;
    let mesh = mesh_of(vertices, faces)?;
    let camera = Pinhole::new(fx, fy, cx, cy, width, height).map_err(core_err)?;
    let mut view = PinholeView::new(camera);
    if let Some(m) = world_from_camera {
        view.world_from_camera = matrix4(&m, "world_from_camera")?;
    }
    let depth = py.detach(|| render_impl(&mesh, &view)).map_err(scene_err)?;
    let a =
        Array2::from_shape_vec((height, width), depth.into_vec()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, a))
}

/// Writes a mesh (`vertices` N x 3, `faces` M x 3 integers, or a mesh file
/// path with `faces=None`) in the format named by the extension of `path`:
/// `.obj`, `.ply` (binary) or `.glb` (metres, z up; glb mapped to glTF's y
/// up). Raises ValueError for another extension or an invalid mesh, OSError
/// when the file cannot be written.
#[pyfunction]
#[pyo3(signature = (path, vertices, faces = None))]
fn save_mesh(
    py: Python<'_>,
    path: std::path::PathBuf,
    vertices: &Bound<'_, PyAny>,
    faces: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let mesh = mesh_of(vertices, faces)?;
    py.detach(|| parse3d_core::mesh::save_mesh(&mesh, &path)).map_err(core_err)
}

/// Writes a depth map (H x W float32 or float64, metres, 0 = no
/// measurement) by the extension of `path`: `.png` as 16-bit millimetres
/// (as `parse3d render` writes and `rgbd-to-cloud --depth-encoding mm`
/// reads), `.npy` as float32 metres. Raises ValueError for another shape or
/// extension, OSError when the file cannot be written.
#[pyfunction]
fn save_depth(py: Python<'_>, path: std::path::PathBuf, depth: &Bound<'_, PyAny>) -> PyResult<()> {
    let (values, shape) = crate::convert::float32_array(depth, "depth")?;
    let [h, w] = shape[..] else {
        return Err(PyValueError::new_err(format!("depth: expected an H x W array, found shape {shape:?}")));
    };
    let img = parse3d_core::Image::from_vec(w, h, 1, values).map_err(core_err)?;
    py.detach(|| parse3d_scene::rgbd::write_depth(&path, &img)).map_err(scene_err)
}

/// Adds this file's functions to the `geometry` submodule.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(sample_surface, m)?)?;
    m.add_function(wrap_pyfunction!(sample_poisson_disk, m)?)?;
    m.add_function(wrap_pyfunction!(render_depth, m)?)?;
    m.add_function(wrap_pyfunction!(save_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(save_depth, m)?)?;
    Ok(())
}
