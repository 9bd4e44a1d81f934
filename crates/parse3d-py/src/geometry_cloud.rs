//! Point-cloud functions of `parse3d._native.geometry`: Chamfer, EMD and
//! F-score metrics, normals, ICP, mesh voxelisation and voxel IoU. Points are
//! `N x 3` numpy arrays of `float32` or `float64` (computed in `float32`, see
//! CONVENTIONS.md, "Units and types"); the GIL is released around the work.

use numpy::ndarray::{Array2, Array3};
use numpy::{PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use parse3d_cloud::emd::{emd_approx, emd_exact};
use parse3d_cloud::icp::{IcpMode, IcpParams, IcpResult};
use parse3d_cloud::metrics;
use parse3d_cloud::normals::{NormalParams, estimate_normals as estimate_normals_impl};
use parse3d_cloud::voxel::{GridSpec, occupancy_iou, voxelize as voxelize_impl};
use parse3d_core::geometry::transform::to_rows;

use crate::convert::cloud_err;

/// Copies an `N x 3` float32 or float64 array into points, or reads them from a file path (a point cloud,
/// `.ply`/`.xyz`/`.txt`/`.pts`, or the vertices of a mesh file; `parse3d_cloud::io::load_points`).
pub(crate) fn points_of(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f32; 3]>> {
    if let Ok(path) = obj.extract::<std::path::PathBuf>() {
        return obj.py().detach(|| parse3d_cloud::io::load_points(&path)).map_err(cloud_err);
    }
    let bad_shape = |shape: &[usize]| {
        PyValueError::new_err(format!("{what}: expected an N x 3 array of float32 or float64, found shape {shape:?}"))
    };
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f32>>() {
        if a.shape()[1] != 3 {
            return Err(bad_shape(a.shape()));
        }
        return Ok(triples(&a, |v| v));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        if a.shape()[1] != 3 {
            return Err(bad_shape(a.shape()));
        }
        return Ok(triples(&a, |v| v as f32));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        return Err(bad_shape(a.shape()));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        return Err(bad_shape(a.shape()));
    }
    Err(PyValueError::new_err(format!("{what}: expected an N x 3 numpy array of float32 or float64, or a file path")))
}

/// The rows of an `N x 3` array, each value mapped by `f`: straight from the buffer when it is C-contiguous (the
/// usual case), else row by row.
fn triples<T: numpy::Element + Copy, U>(a: &PyReadonlyArray2<'_, T>, f: impl Fn(T) -> U) -> Vec<[U; 3]> {
    match a.as_slice() {
        Ok(s) => s.chunks_exact(3).map(|r| [f(r[0]), f(r[1]), f(r[2])]).collect(),
        Err(_) => a.as_array().rows().into_iter().map(|r| [f(r[0]), f(r[1]), f(r[2])]).collect(),
    }
}

/// The rows of an `M x 3` integer array, widened to `i64`.
fn index_rows<T: numpy::Element + Copy + Into<i64>>(a: PyReadonlyArray2<'_, T>) -> PyResult<Vec<[i64; 3]>> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("faces: expected an M x 3 array, found shape {:?}", a.shape())));
    }
    Ok(triples(&a, T::into))
}

/// Copies an `M x 3` array of int32, int64 or uint32 triangle indices.
pub(crate) fn faces_of(obj: &Bound<'_, PyAny>) -> PyResult<Vec<[u32; 3]>> {
    let rows = if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, i64>>() {
        index_rows(a)?
    } else if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, i32>>() {
        index_rows(a)?
    } else if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, u32>>() {
        index_rows(a)?
    } else {
        return Err(PyValueError::new_err("faces: expected an M x 3 array of int32, int64 or uint32"));
    };
    rows.into_iter()
        .map(|r| {
            let ok = r.iter().all(|&i| (0..=u32::MAX as i64).contains(&i));
            ok.then(|| [r[0] as u32, r[1] as u32, r[2] as u32])
                .ok_or_else(|| PyValueError::new_err(format!("faces: index row {r:?} is out of range 0..2^32")))
        })
        .collect()
}

/// Chamfer distance between point clouds `a` and `b`: the sum of the two
/// directional mean nearest-neighbour distances, or with `squared=True` the
/// sum of the two mean squared distances.
#[pyfunction]
#[pyo3(signature = (a, b, squared = false))]
fn chamfer(py: Python<'_>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>, squared: bool) -> PyResult<f64> {
    let (a, b) = (points_of(a, "a")?, points_of(b, "b")?);
    let c = py.detach(|| metrics::chamfer(&a, &b)).map_err(cloud_err)?;
    Ok(if squared { c.squared } else { c.l2 })
}

