//! The `parse3d._native.io` submodule: images read and written through parse3d's own image loader (PNG and
//! JPEG in, PNG out), as `H x W x 3` `uint8` numpy arrays.

use std::path::PathBuf;

use numpy::ndarray::{Array, IxDyn};
use numpy::{PyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use parse3d_core::Image;

use crate::convert::core_err;

/// Reads a PNG or JPEG file as an `H x W x 3` `uint8` array (RGB; grey and RGBA files are converted). Raises
/// OSError when the file cannot be read and ValueError when it is not a PNG or JPEG image.
#[pyfunction]
pub fn read_image<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let img = py.detach(|| parse3d_core::image::load_rgb8(&path)).map_err(core_err)?;
    let (h, w) = (img.height(), img.width());
    let arr = Array::from_shape_vec(IxDyn(&[h, w, 3]), img.into_vec())
        .map_err(|e| PyValueError::new_err(format!("image of shape [{h}, {w}, 3]: {e}")))?;
    Ok(PyArray::from_owned_array(py, arr).into_any())
}

/// An image array as an 8-bit [`Image`]: `H x W` (grey), `H x W x 3` (RGB) or `H x W x 4` (RGBA), `uint8` or
/// `float32` in [0, 1] (rounded and clamped).
fn image_u8(obj: &Bound<'_, PyAny>) -> PyResult<Image<u8>> {
    let dims = |shape: &[usize]| match *shape {
        [h, w] => Ok((h, w, 1)),
        [h, w, c @ (1 | 3 | 4)] => Ok((h, w, c)),
        _ => Err(PyValueError::new_err(format!(
            "image: expected an H x W, H x W x 3 or H x W x 4 array, found shape {shape:?}"
        ))),
    };
    if let Ok(arr) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        let (h, w, c) = dims(arr.shape())?;
        return Image::from_vec(w, h, c, crate::convert::elements(&arr)).map_err(core_err);
    }
    if let Ok(arr) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        let (h, w, c) = dims(arr.shape())?;
        let img = Image::from_vec(w, h, c, crate::convert::elements(&arr)).map_err(core_err)?;
        img.check_finite("image").map_err(core_err)?;
        return Ok(img.to_u8());
    }
    Err(PyValueError::new_err("image: expected a numpy array of dtype uint8 (or float32 in [0, 1])"))
}

/// Writes an image array (`H x W`, `H x W x 3` or `H x W x 4`; `uint8`, or `float32` in [0, 1]) as a PNG file,
/// atomically. Raises ValueError for another shape, dtype or file extension than `.png`, and OSError when the
/// file cannot be written.
#[pyfunction]
pub fn write_image(py: Python<'_>, path: PathBuf, image: &Bound<'_, PyAny>) -> PyResult<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("png") {
        return Err(PyValueError::new_err(format!("path: {}: expected a .png file name", path.display())));
    }
    let img = image_u8(image)?;
    py.detach(|| parse3d_core::image::save_png(&img, &path)).map_err(core_err)
}

/// Creates the `io` submodule and adds it to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "io")?;
    m.add_function(wrap_pyfunction!(read_image, &m)?)?;
    m.add_function(wrap_pyfunction!(write_image, &m)?)?;
    parent.add_submodule(&m)
}
