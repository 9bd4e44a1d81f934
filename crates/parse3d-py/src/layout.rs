//! The `parse3d._native.layout` submodule: the room `Layout` (metric floor
//! polygon and heights, `CONVENTIONS.md`, "Room layout frame"), its files,
//! meshes and maps, the layout metrics and the fitters of network outputs.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Rotation3;

use numpy::ndarray::{Array, Array2, IxDyn};
use numpy::{PyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use parse3d_core::{DEFAULT_CAMERA_HEIGHT_M, Image};
use parse3d_layout::Layout as Inner;
use parse3d_layout::fit::{check_1d_shapes, check_2d_shapes};
use parse3d_layout::fit_overrides::FitOverrides;
use parse3d_layout::formats::{layout_json, read_corners};
use parse3d_layout::metrics::report::MetricsReport;
use parse3d_layout::perspective::{
    PerspectiveAnnotation, PerspectiveParams, RoomType, check_perspective_shapes,
    evaluate_perspective as evaluate_persp, fit_perspective as fit_persp, render_segmentation,
};
use parse3d_pano::level;

use crate::convert::{float32_array, layout_err, report_dict};

/// The ceiling height above the camera of `Layout(...)` when not given, metres
/// (a 2.8 m room with the default camera height, `DEFAULT_CAMERA_HEIGHT_M`).
const DEFAULT_CEILING_Z_M: f64 = 1.2;

/// Copies an `N x 2` array-like of numbers (converted to float64).
fn rows2(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 2]>> {
    let expected = || PyValueError::new_err(format!("{what}: expected an N x 2 array of numbers"));
    let arr = obj.py().import("numpy")?.call_method1("asarray", (obj, "float64")).map_err(|_| expected())?;
    let arr: PyReadonlyArray2<'_, f64> = arr.extract().map_err(|_| expected())?;
    let a = arr.as_array();
    if a.ncols() != 2 {
        return Err(PyValueError::new_err(format!("{what}: expected an N x 2 array, found shape {:?}", a.shape())));
    }
    Ok(a.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// An `N x 2` float64 numpy array of rows.
fn array_n2<'py>(py: Python<'py>, rows: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((rows.len(), 2), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, a))
}

/// An RGB [`Image`] as an `H x W x 3` numpy array (a copy).
fn image_hwc<'py>(py: Python<'py>, img: &Image<u8>) -> PyResult<Bound<'py, PyAny>> {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    let a = Array::from_shape_vec(IxDyn(&[h, w, c]), img.data().to_vec())
        .map_err(|e| PyValueError::new_err(format!("image of shape [{h}, {w}, {c}]: {e}")))?;
    Ok(PyArray::from_owned_array(py, a).into_any())
}

/// An [`Image`] of one channel as an `H x W` numpy array.
fn image_hw<'py, T: numpy::Element>(py: Python<'py>, img: Image<T>) -> PyResult<Bound<'py, PyAny>> {
    let (w, h) = (img.width(), img.height());
    let a = Array::from_shape_vec(IxDyn(&[h, w]), img.into_vec())
        .map_err(|e| PyValueError::new_err(format!("output map of shape [{h}, {w}]: {e}")))?;
    Ok(PyArray::from_owned_array(py, a).into_any())
}

/// The default panorama size `(height, width)` of corner pixels.
const DEFAULT_PANO_HW: (usize, usize) = (512, 1024);

/// What a layout fitted to a panorama knows beyond its geometry: the frames and the panorama.
#[derive(Debug)]
pub struct Fitted {
    /// `aligned_from_input` of the alignment (identity without alignment): the layout is in the aligned frame.
    pub aligned_from_input: Rotation3<f64>,
    /// The same room in the level frame of the input (CONVENTIONS.md, "Level frame").
    pub level: Inner,
    /// The panorama the room was fitted on (the aligned one), the texture of `save_glb`.
    pub image: Image<u8>,
}

