//! The `parse3d._native.pano` submodule: panorama pixel/ray maps, rotation,
//! perspective views and cubemaps (numpy in and out; `H x W x C` or `H x W`
//! arrays of `uint8` or `float32`).

use numpy::ndarray::{Array, ArrayView2, IxDyn};
use numpy::{PyArray, PyArray2, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use parse3d_core::{Image, equirect};
use parse3d_pano::align::{AlignParams, align as align_impl};
use parse3d_pano::cubemap::{c2e as c2e_impl, e2c as e2c_impl};
use parse3d_pano::linemap::{LineMapParams, line_map as line_map_impl};
use parse3d_pano::perspective::{PerspectiveView, e2p as e2p_impl, p2e as p2e_impl};
use parse3d_pano::rotate::{rotate as rotate_impl, rotation_from_rows};
use parse3d_pano::sample::Sample;

use crate::convert::pano_err;

/// A numpy image of either supported dtype, and whether it had no channel axis.
enum AnyImage {
    U8(Image<u8>, bool),
    F32(Image<f32>, bool),
}

/// Copies an `H x W` or `H x W x C` array into an [`Image`]; returns whether it was 2-D.
fn image_of<T: numpy::Element + Copy>(arr: &PyReadonlyArrayDyn<'_, T>, what: &str) -> PyResult<(Image<T>, bool)> {
    let shape = arr.shape().to_vec();
    let (h, w, c, flat) = match shape.as_slice() {
        [h, w] => (*h, *w, 1, true),
        [h, w, c] => (*h, *w, *c, false),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: expected an H x W or H x W x C array, found shape {shape:?}"
            )));
        }
    };
    let data: Vec<T> = crate::convert::elements(arr);
    let img = Image::from_vec(w, h, c, data).map_err(crate::convert::core_err)?;
    Ok((img, flat))
}

/// Reads a `uint8` or `float32` numpy image, or an image file (PNG or JPEG, read as `H x W x 3` `uint8`).
fn any_image(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<AnyImage> {
    if let Ok(path) = obj.extract::<std::path::PathBuf>() {
        let img = obj.py().detach(|| parse3d_core::image::load_rgb8(&path)).map_err(crate::convert::core_err)?;
        return Ok(AnyImage::U8(img, false));
    }
    if let Ok(arr) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        let (img, flat) = image_of(&arr, what)?;
        return Ok(AnyImage::U8(img, flat));
    }
    if let Ok(arr) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        let (img, flat) = image_of(&arr, what)?;
        return Ok(AnyImage::F32(img, flat));
    }
    Err(PyValueError::new_err(format!(
        "{what}: expected a numpy array of dtype uint8 or float32, or an image file path"
    )))
}

/// An [`Image`] as a numpy array, `H x W` when `flat` (one channel) else `H x W x C`.
fn to_numpy<'py, T: numpy::Element + Sample>(
    py: Python<'py>,
    img: Image<T>,
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    let shape: Vec<usize> = if flat && c == 1 { vec![h, w] } else { vec![h, w, c] };
    let arr = Array::from_shape_vec(IxDyn(&shape), img.into_vec())
        .map_err(|e| PyValueError::new_err(format!("output image of shape {shape:?}: {e}")))?;
    Ok(PyArray::from_owned_array(py, arr).into_any())
}

/// `(height, width)` from an `out_hw` pair.
fn hw(out_hw: (usize, usize)) -> (usize, usize) {
    (out_hw.0, out_hw.1)
}

/// Renders a perspective view of the panorama `img` (yaw/pitch/roll in
/// degrees as py360convert's `u_deg`, `v_deg`, `in_rot_deg`; `fov_deg` is
/// horizontal; `out_hw` = (height, width)). Returns an array of `img`'s dtype.
#[pyfunction]
#[pyo3(signature = (img, fov_deg, yaw_deg, pitch_deg, out_hw, roll_deg = 0.0))]
fn e2p<'py>(
    py: Python<'py>,
    img: &Bound<'py, PyAny>,
    fov_deg: f64,
    yaw_deg: f64,
    pitch_deg: f64,
    out_hw: (usize, usize),
    roll_deg: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let (h, w) = hw(out_hw);
    let view = PerspectiveView::from_degrees(fov_deg, yaw_deg, pitch_deg, roll_deg, w, h);
    match any_image(img, "img")? {
        AnyImage::U8(pano, flat) => to_numpy(py, py.detach(|| e2p_impl(&pano, &view)).map_err(pano_err)?, flat),
        AnyImage::F32(pano, flat) => to_numpy(py, py.detach(|| e2p_impl(&pano, &view)).map_err(pano_err)?, flat),
    }
}

