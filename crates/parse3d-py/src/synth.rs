//! The `parse3d._native.synth` submodule: synthetic Manhattan rooms rendered
//! to equirectangular panoramas with their ground truth.

use numpy::PyArray;
use numpy::ndarray::{Array, Array2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use parse3d_pano::synth::{SynthOptions, generate};

use crate::convert::pano_err;

/// A `rows x cols` float64 numpy array from row-major values.
pub(crate) fn array2<'py>(py: Python<'py>, rows: usize, cols: usize, values: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let arr = Array2::from_shape_vec((rows, cols), values)
        .map_err(|e| PyValueError::new_err(format!("array of shape ({rows}, {cols}): {e}")))?;
    Ok(PyArray::from_owned_array(py, arr).into_any())
}

/// Generates synthetic room `seed` (deterministic) and returns a dict:
/// `image` (H x W x 3 uint8, the possibly tilted panorama), `corners`
/// (2N x 2 float64 label_cor points of the untilted panorama: ceiling then
/// floor point per corner), `aligned_from_input` and `level_from_input`
/// (3 x 3, `r_aligned = R @ r_input`), `floor_xy_m` (N x 2), `occluded`
/// (N bools), `camera_height_m`, `ceiling_z_m`, `room_yaw_deg`, `tilt_deg`,
/// and, when `distance` is true, `distance_m` (H x W float32 ray lengths).
/// `realistic` turns on the realistic look (`SynthOptions::realistic`).
/// Raises ValueError for options out of range.
#[pyfunction]
#[pyo3(signature = (
    seed, width = 1024, min_walls = 4, max_walls = 12, min_tilt_deg = 0.0, max_tilt_deg = 0.0,
    random_yaw = true, furniture = 3, supersample = true, noise = 0.012, distance = false, realistic = false
))]
fn room<'py>(
    py: Python<'py>,
    seed: u64,
    width: usize,
    min_walls: usize,
    max_walls: usize,
    min_tilt_deg: f64,
    max_tilt_deg: f64,
    random_yaw: bool,
    furniture: usize,
    supersample: bool,
    noise: f32,
    distance: bool,
    realistic: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = SynthOptions {
        width,
        min_walls,
        max_walls,
        min_tilt_deg,
        max_tilt_deg,
        random_yaw,
        furniture,
        supersample,
        noise,
        realistic,
        ..SynthOptions::default()
    };
    let (room, dist) = py
        .detach(|| {
            generate(seed, &opts).map(|room| {
                let dist = distance.then(|| room.distance_map_m());
                (room, dist)
            })
        })
        .map_err(pano_err)?;
    let out = PyDict::new(py);
    let (w, h) = (room.image.width(), room.image.height());
    let img = Array::from_shape_vec((h, w, 3), room.image.data().to_vec())
        .map_err(|e| PyValueError::new_err(format!("image of shape ({h}, {w}, 3): {e}")))?;
    out.set_item("image", PyArray::from_owned_array(py, img))?;
    let n = room.corners_px.len();
    out.set_item("corners", array2(py, n, 2, room.corners_px.iter().flatten().copied().collect())?)?;
    let rows = |r: &nalgebra::Rotation3<f64>| {
        let m = r.matrix();
        (0..3).flat_map(|i| (0..3).map(move |j| m[(i, j)])).collect::<Vec<f64>>()
    };
    out.set_item("aligned_from_input", array2(py, 3, 3, rows(&room.aligned_from_input))?)?;
    out.set_item("level_from_input", array2(py, 3, 3, rows(&room.level_from_input))?)?;
    let k = room.floor_xy_m.len();
    out.set_item("floor_xy_m", array2(py, k, 2, room.floor_xy_m.iter().flatten().copied().collect())?)?;
    out.set_item("occluded", room.occluded.clone())?;
    out.set_item("camera_height_m", room.camera_height_m)?;
    out.set_item("ceiling_z_m", room.ceiling_z_m)?;
    out.set_item("room_yaw_deg", room.room_yaw_rad.to_degrees())?;
    out.set_item("tilt_deg", room.tilt_rad.to_degrees())?;
    if let Some(d) = dist {
        let arr = Array::from_shape_vec((h, w), d.into_vec())
            .map_err(|e| PyValueError::new_err(format!("distance map of shape ({h}, {w}): {e}")))?;
        out.set_item("distance_m", PyArray::from_owned_array(py, arr))?;
    }
    Ok(out)
}

/// Adds the `synth` submodule to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "synth")?;
    m.add_function(wrap_pyfunction!(room, &m)?)?;
    parent.add_submodule(&m)?;
    Ok(())
}