/// A room layout: a floor polygon `floor_xy_m` (N x 2, metres, corners in the
/// order of the panorama's label_cor columns) with the floor `camera_height_m`
/// below the camera and the ceiling `ceiling_z_m` above it
/// (CONVENTIONS.md, "Room layout frame"). Raises ValueError for fewer than 3
/// corners, non-finite values or non-positive heights.
///
/// A layout that `LayoutModel.predict` fitted also carries its frames: it is
/// in the frame of the aligned panorama (`layout.json`), `level` is the same
/// room in the level frame of the input (`layout_level.json`, the frame
/// layout labels are made in), with the rotations between them and the
/// panorama it was fitted on.
#[pyclass(name = "Layout", module = "parse3d._native.layout", frozen)]
#[derive(Clone)]
pub struct Layout {
    inner: Inner,
    /// The size `(height, width)` of the panorama the layout was fitted on.
    pano_hw: Option<(usize, usize)>,
    fitted: Option<Arc<Fitted>>,
}

impl Layout {
    /// A layout without frames (its own frame is the level one).
    pub fn plain(inner: Inner) -> Self {
        Self { inner, pano_hw: None, fitted: None }
    }

    /// A layout fitted to a panorama, in the aligned frame, with its frames.
    pub fn fitted(inner: Inner, fitted: Fitted) -> Self {
        let pano_hw = Some((fitted.image.height(), fitted.image.width()));
        Self { inner, pano_hw, fitted: Some(Arc::new(fitted)) }
    }

    /// The panorama size `(height, width)` to use: `pano_hw` when given, else the fitted panorama's, else
    /// the default.
    fn size_hw(&self, pano_hw: Option<(usize, usize)>) -> (usize, usize) {
        pano_hw.or(self.pano_hw).unwrap_or(DEFAULT_PANO_HW)
    }

    /// The room in the level frame (itself when it carries no frames).
    fn level_inner(&self) -> &Inner {
        self.fitted.as_ref().map_or(&self.inner, |f| &f.level)
    }
}

/// A 3 x 3 float64 numpy array of a rotation.
fn rotation_array<'py>(py: Python<'py>, r: &Rotation3<f64>) -> Bound<'py, PyArray2<f64>> {
    let m = r.matrix();
    PyArray2::from_owned_array(py, Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]))
}

#[pymethods]
impl Layout {
    #[new]
    #[pyo3(signature = (floor_xy_m, camera_height_m = DEFAULT_CAMERA_HEIGHT_M, ceiling_z_m = DEFAULT_CEILING_Z_M))]
    fn new(floor_xy_m: &Bound<'_, PyAny>, camera_height_m: f64, ceiling_z_m: f64) -> PyResult<Self> {
        let floor = rows2(floor_xy_m, "floor_xy_m")?;
        Ok(Self::plain(Inner::new(floor, camera_height_m, ceiling_z_m).map_err(layout_err)?))
    }

    /// The layout of label_cor corners (N x 2 pixel coordinates of a
    /// panorama of `pano_hw` = (height, width), ceiling then floor corner of
    /// each wall-wall boundary): floor from the floor corners, ceiling from the
    /// interquartile mean of the per-corner heights (as HorizonNet's
    /// post-processing).
    #[staticmethod]
    #[pyo3(signature = (corners_px, pano_hw = DEFAULT_PANO_HW, camera_height_m = DEFAULT_CAMERA_HEIGHT_M))]
    fn from_corners(corners_px: &Bound<'_, PyAny>, pano_hw: (usize, usize), camera_height_m: f64) -> PyResult<Self> {
        let corners = rows2(corners_px, "corners_px")?;
        let (h, w) = pano_hw;
        Ok(Self::plain(Inner::from_corners(&corners, w, h, camera_height_m).map_err(layout_err)?))
    }

    /// Reads a corner file: label_cor `.txt`, or a `.json` layout (HorizonNet
    /// `uv`, PanoAnnotator or parse3d's layout JSON), and makes the layout
    /// as `from_corners` does (`pano_hw` = (height, width) of the panorama
    /// the corners refer to). Raises OSError when the file cannot be read
    /// and ValueError when it is malformed.
    #[staticmethod]
    #[pyo3(signature = (path, pano_hw = DEFAULT_PANO_HW, camera_height_m = DEFAULT_CAMERA_HEIGHT_M))]
    fn from_file(path: PathBuf, pano_hw: (usize, usize), camera_height_m: f64) -> PyResult<Self> {
        let (h, w) = pano_hw;
        let corners = read_corners(&path, w, h).map_err(layout_err)?;
        Ok(Self::plain(Inner::from_corners(&corners, w, h, camera_height_m).map_err(layout_err)?))
    }