/// Pastes the perspective image `img` (seen with horizontal `fov_deg` at
/// `yaw_deg`, `pitch_deg`, `roll_deg`) into a panorama of `out_hw` = (height,
/// width). Returns `(pano, mask)`, `mask` a `uint8` `H x W` array, 255 where
/// the view covers the panorama.
#[pyfunction]
#[pyo3(signature = (img, fov_deg, yaw_deg, pitch_deg, out_hw, roll_deg = 0.0))]
fn p2e<'py>(
    py: Python<'py>,
    img: &Bound<'py, PyAny>,
    fov_deg: f64,
    yaw_deg: f64,
    pitch_deg: f64,
    out_hw: (usize, usize),
    roll_deg: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let (h, w) = hw(out_hw);
    match any_image(img, "img")? {
        AnyImage::U8(persp, flat) => {
            let view =
                PerspectiveView::from_degrees(fov_deg, yaw_deg, pitch_deg, roll_deg, persp.width(), persp.height());
            let (pano, mask) = py.detach(|| p2e_impl(&persp, &view, w, h)).map_err(pano_err)?;
            Ok((to_numpy(py, pano, flat)?, to_numpy(py, mask, true)?))
        }
        AnyImage::F32(persp, flat) => {
            let view =
                PerspectiveView::from_degrees(fov_deg, yaw_deg, pitch_deg, roll_deg, persp.width(), persp.height());
            let (pano, mask) = py.detach(|| p2e_impl(&persp, &view, w, h)).map_err(pano_err)?;
            Ok((to_numpy(py, pano, flat)?, to_numpy(py, mask, true)?))
        }
    }
}

/// Rotates the panorama `img` by the 3x3 rotation `rotation` (any
/// array-like; `aligned_from_input`: content seen along ray `r` moves to `R r`).
#[pyfunction]
fn rotate<'py>(py: Python<'py>, img: &Bound<'py, PyAny>, rotation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let rows: Vec<Vec<f64>> =
        rotation.extract().map_err(|_| PyValueError::new_err("rotation: expected a 3 x 3 array of numbers"))?;
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        let shape: Vec<usize> = rows.iter().map(Vec::len).collect();
        return Err(PyValueError::new_err(format!(
            "rotation: expected a 3 x 3 array, found {} rows of lengths {shape:?}",
            rows.len()
        )));
    }
    let r = rotation_from_rows(std::array::from_fn(|i| std::array::from_fn(|j| rows[i][j]))).map_err(pano_err)?;
    match any_image(img, "img")? {
        AnyImage::U8(pano, flat) => to_numpy(py, py.detach(|| rotate_impl(&pano, &r)).map_err(pano_err)?, flat),
        AnyImage::F32(pano, flat) => to_numpy(py, py.detach(|| rotate_impl(&pano, &r)).map_err(pano_err)?, flat),
    }
}

/// Renders the six `face_w x face_w` cube faces of the panorama `img`, as a
/// list in py360convert's order F, R, B, L, U, D (see CONVENTIONS.md, "Cubemaps").
#[pyfunction]
fn e2c<'py>(py: Python<'py>, img: &Bound<'py, PyAny>, face_w: usize) -> PyResult<Bound<'py, PyList>> {
    let faces: Vec<Bound<'py, PyAny>> = match any_image(img, "img")? {
        AnyImage::U8(pano, flat) => py
            .detach(|| e2c_impl(&pano, face_w))
            .map_err(pano_err)?
            .into_iter()
            .map(|f| to_numpy(py, f, flat))
            .collect::<PyResult<_>>()?,
        AnyImage::F32(pano, flat) => py
            .detach(|| e2c_impl(&pano, face_w))
            .map_err(pano_err)?
            .into_iter()
            .map(|f| to_numpy(py, f, flat))
            .collect::<PyResult<_>>()?,
    };
    PyList::new(py, faces)
}

