//! Interleaved images (row-major, channels last) and their PNG/JPEG I/O.

use std::path::Path;

use crate::CoreError;

/// An image of `height` rows of `width` pixels with `channels` interleaved
/// values each, stored row-major: value `c` of pixel `(x, y)` is at
/// `(y * width + x) * channels + c`.
#[derive(Debug, Clone, PartialEq)]
pub struct Image<T> {
    width: usize,
    height: usize,
    channels: usize,
    data: Vec<T>,
}

impl<T: Copy + Default> Image<T> {
    /// An image filled with `T::default()`.
    pub fn new(width: usize, height: usize, channels: usize) -> Self {
        Self { width, height, channels, data: vec![T::default(); width * height * channels] }
    }
}

impl<T> Image<T> {
    /// Wraps `data`, which must hold exactly `width * height * channels` values.
    ///
    /// # Errors
    /// [`CoreError::Shape`] when `data.len()` is not `width * height * channels`.
    pub fn from_vec(width: usize, height: usize, channels: usize, data: Vec<T>) -> Result<Self, CoreError> {
        if channels == 0 {
            return Err(CoreError::shape("image", "at least one channel", "0 channels"));
        }
        if data.len() != width * height * channels {
            return Err(CoreError::shape(
                "image data",
                format!("{width} x {height} x {channels} = {} values", width * height * channels),
                format!("{} values", data.len()),
            ));
        }
        Ok(Self { width, height, channels, data })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Values per pixel.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// All values, row-major, channels last.
    pub fn data(&self) -> &[T] {
        &self.data
    }

    /// All values, mutable.
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// The underlying buffer.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// The values of pixel `(x, y)`.
    #[inline]
    pub fn pixel(&self, x: usize, y: usize) -> &[T] {
        let o = (y * self.width + x) * self.channels;
        &self.data[o..o + self.channels]
    }

    /// The values of row `y`.
    #[inline]
    pub fn row(&self, y: usize) -> &[T] {
        let n = self.width * self.channels;
        &self.data[y * n..(y + 1) * n]
    }

    /// True when the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

impl Image<u8> {
    /// Values scaled to [0, 1].
    pub fn to_f32(&self) -> Image<f32> {
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: self.data.iter().map(|&v| v as f32 / 255.0).collect(),
        }
    }
}

impl Image<f32> {
    /// Values in [0, 1] scaled to u8 with rounding; out-of-range values are
    /// clamped and NaN becomes 0.
    pub fn to_u8(&self) -> Image<u8> {
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: self
                .data
                .iter()
                .map(|&v| if v.is_nan() { 0 } else { (v * 255.0).round().clamp(0.0, 255.0) as u8 })
                .collect(),
        }
    }

    /// Fails with the first non-finite value, naming `what`.
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] with the flat index of the first NaN or infinite value.
    pub fn check_finite(&self, what: &str) -> Result<(), CoreError> {
        crate::error::check_finite_f32(what, &self.data)
    }
}

/// Reads a PNG or JPEG file as 8-bit RGB.
///
/// # Errors
/// [`CoreError::Io`] when the file cannot be read (check the path), and [`CoreError::Format`] when its content
/// is not valid PNG or JPEG (re-export the file).
pub fn load_rgb8(path: &Path) -> Result<Image<u8>, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    decode_rgb8(&bytes, path)
}

/// Decodes PNG or JPEG bytes (named by `path` in errors) as 8-bit RGB.
///
/// # Errors
/// [`CoreError::Format`] naming `path` when the bytes are not a PNG or JPEG image the decoder can read.
pub fn decode_rgb8(bytes: &[u8], path: &Path) -> Result<Image<u8>, CoreError> {
    if bytes.is_empty() {
        return Err(CoreError::format(path, "image", "the file is empty"));
    }
    let img = decode(bytes, path, "PNG or JPEG image")?.into_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Image::from_vec(w, h, 3, img.into_raw())
}

/// The most pixels an image file may have (2^28, e.g. 16384 x 16384): larger ones are refused from their header,
/// before any pixel memory is allocated.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 28;

/// Decodes PNG or JPEG `bytes` after checking the size their header claims against [`MAX_IMAGE_PIXELS`], so a
/// hostile header cannot make the decoder allocate gigabytes; `format` names the expected file in errors.
fn decode(bytes: &[u8], path: &Path, format: &'static str) -> Result<image::DynamicImage, CoreError> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| CoreError::format(path, format, e.to_string()))?;
    let (w, h) = reader.into_dimensions().map_err(|e| CoreError::format(path, format, e.to_string()))?;
    if u64::from(w) * u64::from(h) > MAX_IMAGE_PIXELS {
        return Err(CoreError::format(
            path,
            format,
            format!("its header claims {w}x{h} pixels, more than the {MAX_IMAGE_PIXELS} parse3d decodes; downscale it"),
        ));
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| CoreError::format(path, format, e.to_string()))?;
    // Room for the widest decode (16-bit RGBA) of the largest accepted image.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(8 * MAX_IMAGE_PIXELS);
    reader.limits(limits);
    reader.decode().map_err(|e| CoreError::format(path, format, e.to_string()))
}