    /// Floor-plan corners, N x 2 float64, metres.
    #[getter]
    fn floor_xy_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n2(py, &self.inner.floor_xy_m)
    }

    /// Height of the camera above the floor, metres.
    #[getter]
    fn camera_height_m(&self) -> f64 {
        self.inner.camera_height_m
    }

    /// Height of the ceiling above the camera, metres.
    #[getter]
    fn ceiling_z_m(&self) -> f64 {
        self.inner.ceiling_z_m
    }

    /// Floor-to-ceiling height, metres.
    #[getter]
    fn room_height_m(&self) -> f64 {
        self.inner.room_height_m()
    }

    /// Length of every wall (wall k from corner k to corner k + 1), metres.
    #[getter]
    fn wall_lengths_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.wall_lengths_m())
    }

    /// Floor area, square metres.
    #[getter]
    fn floor_area_m2(&self) -> f64 {
        self.inner.floor_area_m2()
    }

    /// Number of walls (= corners).
    #[getter]
    fn wall_count(&self) -> usize {
        self.inner.wall_count()
    }

    /// `aligned_from_input`, 3 x 3 float64 (`r_aligned = R @ r_input`): the
    /// rotation of the alignment this layout was fitted after (identity
    /// without alignment or for a layout made by hand).
    #[getter]
    fn aligned_from_input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rotation_array(py, &self.fitted.as_ref().map_or_else(Rotation3::identity, |f| f.aligned_from_input))
    }

    /// `level_from_input`, 3 x 3 float64: the smallest rotation taking the
    /// input's estimated up direction to vertical (CONVENTIONS.md, "Level frame").
    #[getter]
    fn level_from_input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let r =
            self.fitted.as_ref().map_or_else(Rotation3::identity, |f| level::level_from_input(&f.aligned_from_input));
        rotation_array(py, &r)
    }

    /// `aligned_from_level`, 3 x 3 float64: a pure yaw about the vertical, the
    /// turn from `level` to this layout.
    #[getter]
    fn aligned_from_level<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let r =
            self.fitted.as_ref().map_or_else(Rotation3::identity, |f| level::aligned_from_level(&f.aligned_from_input));
        rotation_array(py, &r)
    }

    /// The same room in the level frame of the input panorama (the frame of
    /// `layout_level.json` and of layout labels), with the size of the
    /// panorama but no frames of its own; the layout itself when it carries
    /// no frames.
    #[getter]
    fn level(&self) -> Self {
        Self { pano_hw: self.pano_hw, ..Self::plain(self.level_inner().clone()) }
    }

    /// The panorama the layout was fitted on (aligned; H x W x 3 uint8), or
    /// None for a layout made by hand.
    #[getter]
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.fitted.as_ref().map(|f| image_hwc(py, &f.image)).transpose()
    }

    /// The `(height, width)` of the panorama the layout was fitted on, or None.
    #[getter]
    fn pano_hw(&self) -> Option<(usize, usize)> {
        self.pano_hw
    }

    /// The label_cor corners (2N x 2: ceiling then floor pixel of every
    /// floor corner) of the room seen from its camera in a panorama of
    /// `pano_hw` = (height, width) (default: the one it was fitted on, else
    /// (512, 1024)).
    #[pyo3(signature = (pano_hw = None))]
    fn corners<'py>(&self, py: Python<'py>, pano_hw: Option<(usize, usize)>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (h, w) = self.size_hw(pano_hw);
        array_n2(py, &self.inner.to_corners(w, h).map_err(layout_err)?)
    }

    /// parse3d's metric layout JSON (floor polygon, heights, measurements and
    /// HorizonNet's `uv`, `z0`, `z1` for a panorama of `pano_hw` = (height,
    /// width); default as `corners`), the content of `layout.json`.
    #[pyo3(signature = (pano_hw = None))]
    fn to_json(&self, pano_hw: Option<(usize, usize)>) -> PyResult<String> {
        let (h, w) = self.size_hw(pano_hw);
        layout_json::to_string(&self.inner, w, h).map_err(layout_err)
    }

    /// Writes `to_json(pano_hw)` to `path` atomically.
    #[pyo3(signature = (path, pano_hw = None))]
    fn save_json(&self, path: PathBuf, pano_hw: Option<(usize, usize)>) -> PyResult<()> {
        let (h, w) = self.size_hw(pano_hw);
        layout_json::write(&path, &self.inner, w, h).map_err(layout_err)
    }

    /// Writes the room mesh as glb (z up mapped to glTF's y up, see
    /// CONVENTIONS.md, "Meshes"), textured with `texture` (the panorama,
    /// H x W x 3 uint8) when given, else with the panorama it was fitted on
    /// (untextured for a layout made by hand).
    #[pyo3(signature = (path, texture = None))]
    fn save_glb(&self, py: Python<'_>, path: PathBuf, texture: Option<PyReadonlyArrayDyn<'_, u8>>) -> PyResult<()> {
        let tex = match texture {
            None => None,
            Some(t) => {
                let [h, w, 3] = *t.shape() else {
                    return Err(PyValueError::new_err(format!(
                        "texture: expected an H x W x 3 uint8 array, found shape {:?}",
                        t.shape()
                    )));
                };
                let data: Vec<u8> = crate::convert::elements(&t);
                Some(Image::from_vec(w, h, 3, data).map_err(crate::convert::core_err)?)
            }
        };
        let tex = tex.as_ref().or(self.fitted.as_ref().map(|f| &f.image));
        py.detach(|| self.inner.save_glb(&path, tex)).map_err(layout_err)
    }

    /// Writes the room mesh as OBJ (with panorama UVs).
    fn save_obj(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.inner.save_obj(&path)).map_err(layout_err)
    }

    /// The depth map (`out_hw` = (height, width), float32, metres along each
    /// ray, see CONVENTIONS.md, "Panorama depth") of the room seen from its camera.
    fn depth_map<'py>(&self, py: Python<'py>, out_hw: (usize, usize)) -> PyResult<Bound<'py, PyAny>> {
        let (h, w) = out_hw;
        let img = py.detach(|| self.inner.depth_map(w, h)).map_err(layout_err)?;
        image_hw(py, img)
    }

    /// The surface label map (`out_hw` = (height, width), uint8: 0 ceiling,
    /// 1 wall, 2 floor as `parse3d_layout::maps::Surface`) of the room seen
    /// from its camera.
    fn label_map<'py>(&self, py: Python<'py>, out_hw: (usize, usize)) -> PyResult<Bound<'py, PyAny>> {
        let (h, w) = out_hw;
        let img = py.detach(|| self.inner.label_map(w, h)).map_err(layout_err)?;
        image_hw(py, img)
    }

    fn __repr__(&self) -> String {
        format!(
            "Layout(walls={}, floor_area_m2={:.3}, camera_height_m={:.3}, ceiling_z_m={:.3})",
            self.inner.wall_count(),
            self.inner.floor_area_m2(),
            self.inner.camera_height_m,
            self.inner.ceiling_z_m
        )
    }
}