/// Assembles a panorama of `out_hw` = (height, width) from a sequence of six
/// cube faces (F, R, B, L, U, D), all of one shape and dtype.
#[pyfunction]
fn c2e<'py>(py: Python<'py>, faces: Vec<Bound<'py, PyAny>>, out_hw: (usize, usize)) -> PyResult<Bound<'py, PyAny>> {
    if faces.len() != 6 {
        return Err(PyValueError::new_err(format!(
            "faces: expected 6 cube faces (F, R, B, L, U, D), found {}",
            faces.len()
        )));
    }
    let (h, w) = hw(out_hw);
    let mut u8_faces = Vec::with_capacity(6);
    let mut f32_faces = Vec::with_capacity(6);
    let mut flat = false;
    for (k, face) in faces.iter().enumerate() {
        match any_image(face, &format!("faces[{k}]"))? {
            AnyImage::U8(img, f) => {
                u8_faces.push(img);
                flat = f;
            }
            AnyImage::F32(img, f) => {
                f32_faces.push(img);
                flat = f;
            }
        }
    }
    if let Ok(arr) = <[Image<u8>; 6]>::try_from(u8_faces) {
        return to_numpy(py, py.detach(|| c2e_impl(&arr, w, h)).map_err(pano_err)?, flat);
    }
    if let Ok(arr) = <[Image<f32>; 6]>::try_from(f32_faces) {
        return to_numpy(py, py.detach(|| c2e_impl(&arr, w, h)).map_err(pano_err)?, flat);
    }
    Err(PyValueError::new_err("faces: all six faces must have the same dtype (uint8 or float32)"))
}

/// Checks a panorama size `(height, width)` and returns `(width, height)`.
fn check_size((h, w): (usize, usize)) -> PyResult<(usize, usize)> {
    if w == 0 || h == 0 {
        return Err(PyValueError::new_err(format!("pano_hw: the panorama must be at least 1 x 1, got ({h}, {w})")));
    }
    Ok((w, h))
}

/// Copies an `N x K` array-like of numbers (converted to float64), checking `K`.
fn rows_of(obj: &Bound<'_, PyAny>, k: usize, what: &str) -> PyResult<Vec<f64>> {
    let expected = || PyValueError::new_err(format!("{what}: expected an N x {k} array of numbers"));
    let arr = obj.py().import("numpy")?.call_method1("asarray", (obj, "float64")).map_err(|_| expected())?;
    let arr: PyReadonlyArray2<'_, f64> = arr.extract().map_err(|_| expected())?;
    let a: ArrayView2<'_, f64> = arr.as_array();
    if a.ncols() != k {
        return Err(PyValueError::new_err(format!("{what}: expected an N x {k} array, found shape {:?}", a.shape())));
    }
    Ok(a.iter().copied().collect())
}

/// Maps each row of `obj` (an `N x K_in` array-like named `what`) to `K_out` numbers, after checking the
/// shape.
fn map_rows<'py>(
    py: Python<'py>,
    (obj, what): (&Bound<'py, PyAny>, &str),
    (k_in, k_out): (usize, usize),
    f: impl Fn(&[f64], &mut [f64]),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let values = rows_of(obj, k_in, what)?;
    let n = values.len() / k_in;
    let mut out = vec![0.0; n * k_out];
    for (row, o) in values.chunks_exact(k_in).zip(out.chunks_exact_mut(k_out)) {
        f(row, o);
    }
    let arr = Array::from_shape_vec((n, k_out), out)
        .map_err(|e| PyValueError::new_err(format!("output of shape [{n}, {k_out}]: {e}")))?;
    Ok(PyArray2::from_owned_array(py, arr))
}

/// Unit rays (`N x 3`) of continuous pixels `px` (`N x 2`, columns `px, py`;
/// integers are pixel centres) of a panorama of `pano_hw` = (height, width)
/// (CONVENTIONS.md).
#[pyfunction]
fn px_to_ray<'py>(
    py: Python<'py>,
    px: &Bound<'py, PyAny>,
    pano_hw: (usize, usize),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (w, h) = check_size(pano_hw)?;
    map_rows(py, (px, "px"), (2, 3), |p, o| o.copy_from_slice(&equirect::ray_from_px(p[0], p[1], w, h)))
}

/// Continuous pixels (`N x 2`, `px` in [−0.5, width − 0.5)) of rays (`N x 3`,
/// any non-zero length) in a panorama of `pano_hw` = (height, width).
#[pyfunction]
fn ray_to_px<'py>(
    py: Python<'py>,
    rays: &Bound<'py, PyAny>,
    pano_hw: (usize, usize),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (w, h) = check_size(pano_hw)?;
    map_rows(py, (rays, "rays"), (3, 2), |r, o| {
        let (x, y) = equirect::px_from_ray([r[0], r[1], r[2]], w, h);
        o[0] = x;
        o[1] = y;
    })
}