/// Earth mover's distance (mean matched Euclidean distance) between clouds of
/// equal size: exact (Jonker-Volgenant) or, with `exact=False`, an auction
/// certified within 1% above the exact value.
#[pyfunction]
#[pyo3(signature = (a, b, exact = true))]
fn emd(py: Python<'_>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>, exact: bool) -> PyResult<f64> {
    let (a, b) = (points_of(a, "a")?, points_of(b, "b")?);
    py.detach(|| {
        if exact {
            emd_exact(&a, &b).map(|e| e.mean_distance)
        } else {
            emd_approx(&a, &b, 0.01).map(|e| e.mean_distance)
        }
    })
    .map_err(cloud_err)
}

/// F-score of prediction `a` against reference `b` at distance `tau` (> 0).
#[pyfunction]
fn fscore(py: Python<'_>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>, tau: f32) -> PyResult<f64> {
    let (a, b) = (points_of(a, "a")?, points_of(b, "b")?);
    py.detach(|| metrics::fscore(&a, &b, tau)).map(|f| f.fscore).map_err(cloud_err)
}

/// Unit normals (N x 3 float32) from k-nearest-neighbour plane fits, oriented
/// toward `viewpoint` (default: the origin), and per-point scales (N float32,
/// mean distance to the two nearest other points).
#[pyfunction]
#[pyo3(signature = (points, k = 6, viewpoint = None))]
fn estimate_normals<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    k: usize,
    viewpoint: Option<[f32; 3]>,
) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, numpy::PyArray1<f32>>)> {
    let pts = points_of(points, "points")?;
    let params = NormalParams { k, viewpoint: viewpoint.unwrap_or([0.0; 3]) };
    let est = py.detach(|| estimate_normals_impl(&pts, &params)).map_err(cloud_err)?;
    let n = est.normals.len();
    let flat: Vec<f32> = est.normals.into_iter().flatten().collect();
    let normals = Array2::from_shape_vec((n, 3), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((PyArray2::from_owned_array(py, normals), numpy::PyArray1::from_vec(py, est.scales)))
}

/// The result of `icp`, as Open3D's `RegistrationResult`: the pose, the
/// fraction of source points with a correspondence, and their RMSE.
#[pyclass(name = "IcpResult", module = "parse3d._native.geometry", frozen)]
struct PyIcpResult {
    inner: IcpResult,
}

#[pymethods]
impl PyIcpResult {
    /// `dst_from_src`, the rigid 4 x 4 float64 pose taking `src` onto `dst`.
    #[getter]
    fn dst_from_src<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = to_rows(&self.inner.dst_from_src).iter().flatten().copied().collect();
        let m = Array2::from_shape_vec((4, 4), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyArray2::from_owned_array(py, m))
    }

    /// Fraction of source points with a correspondence within `max_distance` at the final pose (Open3D's
    /// `fitness`).
    #[getter]
    fn fitness(&self) -> f64 {
        self.inner.fitness
    }

    /// RMSE of those correspondences, metres (Open3D's `inlier_rmse`).
    #[getter]
    fn inlier_rmse(&self) -> f64 {
        self.inner.rmse
    }

    /// Number of correspondences at the final pose.
    #[getter]
    fn correspondences(&self) -> usize {
        self.inner.correspondences
    }

    /// Iterations run.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }

    fn __repr__(&self) -> String {
        format!(
            "IcpResult(fitness={:.4}, inlier_rmse={:.6}, correspondences={}, iterations={})",
            self.inner.fitness, self.inner.rmse, self.inner.correspondences, self.inner.iterations
        )
    }
}

/// Rigid ICP of `src` onto `dst` (N x 3 arrays or point files), starting
/// from `init` (a rigid 4 x 4 `dst_from_src`, identity when omitted).
/// Returns an `IcpResult` (`dst_from_src`, `fitness`, `inlier_rmse`,
/// `correspondences`, `iterations`). `mode` is "point-to-point",
/// "point-to-plane" (target normals from 6 neighbours), "translation" or
/// "translation-yaw" (a turn about z and a translation). Omitted
/// tolerances take `IcpParams`' defaults.
#[pyfunction]
#[pyo3(signature = (src, dst, mode = "point-to-point", max_distance = 0.05, max_iterations = 30, init = None,
    relative_fitness = None, relative_rmse = None, absolute_fitness = None, absolute_rmse = None))]