/// The frame `evaluate` compares layouts in.
#[derive(Clone, Copy, PartialEq)]
enum GtFrame {
    /// The level frame of the input (layout labels; `layout_level.json`).
    Level,
    /// The frame of the aligned panorama (`layout.json`).
    Aligned,
}

impl GtFrame {
    fn parse(name: &str) -> PyResult<Self> {
        match name {
            "level" => Ok(Self::Level),
            "aligned" => Ok(Self::Aligned),
            other => Err(PyValueError::new_err(format!("gt_frame: expected \"level\" or \"aligned\", got {other:?}"))),
        }
    }
}

/// label_cor corners of a `Layout` (in `frame`), a corner file (label_cor
/// `.txt` or a layout `.json`) or an N x 2 corner array.
fn corners_arg(obj: &Bound<'_, PyAny>, what: &str, (h, w): (usize, usize), frame: GtFrame) -> PyResult<Vec<[f64; 2]>> {
    if let Ok(l) = obj.cast::<Layout>() {
        let l = l.get();
        let room = if frame == GtFrame::Level { l.level_inner() } else { &l.inner };
        return room.to_corners(w, h).map_err(layout_err);
    }
    if let Ok(path) = obj.extract::<PathBuf>() {
        return read_corners(&path, w, h).map_err(layout_err);
    }
    rows2(obj, what)
}