/// Longitude and latitude in radians (`N x 2`) of continuous pixels (`N x 2`)
/// of a panorama of `pano_hw` = (height, width).
#[pyfunction]
fn px_to_lonlat<'py>(
    py: Python<'py>,
    px: &Bound<'py, PyAny>,
    pano_hw: (usize, usize),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (w, h) = check_size(pano_hw)?;
    map_rows(py, (px, "px"), (2, 2), |p, o| {
        o[0] = equirect::lon_from_px(p[0], w);
        o[1] = equirect::lat_from_py(p[1], h);
    })
}

/// Continuous pixels (`N x 2`, not wrapped) of longitudes and latitudes in
/// radians (`N x 2`) in a panorama of `pano_hw` = (height, width).
#[pyfunction]
fn lonlat_to_px<'py>(
    py: Python<'py>,
    lonlat: &Bound<'py, PyAny>,
    pano_hw: (usize, usize),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (w, h) = check_size(pano_hw)?;
    map_rows(py, (lonlat, "lonlat"), (2, 2), |p, o| {
        o[0] = equirect::px_from_lon(p[0], w);
        o[1] = equirect::py_from_lat(p[1], h);
    })
}

/// Aligns the panorama `img` (`H x W x 3` or `H x W` `uint8`, `W = 2H`, or
/// an image file path) to
/// its Manhattan frame. Returns `(aligned, rotation, vanishing_points)`: the
/// rotated panorama, the 3x3 `aligned_from_input` rotation (aligned ray =
/// R · input ray) and the three unit vanishing directions in the input frame
/// as rows (vertical first, pointing up; then the directions R maps to +x and
/// +y). With `line_map=True` a fourth item is the `H x W x 3` Manhattan line
/// map of the aligned panorama (channels: vertical, x, y; CONVENTIONS.md).
#[pyfunction]
#[pyo3(signature = (img, seed = None, line_map = false))]
fn align<'py>(
    py: Python<'py>,
    img: &Bound<'py, PyAny>,
    seed: Option<u64>,
    line_map: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let (pano, flat) = match any_image(img, "img")? {
        AnyImage::U8(pano, flat) => (pano, flat),
        AnyImage::F32(..) => return Err(PyValueError::new_err("img: align expects a uint8 panorama, got float32")),
    };
    let mut params = AlignParams::default();
    if let Some(seed) = seed {
        params.vanishing.seed = seed;
    }
    let (w, h) = (pano.width(), pano.height());
    let (result, map) = py
        .detach(|| {
            let a = align_impl(&pano, &params)?;
            let map = if line_map {
                Some(line_map_impl(&a.segments, &a.aligned_from_input, w, h, &LineMapParams::default())?)
            } else {
                None
            };
            Ok::<_, parse3d_pano::PanoError>((a, map))
        })
        .map_err(pano_err)?;
    let m = result.aligned_from_input.matrix();
    let rotation = PyArray2::from_owned_array(py, numpy::ndarray::Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]));
    let vps = result.vanishing_points;
    let vps = PyArray2::from_owned_array(py, numpy::ndarray::Array2::from_shape_fn((3, 3), |(i, j)| vps[i][j]));
    let aligned = to_numpy(py, result.image, flat)?;
    let mut items: Vec<Bound<'py, PyAny>> = vec![aligned, rotation.into_any(), vps.into_any()];
    if let Some(map) = map {
        items.push(to_numpy(py, map, false)?);
    }
    PyTuple::new(py, items)
}

/// Creates the `pano` submodule and adds it to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "pano")?;
    m.add_function(wrap_pyfunction!(align, &m)?)?;
    m.add_function(wrap_pyfunction!(e2p, &m)?)?;
    m.add_function(wrap_pyfunction!(p2e, &m)?)?;
    m.add_function(wrap_pyfunction!(rotate, &m)?)?;
    m.add_function(wrap_pyfunction!(e2c, &m)?)?;
    m.add_function(wrap_pyfunction!(c2e, &m)?)?;
    m.add_function(wrap_pyfunction!(px_to_ray, &m)?)?;
    m.add_function(wrap_pyfunction!(ray_to_px, &m)?)?;
    m.add_function(wrap_pyfunction!(px_to_lonlat, &m)?)?;
    m.add_function(wrap_pyfunction!(lonlat_to_px, &m)?)?;
    parent.add_submodule(&m)
}
