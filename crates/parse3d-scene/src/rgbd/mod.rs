//! RGB-D frames: decoding the depth encodings of common datasets, reading
//! PGM/PPM files, and back-projecting depth to organised point clouds.
//!
//! Depth images in metres use 0 for "no measurement" (`CONVENTIONS.md`,
//! "Pinhole camera"); organised clouds put NaN at those pixels.
//! Back-projection is `X = (u − cx)·Z/fx, Y = (v − cy)·Z/fy` in the OpenCV
//! camera frame.
//!
//! ```
//! use parse3d_core::{Image, Pinhole};
//! use parse3d_scene::rgbd::{self, DepthEncoding};
//! let raw = Image::from_vec(2, 1, 1, vec![5000u16, 0]).unwrap();
//! let depth = rgbd::decode_depth(&raw, DepthEncoding::Tum).unwrap();
//! assert_eq!(depth.data(), &[1.0, 0.0]);
//! let cam = Pinhole::new(1.0, 1.0, 0.0, 0.0, 2, 1).unwrap();
//! let cloud = rgbd::backproject(&depth, &cam).unwrap();
//! assert_eq!(cloud.pixel(0, 0), &[0.0, 0.0, 1.0]);
//! assert!(cloud.pixel(1, 0)[2].is_nan());
//! ```

mod pnm;

use std::path::Path;

use parse3d_core::{CoreError, Image, Pinhole};
use rayon::prelude::*;

pub use pnm::{ByteOrder, read_pnm8, read_pnm16};

use crate::SceneError;
use crate::error::check_image_size;

/// How a dataset stores depth in 16-bit samples (see the data sources'
/// documentation; each variant states its formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthEncoding {
    /// NYU Depth v2 raw Kinect disparity `d` (a PGM whose samples are stored
    /// little-endian): `Z = 351.3 / (1092.5 − d)` metres (the NYU toolbox
    /// formula); `d = 2047` and `d ≥ 1092.5` are invalid.
    NyuDisparity,
    /// SUN3D / SUN RGB-D 16-bit PNG: the sample rotated right by 3 bits is
    /// millimetres, `Z = ((d >> 3) | (d << 13)) / 1000`.
    SunRgbd,
    /// TUM RGB-D 16-bit PNG: `Z = d / 5000`.
    Tum,
    /// Millimetres (Redwood, Kinect/RealSense PNGs): `Z = d / 1000`.
    Millimetres,
    /// Any linear encoding: `Z = d · metres_per_unit`.
    Scaled {
        /// Metres per stored unit (> 0).
        metres_per_unit: f64,
    },
}

impl DepthEncoding {
    /// Parses `nyu`, `sun`, `tum`, `mm` (also `redwood`) or `scale:<metres per unit>`.
    ///
    /// # Errors
    /// [`SceneError::Core`] with [`InvalidParameter`](CoreError::InvalidParameter) for an unknown
    /// name, or a `scale:` factor that is not a finite number > 0.
    pub fn parse(name: &str) -> Result<Self, SceneError> {
        let lower = name.to_ascii_lowercase();
        let e = match lower.as_str() {
            "nyu" => Self::NyuDisparity,
            "sun" | "sunrgbd" => Self::SunRgbd,
            "tum" => Self::Tum,
            "mm" | "redwood" | "millimetres" | "millimeters" => Self::Millimetres,
            s => match s.strip_prefix("scale:").map(str::parse::<f64>) {
                Some(Ok(metres_per_unit)) => Self::Scaled { metres_per_unit },
                _ => {
                    return Err(SceneError::invalid(
                        "depth encoding",
                        format!("expected nyu, sun, tum, mm, redwood or scale:<metres per unit>, got '{name}'"),
                    ));
                }
            },
        };
        e.validate()?;
        Ok(e)
    }

    fn validate(&self) -> Result<(), SceneError> {
        if let Self::Scaled { metres_per_unit } = self
            && !(metres_per_unit.is_finite() && *metres_per_unit > 0.0)
        {
            return Err(SceneError::invalid(
                "depth scale",
                format!("metres per unit must be finite and > 0, got {metres_per_unit}"),
            ));
        }
        Ok(())
    }