/// Evaluates `pred` against `gt`, each a `Layout`, a corner file (label_cor
/// `.txt`, a layout `.json`) or label_cor corners (N x 2 pixels of a panorama
/// of `pano_hw` = (height, width)). A layout that `LayoutModel.predict`
/// fitted is compared in the level frame of its input (`gt_frame="level"`,
/// the frame of layout labels), or in the frame of the aligned panorama with
/// `gt_frame="aligned"`. Returns a dict like `parse3d eval-layout --json`:
/// `iou3d`, `iou2d`, `corner_error` (None when the corner counts differ) and
/// `pixel_error` in percent, `rmse` (metres), `delta1` (fraction), and the
/// `pred_self_intersecting` / `gt_self_intersecting` flags.
#[pyfunction]
#[pyo3(signature = (pred, gt, pano_hw = DEFAULT_PANO_HW, gt_frame = "level"))]
fn evaluate<'py>(
    py: Python<'py>,
    pred: &Bound<'py, PyAny>,
    gt: &Bound<'py, PyAny>,
    pano_hw: (usize, usize),
    gt_frame: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let frame = GtFrame::parse(gt_frame)?;
    let p = corners_arg(pred, "pred", pano_hw, frame)?;
    let g = corners_arg(gt, "gt", pano_hw, frame)?;
    let (height, width) = pano_hw;
    let m = py.detach(|| parse3d_layout::evaluate(&p, &g, width, height)).map_err(layout_err)?;
    report_dict(py, &MetricsReport::from(&m).entries())
}

/// The shape of one panorama's network output: a leading batch axis of 1 dropped when the array has more than
/// `max_ndim` axes (a network's batched output, `[1, ...]`). A batch of more than one panorama is a ValueError
/// naming the shape.
fn unbatched(shape: Vec<usize>, what: &str, max_ndim: usize) -> PyResult<Vec<usize>> {
    if shape.len() <= max_ndim {
        return Ok(shape);
    }
    match shape.first() {
        Some(1) => Ok(shape[1..].to_vec()),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected the outputs of one panorama (a batch of 1), found shape {shape:?}; fit each panorama \
             on its own, e.g. {what}[k]"
        ))),
    }
}

/// Fits a Manhattan room to HorizonNet outputs (float32 or float64 arrays):
/// `bon` (2 x W, ceiling then floor boundary, radians positive downward,
/// CONVENTIONS.md "HorizonNet bon") and `cor` (W or 1 x W, wall-wall
/// probability after the sigmoid); the network's batched outputs
/// (`1 x 2 x W`, `1 x 1 x W`) are taken as they are. `mode` is "auto", "cuboid" or "general";
/// `camera_height_m` (default `DEFAULT_CAMERA_HEIGHT_M`, 1.6 m) sets the scale.
#[pyfunction]
#[pyo3(signature = (bon, cor, mode = "auto", camera_height_m = DEFAULT_CAMERA_HEIGHT_M))]
fn fit_1d(
    py: Python<'_>,
    bon: &Bound<'_, PyAny>,
    cor: &Bound<'_, PyAny>,
    mode: &str,
    camera_height_m: f64,
) -> PyResult<Layout> {
    let ((b, bon_shape), (c, cor_shape)) = (float32_array(bon, "bon")?, float32_array(cor, "cor")?);
    let (bon_shape, cor_shape) = (unbatched(bon_shape, "bon", 2)?, unbatched(cor_shape, "cor", 2)?);
    check_1d_shapes(&bon_shape, &cor_shape).map_err(layout_err)?;
    let params = FitOverrides::parse(mode, camera_height_m).map_err(layout_err)?.fit_1d_params();
    let fit = py.detach(|| parse3d_layout::fit::fit_1d(&b, &c, &params)).map_err(layout_err)?;
    Ok(Layout::plain(fit.layout))
}

