//! `parse3d._native.primitives`: cuboid parsing of a point cloud (the seed's
//! Algorithm 6.2, `parse3d_primitives::parse`) and 3D-PRNN's cuboids of a
//! depth map (`parse3d_infer::prnn`); the GIL is released around both.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use std::path::PathBuf;

use parse3d_infer::prnn::{PrnnGenerator, PrnnPaths};
use parse3d_infer::session::SessionOptions;
use parse3d_primitives::prnn::view::orthographic_view;
use parse3d_primitives::prnn::{Components, GenerateParams, nearest_neighbour};
use parse3d_primitives::{ParseParams, PrimitivesError, parse};

use crate::convert::{cloud_err, core_err, infer_err};
use crate::geometry_cloud::points_of;
use crate::scene::{camera_of, depth_of};
use crate::synth::array2;

fn primitives_err(e: PrimitivesError) -> PyErr {
    match e {
        PrimitivesError::Core(c) => core_err(c),
        PrimitivesError::Cloud(c) => cloud_err(c),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Parses `points` (N x 3, metres) into oriented cuboids and returns a dict: `size` (M x 3 full edge lengths),
/// `centre` (M x 3), `rotation` (M x 3 x 3 world_from_box), `euler_zyx` (M x 3, radians), `points` (M ints, the
/// points each explains), `mirror_of` (M ints, -1 for none), `assignment` (N int64, -1 for none) and `coverage`.
#[pyfunction]
#[pyo3(signature = (points, max_primitives = 12, seed = 0, resolution = 40, symmetry = true, fill_enclosed = false,
    tighten_to_layers = false))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    max_primitives: usize,
    seed: u64,
    resolution: usize,
    symmetry: bool,
    fill_enclosed: bool,
    tighten_to_layers: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let pts = points_of(points, "points")?;
    let params = ParseParams {
        max_primitives,
        seed,
        resolution,
        symmetry,
        fill_enclosed,
        tighten_to_layers,
        ..ParseParams::default()
    };
    let r = py.detach(|| parse(&pts, &params)).map_err(primitives_err)?;
    let m = r.primitives.len();
    let out = PyDict::new(py);
    out.set_item("size", array2(py, m, 3, r.primitives.iter().flat_map(|p| p.cuboid.size).collect())?)?;
    out.set_item("centre", array2(py, m, 3, r.primitives.iter().flat_map(|p| p.cuboid.centre).collect())?)?;
    let rot: Vec<f64> = r.primitives.iter().flat_map(|p| p.cuboid.rotation.into_iter().flatten()).collect();
    out.set_item("rotation", array2(py, m * 3, 3, rot)?.call_method1("reshape", ((m, 3, 3),))?)?;
    out.set_item("euler_zyx", array2(py, m, 3, r.primitives.iter().flat_map(|p| p.euler_zyx).collect())?)?;
    out.set_item("points", PyArray1::from_vec(py, r.primitives.iter().map(|p| p.points as i64).collect()))?;
    let mirror: Vec<i64> = r.primitives.iter().map(|p| p.mirror_of.map_or(-1, |i| i as i64)).collect();
    out.set_item("mirror_of", PyArray1::from_vec(py, mirror))?;
    let assignment: Vec<i64> = r.assignment.iter().map(|a| a.map_or(-1, i64::from)).collect();
    out.set_item("assignment", PyArray1::from_vec(py, assignment))?;
    out.set_item("coverage", r.coverage)?;
    Ok(out)
}

/// 3D-PRNN's cuboids of one object's depth map (H x W metres, 0 = background), in the unit object frame, as a
/// dict: `size` (M x 3), `centre` (M x 3), `rotation` (M x 3 x 3), `mirror_of` (M ints, -1 for none), `steps`,
/// `nearest_training_entry` (-1 for none). `camera` (`fx`, `fy`, `cx`, `cy`) re-projects a pinhole map
/// orthographically first. The models default to the shipped ones (found as `parse3d primitives-from-depth` finds
/// them); they are loaded on each call.
#[pyfunction]
#[pyo3(signature = (depth, camera = None, encoder = None, step = None, bank = None, seed = 0,
    all_components = false, max_steps = 33, nearest = false))]
#[allow(clippy::too_many_arguments)]
fn from_depth<'py>(
    py: Python<'py>,
    depth: &Bound<'py, PyAny>,
    camera: Option<&Bound<'py, PyDict>>,
    encoder: Option<PathBuf>,
    step: Option<PathBuf>,
    bank: Option<PathBuf>,
    seed: u64,
    all_components: bool,
    max_steps: usize,
    nearest: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut depth = depth_of(depth)?;
    if let Some(cam) = camera {
        let cam = camera_of(cam, (depth.width(), depth.height()))?;
        depth = orthographic_view(&depth, &cam.view.camera, "depth").map_err(primitives_err)?;
    }
    let mut paths = match (encoder, step) {
        (Some(e), Some(s)) => PrnnPaths::with_models(e, s),
        (None, None) => PrnnPaths::bundled().map_err(infer_err)?,
        _ => return Err(PyValueError::new_err("encoder and step: pass both model paths, or neither")),
    };
    if let Some(b) = bank {
        paths.bank = b;
    }
    let params = GenerateParams {
        components: if all_components { Components::All } else { Components::TopTwo },
        max_steps,
        seed,
    };
    let shape = py
        .detach(|| {
            let mut g = PrnnGenerator::load(&paths, &SessionOptions { threads: Some(1), ..Default::default() })?;
            if nearest {
                let f = g.feature(&depth)?;
                Ok(nearest_neighbour(&f, &g.bank)?)
            } else {
                g.from_depth(&depth, &params)
            }
        })
        .map_err(infer_err)?;
    let m = shape.cuboids.len();
    let out = PyDict::new(py);
    out.set_item("size", array2(py, m, 3, shape.cuboids.iter().flat_map(|c| c.size).collect())?)?;
    out.set_item("centre", array2(py, m, 3, shape.cuboids.iter().flat_map(|c| c.centre).collect())?)?;
    let rot: Vec<f64> = shape.cuboids.iter().flat_map(|c| c.rotation.into_iter().flatten()).collect();
    out.set_item("rotation", array2(py, m * 3, 3, rot)?.call_method1("reshape", ((m, 3, 3),))?)?;
    let mirror: Vec<i64> = shape.mirror_of.iter().map(|p| p.map_or(-1, |i| i as i64)).collect();
    out.set_item("mirror_of", PyArray1::from_vec(py, mirror))?;
    out.set_item("steps", shape.steps.len())?;
    out.set_item("nearest_training_entry", shape.nearest.map_or(-1, |i| i as i64))?;
    Ok(out)
}

/// Registers `primitives` under `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "primitives")?;
    m.add_function(wrap_pyfunction!(fit, &m)?)?;
    m.add_function(wrap_pyfunction!(from_depth, &m)?)?;
    parent.add_submodule(&m)
}
