//! Per-pixel ray casting of a synthetic room into an equirectangular image
//! (rayon over rows), with optional 2x2 supersampling, the camera's gain and
//! vignetting, gamma and noise.

use nalgebra::Matrix3;
use parse3d_core::Image;
use rayon::prelude::*;

use super::look::{Look, rand01};
use super::scene::Scene;

/// Renders the `width x width/2` panorama seen by a camera whose input rays
/// map to room-frame rays by `room_from_input`. `noise` is the amplitude of
/// the per-channel noise added after gamma (in `[0, 1]` units).
pub(crate) fn render(
    scene: &Scene,
    look: &Look,
    room_from_input: &Matrix3<f64>,
    width: usize,
    supersample: bool,
    noise: f32,
    noise_seed: u32,
) -> Image<u8> {
    let height = width / 2;
    let k = if supersample { 2 } else { 1 };
    let offsets: &[f64] = if supersample { &[-0.25, 0.25] } else { &[0.0] };
    // Per-sub-column (sin lon, cos lon), per-sub-row (sin lat, cos lat).
    let cols: Vec<(f64, f64)> = (0..width * k)
        .map(|s| parse3d_core::equirect::lon_from_px((s / k) as f64 + offsets[s % k], width).sin_cos())
        .collect();
    let gamma: Vec<f32> = (0..LUT).map(|i| (i as f32 / (LUT - 1) as f32).powf(1.0 / 2.2)).collect();
    let m = room_from_input;
    let inv = 1.0 / (k * k) as f32;
    let cam = &look.camera;
    let vignette = cam.vignette > 0.0;
    let col_lon: Vec<f64> = (0..width).map(|i| parse3d_core::equirect::lon_from_px(i as f64, width)).collect();
    let mut image = Image::<u8>::new(width, height, 3);
    image.data_mut().par_chunks_mut(width * 3).enumerate().for_each(|(j, row)| {
        let rows: [(f64, f64); 2] =
            std::array::from_fn(|r| parse3d_core::equirect::lat_from_py(j as f64 + offsets[r % k], height).sin_cos());
        for i in 0..width {
            let mut acc = [0.0f32; 3];
            for &(sb, cb) in &rows[..k] {
                for &(sl, cl) in &cols[i * k..i * k + k] {
                    let r = [cb * sl, cb * cl, sb];
                    let d = [
                        m[(0, 0)] * r[0] + m[(0, 1)] * r[1] + m[(0, 2)] * r[2],
                        m[(1, 0)] * r[0] + m[(1, 1)] * r[1] + m[(1, 2)] * r[2],
                        m[(2, 0)] * r[0] + m[(2, 1)] * r[1] + m[(2, 2)] * r[2],
                    ];
                    if let Some(hit) = scene.cast(d) {
                        let c = look.shade(scene, &hit);
                        acc[0] += c[0];
                        acc[1] += c[1];
                        acc[2] += c[2];
                    }
                }
            }
            let px = &mut row[i * 3..i * 3 + 3];
            let vig = if vignette {
                cam.vignetting(col_lon[i], parse3d_core::equirect::lat_from_py(j as f64, height))
            } else {
                1.0
            };
            for c in 0..3 {
                let lin = (acc[c] * inv * cam.gain[c] * vig).clamp(0.0, 1.0);
                let g = gamma[(lin * (LUT - 1) as f32 + 0.5) as usize];
                let n = if noise > 0.0 {
                    let s = noise_seed.wrapping_add(c as u32 * 0x9E37);
                    noise * (rand01(s, i as i64, j as i64) + rand01(s ^ 0xA5A5_A5A5, i as i64, j as i64) - 1.0)
                } else {
                    0.0
                };
                px[c] = ((g + n) * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
            }
        }
    });
    image
}

/// Entries of the gamma lookup table.
const LUT: usize = 4096;