/// Fits a Manhattan room to LayoutNet maps (float32 or float64 arrays):
/// `edges` (3 x H x W boundary probabilities) and `corners` (1 x H x W or H x W corner
/// probabilities), or the network's batched outputs (`1 x 3 x H x W`, `1 x 1 x H x W`). `mode` is "auto", "cuboid" or "general"; `camera_height_m`
/// (default `DEFAULT_CAMERA_HEIGHT_M`, 1.6 m) sets the scale.
#[pyfunction]
#[pyo3(signature = (edges, corners, mode = "auto", camera_height_m = DEFAULT_CAMERA_HEIGHT_M))]
fn fit_2d(
    py: Python<'_>,
    edges: &Bound<'_, PyAny>,
    corners: &Bound<'_, PyAny>,
    mode: &str,
    camera_height_m: f64,
) -> PyResult<Layout> {
    let ((e, edges_shape), (c, corners_shape)) = (float32_array(edges, "edges")?, float32_array(corners, "corners")?);
    let (edges_shape, corners_shape) = (unbatched(edges_shape, "edges", 3)?, unbatched(corners_shape, "corners", 3)?);
    let (w, h) = check_2d_shapes(&edges_shape, &corners_shape).map_err(layout_err)?;
    let params = FitOverrides::parse(mode, camera_height_m).map_err(layout_err)?.fit_2d_params();
    let fit = py.detach(|| parse3d_layout::fit::fit_2d(&e, &c, w, h, &params)).map_err(layout_err)?;
    Ok(Layout::plain(fit.layout))
}

/// An LSUN room type from its index (0 to 10); a negative index is a `ValueError` too.
fn room_type_of(index: i64) -> PyResult<RoomType> {
    let index = usize::try_from(index)
        .map_err(|_| PyValueError::new_err(format!("room_type: LSUN room types are 0 to 10, got {index}")))?;
    RoomType::new(index).map_err(layout_err)
}

/// Copies an `H x W` uint8 label array into a one-channel image.
fn labels_arg(arr: &PyReadonlyArrayDyn<'_, u8>, what: &str) -> PyResult<Image<u8>> {
    let [h, w] = *arr.shape() else {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an H x W uint8 label array, found shape {:?}",
            arr.shape()
        )));
    };
    Image::from_vec(w, h, 1, crate::convert::elements(arr)).map_err(crate::convert::core_err)
}

/// Fits an LSUN room layout to LayoutNet's perspective head: `edges`
/// (3 x H x W: ceiling-wall, wall-wall, floor-wall), `keypoints` (8 x H x W
/// keypoint maps) and `room_type_scores` (11), float32 or float64.
/// `room_type` (0 to 10) forces the type instead of the best score. Returns a
/// dict: `room_type` (int), `keypoints` (K x 2 float64 pixels, integers at
/// pixel centres, in the type's keypoint order), `segmentation` (H x W uint8:
/// 1 floor, 2 front wall, 3 right wall, 4 left wall, 5 ceiling) and
/// `room_type_score` (float). See CONVENTIONS.md, "Perspective room layout".
#[pyfunction]
#[pyo3(signature = (edges, keypoints, room_type_scores, room_type = None))]
fn fit_perspective<'py>(
    py: Python<'py>,
    edges: &Bound<'py, PyAny>,
    keypoints: &Bound<'py, PyAny>,
    room_type_scores: &Bound<'py, PyAny>,
    room_type: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (e, edges_shape) = float32_array(edges, "edges")?;
    let (k, keypoints_shape) = float32_array(keypoints, "keypoints")?;
    let (s, scores_shape) = float32_array(room_type_scores, "room_type_scores")?;
    let (w, h) = check_perspective_shapes(&edges_shape, &keypoints_shape, &scores_shape).map_err(layout_err)?;
    let params = PerspectiveParams { room_type: room_type.map(room_type_of).transpose()?, ..Default::default() };
    let fit = py.detach(|| fit_persp(&e, &k, &s, w, h, &params)).map_err(layout_err)?;
    let d = PyDict::new(py);
    d.set_item("room_type", fit.layout.room_type.index())?;
    d.set_item("keypoints", array_n2(py, &fit.layout.keypoints_px)?)?;
    d.set_item("segmentation", image_hw(py, fit.segmentation)?)?;
    d.set_item("room_type_score", fit.room_type_score)?;
    Ok(d)
}