    /// Metres of one stored sample; 0 for an invalid sample.
    #[inline]
    pub fn metres(&self, d: u16) -> f32 {
        let z = match *self {
            Self::NyuDisparity => {
                if d == 2047 || d as f64 >= 1092.5 {
                    0.0
                } else {
                    351.3 / (1092.5 - d as f64)
                }
            }
            Self::SunRgbd => d.rotate_right(3) as f64 / 1000.0,
            Self::Tum => d as f64 / 5000.0,
            Self::Millimetres => d as f64 / 1000.0,
            Self::Scaled { metres_per_unit } => d as f64 * metres_per_unit,
        };
        z as f32
    }

    fn name(&self) -> &'static str {
        match self {
            Self::NyuDisparity => "NYU raw disparity",
            Self::SunRgbd => "SUN RGB-D",
            Self::Tum => "TUM",
            Self::Millimetres => "millimetre",
            Self::Scaled { .. } => "scaled 16-bit",
        }
    }
}

/// Intrinsics stated by the datasets (see the data sources' documentation).
pub mod intrinsics {
    use parse3d_core::Pinhole;

    /// The PrimeSense / ROS default for 640x480 Kinect-v1-class sensors
    /// (fx = fy = 525, cx = 319.5, cy = 239.5), used by TUM, Redwood and
    /// Open3D's examples.
    pub const PRIMESENSE_640X480: Pinhole =
        Pinhole { fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480 };

    /// NYU Depth v2's depth camera (NYU toolbox `camera_params.m`).
    pub const NYU_DEPTH: Pinhole =
        Pinhole { fx: 582.624482, fy: 582.691033, cx: 313.044759, cy: 238.443896, width: 640, height: 480 };

    /// NYU Depth v2's colour camera (NYU toolbox `camera_params.m`), without distortion.
    pub const NYU_COLOR: Pinhole =
        Pinhole { fx: 518.857901, fy: 519.469611, cx: 325.582449, cy: 253.736166, width: 640, height: 480 };
}

/// Converts stored samples to metres (0 where invalid).
///
/// # Errors
/// [`SceneError::Core`] with [`InvalidParameter`](CoreError::InvalidParameter) for a
/// [`DepthEncoding::Scaled`] factor that is not finite and > 0, and [`SceneError::ImageSize`] for
/// an image with more than one channel.
pub fn decode_depth(raw: &Image<u16>, encoding: DepthEncoding) -> Result<Image<f32>, SceneError> {
    encoding.validate()?;
    if raw.channels() != 1 {
        return Err(SceneError::ImageSize {
            what: "raw depth image".into(),
            expected: "1 channel".into(),
            found: format!("{} channels", raw.channels()),
        });
    }
    let data: Vec<f32> = raw.data().par_iter().map(|&d| encoding.metres(d)).collect();
    Ok(Image::from_vec(raw.width(), raw.height(), 1, data)?)
}

/// Reads a depth file in `encoding` and returns metres (0 where invalid):
/// NYU raw disparity from its PGM (samples little-endian), the others from a
/// 16-bit PNG (or a 16-bit PGM, big-endian as the format says).
///
/// # Errors
/// [`SceneError::Core`] with [`Io`](CoreError::Io) when the file cannot be read,
/// [`SceneError::DepthFile`] when it is not in the encoding's format (a colour PNG, a truncated
/// PGM, ...; check the encoding), and [`SceneError::Core`] with
/// [`InvalidParameter`](CoreError::InvalidParameter) for an invalid scale factor.
pub fn read_depth(path: &Path, encoding: DepthEncoding) -> Result<Image<f32>, SceneError> {
    encoding.validate()?;
    let is_pgm = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("pgm"));
    let wrap = |e: CoreError| match e {
        CoreError::Format { path, detail, .. } => {
            SceneError::DepthFile { path, encoding: encoding.name().to_string(), detail }
        }
        other => SceneError::Core(other),
    };
    let raw = match encoding {
        DepthEncoding::NyuDisparity => read_pnm16(path, ByteOrder::Little).map_err(wrap)?,
        _ if is_pgm => read_pnm16(path, ByteOrder::Big).map_err(wrap)?,
        _ => {
            check_png_is_gray(path, encoding)?;
            parse3d_core::image::load_gray16(path).map_err(wrap)?
        }
    };
    decode_depth(&raw, encoding)
}