/// Writes a 1-, 3- or 4-channel 8-bit image as PNG, atomically.
///
/// # Errors
/// [`CoreError::Shape`] for a channel count other than 1, 3 or 4, [`CoreError::Format`] when the encoder fails,
/// and [`CoreError::Io`] when the folder is missing or not writable.
pub fn save_png(img: &Image<u8>, path: &Path) -> Result<(), CoreError> {
    let buf = encode_png(img).map_err(|e| match e {
        CoreError::Format { format, detail, .. } => CoreError::format(path, format, detail),
        other => other,
    })?;
    crate::io::write_atomic(path, &buf)
}

/// Encodes a 1-, 3- or 4-channel 8-bit image as PNG bytes in memory.
///
/// # Errors
/// [`CoreError::Shape`] for a channel count other than 1, 3 or 4, and [`CoreError::Format`] when the encoder
/// fails (an empty image).
pub fn encode_png(img: &Image<u8>) -> Result<Vec<u8>, CoreError> {
    let color = match img.channels() {
        1 => image::ExtendedColorType::L8,
        3 => image::ExtendedColorType::Rgb8,
        4 => image::ExtendedColorType::Rgba8,
        c => return Err(CoreError::shape("PNG image", "1, 3 or 4 channels", format!("{c} channels"))),
    };
    let mut buf = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut buf),
        img.data(),
        img.width() as u32,
        img.height() as u32,
        color,
    )
    .map_err(|e| CoreError::format("<memory>", "PNG", e.to_string()))?;
    Ok(buf)
}

/// Writes a 16-bit single-channel image as PNG, atomically.
///
/// # Errors
/// [`CoreError::Shape`] for an image that is not single-channel, [`CoreError::Format`] when the encoder fails,
/// and [`CoreError::Io`] when the folder is missing or not writable.
pub fn save_png16(img: &Image<u16>, path: &Path) -> Result<(), CoreError> {
    if img.channels() != 1 {
        return Err(CoreError::shape("16-bit PNG image", "1 channel", format!("{} channels", img.channels())));
    }
    // The image crate takes 16-bit samples in native byte order (PNG itself is big-endian).
    let bytes: Vec<u8> = img.data().iter().flat_map(|v| v.to_ne_bytes()).collect();
    let mut buf = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut buf),
        &bytes,
        img.width() as u32,
        img.height() as u32,
        image::ExtendedColorType::L16,
    )
    .map_err(|e| CoreError::format(path, "PNG", e.to_string()))?;
    crate::io::write_atomic(path, &buf)
}

/// Reads a 16-bit (or 8-bit, widened) single-channel PNG, e.g. a depth map.
///
/// # Errors
/// [`CoreError::Io`] when the file cannot be read (check the path), and [`CoreError::Format`] when its content
/// is not valid PNG (re-export the file); a colour PNG is also a [`CoreError::Format`] (convert it to grayscale
/// first).
pub fn load_gray16(path: &Path) -> Result<Image<u16>, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    if bytes.is_empty() {
        return Err(CoreError::format(path, "image", "the file is empty"));
    }
    let img = decode(&bytes, path, "PNG image")?.into_luma16();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Image::from_vec(w, h, 1, img.into_raw())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let data: Vec<u8> = (0..4 * 3 * 3).map(|v| (v * 7) as u8).collect();
        let img = Image::from_vec(4, 3, 3, data).unwrap();
        save_png(&img, &p).unwrap();
        assert_eq!(load_rgb8(&p).unwrap(), img);
    }

    #[test]
    fn truncated_and_empty_files_are_format_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let img = Image::from_vec(8, 8, 3, vec![9u8; 192]).unwrap();
        save_png(&img, &p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(load_rgb8(&p), Err(CoreError::Format { .. })));
        std::fs::write(&p, b"").unwrap();
        assert!(matches!(load_rgb8(&p), Err(CoreError::Format { .. })));
        std::fs::write(&p, b"not an image at all").unwrap();
        assert!(matches!(load_rgb8(&p), Err(CoreError::Format { .. })));
    }

    #[test]
    fn png16_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.png");
        let img = Image::from_vec(3, 2, 1, vec![0u16, 1, 1500, 0x1234, 40000, 65535]).unwrap();
        save_png16(&img, &p).unwrap();
        assert_eq!(load_gray16(&p).unwrap(), img);
    }

    #[test]
    fn wrong_length_is_a_shape_error() {
        assert!(Image::from_vec(2, 2, 3, vec![0u8; 11]).is_err());
        assert!(Image::<u8>::from_vec(2, 2, 0, vec![]).is_err());
    }
}