#[allow(clippy::too_many_arguments)]
fn icp(
    py: Python<'_>,
    src: &Bound<'_, PyAny>,
    dst: &Bound<'_, PyAny>,
    mode: &str,
    max_distance: f32,
    max_iterations: usize,
    init: Option<PyReadonlyArray2<'_, f64>>,
    relative_fitness: Option<f64>,
    relative_rmse: Option<f64>,
    absolute_fitness: Option<f64>,
    absolute_rmse: Option<f64>,
) -> PyResult<PyIcpResult> {
    let mode: IcpMode = mode.parse().map_err(cloud_err)?;
    let (src, dst) = (points_of(src, "src")?, points_of(dst, "dst")?);
    let defaults = IcpParams::default();
    let mut params = IcpParams {
        mode,
        max_correspondence_distance: max_distance,
        max_iterations,
        relative_fitness: relative_fitness.unwrap_or(defaults.relative_fitness),
        relative_rmse: relative_rmse.unwrap_or(defaults.relative_rmse),
        absolute_fitness: absolute_fitness.unwrap_or(defaults.absolute_fitness),
        absolute_rmse: absolute_rmse.unwrap_or(defaults.absolute_rmse),
        ..defaults
    };
    if let Some(m) = init {
        params.initial = crate::convert::matrix4(&m, "init")?;
    }
    let inner = py.detach(|| parse3d_cloud::icp::register(&src, &dst, &params)).map_err(cloud_err)?;
    Ok(PyIcpResult { inner })
}

/// Writes points (N x 3) and optional normals (N x 3) atomically: binary PLY
/// for `.ply`, XYZ text for `.xyz`, `.txt` and `.pts`. Raises ValueError for
/// another extension or mismatched normals, OSError when the file cannot be
/// written.
#[pyfunction]
#[pyo3(signature = (path, points, normals = None))]
fn save_cloud(
    py: Python<'_>,
    path: std::path::PathBuf,
    points: &Bound<'_, PyAny>,
    normals: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let pts = points_of(points, "points")?;
    let normals = normals.map(|n| points_of(n, "normals")).transpose()?;
    py.detach(|| parse3d_cloud::io::save_points(&path, &pts, normals.as_deref())).map_err(cloud_err)
}

/// Voxelises the mesh (`vertices` N x 3, `faces` M x 3 integers, or a mesh
/// file path and `faces=None`) on a
/// `resolution`³ grid of cubic voxels around its bounds: surface voxels, plus
/// the interior when `solid`. Returns a bool array of shape
/// (resolution, resolution, resolution) indexed [x, y, z].
#[pyfunction]
#[pyo3(signature = (vertices, faces, resolution, solid = true))]
fn voxelize<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    resolution: usize,
    solid: bool,
) -> PyResult<Bound<'py, PyArray3<bool>>> {
    let mesh = crate::convert::mesh_of(vertices, faces)?;
    let grid = py
        .detach(|| {
            let spec = GridSpec::around_mesh(&mesh, resolution)?;
            voxelize_impl(&mesh, &spec, solid)
        })
        .map_err(cloud_err)?;
    let [nx, ny, nz] = grid.spec.dims;
    let arr = Array3::from_shape_vec((nx, ny, nz), grid.occupied).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(PyArray3::from_owned_array(py, arr))
}

/// Intersection over union of two boolean occupancy arrays of equal shape.
#[pyfunction]
fn voxel_iou(py: Python<'_>, a: PyReadonlyArrayDyn<'_, bool>, b: PyReadonlyArrayDyn<'_, bool>) -> PyResult<f64> {
    if a.shape() != b.shape() {
        return Err(PyValueError::new_err(format!(
            "b: expected the shape of a, {:?}, found {:?}",
            a.shape(),
            b.shape()
        )));
    }
    let (va, vb): (Vec<bool>, Vec<bool>) = (crate::convert::elements(&a), crate::convert::elements(&b));
    py.detach(|| occupancy_iou(&va, &vb)).map_err(cloud_err)
}

/// Adds this file's functions to the `geometry` submodule.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(chamfer, m)?)?;
    m.add_function(wrap_pyfunction!(emd, m)?)?;
    m.add_function(wrap_pyfunction!(fscore, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_normals, m)?)?;
    m.add_function(wrap_pyfunction!(icp, m)?)?;
    m.add_class::<PyIcpResult>()?;
    m.add_function(wrap_pyfunction!(save_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(voxelize, m)?)?;
    m.add_function(wrap_pyfunction!(voxel_iou, m)?)?;
    Ok(())
}