/// The surface segmentation (`out_hw` = (height, width), uint8, labels as in
/// `fit_perspective`) of an LSUN layout: `room_type` (0 to 10) and its
/// `keypoints` (K x 2 pixels, in the type's keypoint order).
#[pyfunction]
fn perspective_segmentation<'py>(
    py: Python<'py>,
    room_type: i64,
    keypoints: &Bound<'py, PyAny>,
    out_hw: (usize, usize),
) -> PyResult<Bound<'py, PyAny>> {
    let (height, width) = out_hw;
    let t = room_type_of(room_type)?;
    let kp = rows2(keypoints, "keypoints")?;
    let img = py.detach(|| render_segmentation(t, &kp, width, height)).map_err(layout_err)?;
    image_hw(py, img)
}

/// LSUN keypoint and pixel errors of a perspective prediction against its
/// ground truth, each given as keypoints (K x 2 pixels), room type (0 to 10)
/// and segmentation (H x W uint8, both the same size). Returns a dict in
/// percent like the LSUN toolkit: `keypoint_error` (optimal one-to-one
/// keypoint matching over the image diagonal, 1/3 per unmatched keypoint),
/// `pixel_error` (best one-to-one label matching), `semantic_pixel_error`
/// (labels compared as they are), and `same_type` (bool).
#[pyfunction]
fn evaluate_perspective<'py>(
    py: Python<'py>,
    pred_keypoints: &Bound<'py, PyAny>,
    pred_type: i64,
    pred_segmentation: PyReadonlyArrayDyn<'py, u8>,
    gt_keypoints: &Bound<'py, PyAny>,
    gt_type: i64,
    gt_segmentation: PyReadonlyArrayDyn<'py, u8>,
) -> PyResult<Bound<'py, PyDict>> {
    let (pk, gk) = (rows2(pred_keypoints, "pred_keypoints")?, rows2(gt_keypoints, "gt_keypoints")?);
    let (ps, gs) =
        (labels_arg(&pred_segmentation, "pred_segmentation")?, labels_arg(&gt_segmentation, "gt_segmentation")?);
    let pred = PerspectiveAnnotation { room_type: room_type_of(pred_type)?, keypoints_px: &pk, segmentation: &ps };
    let gt = PerspectiveAnnotation { room_type: room_type_of(gt_type)?, keypoints_px: &gk, segmentation: &gs };
    let m = py.detach(|| evaluate_persp(&pred, &gt)).map_err(layout_err)?;
    let d = PyDict::new(py);
    d.set_item("keypoint_error", 100.0 * m.keypoint_error)?;
    d.set_item("pixel_error", 100.0 * m.pixel_error)?;
    d.set_item("semantic_pixel_error", 100.0 * m.semantic_pixel_error)?;
    d.set_item("same_type", m.same_type)?;
    Ok(d)
}

/// Creates the `layout` submodule and adds it to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "layout")?;
    m.add_class::<Layout>()?;
    m.add_function(wrap_pyfunction!(evaluate, &m)?)?;
    m.add_function(wrap_pyfunction!(fit_1d, &m)?)?;
    m.add_function(wrap_pyfunction!(fit_2d, &m)?)?;
    m.add_function(wrap_pyfunction!(fit_perspective, &m)?)?;
    m.add_function(wrap_pyfunction!(perspective_segmentation, &m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_perspective, &m)?)?;
    parent.add_submodule(&m)
}