/// Writes a depth map in metres (0 = no measurement), atomically, in the format named by the extension:
/// `.png` as 16-bit millimetres (the [`DepthEncoding::Millimetres`] encoding that [`read_depth`] reads back;
/// depths beyond 65.535 m and non-positive or non-finite ones become 0), `.npy` as float32 metres as they are.
///
/// # Errors
/// [`SceneError::Core`] with [`Shape`](CoreError::Shape) for an image of more than one channel, with
/// [`InvalidParameter`](CoreError::InvalidParameter) for another extension, and with [`Io`](CoreError::Io) when
/// the file cannot be written (check that its folder exists and is writable).
pub fn write_depth(path: &Path, depth_m: &Image<f32>) -> Result<(), SceneError> {
    if depth_m.channels() != 1 {
        return Err(CoreError::shape("depth map", "1 channel", format!("{} channels", depth_m.channels())).into());
    }
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(parse3d_core::image::save_png16(&crate::folder::millimetres(depth_m), path)?),
        Some("npy") => Ok(parse3d_core::npy::write_npy(path, &[depth_m.height(), depth_m.width()], depth_m.data())?),
        _ => {
            Err(CoreError::invalid("depth output", format!("{}: expected a .png or .npy file name", path.display()))
                .into())
        }
    }
}

/// Fails unless `path` is a single-channel (greyscale) PNG of 8 or 16 bits, so
/// a colour image passed as depth is caught instead of converted to grey.
fn check_png_is_gray(path: &Path, encoding: DepthEncoding) -> Result<(), SceneError> {
    std::fs::File::open(path).map_err(|e| CoreError::io(path, e))?;
    png_gray_bits(path).map(|_| ()).map_err(|detail| SceneError::DepthFile {
        path: path.to_path_buf(),
        encoding: encoding.name().into(),
        detail,
    })
}

/// The sample depth (8 or 16) of a single-channel PNG, read from its header;
/// `Err` says why the file is not one.
pub(crate) fn png_gray_bits(path: &Path) -> Result<u8, String> {
    use std::io::Read;
    let mut head = [0u8; 26];
    let mut f = std::fs::File::open(path).map_err(|e| format!("cannot be read: {e}"))?;
    f.read_exact(&mut head).map_err(|_| "too short for a PNG".to_string())?;
    if &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return Err("expected a 16-bit greyscale PNG (or a .pgm)".into());
    }
    let (bits, colour_type) = (head[24], head[25]);
    if colour_type != 0 || !(bits == 16 || bits == 8) {
        return Err(format!(
            "expected a single-channel 8- or 16-bit PNG, found PNG colour type {colour_type} with {bits}-bit samples"
        ));
    }
    Ok(bits)
}

/// Reads a colour image: PPM (P6) through [`read_pnm8`], PNG or JPEG otherwise.
///
/// # Errors
/// [`SceneError::Core`] with [`Io`](CoreError::Io) when the file cannot be read and
/// [`Format`](CoreError::Format) when it is not a valid PPM, PNG or JPEG.
pub fn read_color(path: &Path) -> Result<Image<u8>, SceneError> {
    let is_ppm = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ppm"));
    Ok(if is_ppm { read_pnm8(path)? } else { parse3d_core::image::load_rgb8(path)? })
}

/// Reads a camera file in either format the CLI takes: parse3d's camera JSON
/// ([`CameraJson`](crate::render::CameraJson), with an optional pose), or an
/// Open3D `PinholeCameraIntrinsic` file (recognised by its
/// `intrinsic_matrix`; no pose).
///
/// # Errors
/// Those of [`CameraJson::read`](crate::render::CameraJson::read) and [`read_open3d_intrinsics`].
pub fn read_camera(path: &Path) -> Result<crate::render::CameraJson, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
    if text.contains("intrinsic_matrix") {
        let camera = read_open3d_intrinsics(path)?;
        Ok(crate::render::CameraJson { view: crate::render::PinholeView::new(camera), world_from_camera: None })
    } else {
        crate::render::CameraJson::from_json(&text, path)
    }
}

/// Reads an Open3D `PinholeCameraIntrinsic` JSON (`width`, `height` and a
/// column-major 3x3 `intrinsic_matrix`).
///
/// # Errors
/// [`SceneError::Core`] with [`Io`](CoreError::Io) when the file cannot be read,
/// [`SceneError::CameraJson`] for text that is not JSON or lacks `width`, `height` or a 9-number
/// `intrinsic_matrix`, and [`SceneError::Core`] for invalid intrinsics (see [`Pinhole::new`]).
pub fn read_open3d_intrinsics(path: &Path) -> Result<Pinhole, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
    let bad = |d: &str| SceneError::CameraJson { path: path.to_path_buf(), detail: d.to_string() };
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(&e.to_string()))?;
    let size = |k: &str| v.get(k).and_then(serde_json::Value::as_u64).ok_or_else(|| bad(&format!("missing '{k}'")));
    let k: Vec<f64> = v
        .get("intrinsic_matrix")
        .and_then(|m| serde_json::from_value(m.clone()).ok())
        .filter(|m: &Vec<f64>| m.len() == 9)
        .ok_or_else(|| bad("'intrinsic_matrix' must be 9 numbers (column-major 3x3)"))?;
    Ok(Pinhole::new(k[0], k[4], k[6], k[7], size("width")? as usize, size("height")? as usize)?)
}

/// Back-projects a depth image (metres, 0 = invalid) to an organised cloud:
/// an `H x W x 3` image of camera-frame points, NaN where depth is 0 or not
/// finite. The depth image must have the camera's size.
///
/// # Errors
/// [`SceneError::Core`] for invalid intrinsics (see [`Pinhole::validate`]), and
/// [`SceneError::ImageSize`] for a depth image that is not `W x H x 1` with the camera's size.
pub fn backproject(depth_m: &Image<f32>, camera: &Pinhole) -> Result<Image<f32>, SceneError> {
    camera.validate()?;
    check_size("depth image", depth_m, 1, camera)?;
    let w = camera.width;
    let mut out = vec![0.0f32; depth_m.data().len() * 3];
    out.par_chunks_mut(3 * w).zip(depth_m.data().par_chunks(w)).enumerate().for_each(|(j, (row, d))| {
        let y = (j as f64 - camera.cy) / camera.fy;
        for (i, (p, &z)) in row.chunks_exact_mut(3).zip(d).enumerate() {
            if z > 0.0 && z.is_finite() {
                let z = z as f64;
                let x = (i as f64 - camera.cx) / camera.fx;
                p.copy_from_slice(&[(x * z) as f32, (y * z) as f32, z as f32]);
            } else {
                p.fill(f32::NAN);
            }
        }
    });
    Ok(Image::from_vec(w, camera.height, 3, out)?)
}

/// The valid points of an RGB-D frame, with their colours when a colour image
/// was given (see [`rgbd_points`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RgbdPoints {
    /// Camera-frame points, metres, in row-major pixel order.
    pub points: Vec<[f32; 3]>,
    /// The colour of each point, when a colour image was given.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// The valid points of an RGB-D frame (and their colours, when a colour image
/// of the same size is given), in row-major pixel order, in the camera frame.
/// Depths outside `(0, max_depth_m]` are dropped.
///
/// # Errors
/// [`SceneError::Core`] with [`InvalidParameter`](CoreError::InvalidParameter) for a `max_depth_m`
/// that is NaN or ≤ 0, [`SceneError::ImageSize`] for a colour image that is not `W x H x 3` with
/// the camera's size, and those of [`backproject`].
pub fn rgbd_points(
    depth_m: &Image<f32>,
    color: Option<&Image<u8>>,
    camera: &Pinhole,
    max_depth_m: f32,
) -> Result<RgbdPoints, SceneError> {
    if max_depth_m.is_nan() || max_depth_m <= 0.0 {
        return Err(SceneError::invalid("max depth", format!("must be > 0 metres, got {max_depth_m}")));
    }
    if let Some(c) = color {
        check_size("colour image", c, 3, camera)?;
    }
    let cloud = backproject(depth_m, camera)?;
    let xyz = cloud.data();
    let keep: Vec<usize> = (0..depth_m.data().len()).filter(|&k| xyz[3 * k + 2] <= max_depth_m).collect();
    let points = keep.iter().map(|&k| [xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]]).collect();
    let colors = color.map(|c| {
        let rgb = c.data();
        keep.iter().map(|&k| [rgb[3 * k], rgb[3 * k + 1], rgb[3 * k + 2]]).collect()
    });
    Ok(RgbdPoints { points, colors })
}

pub(crate) fn check_size<T>(what: &str, img: &Image<T>, channels: usize, camera: &Pinhole) -> Result<(), SceneError> {
    check_image_size(what, img, (camera.width, camera.height), channels, "the camera's")
}

#[cfg(test)]
mod tests;
